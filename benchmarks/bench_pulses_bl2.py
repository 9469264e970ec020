"""Benchmark (not a test): does the travelling pulse's boundary layer have a solution at second order?

    nice -n 10 .venv/bin/python benchmarks/bench_pulses_bl2.py     # docs/data/pulses_bl2.json, ~5 min on one core

At B = 5, zeta1 = 4, D = 0.5, R = 10 (:mod:`stchaos.elastomer.pulse_boundary_layer`):
a seeded multi-start of ``fit(order=2)`` (``--starts`` random starts in
``BL2_BOX`` plus the paper's constants and the first-order solution), each end
polished by ``solve`` (Newton: roots only); ``order_homotopy`` from the
first-order solution in the weight of the second-order terms, and its fold,
also along the first-order speed curves (zeta1 at B = 5, B at zeta1 = 8) and
in D. docs/travelling-pulses.md, "The boundary layer at second order", shows
the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_pulses import DATA, _write  # noqa: E402


#: the multi-start box of this benchmark: (c2, v, eps_min, xi_min, eps_max, xi_max), around the first-order
#: solution (4.98, -6.44, -3.33, 0.077, 1.63, 0.109) and the paper's constants (8.03, -5.3, -3.61, 0.26, 2.77, 0.13)
BL2_BOX = ((2.0, 12.0), (-10.0, -3.0), (-6.0, -1.0), (0.02, 0.5), (0.5, 4.0), (0.02, 0.5))


def boundary_layer_second_order(path: str, starts: int = 100, seed: int = 22) -> dict:
    """Does the second-order matching have a solution? A seeded multi-start of least squares (each end then
    polished by Newton, which returns roots only), the homotopy from the first-order solution in the weight of the
    second-order terms, and that homotopy's fold along the first-order speed curves."""
    from stchaos import provenance
    from stchaos.elastomer import pulse_boundary_layer as bl

    data = {"provenance": provenance.record(), "boundary_layer_parameters": dict(bl.PARAMETERS),
            "constants_order": list(bl.CONSTANTS), "box": [list(b) for b in BL2_BOX], "seed": seed, "wall_s": {}}
    t0 = time.perf_counter()
    lo, hi = np.array(BL2_BOX).T
    first = bl.fit(order=1)
    x1 = [first.constants[k] for k in bl.CONSTANTS]
    named = [("paper", [bl.PAPER[k] for k in bl.CONSTANTS]), ("first_order", x1)]
    rng = np.random.default_rng(seed)
    runs = []
    for label, x0 in named + [(f"random_{i}", list(lo + (hi - lo) * rng.random(6))) for i in range(starts)]:
        f = bl.fit(start=x0, order=2)
        end = [f.constants[k] for k in bl.CONSTANTS]
        root = bl.solve(start=end, order=2)
        runs.append({"start_label": label, "start": [float(z) for z in x0], "end": end, "cost": f.cost,
                     "residual": [float(z) for z in f.residual], "root": None if root is None else root.constants})
    clusters: dict = {}
    for r in runs:
        key = tuple(round(z, 3) for z in r["end"])
        c = clusters.setdefault(key, {"end": r["end"], "cost": r["cost"], "residual": r["residual"], "count": 0})
        c["count"] += 1
    data["multistart"] = {"runs": runs, "roots": sum(r["root"] is not None for r in runs),
                          "best_cost": min(r["cost"] for r in runs),
                          "minima": sorted(clusters.values(), key=lambda c: c["cost"])}
    data["wall_s"]["multistart"] = time.perf_counter() - t0
    print(json.dumps({"part": "bl2_multistart", "starts": len(runs), "roots": data["multistart"]["roots"],
                      "best_cost": data["multistart"]["best_cost"],
                      "minima": [(c["count"], c["cost"], [round(z, 4) for z in c["end"]])
                                 for c in data["multistart"]["minima"][:6]]}), flush=True)

    t0 = time.perf_counter()
    h = bl.order_homotopy()
    data["homotopy"] = {"fold": h.fold, "fold_constants": h.fold_constants, "s": [float(z) for z in h.s],
                        "v": [float(z) for z in h.constants[:, 1]], "reached": h.second_order is not None}
    sol = bl.inner(np.array([-first.constants["xi_min"], first.constants["xi_max"]]) * abs(first.constants["v"])
                   / bl.PARAMETERS["D"], first.constants["c2"], first.constants["v"])
    d = sol.delta
    data["orders_at_first_order_solution"] = {  # each order's term of eps, eps', eps'' at xi_max
        "eps": [float(sol.eps0[1]), float(d * sol.eps1[1]), float(d * d * sol.eps2[1])],
        "deps": [float(sol.deps[0, 1] / d), float(sol.deps[1, 1]), float(d * sol.deps[2, 1])],
        "d2eps": [0.0, float(sol.d2eps[1, 1] / d), float(sol.d2eps[2, 1])]}
    folds = {}
    for name, down, up, base, start in (("zeta1", [4.0, 3.0, 2.0, 1.5], list(np.arange(4.0, 24.01, 2.0)), {"B": 5.0},
                                         None),
                                        ("B", [5.0, 2.5, 1.0, 0.5], list(np.arange(5.0, 12.01, 1.0)), {"zeta1": 8.0},
                                         "zeta1=8")):
        if start == "zeta1=8":
            f8 = bl.speed_curve("zeta1", [4.0, 6.0, 8.0], {"B": 5.0}, order=1)[-1]
            start = [f8.constants[k] for k in bl.CONSTANTS]
        rows = []
        for values in (down, up):
            for z, f in zip(values, bl.speed_curve(name, values, base, start=start, order=1)):
                hz = None if f is None else bl.order_homotopy({**base, name: float(z)},
                                                               start=[f.constants[k] for k in bl.CONSTANTS])
                rows.append({name: float(z), "v_first_order": None if f is None else f.constants["v"],
                             "fold": None if hz is None else hz.fold,
                             "second_order": None if hz is None or hz.second_order is None else
                             hz.second_order.constants})
        folds[name] = sorted({r[name]: r for r in rows}.values(), key=lambda r: r[name])
        print(json.dumps({"part": f"bl2_fold_{name}", "points": [(r[name], r["fold"]) for r in folds[name]]}),
              flush=True)
    data["homotopy_fold_zeta1_B5"], data["homotopy_fold_B_zeta1_8"] = folds["zeta1"], folds["B"]
    rows, Ds = [], [0.5, 0.4, 0.3, 0.2, 0.1, 0.05]  # smaller D, smaller Delta: does the second order get closer?
    for Dv, f in zip(Ds, bl.speed_curve("D", Ds, {}, order=1)):
        if f is None:
            rows.append({"D": Dv, "fold": None})
            continue
        k = f.constants
        hD = bl.order_homotopy({"D": Dv}, start=[k[n] for n in bl.CONSTANTS])
        s = bl.inner(np.array([k["xi_max"]]) * abs(k["v"]) / Dv, k["c2"], k["v"], {"D": Dv})
        rows.append({"D": Dv, "delta": s.delta, "v_first_order": k["v"], "fold": hD.fold,
                     "d2eps_orders_at_xi_max": [0.0, float(s.d2eps[1, 0] / s.delta), float(s.d2eps[2, 0])],
                     "eps_orders_at_xi_max": [float(s.eps0[0]), float(s.delta * s.eps1[0]),
                                              float(s.delta ** 2 * s.eps2[0])]})
    data["homotopy_fold_D"] = rows
    print(json.dumps({"part": "bl2_fold_D", "points": rows}), flush=True)
    data["wall_s"]["homotopy"] = time.perf_counter() - t0
    print(json.dumps({"part": "bl2_homotopy", "fold": h.fold, "fold_constants": h.fold_constants,
                      "orders": data["orders_at_first_order_solution"], "wall_s": data["wall_s"]}), flush=True)
    _write(path, data)
    return data


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=DATA, help="folder of pulses_bl2.json (default docs/data)")
    ap.add_argument("--starts", type=int, default=100, help="random starts (default 100)")
    args = ap.parse_args(argv)
    from stchaos import provenance

    provenance.set_command(["benchmarks/bench_pulses_bl2.py", *(argv if argv is not None else sys.argv[1:])])
    boundary_layer_second_order(os.path.join(args.data, "pulses_bl2.json"), starts=args.starts)


if __name__ == "__main__":
    main()
