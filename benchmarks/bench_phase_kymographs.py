"""Benchmark figure: kymographs of the myosin density in chosen cells of a paper-resolution phase diagram.

    .venv/bin/python benchmarks/bench_phase_kymographs.py --only catch     # docs/figures/phase_kymographs_catch.png
    .venv/bin/python benchmarks/bench_phase_kymographs.py --only slip --cells 16,2,0 12,6,0

Each panel is one seed of one cell of ``bench_phase_diagram_paper.py``, run
again with the campaign's numerics (the same scene, n = 256, order 4, dt,
seed and run length; no spectrum) and drawn over the classified window
(t = 40-50 catch, 50-60 slip). The panel's title is the class the campaign
stored for that seed (``docs/data/phase_diagram_{name}.json``), so the
picture shows what each class of the diagram looks like, and the reason the
rule gave is printed beside it; ``docs/data/phase_kymographs_{name}.json``
records each panel's stored class beside the class of the rerun (without
a spectrum, so a time-dependent state may differ only in its chaos
verdict). A run takes seconds (4 s on a quiet core).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_phase_diagram_paper as paper  # noqa: E402
from chunked import shown  # noqa: E402

#: the lowest density the colours resolve (the fields are positive; far below the homogeneous 1/k = 5)
LOG_FLOOR = 1e-3

#: (zeta1, B, seed) per panel: one of each class the diagram shows, and its chaos candidates
CELLS = {
    "catch": ["4,5,0", "14,7,0", "14,4,0", "6,3,0", "10,3,0", "8,1,0", "8,6,0", "2,1,0", "22,7,1"],
    "slip": ["16,2,0", "12,6,0", "6,1,0", "8,4,0", "6,6,0", "18,1,0"],
}


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", choices=sorted(paper.DIAGRAMS), default="catch", help="which diagram (default catch)")
    p.add_argument("--cells", nargs="+", help="ZETA1,B,SEED per panel (default: one of each class)")
    p.add_argument("--data-dir", default=str(ROOT / "docs" / "data"), help="where the campaign's summary is")
    p.add_argument("--figure-dir", default=str(ROOT / "docs" / "figures"), help="where the figure goes")
    return p.parse_args(argv)


def stored_seed(summary: dict, zeta1: float, B: float, seed: int) -> dict:
    """The campaign's evidence for one seed of one cell (KeyError if the grid has no such point)."""
    for cell in summary["cells"]:
        if cell["values"] == {"zeta1": zeta1, "B": B}:
            for s in cell["seeds"]:
                if s["seed"] == seed:
                    return s
    raise KeyError(f"no point zeta1={zeta1:g}, B={B:g}, seed={seed} in the {summary['diagram']} summary")


def run_window(name: str, summary: dict, zeta1: float, B: float, seed: int):
    """The classified window of one seed, recomputed with the campaign's numerics (no spectrum)."""
    from stchaos.elastomer.phase_diagram import measure_phase

    num = summary["numerics"]  # the scene, grid and numerics as the campaign ran them
    params = dict(summary["set"], zeta1=zeta1, B=B)
    res = measure_phase(summary["scene"], params, t_total=num["t_total"], t_window=num["t_window"], dt=num["dt"],
                        seed=seed, exponents=0)
    return res


def main(argv=None) -> int:
    from stchaos.plots.backend import pyplot

    plt = pyplot()
    from matplotlib.colors import LogNorm

    args = parse(argv)
    name = args.only
    summary = json.loads((Path(args.data_dir) / f"phase_diagram_{name}.json").read_text())
    cells = [tuple(float(v) for v in c.split(",")) for c in (args.cells or CELLS[name])]
    ncol = 3
    nrow = -(-len(cells) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.4 * nrow), squeeze=False)
    for ax in axes.flat[len(cells):]:
        ax.axis("off")
    panels = []
    for ax, (z, b, s) in zip(axes.flat, cells):
        t0 = time.perf_counter()
        stored = stored_seed(summary, z, b, int(s))
        res = run_window(name, summary, z, b, int(s))
        title = f"zeta1 = {z:g}, B = {b:g}, seed {int(s)}: {stored['phase']}"
        if res.failure is not None:
            ax.text(0.5, 0.5, f"integration failed\nat t = {stored.get('t_fail')}", ha="center", va="center",
                    transform=ax.transAxes)
        else:
            rho = np.asarray(res.simulation.fields()["rho"])
            t = np.asarray(res.simulation.times)
            x = np.asarray(res.simulation.x)  # the cell centres
            # logarithmic colours where pulses reach many times the depleted background that carries the pattern
            low = max(float(rho.min()), LOG_FLOOR)
            log = float(rho.max()) > 10 * low
            norm = LogNorm(vmin=low, vmax=float(rho.max())) if log else None
            im = ax.pcolormesh(x, t, np.maximum(rho, LOG_FLOOR), shading="auto", cmap="magma", norm=norm)
            fig.colorbar(im, ax=ax, label="rho (log scale)" if log else "rho")
            lam = stored.get("lambda1")
            if lam is not None:
                title += f"\nlambda1 = {lam:.3f} +- {stored['lambda1_stderr']:.3f} (T = {summary['numerics']['t_spectrum']:g})"
            if stored.get("speed") is not None and stored["phase"] != "contractile collapse":
                title += f"; speed {stored['speed']:.2f}"
        ax.set_title(title, fontsize=8)
        ax.set_xlabel("x")
        ax.set_ylabel("t")
        panels.append({"zeta1": z, "B": b, "seed": int(s), "stored_phase": stored["phase"], "rerun_phase": res.phase,
                       "rerun_reason": res.reason, "wall_s": time.perf_counter() - t0})
        print(f"{name} zeta1={z:g} B={b:g} seed={int(s)}: stored {stored['phase']}; rerun {res.phase} "
              f"({time.perf_counter() - t0:.1f} s): {stored['reason'][:160]}", file=sys.stderr)
    fig.suptitle(f"{name} bond: myosin density over the classified window (n = 256, order 4, "
                 f"dt = {summary['numerics']['dt']:g})", fontsize=10)
    fig.tight_layout()
    path = Path(args.figure_dir) / f"phase_kymographs_{name}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    from stchaos.run.campaign import write_summary

    record = Path(args.data_dir) / f"phase_kymographs_{name}.json"
    write_summary(record, {"diagram": name, "figure": shown(path), "panels": panels,
                           "all_reproduced": all(p["stored_phase"] == p["rerun_phase"] for p in panels)})
    print(f"wrote {path} and {record}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
