"""Largest exponent of a scene by an ensemble in a fixed wall-time budget, regimes reported.

Members are added in rounds of ``--workers`` (each round one member per
core, every member its own seed: own initial noise, state transient and
tangent alignment) through one resumable ensemble file, until the next round
would not finish within ``--budget`` seconds (estimated from the rounds so
far). Prints and writes (``--json``) the pooled exponent, each regime's
pooled exponent and member count, and the honest error reached.

Run (kymchaos, 15 minutes on this 2-core machine; see docs/estimators.md)::

    .venv/bin/python benchmarks/bench_ensemble.py kymchaos --budget 900 --t-total 1000 \\
        --exponents 1 --json ensemble_kymchaos.json

It is a benchmark, not a test: nothing here runs in CI.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stchaos.run.cluster import default_workers  # noqa: E402
from stchaos.run.ensemble import ensemble_spectrum  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("target", help="system or scene")
    p.add_argument("--budget", type=float, default=900.0, help="wall-time budget in seconds (default 900)")
    p.add_argument("--t-total", type=float, default=1000.0, help="averaging time per member")
    p.add_argument("--t-transient", type=float, default=None, help="state transient per member (default: scene's)")
    p.add_argument("--t-align", type=float, default=None, help="tangent alignment per member (default: scene's)")
    p.add_argument("--exponents", type=int, default=1)
    p.add_argument("--workers", type=int, default=default_workers())
    p.add_argument("--out", default="bench_ensemble.h5", help="the resumable ensemble file")
    p.add_argument("--json", metavar="FILE", help="write the summary here")
    args = p.parse_args(argv)

    start = time.perf_counter()
    n, rounds, res = 0, [], None
    while True:
        elapsed = time.perf_counter() - start
        per_round = max(rounds) if rounds else 0.0
        if n and elapsed + per_round > args.budget:
            break
        t0 = time.perf_counter()
        n += args.workers
        res = ensemble_spectrum(args.target, members=n, workers=args.workers, out=args.out,
                                exponents=args.exponents, t_total=args.t_total, t_transient=args.t_transient,
                                t_align=args.t_align)
        rounds.append(time.perf_counter() - t0)
        d = res.to_dict()
        print(f"{n} members after {time.perf_counter() - start:.0f} s: lambda1 = {d['exponents'][0]:.5f} "
              f"+- {d['stderr'][0]:.5f}; regimes: "
              + ", ".join(f"{r['name']} ({r['n_members']}): {r['exponents'][0]:.5f} +- {r['stderr'][0]:.5f}"
                          for r in d["ensemble"]["regimes"]), flush=True)
    d = res.to_dict()
    summary = {"target": args.target, "budget_s": args.budget, "wall_s": time.perf_counter() - start,
               "workers": args.workers, "members": d["ensemble"]["n_members"], "t_total_per_member": args.t_total,
               "exponents": args.exponents, "lambda1": d["exponents"][0], "stderr": d["stderr"][0],
               "spread_stderr": d["ensemble"]["spread_stderr"][0], "batch_stderr": d["ensemble"]["batch_stderr"][0],
               "chi2_p": d["ensemble"]["chi2_p"][0],
               "regimes": [{"name": r["name"], "n_members": r["n_members"], "lambda1": r["exponents"][0],
                            "stderr": r["stderr"][0], "features": r["features"]} for r in d["ensemble"]["regimes"]],
               "regime_rule": d["ensemble"]["regime_rule"],
               "member_lambda1": [m["exponents"][0] if m["exponents"] else None for m in d["ensemble"]["members"]],
               "member_regime": [m["regime"] for m in d["ensemble"]["members"]]}
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=1, allow_nan=False))
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
