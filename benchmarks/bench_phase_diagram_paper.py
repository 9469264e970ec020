"""Benchmark campaign: the paper's two phase diagrams in the (zeta1, B) plane at its resolution, in resumable chunks.

    .venv/bin/python benchmarks/bench_phase_diagram_paper.py --chunk-minutes 40        # one chunk of the campaign
    .venv/bin/python benchmarks/bench_phase_diagram_paper.py --zeta1 12,20 --B 4,8 --t-total 6 --t-window 2 \\
        --t-align 1 --t-spectrum 4 --workers 1 --chunk-minutes 0.5 --max-chunks 3 --outdir /tmp/pd \\
        --data-dir /tmp/pd --figure-dir /tmp/pd                                           # the smoke version

Each diagram is one ``stchaos phase-diagram`` command over ``--vary zeta1=...
--vary B=... --vary seed=0,1`` (every point from two seeds of the initial
noise; the cell of a (zeta1, B) pair combines them: the same class, else
``multistable`` with both kept), run as a child process for at most
``--chunk-minutes`` (``chunked.run_chunk``: interrupted with SIGINT to its
process group when the time is up; the points finished so far stay in the
``--out`` file and the next chunk, the same command, skips them). After every
chunk, finished or not, the script writes from the file (no simulation):

* ``docs/data/phase_diagram_{catch,slip}.json``: per cell its class and each
  seed's evidence (rule, reason, lambda1 and its error, speed, shape residual,
  spatial symmetry, recurrence, domains, the coexistence features, the
  collapse time, wall time), the counts, the coexistence and multistable
  cells, the cost per class and the estimate of what remains, and the
  chunks' log (wall times, load);
* ``docs/figures/phase_diagram_{catch,slip}_paper.png`` (pending points grey).

Numerics (the paper's appendix: 256 modes on L = 10, dt = 5e-4 for alpha = 3
and 2e-3 for alpha = -2.32; here finite differences): both diagrams on
n = 256 cells with fourth-order stencils (docs/phase-diagrams.md, "The
campaign at the paper's resolution", for why the slip bond too). Catch bond:
the ``pulse`` scene, dt = 5e-4, run to t = 50, window [40, 50]; slip bond:
the ``wavetrain`` scene, dt = 2e-3, run to t = 60, window [50, 60]; for a
time-dependent state one exponent over T = --t-spectrum after 10 of
alignment. Other parameters are the scenes' (c = 0.1, chi0 = chi1 = 1,
chi2 = 0.01, chi3 = -0.001, D = 1, zeta2 = 0.215, k = 0.2).

The files ``campaign/phase_diagram_{catch,slip}.h5`` (and their
``.chunks.json`` logs) are the campaign's state: keep them between sessions,
do not commit them; commit the summaries and the figures. Do not run other
benchmarks while a chunk occupies both cores.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from chunked import load_chunks, run_chunk, save_chunks, shown, stchaos_command  # noqa: E402

#: the two diagrams: scene, fixed grid overrides, step, run and window (docs/phase-diagrams.md)
DIAGRAMS = {
    "slip": {"scene": "wavetrain", "alpha": -2.32, "set": {"n": 256, "order": 4}, "dt": 2e-3, "t_total": 60.0},
    "catch": {"scene": "pulse", "alpha": 3.0, "set": {"n": 256, "order": 4}, "dt": 5e-4, "t_total": 50.0},
}

#: features of a point kept as its evidence in the summary (analysis.pattern_class.PatternFeatures)
EVIDENCE_FEATURES = ("contrast_end", "shape_residual", "speed", "position_rms_cells", "undersampled", "symmetry",
                     "period", "n_domains", "n_static_domains", "transient_fraction", "free_coverage", "free_width",
                     "moving_domains")


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", choices=sorted(DIAGRAMS), help="one diagram (default: slip, then catch)")
    p.add_argument("--zeta1", default="2:22:2", help="zeta1 values, --vary notation (default 2:22:2, 11 values)")
    p.add_argument("--B", default="1:8:1", help="B values (default 1:8:1, 8 values)")
    p.add_argument("--seeds", default="0,1", help="seeds of the initial noise per point (default 0,1)")
    p.add_argument("--t-total", type=float, help="simulated time (default: catch 50, slip 60)")
    p.add_argument("--t-window", type=float, default=10.0, help="classified final part (default 10)")
    p.add_argument("--t-align", type=float, default=10.0, help="spectrum alignment (default 10)")
    p.add_argument("--t-spectrum", type=float, default=200.0, help="spectrum averaging time T (default 200)")
    p.add_argument("--workers", type=int, default=2, help="points in parallel (default 2 cores)")
    p.add_argument("--chunk-minutes", type=float, default=40.0, help="wall time of one chunk, both diagrams (40)")
    p.add_argument("--max-chunks", type=int, default=1, help="chunks in this invocation (default 1)")
    p.add_argument("--retry-failed", action="store_true", help="compute again points stored as failed")
    p.add_argument("--outdir", default=str(ROOT / "campaign"), help="the resumable files (not committed)")
    p.add_argument("--data-dir", default=str(ROOT / "docs" / "data"), help="where the summaries go")
    p.add_argument("--figure-dir", default=str(ROOT / "docs" / "figures"), help="where the figures go")
    return p.parse_args(argv)


def grid(args) -> dict:
    from stchaos.cli.parsing import parse_vary

    vary = {name: parse_vary(f"{name}={text}")[1] for name, text in (("zeta1", args.zeta1), ("B", args.B),
                                                                      ("seed", args.seeds))}
    vary["seed"] = [int(s) for s in vary["seed"]]
    return vary


def _values_text(values) -> str:
    return ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)


def paths(args, name: str) -> dict:
    out = Path(args.outdir) / f"phase_diagram_{name}.h5"
    return {"out": out, "log": out.with_suffix(".chunks.json"),
            "summary": Path(args.data_dir) / f"phase_diagram_{name}.json",
            "figure": Path(args.figure_dir) / f"phase_diagram_{name}_paper.png"}


def numerics(args, name: str) -> dict:
    spec = DIAGRAMS[name]
    return {"dt": spec["dt"], "t_total": args.t_total if args.t_total is not None else spec["t_total"],
            "t_window": args.t_window, "t_align": args.t_align, "t_spectrum": args.t_spectrum, "exponents": 1}


def command(args, name: str) -> list:
    """The ``stchaos phase-diagram`` arguments of one diagram (``--out`` as the summary shows it)."""
    spec, vary = DIAGRAMS[name], grid(args)
    cmd = ["phase-diagram", spec["scene"]]
    for key, values in vary.items():
        cmd += ["--vary", f"{key}={_values_text(values)}"]
    for key, value in spec["set"].items():
        cmd += ["--set", f"{key}={value}"]
    for key, value in numerics(args, name).items():
        cmd += [f"--{key.replace('_', '-')}", f"{value:g}"]
    cmd += ["--workers", str(args.workers), "--out", shown(paths(args, name)["out"]), "--json", "--quiet"]
    if args.retry_failed:
        cmd.append("--retry-failed")
    return cmd


def _finite(obj, where: str, found: list):
    """``obj`` with every non-finite float replaced by None; the places are listed in ``found`` (never silent)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        found.append(where)
        return None
    if isinstance(obj, dict):
        return {k: _finite(v, f"{where}.{k}", found) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v, f"{where}[{i}]", found) for i, v in enumerate(obj)]
    return obj


def evidence(point: dict) -> dict:
    """What the summary keeps of one seed's point: its class, why, and the measured features."""
    feats = point.get("features") or {}
    out = {"group": point["group"], "seed": point.get("seed"), "phase": point["phase"], "rule": point.get("rule"),
           "reason": point.get("reason"), "notes": point.get("notes", []), "status": point.get("status"),
           "lambda1": point.get("lambda1"), "lambda1_stderr": point.get("lambda1_stderr"),
           "t_fail": (point.get("collapse") or {}).get("t_fail"), "wall_s": point.get("wall_s")}
    out.update({k: feats.get(k) for k in EVIDENCE_FEATURES})
    return out


def cost(points: list, pending: int, workers: int) -> dict:
    """Wall time per point by class (as measured, under whatever load the chunks had) and what remains."""
    by_class: dict = {}
    for p in points:
        if p["phase"] != "pending" and p.get("wall_s") is not None:
            by_class.setdefault(p["phase"], []).append(p["wall_s"])
    walls = [w for ws in by_class.values() for w in ws]
    median = statistics.median(walls) if walls else None
    return {"per_class": {k: {"n": len(v), "median_s": statistics.median(v), "max_s": max(v)}
                          for k, v in sorted(by_class.items())},
            "points_wall_s": float(sum(walls)), "median_point_s": median,
            "estimate_remaining_s": None if median is None else median * pending / max(workers, 1)}


def write_outputs(args, name: str, chunks: list) -> dict:
    from stchaos.elastomer.phase_diagram import MULTISTABLE, PENDING, stored_diagram
    from stchaos.plots.phase import phase_diagram_plot
    from stchaos.run.campaign import write_summary

    spec, where = DIAGRAMS[name], paths(args, name)
    dia = stored_diagram(where["out"], spec["scene"], grid(args))
    by_group = {p["group"]: p for p in dia.points}
    cells = []
    for c in dia.cells():
        cells.append({"values": c["values"], "phase": c["phase"], "complete": c["complete"],
                      "phases": c["phases"], "seeds": [evidence(by_group[g]) for g in c["groups"]]})
    d = dia.to_dict()
    pending = d["counts"].get(PENDING, 0)
    summary = {
        "diagram": name, "scene": spec["scene"], "alpha": spec["alpha"], "set": spec["set"],
        "numerics": numerics(args, name), "vary": dia.vary, "file": shown(where["out"]),
        "status": "complete" if pending == 0 else "partial", "n_points": d["n_points"],
        "n_done": d["n_points"] - pending, "counts": d["counts"], "n_cells": d["n_cells"],
        "cell_counts": d["cell_counts"],
        "coexistence": [c for c in cells if "coexistence" in c["phases"]],
        "multistable": [{"values": c["values"], "phases": c["phases"]} for c in cells if c["phase"] == MULTISTABLE],
        "cost": cost(dia.points, pending, args.workers), "cells": cells,
        "campaign": {"command": "stchaos " + " ".join(command(args, name)),
                     "chunks": chunks,
                     "wall_s_total": float(sum(ch["wall_s"] for ch in chunks))},
    }
    found: list = []
    summary = _finite(summary, "summary", found)
    summary["non_finite_replaced_by_null"] = found
    where["summary"].parent.mkdir(parents=True, exist_ok=True)
    write_summary(where["summary"], summary)
    where["figure"].parent.mkdir(parents=True, exist_ok=True)
    num = summary["numerics"]
    title = (f"{name} bond, alpha = {spec['alpha']:g}: {spec['scene']} scene, n = {spec['set']['n']}, order "
             f"{spec['set']['order']}, dt = {num['dt']:g}\nwindow t = {num['t_total'] - num['t_window']:g}-"
             f"{num['t_total']:g}, T = {num['t_spectrum']:g}; seeds {_values_text(dia.vary['seed'])} per cell; "
             f"{summary['n_done']} of {summary['n_points']} points done")
    phase_diagram_plot(dia.cell_diagram(), where["figure"], title=title, params=dict(spec["set"]))
    return summary


def main(argv=None) -> int:
    args = parse(argv)
    Path(args.outdir).mkdir(parents=True, exist_ok=True)
    names = [args.only] if args.only else list(DIAGRAMS)
    summaries = {}
    for _ in range(args.max_chunks):
        deadline = time.perf_counter() + args.chunk_minutes * 60
        ran = False
        for name in names:
            where = paths(args, name)
            chunks = load_chunks(where["log"])
            summary = write_outputs(args, name, chunks)
            summaries[name] = summary
            left = deadline - time.perf_counter()
            if summary["status"] == "complete" or left < 1.0:
                continue
            cmd = stchaos_command(*command(args, name))
            cmd[cmd.index("--out") + 1] = str(where["out"].resolve())
            chunk = dict(run_chunk(cmd, left), diagram=name, done_before=summary["n_done"])
            ran = True
            chunks.append(chunk)
            save_chunks(where["log"], chunks)
            summary = summaries[name] = write_outputs(args, name, chunks)
            chunk_done = summary["n_done"] - chunk["done_before"]
            print(f"{name}: chunk {len(chunks)}: {chunk['wall_s']:.0f} s, finished {chunk['finished']}, rc "
                  f"{chunk['returncode']}, {chunk_done} points this chunk, {summary['n_done']} of "
                  f"{summary['n_points']} done", file=sys.stderr)
            if chunk["finished"] and chunk["returncode"] != 0:
                print(chunk["stderr_tail"], file=sys.stderr)
                return 1
        if not ran:
            break
    for name, s in summaries.items():
        counts = ", ".join(f"{k} {v}" for k, v in s["cell_counts"].items())
        est = s["cost"]["estimate_remaining_s"]
        print(f"{name}: {s['status']}, {s['n_done']} of {s['n_points']} points; cells: {counts}"
              + ("" if est is None or s["status"] == "complete" else f"; about {est / 60:.0f} min left"))
        print(f"  summary {paths(args, name)['summary']}, figure {paths(args, name)['figure']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
