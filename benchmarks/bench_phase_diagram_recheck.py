"""Benchmark: the paper-resolution phase diagrams' undecided chaos candidates, averaged longer.

    .venv/bin/python benchmarks/bench_phase_diagram_recheck.py --only catch                 # the catch bond's
    .venv/bin/python benchmarks/bench_phase_diagram_recheck.py --only slip --t-spectrum 2000
    .venv/bin/python benchmarks/bench_phase_diagram_recheck.py --only catch --t-spectrum 3000 --points 8,1,0 10,8,1

A point of ``bench_phase_diagram_paper.py`` is called chaotic (rule 4) only
when its largest exponent over T = 200 lies beyond two standard errors and
the linear-growth floor *and* the convergence diagnostics trust the error
bar. Some irregular points have lambda1 well beyond the bar, but too few
independent samples in T = 200 for the bar to be trusted; the diagnostics
name the longer T that would do. This script takes exactly those seeds
(from the committed summary ``docs/data/phase_diagram_{name}.json``: lambda1
> 2 errors and > the floor, class not chaotic), runs each again with the
same numerics and a longer ``--t-spectrum`` (one ``stchaos phase-diagram``
command per seed, its file in ``campaign/recheck/``; a finished seed is not
run again), and writes ``docs/data/phase_diagram_{name}_recheck.json``: for
each seed the T = 200 and the long-T class, lambda1, its error and the
reason. The rule is not changed: a seed is called chaotic only if the long
run passes it. ``--points`` keeps only the named seeds; a T other than
1500 names its files and its summary ``..._T<T>``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_phase_diagram_paper as paper  # noqa: E402
from chunked import run_chunk, shown, stchaos_command  # noqa: E402


#: the longer averaging time by default (the summaries of other T are named ``..._T<T>``)
T_DEFAULT = 1500.0


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", choices=sorted(paper.DIAGRAMS), default="catch", help="which diagram (default catch)")
    p.add_argument("--t-spectrum", type=float, default=T_DEFAULT, help=f"the longer averaging time T (default {T_DEFAULT:g})")
    p.add_argument("--minutes", type=float, default=60.0, help="wall time for all the reruns (default 60)")
    p.add_argument("--outdir", default=str(ROOT / "campaign" / "recheck"), help="the reruns' files")
    p.add_argument("--data-dir", default=str(ROOT / "docs" / "data"), help="where the summaries are")
    p.add_argument("--points", nargs="+", metavar="ZETA1,B,SEED", help="only these seeds of the candidates")
    return p.parse_args(argv)


def candidates(summary: dict) -> list:
    """The seeds with lambda1 beyond two errors and the floor that the rule left undecided (not chaotic)."""
    from analysis.pattern_class import beyond_bar

    num = summary["numerics"]
    out = []
    for cell in summary["cells"]:
        for s in cell["seeds"]:
            lam, err = s.get("lambda1"), s.get("lambda1_stderr")
            if lam is None or err is None or s["phase"] == "chaotic":
                continue
            if beyond_bar(lam, err, num["t_align"], num["t_spectrum"]):
                out.append({"values": cell["values"], "seed": s["seed"], "phase": s["phase"], "lambda1": lam,
                            "lambda1_stderr": err, "reason": s["reason"]})
    return sorted(out, key=lambda c: -c["lambda1"])  # the likeliest chaos first


def rerun(args, name: str, cand: dict, numerics: dict, seconds: float) -> dict:
    """One seed again with the summary's numerics but the longer T; its own file, so a finished seed is read back,
    not recomputed."""
    from stchaos.elastomer.phase_diagram import stored_diagram

    if numerics["dt"] != paper.DIAGRAMS[name]["dt"]:
        raise SystemExit(f"the {name} summary was run with dt={numerics['dt']:g}, the campaign script now uses "
                         f"dt={paper.DIAGRAMS[name]['dt']:g}: rerun the campaign first")
    v = cand["values"]
    tag = f"{name}_zeta1={v['zeta1']:g}_B={v['B']:g}_seed={cand['seed']}{_suffix(args)}"
    out = Path(args.outdir) / f"{tag}.h5"
    pargs = paper.parse(["--zeta1", f"{v['zeta1']:g}", "--B", f"{v['B']:g}", "--seeds", str(cand["seed"]),
                         "--t-total", f"{numerics['t_total']:g}", "--t-window", f"{numerics['t_window']:g}",
                         "--t-align", f"{numerics['t_align']:g}", "--t-spectrum", f"{args.t_spectrum:g}",
                         "--workers", "1", "--outdir", args.outdir])
    vary = paper.grid(pargs)
    dia = stored_diagram(out, paper.DIAGRAMS[name]["scene"], vary)
    chunk = None
    if not dia.points[0]["computed"]:
        cmd = stchaos_command(*paper.command(pargs, name))
        cmd[cmd.index("--out") + 1] = str(out.resolve())
        chunk = run_chunk(cmd, seconds)
        dia = stored_diagram(out, paper.DIAGRAMS[name]["scene"], vary)
    p = dia.points[0]
    return {"values": v, "seed": cand["seed"], "file": shown(out),
            "short": {k: cand[k] for k in ("phase", "lambda1", "lambda1_stderr", "reason")},
            "long": {"phase": p["phase"], "lambda1": p.get("lambda1"), "lambda1_stderr": p.get("lambda1_stderr"),
                     "reason": p.get("reason"), "notes": p.get("notes", []), "wall_s": p.get("wall_s")},
            "chunk": chunk}


def _suffix(args) -> str:
    return "" if args.t_spectrum == T_DEFAULT else f"_T{args.t_spectrum:g}"


def _selected(cands: list, points) -> list:
    if not points:
        return cands
    wanted = {tuple(float(x) for x in p.split(",")) for p in points}
    chosen = [c for c in cands if (c["values"]["zeta1"], c["values"]["B"], float(c["seed"])) in wanted]
    if len(chosen) < len(wanted):
        print(f"  {len(wanted) - len(chosen)} of the --points are not candidates (or not on the grid): skipped",
              file=sys.stderr)
    return chosen


def main(argv=None) -> int:
    from stchaos.run.campaign import write_summary

    args = parse(argv)
    name = args.only
    Path(args.outdir).mkdir(parents=True, exist_ok=True)
    summary = json.loads((Path(args.data_dir) / f"phase_diagram_{name}.json").read_text())
    cands = _selected(candidates(summary), args.points)
    print(f"{name}: {len(cands)} seeds with lambda1 beyond the bar and the floor, not chaotic", file=sys.stderr)
    deadline = time.perf_counter() + args.minutes * 60
    rows, failed = [], False
    for cand in cands:
        left = deadline - time.perf_counter()
        if left < 1.0:
            break
        row = rerun(args, name, cand, summary["numerics"], left)
        rows.append(row)
        chunk = row["chunk"]
        if chunk is not None and chunk["finished"] and chunk["returncode"] != 0:  # failed: keep what was done
            print(chunk["stderr_tail"], file=sys.stderr)
            failed = True
            break
        s, lg = row["short"], row["long"]
        print(f"  {row['values']} seed {row['seed']}: T = {summary['numerics']['t_spectrum']:g} {s['phase']} "
              f"{s['lambda1']:.4g} +- {s['lambda1_stderr']:.2g}; T = {args.t_spectrum:g} {lg['phase']} "
              f"{lg['lambda1']} +- {lg['lambda1_stderr']}", file=sys.stderr)
    found: list = []
    result = paper._finite({"diagram": name, "numerics": dict(summary["numerics"], t_spectrum=args.t_spectrum),
                            "t_spectrum_before": summary["numerics"]["t_spectrum"], "n_candidates": len(cands),
                            "n_done": sum(r["long"]["phase"] != "pending" for r in rows), "seeds": rows},
                           "recheck", found)
    result["non_finite_replaced_by_null"] = found
    path = Path(args.data_dir) / f"phase_diagram_{name}_recheck{_suffix(args)}.json"
    write_summary(path, result)
    print(f"wrote {path}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
