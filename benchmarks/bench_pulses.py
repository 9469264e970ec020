"""Benchmark (not a test): travelling-pulse speeds and onsets from the reductions and from PDE runs.

    nice -n 10 .venv/bin/python benchmarks/bench_pulses.py --part reductions   # ~3 min on one core
    nice -n 10 .venv/bin/python benchmarks/bench_pulses.py --part pde          # ~10 core-minutes
    nice -n 10 .venv/bin/python benchmarks/bench_pulses.py --part figures      # from the two JSON files

Parts:

* ``reductions`` writes ``docs/data/pulses_reductions.json``: the translation
  reduction (:mod:`stchaos.elastomer.pulse_translation`, the paper's k = 1,
  D = 0.5, zeta2 = 0.2, alpha = 0.2, r = 1, c = 0) -- zeta1^trans against B,
  found from below in each B's branch (``translation_onset``), and the pulse
  fixed point's speed a' continued up in zeta1 from the onset at B = 5 and at
  B = 7.5 (the paper's speed panel); the boundary-layer solution
  (:mod:`stchaos.elastomer.pulse_boundary_layer`, D = 0.5, R = 10, first
  order, ``speed_curve``) -- |v| against zeta1 at B = 5 and against B at
  zeta1 = 8; and the linear instability threshold of the homogeneous state on
  the PDE's grid against B (:mod:`stchaos.elastomer.linear_stability`).
* ``pde`` writes ``docs/data/pulses_pde.json``: the ``simplified`` scene
  (chi = 1) with exactly the reduction's parameters (checked), L = 10, n = 128,
  dt 1e-3, measured by :func:`stchaos.elastomer.pulse_speed.measure_pulse_speed`:
  zeta1 swept up and then down at B = 5, each point started from the last
  state of the previous one (continuation), for two seeds of the initial
  noise, to test the paper's "no hysteresis"; and a resolution check
  (n = 256, fourth order, dt 5e-4) at two points.
* the boundary layer at second order is ``bench_pulses_bl2.py``.
* ``figures`` draws ``docs/figures/pulse_speed_zeta1.png``,
  ``pulse_onset_B.png`` and ``pulse_speed_B.png`` from the two files.

Speeds in the files are lab-frame (``speed``, positive to +x) for the PDE; the
reductions give a' (the pulse moves at -a') and the boundary layer's v (the
paper's xi = x + v t, so the lab speed is -v): the figures compare magnitudes.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import time

import numpy as np

#: the translation reduction's parameters other than B and zeta1 (the paper's caption; c = 0)
TRANSLATION = {"k": 1.0, "D": 0.5, "zeta2": 0.2, "alpha": 0.2, "c": 0.0}
#: the PDE grid of the sweeps and of the resolution check
GRID = {"n": 128, "length": 10.0}
FINE = {"n": 256, "order": 4, "length": 10.0}

DATA = os.path.join("docs", "data")
FIGURES = os.path.join("docs", "figures")


def _write(path, data):
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(data, fh, allow_nan=False, separators=(",", ":"))  # compact: the profiles are long lists
    os.replace(tmp, path)


def _point(f):
    if f is None:
        return None
    return {"p0": f.p0, "p1": f.p1, "e0": f.e0, "e1": f.e1, "speed": f.speed, "stable_2d": f.stable_2d,
            "rho_min": f.rho_min, "eigenvalues_2d": [[float(z.real), float(z.imag)] for z in f.eigenvalues_2d]}


def linear_threshold(B: float, grid: dict) -> dict:
    """Where the homogeneous state's fastest mode on the grid turns unstable (zeta1 bisected to 1e-4), that
    mode's q and its phase speed |Im lambda| / q there (the instability is oscillatory: a travelling wave)."""
    from stchaos.elastomer.linear_stability import discrete_dispersion, scene_values

    def disp(z):
        return discrete_dispersion(scene_values("simplified", dict(TRANSLATION, B=B, zeta1=z, **grid))[1])

    lo, hi = 0.0, 60.0
    if disp(hi).max_growth_rate <= 0:
        return {"zeta1": None, "q": None, "phase_speed": None}
    while hi - lo > 1e-4:
        m = 0.5 * (lo + hi)
        lo, hi = (m, hi) if disp(m).max_growth_rate <= 0 else (lo, m)
    d = disp(hi)
    i = int(np.argmax(d.lambda_plus.real[1:])) + 1
    return {"zeta1": hi, "q": float(d.q[i]), "phase_speed": float(abs(d.lambda_plus[i].imag) / d.q[i])}


def reductions(path: str) -> dict:
    from stchaos import provenance
    from stchaos.elastomer import pulse_boundary_layer as bl
    from stchaos.elastomer import pulse_translation as pt

    data = {"provenance": provenance.record(), "translation_parameters": {**pt.PARAMETERS, **TRANSLATION},
            "boundary_layer_parameters": dict(bl.PARAMETERS), "wall_s": {}}
    t0 = time.perf_counter()
    onset, prev = [], None
    for B in np.arange(2.0, 10.01, 0.5):
        t = time.perf_counter()
        lo = 4.0 if prev is None else math.floor(prev) - 1.0
        z, f = pt.translation_onset({"B": float(B)}, zeta1_values=np.arange(lo, 60.0, 1.0))
        prev = z if z is not None else prev
        lin = linear_threshold(float(B), GRID)
        onset.append({"B": float(B), "zeta1_trans": z, "speed_at_onset": None if f is None else f.speed,
                      "point": _point(f), "zeta1_linear_grid": lin["zeta1"], "q_linear_grid": lin["q"],
                      "phase_speed_linear_grid": lin["phase_speed"], "wall_s": time.perf_counter() - t})
        print(json.dumps({k: onset[-1][k] for k in ("B", "zeta1_trans", "speed_at_onset", "zeta1_linear_grid",
                                                    "phase_speed_linear_grid", "wall_s")}), flush=True)
    data["translation_onset"] = onset
    data["wall_s"]["translation_onset"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    data["translation_speed"] = {}
    for B in (5.0, 7.5):
        row = next(r for r in onset if r["B"] == B)
        z0, st = row["zeta1_trans"], row["point"]
        values = [z0 + 0.01] + list(np.arange(math.ceil(z0 * 2) / 2, 40.01, 0.5))
        branch = pt.continue_branch({"B": B}, values=values, start=(st["p0"], st["p1"], st["speed"]))
        data["translation_speed"][f"B={B:g}"] = [{"zeta1": float(z), **(_point(f) or {"speed": None})}
                                                  for z, f in zip(values, branch)]
        ends = [r for r in data["translation_speed"][f"B={B:g}"] if r["speed"] is not None]
        print(json.dumps({"part": "translation_speed", "B": B, "points": len(ends),
                          "speed_range": [ends[0]["speed"], ends[-1]["speed"]]}), flush=True)
    data["wall_s"]["translation_speed"] = time.perf_counter() - t0

    t0 = time.perf_counter()

    def curve(name, down, up, params, start=None):
        rows = []
        for values in (down, up):
            fits = bl.speed_curve(name, values, params, start=start, order=1)
            rows += [{name: float(z), "v": None if f is None else f.constants["v"],
                      "constants": None if f is None else f.constants,
                      "max_residual": None if f is None else float(np.max(np.abs(f.residual))),
                      "rho_max": None if f is None else f.rho_max} for z, f in zip(values, fits)]
        rows = sorted({r[name]: r for r in rows}.values(), key=lambda r: r[name])
        return rows

    data["boundary_layer_speed_zeta1"] = curve("zeta1", np.arange(4.0, 0.99, -0.25), np.arange(4.0, 24.01, 0.5),
                                               {"B": 5.0})
    at8 = next(r for r in data["boundary_layer_speed_zeta1"] if r["zeta1"] == 8.0)
    start8 = [at8["constants"][k] for k in bl.CONSTANTS]
    data["boundary_layer_speed_B"] = curve("B", np.arange(5.0, 0.49, -0.5), np.arange(5.0, 12.01, 0.5),
                                           {"zeta1": 8.0}, start=start8)
    data["wall_s"]["boundary_layer"] = time.perf_counter() - t0
    for key in ("boundary_layer_speed_zeta1", "boundary_layer_speed_B"):
        ok = [r for r in data[key] if r["v"] is not None]
        print(json.dumps({"part": key, "solved": len(ok), "of": len(data[key])}), flush=True)
    _write(path, data)
    return data


# --- PDE ---------------------------------------------------------------------------------------------------

def _check_same_parameters():
    """The PDE runs use exactly the reduction's parameters: every shared one equal, chi = chi0 = 1."""
    from stchaos.elastomer import pulse_translation as pt
    from stchaos.models.targets import resolve_target

    vals = resolve_target("simplified", dict(TRANSLATION, B=5.0, zeta1=20.0, **GRID)).system.values
    for key, value in {**pt.PARAMETERS, **TRANSLATION}.items():
        assert float(vals[key]) == float(value), (key, vals[key], value)
    assert not vals["mesh_feedback"] and float(vals["chi0"]) == 1.0
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in vals.items()}


def pde_point(params, state, *, t_total, t_window, dt, seed, tag, profile=True):
    from stchaos.elastomer.linear_stability import discrete_dispersion, scene_values
    from stchaos.elastomer.pulse_speed import measure_pulse_speed

    run = measure_pulse_speed("simplified", params, t_total=t_total, t_window=t_window, save_every=0.02, dt=dt,
                              seed=seed, initial_state=state)
    out = {"sweep": tag, "B": params["B"], "zeta1": params["zeta1"], "n": params["n"],
           "order": params.get("order", 2), "dt": dt, "seed": seed, "t_total": t_total, "t_window": t_window,
           "from_previous_state": state is not None, "wall_s": run.wall_s, "failure": run.failure,
           "linear_growth_rate": discrete_dispersion(scene_values("simplified", params)[1]).max_growth_rate}
    if run.pulse is None:
        print(json.dumps(out), flush=True)
        return out, None
    p = run.pulse
    f = run.simulation.fields()
    rho = f["rho"]
    dx = p.dx
    prof = p.profile
    out.update(p.to_dict(profile=profile))  # with the mean comoving profile's arrays, unless profile=False
    out["contrast_start"] = float(np.ptp(rho[0]))
    out["contrast_end"] = float(np.ptp(rho[-1]))
    # myosin in one pulse above the background (the boundary layer's R): the period's excess over rho_min
    out["myosin_per_pulse"] = float(np.sum(prof["rho"] - prof["rho"].min()) * dx / p.copies)
    print(json.dumps({k: v for k, v in out.items() if k != "profile"}), flush=True)
    return out, np.asarray(run.simulation.frames[-1]).ravel()


def perturb(state, amplitude: float, rng) -> np.ndarray:
    """The state plus mean-free noise of rms ``amplitude`` in each field (the total strain and myosin kept)."""
    y = np.asarray(state, dtype=float).reshape(2, -1).copy()
    noise = rng.standard_normal(y.shape)
    noise -= noise.mean(axis=1, keepdims=True)
    return (y + amplitude * noise).ravel()


def boundary_layer_at(points, red) -> list:
    """The first-order boundary layer's v at each travelling point's zeta1 and measured myosin per pulse R."""
    from stchaos.elastomer import pulse_boundary_layer as bl

    if red is None:
        return []
    starts = {r["zeta1"]: r["constants"] for r in red["boundary_layer_speed_zeta1"] if r["v"] is not None}
    out = []
    for p in points:
        if not (_travelling(p) and p["zeta1"] in starts and p["myosin_per_pulse"] > 0):
            continue
        st = [starts[p["zeta1"]][k] for k in bl.CONSTANTS]
        R = p["myosin_per_pulse"]
        f = bl.speed_curve("R", [10.0, R], {"zeta1": p["zeta1"], "B": p["B"], "D": TRANSLATION["D"]}, start=st,
                           order=1)[-1]
        out.append({"sweep": p["sweep"], "seed": p["seed"], "n": p["n"], "zeta1": p["zeta1"], "R": R,
                    "v": None if f is None else f.constants["v"],
                    "constants": None if f is None else f.constants, "pde_speed": p["speed"]})
        print(json.dumps({k: out[-1][k] for k in ("zeta1", "n", "R", "v", "pde_speed")}), flush=True)
    return out


def pde(path: str, *, seeds=(0, 1), t_near=200.0, t_far=60.0, perturbation=1e-3, red=None) -> dict:
    """The sweeps up and down (each point from the previous state plus mean-free noise of rms ``perturbation``,
    so that a homogeneous state is tested for stability too), then the resolution check."""
    from stchaos import provenance

    data = {"provenance": provenance.record(), "parameters": _check_same_parameters(), "points": [],
            "settings": {"t_near": t_near, "t_far": t_far, "t_window": 10.0, "save_every": 0.02,
                         "perturbation": perturbation, "near": [10.0, 18.0]}}
    near = (10.0, 18.0)  # near the onsets: long runs
    up = [8.0, 10.0, 11.0, 11.5, 12.0, 13.0, 14.0, 16.0, 18.0, 20.0, 24.0]
    down = [20.0, 18.0, 16.0, 14.0, 13.0, 12.0, 11.5, 11.0, 10.5, 10.0, 9.5, 9.0, 8.0]
    t0 = time.perf_counter()

    def run(params, state, z, tag, seed, dt, rng):
        t_total = t_near if near[0] <= z <= near[1] else t_far
        start = None if state is None else perturb(state, perturbation, rng)
        out, last = pde_point({**params, "B": 5.0, "zeta1": z}, start, t_total=t_total, t_window=10.0, dt=dt,
                              seed=seed, tag=tag)
        data["points"].append(out)
        _write(path, data)
        return last

    for seed in seeds:
        rng = np.random.default_rng(1000 + seed)
        state = None
        for tag, values in (("up", up), ("down", down)):
            for z in values:
                state = run({**TRANSLATION, **GRID}, state, z, tag, seed, 1e-3, rng)
    # resolution: a pulse from noise at zeta1 = 20, continued down into the window where the coarse grid's
    # homogeneous state is stable and its pulse persists
    rng = np.random.default_rng(2000)
    state = run({**TRANSLATION, **FINE}, None, 20.0, "resolution", seeds[0], 5e-4, rng)
    run({**TRANSLATION, **FINE}, state, 10.5, "resolution", seeds[0], 5e-4, rng)
    data["boundary_layer"] = boundary_layer_at(data["points"], red)
    data["wall_s"] = time.perf_counter() - t0
    _write(path, data)
    return data


def pde_onset(path: str, *, Bs=(2.5, 7.5, 10.0), t_total=100.0, perturbation=1e-3) -> dict:
    """The PDE's two onsets against B: the homogeneous state's linear threshold on the grid (the up-sweep's
    onset, computed) and the lowest zeta1 of the travelling pulse, from a down-sweep in steps of 0.5 that
    starts 2.5 above that threshold (from noise; 0.5 lower each time the run from noise fails) and stops at
    the first homogeneous point."""
    from stchaos import provenance

    data = {"provenance": provenance.record(), "settings": {"t_total": t_total, "t_window": 10.0,
                                                             "perturbation": perturbation, "step": 0.5},
            "points": []}
    t0 = time.perf_counter()
    for B in Bs:
        rng = np.random.default_rng(3000 + int(10 * B))
        z_lin = linear_threshold(B, GRID)["zeta1"]
        z, state = math.floor(2 * (z_lin + 2.5)) / 2, None
        while z > 0:
            start = None if state is None else perturb(state, perturbation, rng)
            out, state = pde_point({**TRANSLATION, **GRID, "B": B, "zeta1": z}, start, t_total=t_total,
                                   t_window=10.0, dt=1e-3, seed=0, tag="down")
            out["zeta1_linear_grid"] = z_lin
            data["points"].append(out)
            _write(path, data)
            if state is None and start is None and z - 0.5 > z_lin:  # blew up from noise: start lower
                z -= 0.5
                continue
            if state is None or out.get("contrast_end", 0.0) < 1e-3:
                break
            z -= 0.5
    data["wall_s"] = time.perf_counter() - t0
    _write(path, data)
    return data


# --- figures -------------------------------------------------------------------------------------------------

def _save(fig, folder: str, filename: str) -> str:
    """Write a figure of this benchmark into ``folder`` and close it; its path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    name = os.path.join(folder, filename)
    fig.savefig(name, dpi=110)
    plt.close(fig)
    return name


def _travelling(p) -> bool:
    """A measured pattern that moves rigidly: contrast, a straight track (< 1 cell rms) and a speed."""
    return (p.get("speed") is not None and p["contrast_end"] > 1e-3 and p["position_rms"] < p["dx"]
            and abs(p["speed"]) > 1e-2)


def figures(red: dict | None, pde_data: dict | None, folder: str, onset: dict | None = None,
            more: dict | None = None) -> list[str]:
    """The three figures; ``more`` adds ``bench_pulses_fine.py``'s files (``single``, ``onset_fine``) if given."""
    from stchaos.plots.backend import pyplot

    plt = pyplot()
    written = []
    pts = [] if pde_data is None else [p for p in pde_data["points"] if p.get("speed") is not None]

    # speed against zeta1 at B = 5
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    if red is not None:
        for key, colour, label in (("B=5", "tab:green", r"translation reduction $a'$, B = 5"),
                                   ("B=7.5", "0.6", r"translation reduction $a'$, B = 7.5 (the paper's panel)")):
            rows = [r for r in red["translation_speed"][key] if r["speed"] is not None]
            z = np.array([r["zeta1"] for r in rows])
            v = np.array([r["speed"] for r in rows])
            st = np.array([r["stable_2d"] for r in rows])
            ax.plot(np.where(st, z, np.nan), np.where(st, v, np.nan), "-", color=colour, lw=1.6, label=label)
            ax.plot(np.where(~st, z, np.nan), np.where(~st, v, np.nan), ":", color=colour, lw=1.2)
            ax.plot([z[0], z[0]], [0, v[0]], "--", color=colour, lw=0.8)
        rows = [r for r in red["boundary_layer_speed_zeta1"] if r["v"] is not None]
        ax.plot([r["zeta1"] for r in rows], [abs(r["v"]) for r in rows], "-", color="tab:purple", lw=1.4,
                label=r"boundary layer $|v|$, first order, R = 10, B = 5")
    styles = {"up": ("^", "tab:orange", r"PDE, $\zeta_1$ swept up"), "down": ("v", "tab:red", r"PDE, $\zeta_1$ swept down"),
              "resolution": ("s", "k", "PDE, n = 256, 4th order")}
    for tag, (marker, colour, label) in styles.items():
        for seed in sorted({p["seed"] for p in pts if p["sweep"] == tag}):
            sel = [p for p in pts if p["sweep"] == tag and p["seed"] == seed]
            mov = [p for p in sel if _travelling(p)]
            rest = [p for p in sel if not _travelling(p)]
            face = colour if seed == 0 else "none"
            ax.plot([p["zeta1"] for p in mov], [abs(p["speed"]) for p in mov], marker, color=colour, mfc=face,
                    ms=6, ls="none", label=f"{label}, seed {seed}")
            ax.plot([p["zeta1"] for p in rest], [0.0] * len(rest), marker, color=colour, mfc=face, ms=6,
                    ls="none", alpha=0.5)
    extra = {"single": ("D", "tab:blue", "PDE, one pulse in L = 10 (from one bump)"),
             "onset_fine": ("P", "k", r"PDE, n = 256, 4th order, $\zeta_1$ swept up and down")}
    for key, (marker, colour, label) in extra.items():
        mov = [p for p in ((more or {}).get(key) or {}).get("points", []) if _travelling(p)]
        if mov:
            ax.plot([p["zeta1"] for p in mov], [abs(p["speed"]) for p in mov], marker, color=colour, mfc="none",
                    ms=5, ls="none", label=label)
    if red is not None:
        zl = next(r for r in red["translation_onset"] if r["B"] == 5.0)["zeta1_linear_grid"]
        ax.axvline(zl, color="0.4", lw=0.8, ls="-.", label="homogeneous state unstable above (PDE grid, n = 128)")
    ax.set_xlabel(r"$\zeta_1$")
    ax.set_ylabel(r"speed: |PDE lab-frame speed|, $|a'|$, $|v|$")
    ax.set_ylim(bottom=-0.3)
    ax.set_title(r"Pulse speed against contractility, B = 5 (k = 1, D = 0.5, $\zeta_2 = \alpha = 0.2$, c = 0)", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left")
    written.append(_save(fig, folder, "pulse_speed_zeta1.png"))

    if red is None:
        return written
    # onset against B
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    rows = [r for r in red["translation_onset"] if r["zeta1_trans"] is not None]
    ax.plot([r["B"] for r in rows], [r["zeta1_trans"] for r in rows], "o-", color="tab:green", ms=3.5,
            label=r"$\zeta_1^{\rm trans}$, translation reduction")
    ax.plot([r["B"] for r in red["translation_onset"]], [r["zeta1_linear_grid"] for r in red["translation_onset"]],
            "-.", color="0.4", label="homogeneous state unstable on the PDE grid (L = 10, n = 128)")
    lowest = _lowest_pulses(pts + ([] if onset is None else onset["points"]))
    if lowest:
        ax.plot(list(lowest), list(lowest.values()), "v", color="tab:red", ms=7, ls="none",
                label=r"PDE: lowest $\zeta_1$ of a travelling pulse ($\zeta_1$ swept down, steps 0.5)")
    ups = _pde_onsets(pts).get("up", [])
    if ups:
        ax.plot([5.0] * len(ups), ups, "^", color="tab:orange", ms=7, ls="none",
                label=r"PDE, B = 5: first travelling point, $\zeta_1$ swept up")
    fine = (more or {}).get("onset_fine_all") or []
    for tag, marker, label in (("down", "v", r"PDE, n = 256, 4th order: lowest pulse ($\zeta_1$ swept down)"),
                               ("up", "^", r"PDE, n = 256, 4th order: first pulse ($\zeta_1$ swept up)")):
        mov = {}  # B -> the lowest zeta1 of a travelling point of that sweep
        for p in fine:
            if p["sweep"] == tag and _travelling(p):
                mov[p["B"]] = min(mov.get(p["B"], math.inf), p["zeta1"])
        if mov:
            ax.plot(list(mov), list(mov.values()), marker, color="k", mfc="none", ms=8, ls="none", label=label)
    ax.set_xlabel("B")
    ax.set_ylabel(r"$\zeta_1$ at onset")
    ax.set_title(r"Onset of the travelling pulse (k = 1, D = 0.5, $\zeta_2 = \alpha = 0.2$, c = 0)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    written.append(_save(fig, folder, "pulse_onset_B.png"))

    # speed against B at zeta1 = 8 (boundary layer) and the reduction's speed at onset
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    rows = [r for r in red["boundary_layer_speed_B"] if r["v"] is not None]
    ax.plot([r["B"] for r in rows], [abs(r["v"]) for r in rows], "-", color="tab:purple",
            label=r"boundary layer $|v|$, first order, $\zeta_1$ = 8, R = 10")
    rows = [r for r in red["translation_onset"] if r["speed_at_onset"] is not None]
    ax.plot([r["B"] for r in rows], [r["speed_at_onset"] for r in rows], "o-", color="tab:green", ms=3.5,
            label=r"translation reduction: $a'$ at $\zeta_1^{\rm trans}(B)$")
    ax.plot([r["B"] for r in red["translation_onset"]], [r["phase_speed_linear_grid"] for r in red["translation_onset"]],
            "-.", color="0.4", label="PDE: phase speed of the homogeneous state's unstable mode at its onset")
    ax.set_xlabel("B")
    ax.set_ylabel("speed")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, loc="upper left")
    written.append(_save(fig, folder, "pulse_speed_B.png"))
    name = _profile_figure(pde_data, folder)
    if name:
        written.append(name)
    return written


def _profile_figure(pde_data, folder, zeta1=20.0):
    """The PDE's mean comoving profile at zeta1 (both grids) beside the first-order boundary layer at the
    measured myosin per pulse. Profiles are mirrored where needed so that every pulse moves to +x."""
    from stchaos.elastomer import pulse_boundary_layer as bl
    from stchaos.plots.backend import pyplot

    if pde_data is None:
        return None
    plt = pyplot()
    pick = [p for p in pde_data["points"] if p["zeta1"] == zeta1 and p.get("speed") is not None and _travelling(p)
            and p["seed"] == 0 and p["sweep"] in ("down", "resolution")]
    if not pick:
        return None
    fig, axes = plt.subplots(2, 1, figsize=(6.0, 5.6), sharex=True)
    for p, colour in zip(pick, ("tab:red", "k")):
        xi, rho, eps = (np.array(p["profile"][k]) for k in ("xi", "rho", "eps"))
        if p["speed"] < 0:
            xi, rho, eps = -xi[::-1], rho[::-1], eps[::-1]
        xi = xi - xi[np.argmax(rho)]
        label = f"PDE n = {p['n']}, order {p['order']} ({p['sweep']}), speed {abs(p['speed']):.2f}"
        axes[0].plot(xi, rho, ".-", color=colour, ms=3, lw=0.8, label=label)
        axes[1].plot(xi, eps, ".-", color=colour, ms=3, lw=0.8)
    fine = pick[-1]
    match = [b for b in pde_data.get("boundary_layer", []) if b["zeta1"] == zeta1 and b["n"] == fine["n"]
             and b["sweep"] == fine["sweep"] and b["v"] is not None]
    if match:
        b = match[0]
        prm = {"zeta1": zeta1, "B": fine["B"], "D": TRANSLATION["D"], "R": b["R"]}
        prof = bl.profile(b["constants"], prm, xi=np.linspace(-2.5, 2.5, 2001), order=1)
        x0 = prof["xi"][np.argmax(prof["rho"])]
        lab = f"boundary layer, first order, R = {b['R']:.2f} (measured), |v| = {abs(b['v']):.2f}"
        axes[0].plot(prof["xi"] - x0, prof["rho"], "-", color="tab:purple", lw=1.2, label=lab)
        axes[1].plot(prof["xi"] - x0, prof["eps"], "-", color="tab:purple", lw=1.2)
    axes[0].set_ylabel(r"$\rho$")
    axes[1].set_ylabel(r"$\varepsilon$")
    axes[1].set_xlabel(r"$\xi$ (pulse maximum at 0, moving to +x)")
    axes[0].set_xlim(-2.5, 2.5)
    axes[0].legend(fontsize=6.5, loc="upper left")
    axes[0].set_title(rf"Pulse profile at $\zeta_1$ = {zeta1:g}, B = 5", fontsize=9)
    return _save(fig, folder, "pulse_profile.png")


def _lowest_pulses(pts) -> dict:
    """B -> the lowest zeta1 of a travelling point of a down-sweep on the coarse grid."""
    out = {}
    for p in pts:
        if p["sweep"] == "down" and p["n"] == GRID["n"] and _travelling(p):
            out[p["B"]] = min(out.get(p["B"], math.inf), p["zeta1"])
    return dict(sorted(out.items()))


def _pde_onsets(pts) -> dict:
    """Per sweep direction and seed, the zeta1 of the travelling point nearest the homogeneous ones."""
    out = {}
    for tag in ("up", "down"):
        for seed in sorted({p["seed"] for p in pts if p["sweep"] == tag}):
            sel = [p for p in pts if p["sweep"] == tag and p["seed"] == seed]
            mov = [p["zeta1"] for p in sel if _travelling(p)]
            if mov:
                out.setdefault(tag, []).append(min(mov))
    return out


def _load(path):
    if not os.path.exists(path):
        return None
    with open(path) as fh:
        return json.load(fh)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("reductions", "pde", "pde-onset", "figures", "all"), default="reductions")
    ap.add_argument("--data", default=DATA, help="folder of pulses_reductions.json and pulses_pde.json")
    ap.add_argument("--figures", default=FIGURES, help="folder of the pictures")
    ap.add_argument("--t-near", type=float, default=200.0, help="t per PDE point for 10 <= zeta1 <= 18")
    ap.add_argument("--t-far", type=float, default=60.0, help="t per PDE point elsewhere")
    args = ap.parse_args(argv)
    from stchaos import provenance

    provenance.set_command(["benchmarks/bench_pulses.py", *(argv if argv is not None else __import__("sys").argv[1:])])
    red_path = os.path.join(args.data, "pulses_reductions.json")
    pde_path = os.path.join(args.data, "pulses_pde.json")
    onset_path = os.path.join(args.data, "pulses_pde_onset.json")
    if args.part in ("reductions", "all"):
        reductions(red_path)
    if args.part in ("pde", "all"):
        pde(pde_path, t_near=args.t_near, t_far=args.t_far, red=_load(red_path))
    if args.part in ("pde-onset", "all"):
        pde_onset(onset_path)
    more = {key: _load(os.path.join(args.data, f"pulses_{key}.json")) for key in ("single", "onset_fine")}
    more["onset_fine_all"] = [p for f in sorted(glob.glob(os.path.join(args.data, "pulses_onset_fine*.json")))
                              for p in _load(f)["points"]]
    for name in figures(_load(red_path), _load(pde_path), args.figures, _load(onset_path), more):
        print("wrote", name, flush=True)


if __name__ == "__main__":
    main()
