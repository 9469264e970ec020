"""Benchmark (not a test): the paper's two phase diagrams in the (zeta1, B) plane on a coarse grid, by the CLI.

    .venv/bin/python benchmarks/bench_phase_diagram.py [--outdir DIR] [--workers 1] [--only catch|slip]

Common parameters (docs/model.md): c = 0.1, chi0 = chi1 = 1,
chi2 = 0.01, chi3 = -0.001, D = 1, zeta2 = 0.215, k = 0.2, L = 10; these are
the ``pulse`` scene's (catch bond, alpha = 3) and the ``wavetrain`` scene's
(slip bond, alpha = -2.32), whose other numerics the two diagrams start
from. The 4 x 3 grid covers the linear classes of the homogeneous state (from
the scenes' grid modes, :func:`stchaos.elastomer.linear_stability.discrete_dispersion`):
zeta1 = 2.5 (stable, damped oscillations at B >= 4) to 17.5 (mechanically
unstable, B' < 0, at B <= 4), B = 2, 4, 8.

* catch bond: n = 256, fourth-order stencils, dt = 5e-4 (the paper's step;
  the scene's n = 128, second order, dt = 1e-3 does not form the pulse:
  docs/phase-diagrams.md), run to t = 50, window [40, 50], one
  exponent over T = 60 after 10 of alignment for time-dependent states;
* slip bond: the wavetrain scene's numerics (n = 128, second order,
  dt = 2e-3, the paper's step), run to t = 60, window [50, 60], one
  exponent over T = 100.

Each diagram is one ``stchaos phase-diagram`` process (one worker); the
script prints one JSON line per diagram (its wall time, its counts and every
point's class) and writes docs/figures/phase_diagram_catch.png and
docs/figures/phase_diagram_slip.png. Rerunning with the same --outdir skips
the points already computed (the sweep is resumable) and, with
``--reclassify``, classifies the stored points again with the current rules
(no new simulation) before drawing.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ZETA1 = "2.5,7.5,12.5,17.5"
B = "2,4,8"

DIAGRAMS = {
    "catch": {"scene": "pulse", "set": ["n=256", "order=4"],
              "title": "catch bond, alpha = 3 (pulse scene; n = 256, order 4, dt = 5e-4; window t = 40-50)",
              "numerics": ["--dt", "5e-4", "--t-total", "50", "--t-window", "10", "--t-spectrum", "60",
                           "--t-align", "10"]},
    "slip": {"scene": "wavetrain", "set": [],
             "title": "slip bond, alpha = -2.32 (wavetrain scene; n = 128, order 2, dt = 2e-3; window t = 50-60)",
             "numerics": ["--dt", "2e-3", "--t-total", "60", "--t-window", "10", "--t-spectrum", "100",
                          "--t-align", "10"]},
}


def run_diagram(name: str, outdir: Path, workers: int) -> dict:
    spec = DIAGRAMS[name]
    stchaos = Path(sys.executable).with_name("stchaos")
    cmd = [str(stchaos), "phase-diagram", spec["scene"], "--vary", f"zeta1={ZETA1}", "--vary", f"B={B}",
           "--workers", str(workers), "--out", str(outdir / f"phase_{name}.h5"),
           "--plot", str(ROOT / "docs" / "figures" / f"phase_diagram_{name}.png"), "--title", spec["title"],
           "--reclassify", "--json", "--quiet"]
    for item in spec["set"]:
        cmd += ["--set", item]
    cmd += spec["numerics"]
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{name}: exit {proc.returncode}: {proc.stderr.strip()}")
    d = json.loads(proc.stdout)
    return {"diagram": name, "command": " ".join(cmd[1:]), "wall_s": wall, "counts": d["counts"],
            "computed": d["computed"], "skipped": d["skipped"],
            "points": [{"zeta1": p["values"]["zeta1"], "B": p["values"]["B"], "phase": p["phase"],
                        "lambda1": p["lambda1"], "lambda1_stderr": p["lambda1_stderr"], "speed": p["speed"],
                        "shape_residual": (p.get("features") or {}).get("shape_residual"),
                        "period": (p.get("features") or {}).get("period"),
                        "symmetry": (p.get("features") or {}).get("symmetry"),
                        "wall_s": p["wall_s"]} for p in d["points"]]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--outdir", help="where the sweep files go (default: a new temporary directory)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--only", choices=sorted(DIAGRAMS))
    args = ap.parse_args(argv)
    outdir = Path(args.outdir) if args.outdir else Path(tempfile.mkdtemp(prefix="stchaos-phase-"))
    outdir.mkdir(parents=True, exist_ok=True)
    total = time.perf_counter()
    for name in ([args.only] if args.only else list(DIAGRAMS)):
        print(json.dumps(run_diagram(name, outdir, args.workers)), flush=True)
    print(json.dumps({"total_wall_s": time.perf_counter() - total, "outdir": str(outdir)}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
