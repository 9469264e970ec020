"""What accuracy costs in time: the leading exponents' error against wall time, knob by knob.

Each knob (time step, grid points, stencil order, scheme, QR interval,
averaging time, number of exponents, or any model parameter) is varied on
its own around the base settings; every setting's leading exponents are
compared with a reference and timed. The automatic reference is one run at
the finest value of every knob at once (smallest dt and qr_every, largest n,
order, t_total and exponents), checked by a second reference run with
another seed: the difference between the two is reported as the
reference's own uncertainty, below which errors mean nothing.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from stchaos.errors import InputError
from stchaos.run.regrid import remap_state

#: knobs that are numerics arguments of lyapunov_spectrum (the rest are parameters)
NUMERICS = {"dt": float, "qr_every": int, "qr_time": float, "t_total": float, "exponents": int, "scheme": str,
            "t_transient": float, "t_align": float}
#: direction of "finer" for each known knob (+1: larger is finer, -1: smaller is finer)
FINER = {"dt": -1, "qr_every": -1, "qr_time": -1, "t_total": +1, "exponents": +1, "n": +1, "order": +1,
         "t_transient": +1, "t_align": +1}


def pareto_front(errors, times) -> list[bool]:
    """True for the settings no other setting beats in both error and time."""
    e, t = np.asarray(errors, dtype=float), np.asarray(times, dtype=float)
    front = []
    for i in range(e.size):
        dominated = np.any((e <= e[i]) & (t <= t[i]) & ((e < e[i]) | (t < t[i])))
        front.append(bool(not dominated))
    return front


def _finest(name, values):
    if name not in FINER:
        raise InputError(f"knob {name} has no known 'finest' value: give reference=FILE.json")
    return max(values) if FINER[name] > 0 else min(values)


def _split(settings: dict):
    numerics = {k: v for k, v in settings.items() if k in NUMERICS}
    params = {k: v for k, v in settings.items() if k not in NUMERICS}
    return params, numerics


def accuracy_cost(target: str, params: dict | None = None, *, knobs: dict, reference="auto", leading: int = 1,
                  seed: int = 0, progress=None, initial_state=None, ensemble: int | None = None,
                  workers: int | None = None, **numerics) -> dict:
    """Error of the ``leading`` exponents against wall time for each knob setting.

    Parameters
    ----------
    target : str
        System or scene name.
    knobs : dict
        Knob name -> values to try (each knob varied alone around the base).
    reference : "auto" or path
        ``auto``: computed at the finest settings (and checked with a second
        seed); or a JSON file with ``exponents`` (e.g. ``stchaos spectrum --json``).
    leading : int
        How many leading exponents the error covers (max over them).
    initial_state : array, optional
        Every run starts from this state (for a scene whose attractor takes a
        long transient to reach, e.g. ``data_samples/kymchaos_state.npy``);
        where a setting changes the grid (``n``) each field is remapped
        conservatively (:func:`stchaos.run.regrid.remap_state`).
    ensemble : int, optional
        With ``reference="auto"``: the reference is an ensemble of this many
        independent members at the finest settings
        (:func:`stchaos.run.ensemble.ensemble_spectrum`, on ``workers``
        processes, default the cores), its uncertainty the pooled honest error;
        without it, one run checked against a second seed.
    **numerics
        Base numerics (dt, t_total, ...); knob values override them.
    """
    from solvers.schemes import IntegrationError, make_stepper

    from stchaos.models.targets import resolve_target
    from stchaos.run.settings import SpectrumSettings
    from stchaos.run.spectrum import lyapunov_spectrum

    if not knobs:
        raise InputError("give at least one knob (knob=NAME=V1,V2,...)")
    base = {**(params or {}), **{k: v for k, v in numerics.items() if v is not None}}
    leading = int(leading)
    if leading < 1:
        raise InputError(f"leading={leading}: must be at least 1")

    def warm(settings):
        """Load (or compile) the kernels of a setting, so that its timing is of the run alone."""
        p, n = _split(settings)
        resolved = resolve_target(target, p)
        system = resolved.system
        num = SpectrumSettings.resolve(resolved.system, resolved.numerics, scheme=n.get("scheme"), dt=n.get("dt")).to_dict()
        make_stepper(num["scheme"], system.kernels, num["dt"]).advance(system.initial_state(np.random.default_rng(0)), 1)

    def start_state(settings):
        if initial_state is None:
            return None
        system = resolve_target(target, _split(settings)[0]).system
        y = np.asarray(initial_state, dtype=float).ravel()
        if y.size == system.dim:
            return y
        n_fields = system.kernels.n_fields
        return remap_state(y, n_fields, system.dim // n_fields)

    def run(settings, run_seed):
        warm(settings)
        p, n = _split(settings)
        y0 = start_state(settings)
        start = time.perf_counter()
        res = lyapunov_spectrum(target, p, seed=run_seed, initial_state=y0, **n)
        return res, time.perf_counter() - start

    if ensemble is not None and reference != "auto":
        raise InputError("ensemble= makes the automatic reference; it does not apply to a reference file")
    if reference == "auto" and ensemble is not None:
        from stchaos.run.ensemble import ensemble_spectrum

        finest = {**base, **{name: _finest(name, values) for name, values in knobs.items()}}
        p, n = _split(finest)
        ens = ensemble_spectrum(target, p, members=ensemble, workers=workers, seed=seed,
                                initial_state=start_state(finest), **n)
        if ens.exponents.size < leading:
            raise InputError(f"the reference has {ens.exponents.size} exponents; leading={leading} needs more")
        ref_lam = ens.exponents[:leading]
        ref_unc = float(np.max(ens.stderr[:leading]))
        ref_info = {"kind": f"auto: ensemble of {len(ens.complete)} members at the finest value of every knob",
                    "settings": finest, "wall_s": ens.wall_s, "check": ens.error_method,
                    "exponents": ens.exponents.tolist(), "uncertainty": ref_unc}
    elif reference == "auto":
        finest = {**base, **{name: _finest(name, values) for name, values in knobs.items()}}
        ref, ref_time = run(finest, seed)
        check, _ = run(finest, seed + 1)
        if ref.exponents.size < leading:
            raise InputError(f"the reference has {ref.exponents.size} exponents; leading={leading} needs more")
        ref_lam = ref.exponents[:leading]
        ref_unc = float(np.max(np.abs(check.exponents[:leading] - ref_lam)))
        ref_info = {"kind": "auto: finest value of every knob", "settings": finest, "wall_s": ref_time,
                    "check": f"second run with seed {seed + 1}: max difference {ref_unc:.3g}",
                    "exponents": ref.exponents.tolist(), "uncertainty": ref_unc}
    else:
        path = Path(reference)
        if not path.is_file():
            raise InputError(f"reference file {path} does not exist")
        try:
            ref_lam = np.asarray(json.loads(path.read_text())["exponents"], dtype=float)[:leading]
        except (ValueError, KeyError, TypeError):
            raise InputError(f"reference file {path} must be JSON with an 'exponents' list") from None
        if ref_lam.size < leading:
            raise InputError(f"the reference has {ref_lam.size} exponents; leading={leading} needs more")
        ref_unc = None
        ref_info = {"kind": f"loaded from {path}", "exponents": ref_lam.tolist(), "uncertainty": None}
    rows = []
    total = sum(len(v) for v in knobs.values())
    for name, values in knobs.items():
        for value in values:
            settings = {**base, name: value}
            start = time.perf_counter()
            try:
                res, wall = run(settings, seed)
            except IntegrationError as err:
                # a setting that cannot be integrated (e.g. an explicit scheme at a stiff step) is a
                # result of the table, not the end of it: it has no error (null in JSON, never NaN or inf)
                rows.append({"knob": name, "value": value, "error": None,
                             "wall_s": time.perf_counter() - start, "exponents": [], "stderr": [],
                             "below_reference_uncertainty": False, "status": f"failed: {err}"})
            else:
                k = min(leading, res.exponents.size)
                err = float(np.max(np.abs(res.exponents[:k] - ref_lam[:k])))
                rows.append({"knob": name, "value": value, "error": err, "wall_s": wall,
                             "exponents": res.exponents[:k].tolist(), "stderr": res.stderr[:k].tolist(),
                             "below_reference_uncertainty": ref_unc is not None and err <= ref_unc,
                             "status": "complete"})
            if progress:
                progress("cost", len(rows), total)
    ok = [i for i, r in enumerate(rows) if r["error"] is not None]
    front = pareto_front([rows[i]["error"] for i in ok], [rows[i]["wall_s"] for i in ok])
    for r in rows:
        r["pareto"] = False
    for i, f in zip(ok, front):
        rows[i]["pareto"] = f
    return {"target": target, "base": base, "leading": leading, "reference": ref_info, "rows": rows,
            "digits_note": "an error e gives about -log10(e / |lambda1|) correct digits of lambda1"}


def digits(error: float, value: float) -> float:
    """Correct significant digits of ``value`` with absolute ``error``."""
    if error <= 0 or value == 0:
        return math.inf
    return -math.log10(error / abs(value))
