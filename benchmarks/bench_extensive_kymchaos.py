"""Benchmark: is the elastomer's chaos extensive? The size-study campaign on kymchaos, in resumable chunks.

Runs ``stchaos scaling kymchaos --lengths 30,45,60,90,120 --exponents auto
--ensemble 4 --out FILE.h5`` as a child process for at most
``--chunk-minutes``; when the chunk's time is up the child is interrupted
(SIGINT to its process group, so its dask workers shut down; SIGKILL after
60 s) and the next invocation of this script resumes from the file: the
lengths done and every member done of the length in progress are kept
(``stchaos.run.size_scaling``). After every chunk, finished or not, the
summary is written from the ``--out`` file (``stchaos.run.campaign.campaign_summary``:
per length over the members called chaotic, λ1, n_positive, the zero
crossing of the Lyapunov density, D_KY, h_KS with ensemble errors, the
exponents near zero, fits against L, the verdict) together with the chunks'
log, the precision of the zero-crossing density at each length against
``--precision`` (default ±15 %) and the averaging time that would reach it,
and the figure (``stchaos.plots.scaling.plot_campaign``). Commit the summary
and the figure after each chunk; rerun the same command in the next session.

    .venv/bin/python benchmarks/bench_extensive_kymchaos.py --chunk-minutes 40     # the campaign, one chunk
    .venv/bin/python benchmarks/bench_extensive_kymchaos.py --target ks --lengths 22,44 --members 2 \\
        --t-total 200 --t-transient 50 --t-align 20 --out /tmp/ks.h5 --summary /tmp/ks.json --figure /tmp/ks.png

Do not run other benchmarks while a chunk occupies both cores.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from chunked import load_chunks, run_chunk as run_child, save_chunks, shown, stchaos_command  # noqa: E402

#: exact zero exponents of the symmetries (docs/numerics.md): kymchaos time and space translation and the conserved
#: mean strain; Kuramoto-Sivashinsky (mean-free tangent space) time and space translation
SYMMETRY_ZEROS = {"kymchaos": 3, "ks": 2}


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--target", default="kymchaos")
    p.add_argument("--lengths", default="30,45,60,90,120")
    p.add_argument("--members", type=int, default=4, help="ensemble members per length (default 4)")
    p.add_argument("--workers", type=int, default=2, help="dask workers: members in parallel (default 2 cores)")
    p.add_argument("--t-total", type=float, default=1000.0, help="averaging time of each member (default 1000)")
    p.add_argument("--t-transient", type=float, default=400.0, help="state transient (default 400)")
    p.add_argument("--t-align", type=float, default=50.0, help="tangent alignment (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--symmetry-zeros", type=int, default=None, help="default: SYMMETRY_ZEROS of the target")
    p.add_argument("--chunk-minutes", type=float, default=40.0, help="wall time of one chunk (default 40)")
    p.add_argument("--max-chunks", type=int, default=1, help="chunks in this invocation (default 1)")
    p.add_argument("--precision", type=float, default=0.15, help="relative error of the density to reach")
    p.add_argument("--out", default=str(ROOT / "campaign" / "extensive_kymchaos.h5"),
                   help="the resumable file (not committed; default campaign/extensive_kymchaos.h5)")
    p.add_argument("--summary", default=str(ROOT / "docs" / "data" / "extensive_kymchaos.json"))
    p.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "extensive_kymchaos.png"))
    args = p.parse_args(argv)
    if args.symmetry_zeros is None:
        args.symmetry_zeros = SYMMETRY_ZEROS.get(args.target)
    return args


def command(args) -> list:
    cmd = ["scaling", args.target, "--lengths", args.lengths, "--exponents", "auto", "--ensemble",
           str(args.members), "--workers", str(args.workers), "--t-total", f"{args.t_total:g}", "--t-transient",
           f"{args.t_transient:g}", "--t-align", f"{args.t_align:g}", "--seed", str(args.seed), "--out", shown(args.out),
           "--json", "--quiet"]
    if args.symmetry_zeros is not None:
        cmd += ["--symmetry-zeros", str(args.symmetry_zeros)]
    return cmd


def run_chunk(args) -> dict:
    """One chunk: the command for at most --chunk-minutes, interrupted (its process group) when time is up."""
    cmd = stchaos_command(*command(args))
    cmd[cmd.index("--out") + 1] = str(Path(args.out).resolve())
    return run_child(cmd, args.chunk_minutes * 60)


def precision(extensivity: dict, target: float, t_total: float, members: int) -> list:
    """Per length: the zero-crossing density's relative error, whether it reaches ``target``, and the averaging
    time per member that would (ensemble errors scale as 1/sqrt(members x T))."""
    rows = []
    for row in extensivity["per_length"]:
        d = row["zero_crossing_density"]
        if d["value"] is None or d["stderr"] is None or d["value"] <= 0:
            rows.append({"length": row["length"], "relative_error": None, "ok": None, "t_total_needed": None})
            continue
        rel = d["stderr"] / d["value"]
        scale = (rel / target) ** 2 * members / max(row["n_chaotic"], 1)
        rows.append({"length": row["length"], "relative_error": rel, "ok": rel <= target,
                     "t_total_needed": None if not math.isfinite(scale) else math.ceil(t_total * max(scale, 1.0))})
    return rows


def write_outputs(args, chunks: list) -> dict | None:
    from stchaos.plots.scaling import plot_campaign
    from stchaos.run.campaign import campaign_summary, write_summary

    if not Path(args.out).exists():
        return None
    summary = campaign_summary(args.out, symmetry_zeros=args.symmetry_zeros)
    summary["file"] = shown(args.out)
    summary["campaign"] = {"command": "stchaos " + " ".join(command(args)), "chunks": chunks,
                           "wall_s_total": float(sum(c["wall_s"] for c in chunks)),
                           "precision_target": args.precision,
                           "precision": precision(summary["extensivity"], args.precision, args.t_total, args.members)}
    Path(args.summary).parent.mkdir(parents=True, exist_ok=True)
    write_summary(args.summary, summary)
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    plot_campaign(summary["extensivity"], args.figure, title=f"{args.target} size study")
    return summary


def main(argv=None) -> int:
    args = parse(argv)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    log = Path(args.out).with_suffix(".chunks.json")
    chunks = load_chunks(log)
    summary = None
    for _ in range(args.max_chunks):
        chunk = run_chunk(args)
        chunks.append(chunk)
        save_chunks(log, chunks)
        summary = write_outputs(args, chunks)
        status = "no file yet" if summary is None else summary["status"]
        print(f"chunk {len(chunks)}: {chunk['wall_s']:.0f} s, finished {chunk['finished']}, rc "
              f"{chunk['returncode']}, file status {status}", file=sys.stderr)
        if chunk["finished"] and chunk["returncode"] != 0:
            print(chunk["stderr_tail"], file=sys.stderr)
            return 1
        if summary is not None and summary["status"] == "complete":
            break
    if summary is not None:
        ext = summary["extensivity"]
        for row in ext["per_length"]:
            cells = {m: row[m] for m in ("max_exponent", "zero_crossing", "kaplan_yorke_dimension", "ks_entropy")}
            text = ", ".join(f"{m} {v['value']:.4g}" + ("" if v["stderr"] is None else f" ± {v['stderr']:.2g}")
                             for m, v in cells.items() if v["value"] is not None)
            print(f"L = {row['length']:g}: {row['n_chaotic']} of {row['n_members']} chaotic, K = {row['k']}, "
                  f"near zero {row['near_zero']}; {text}")
        print(f"verdict: {ext['verdict']}")
        print(f"summary {args.summary}, figure {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
