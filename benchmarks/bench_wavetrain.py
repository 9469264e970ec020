"""Wavetrains and nucleation of the active elastomer: the paper's reductions against each other and the PDE.

What it computes (docs/travelling-wavetrains.md shows the figures and the numbers):

1. the comoving system at the paper's Fig. (wavetrainexcit) point, in four variants (unbinding sign as
   derived or as printed; zeta2 = 0.215 or 0): fixed points, Hopf speed, limit cycles at v = -4, and the
   band of speeds with a limit cycle;
2. the region of the zeta1-alpha plane where the comoving system has a limit cycle (at the same
   B, k, c, zeta2), with the Hopf speed and the wavelength;
3. a handful of PDE runs of the ``wavetrain`` scene in the zeta1-alpha plane classified by the phase
   machinery (speed, wavelength L/m), each with the comoving system at the same parameters;
4. nucleation: every threshold of :mod:`stchaos.elastomer.nucleation` at the caption's parameters, and
   short PDE runs of the ``simplified`` scene at those parameters: the growth rate of a small
   perturbation against the dispersion relation on the scene's grid.

Run (about 40 min on a shared 2-core machine; ``--parts`` picks some, each written as it ends)::

    nice -n 10 python benchmarks/bench_wavetrain.py --out docs/data/wavetrain.json --figures docs/figures
    nice -n 10 python benchmarks/bench_wavetrain.py --parts pde,nucleation --out pde.json
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from stchaos.elastomer import nucleation as nu
from stchaos.elastomer import wavetrain as wt
from stchaos.elastomer.linear_stability import discrete_dispersion, scene_values
from stchaos.elastomer.phase_diagram import measure_phase
from stchaos.run.simulate import simulate

VARIANTS = {"derived, zeta2 = 0.215": {}, "derived, zeta2 = 0": {"zeta2": 0.0},
            "printed sign, zeta2 = 0.215": {"printed_sign": True},
            "printed sign, zeta2 = 0": {"printed_sign": True, "zeta2": 0.0}}


def _cycles(vals, **kw):
    return [c.to_dict() for c in wt.limit_cycles(vals, n=kw.pop("n", 30), **kw)]


def _light_cycles(vals):
    """A coarser, shorter search (the scene's k = 0.2 makes orbits long)."""
    return _cycles(vals, n=16, t_max=200.0)


def paper_point(figures) -> dict:
    out = {}
    for name, over in VARIANTS.items():
        vals = wt.comoving_values(over)
        vh = wt.hopf_speed(vals)
        band = []
        if vh is not None:
            for dv in np.arange(-0.3, 0.31, 0.05):
                cyc = _cycles(dict(vals, v=-(vh + dv)))
                band.append({"v": -(vh + dv), "cycles": cyc})
        out[name] = {"fixed_points": [p.to_dict() for p in wt.fixed_points(vals)], "hopf_speed": vh,
                     "cycles_at_v_-4": _cycles(vals), "band": band}
        print(name, "hopf", vh, "cycles at -4:", len(out[name]["cycles_at_v_-4"]),
              "band:", [(round(b["v"], 3), [round(c["wavelength"], 2) for c in b["cycles"]]) for b in band],
              flush=True)
    if figures:
        from stchaos.plots.phase_portrait import plot_phase_portrait

        vals = wt.comoving_values()
        plot_phase_portrait(vals, f"{figures}/comoving_paper_point.png", cycles=[])
        with_cycle = dict(vals, v=-(wt.hopf_speed(vals) - 0.03))
        plot_phase_portrait(with_cycle, f"{figures}/comoving_limit_cycle.png")
    return out


def plane(zeta1s, alphas, fractions=(0.98, 0.99, 0.995, 1.005, 1.01, 1.02)) -> list:
    """Limit cycles near the Hopf speed at each (zeta1, alpha) of the paper's Fig. (c) plane."""
    base = wt.comoving_values()
    rows = []
    for z1 in zeta1s:
        for a in alphas:
            vals = dict(base, zeta1=float(z1), alpha=float(a))
            vh = wt.hopf_speed(vals)
            found = []
            if vh is not None:
                for f in fractions:
                    for c in _cycles(dict(vals, v=-vh * f)):
                        found.append({"v": -vh * f, "wavelength": c["wavelength"], "eps_amplitude": c["eps_amplitude"]})
            rows.append({"zeta1": float(z1), "alpha": float(a), "hopf_speed": vh, "cycles": found})
            print("plane", z1, a, "hopf", None if vh is None else round(vh, 3),
                  [(round(c["v"], 3), round(c["wavelength"], 2)) for c in found], flush=True)
    return rows


def pde_wavetrains(points, t_total=220.0) -> list:
    """The wavetrain scene at a few (zeta1, alpha), classified, with the comoving system at its parameters."""
    rows = []
    for z1, a in points:
        t0 = time.time()
        res = measure_phase("wavetrain", {"zeta1": z1, "alpha": a}, t_total=t_total)
        f = res.features or {}
        length = res.parameters["length"]
        m = f.get("symmetry") or 1
        speed = f.get("speed")
        # the comoving system at the PDE's speed only for a wavetrain: a standing state's speed (~1e-8) makes
        # the comoving field (N / Delta, Delta ~ v) stiff enough to stall the cycle search for tens of minutes
        travelling = res.phase == "wavetrain" and bool(speed)
        p = res.parameters
        vals = wt.comoving_values(dict(B=p["B"], zeta1=z1, alpha=a, c=p["c"], k=p["k"], zeta2=p["zeta2"],
                                       chi0=p["chi0"], v=-abs(speed) if travelling else -1.0))
        vh = wt.hopf_speed(vals)
        near = []
        if vh is not None:
            for fr in (0.995, 1.005, 1.01, 1.02):
                near += [{"v": -vh * fr, **c} for c in _light_cycles(dict(vals, v=-vh * fr))]
        row = {"zeta1": z1, "alpha": a, "phase": res.phase, "reason": res.reason, "speed": speed,
               "wavelength": length / m if res.phase == "wavetrain" else None,
               "comoving_hopf_speed": vh, "comoving_cycles_at_pde_speed": _light_cycles(vals) if travelling else [],
               "comoving_cycles_near_hopf": near, "wall_s": time.time() - t0}
        print("pde", z1, a, res.phase, "speed", speed, "wavelength", row["wavelength"], "hopf", vh,
              "cycles near hopf", [(round(c["v"], 3), round(c["wavelength"], 1)) for c in near], flush=True)
        rows.append(row)
    return rows


def nucleation_runs(zeta1s, t_total=40.0, t_fit=(15.0, 40.0)) -> dict:
    over = {n: nu.CAPTION[n] for n in ("k", "D", "zeta2", "B", "alpha", "c")}
    runs = []
    for z in zeta1s:
        sim = simulate("simplified", dict(over, zeta1=float(z), noise=1e-4), t_total=t_total, save_every=0.5, seed=1)
        frames = np.array(sim.frames)
        g = nu.growth_rate(sim.times, frames, t_fit)
        _, vals = scene_values("simplified", dict(over, zeta1=float(z)))
        d = discrete_dispersion(vals)
        runs.append({"zeta1": float(z), "measured_growth_rate": g, "dispersion_growth_rate": d.max_growth_rate,
                     "final_rho_range": float(np.ptp(frames[-1, 1]))})
        print("nucleation run", z, "measured", round(g, 4), "dispersion", round(d.max_growth_rate, 4), flush=True)
    return {"report": nu.report(), "report_c0": nu.report({"c": 0.0}), "runs": runs,
            "t_total": t_total, "t_fit": list(t_fit), "noise": 1e-4}


def _points(text: str) -> list:
    return [tuple(float(v) for v in pair.split(",")) for pair in text.split()]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="wavetrain.json")
    ap.add_argument("--figures", default="", help="folder for the phase portraits (none if empty)")
    ap.add_argument("--parts", default="paper_point,plane,pde,nucleation",
                    help="comma-separated parts to run (default: all four)")
    ap.add_argument("--pde-points", type=_points, default=_points("17,-2.32 12,-2.32 17,-1 17,-3.5"),
                    help="the (zeta1, alpha) of part pde, as 'Z,A Z,A ...' (default: 17,-2.32 12,-2.32 17,-1 17,-3.5)")
    args = ap.parse_args(argv)
    parts = {
        "paper_point": lambda: paper_point(args.figures),
        "plane": lambda: plane([5.0, 9.68, 14.0, 20.0], [-4.0, -2.32, -1.5, -0.5]),
        "pde": lambda: pde_wavetrains(args.pde_points),
        "nucleation": lambda: nucleation_runs([6.38, 9.71, 10.5, 11.0, 11.8, 12.6, 14.57]),
    }
    t0 = time.time()
    data = {"wall_s": {}}
    for name in args.parts.split(","):
        t = time.time()
        data[name] = parts[name]()
        data["wall_s"][name] = time.time() - t
        with open(args.out, "w") as fh:           # after every part: a long run keeps what it did
            json.dump(data, fh, indent=1, allow_nan=False, default=float)
    print("wrote", args.out, "in", round(time.time() - t0), "s")


if __name__ == "__main__":
    main()
