"""Subsystem Lyapunov spectra from the tangent dynamics (Carretero-González et al. 1999).

A subsystem is a window of ``s`` adjacent sites (for the elastomer a site
holds eps and rho, so the window has ``2 s`` variables). The whole system
evolves unchanged; the tangent vectors live only on the window's variables
and see the Jacobian of each step truncated to them. All windows of a run
follow the same trajectory (same seed, same initial state), so their spectra
differ only by where the window sits. This is the model-based counterpart of
the data-based :func:`analysis.subsystems.subsystem_spectra`.

References
----------
.. [1] R. Carretero-González, S. Ørstavik, J. Huke, D. S. Broomhead, J. Stark,
   "Scaling and interleaving of subsystem Lyapunov exponents for
   spatio-temporal systems", Chaos 9, 466 (1999).
"""

from __future__ import annotations

import time

import numpy as np

from analysis.line_fits import linear_fit
from analysis.spectrum_measures import count_positive
from analysis.subsystems import window_sites

from stchaos.errors import InputError


def site_mask(n_sites: int, n_fields: int, sites: np.ndarray) -> np.ndarray:
    """0/1 mask over the state (fields one after another) selecting ``sites`` of every field."""
    mask = np.zeros(n_fields * n_sites)
    for f in range(n_fields):
        mask[f * n_sites + np.asarray(sites)] = 1.0
    return mask


def tangent_subsystems(target, params=None, *, sizes=(1, 2, 4, 8, 16), placements: int = 4,
                       exponents: int | None = None, progress=None, initial_state=None, **numerics) -> dict:
    """Spectra of windows of ``s`` sites from the truncated tangent dynamics.

    Parameters
    ----------
    target : str
        Scene or system name (a field on periodic sites).
    sizes : sequence of int
        Window sizes in sites.
    placements : int
        Windows per size, evenly spread (they may wrap around).
    exponents : int, optional
        Exponents per window (default: all, ``n_fields * s``).
    **numerics
        dt, t_transient, t_align, t_total, qr_every, seed, scheme.

    Returns
    -------
    dict
        The JSON contract shared with the data-based form: ``sizes``,
        ``placements``, ``spectra``, ``spectra_stderr`` (the honest errors of
        :func:`analysis.convergence.diagnose`), ``n_positive`` (exponents
        positive beyond 2 honest errors) and ``max_exponent`` (each ``{mean,
        spread, values}``), ``fits``, plus ``rescaled`` (exponent against
        ``j / s``), ``spectra_trustworthy`` (per window: whether the
        convergence diagnostics trust its error bars), ``warnings`` (one line
        if some window's are not), ``parameters_used``, ``units``,
        ``wall_s``.
    """
    from stchaos.models.targets import resolve_target
    from stchaos.run.spectrum import lyapunov_spectrum

    start = time.perf_counter()
    resolved = resolve_target(target, params)
    system, scene_name = resolved.system, resolved.scene
    nf = system.kernels.n_fields
    n_sites = system.dim // nf
    sizes = sorted(int(s) for s in sizes)
    try:
        windows = {s: window_sites(n_sites, s, placements) for s in sizes}
    except ValueError as err:
        raise InputError(str(err)) from None
    spectra, errors, npos, lmax, numerics_used, trusted, untrusted = [], [], [], [], None, [], []
    total = sum(len(w) for w in windows.values())
    count = 0
    for s in sizes:
        rows, errs, pos, top, ok = [], [], [], [], []
        for sites in windows[s]:
            k = nf * s if exponents is None else min(int(exponents), nf * s)
            res = lyapunov_spectrum(target, params, exponents=k, initial_state=initial_state,
                                    tangent_mask=site_mask(n_sites, nf, sites), **numerics)
            rows.append(res.exponents.tolist())
            errs.append(res.stderr.tolist())
            pos.append(count_positive(res.exponents, res.stderr))
            top.append(float(res.exponents[0]))
            ok.append(res.trustworthy)
            if not res.trustworthy:
                why = res.warnings[0] if res.warnings else "no diagnostics"
                untrusted.append(f"size {s} at site {int(sites[0])}: {why}")
            numerics_used = res.numerics
            count += 1
            if progress:
                progress("windows", count, total)
        spectra.append(rows)
        errors.append(errs)
        npos.append(pos)
        lmax.append(top)
        trusted.append(ok)
    npos_a, lmax_a = np.array(npos, dtype=float), np.array(lmax)

    def summary(a):
        spread = a.std(axis=1, ddof=1) if a.shape[1] > 1 else np.zeros(a.shape[0])
        return {"mean": a.mean(axis=1).tolist(), "spread": spread.tolist(), "values": a.tolist()}

    def fit(a):
        if len(sizes) < 2:
            return None
        return linear_fit(sizes, a.mean(axis=1)).to_dict()

    rescaled = [{"s": s, "j_over_s": ((np.arange(len(rows[0])) + 1) / s).tolist(),
                 "exponents": np.mean(rows, axis=0).tolist()} for s, rows in zip(sizes, spectra)]
    return {
        "method": "tangent",
        "sizes": sizes,
        "placements": [w[:, 0].tolist() for w in windows.values()],
        "spectra": spectra,
        "spectra_stderr": errors,
        "n_positive": summary(npos_a),
        "max_exponent": summary(lmax_a),
        "fits": {"n_positive": fit(npos_a), "max_exponent": fit(lmax_a)},
        "rescaled": rescaled,
        "spectra_trustworthy": trusted,
        "warnings": ([f"the error bars of {len(untrusted)} of {count} windows are not trustworthy (first: "
                      f"{untrusted[0]})"] if untrusted else []),
        "parameters_used": {"source": scene_name or system.name, "n_sites": n_sites, "fields": nf,
                            "placements": placements, **(numerics_used or {}), "parameters": system.values},
        "units": "per time unit",
        "wall_s": time.perf_counter() - start,
    }
