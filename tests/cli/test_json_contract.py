"""The ``--json`` output of every command: the public contract (docs/json.md).

Every command of :data:`stchaos.cli.commands.COMMANDS` runs once, at the cheapest settings that exercise it
(module-scoped: the cases share one directory and one run each), and its output is checked against the key sets
written below as literal data: they are the pin. Change them only together with docs/json.md (tests/test_docs.py checks it).

Where a command has two forms whose keys differ (estimate's three methods, subsystems from data or from the
tangent dynamics, sweep's two measures) each form is a case of its own. ``plot`` has no ``--json``: its case
pins what it prints instead (the picture's path).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stchaos.cli import build_parser, main
from stchaos.cli.commands import COMMANDS

ROOT = Path(__file__).resolve().parents[2]

# --- the cases: case -> (module of stchaos.cli.commands, argv); {dir} is the module's scratch directory ---------
# series.csv (a logistic-map series, written by the fixture) and ks.h5 (written by the "simulate" case) live there.

CASES = {
    "systems": ("systems", ["systems", "--json"]),
    "scenes": ("scenes", ["scenes", "--json"]),
    "spectrum": ("spectrum", ["spectrum", "lorenz63", "--t-total", "20", "--t-transient", "1", "--t-align", "1",
                              "--json", "--quiet"]),
    "clv": ("clv", ["clv", "lorenz63", "--t-total", "20", "--t-transient", "1", "--t-align", "1", "--t-backward", "2",
                    "--json", "--quiet"]),
    "spectrum --ensemble": ("spectrum", ["spectrum", "henon", "--ensemble", "2", "--workers", "1", "--t-total", "500",
                                         "--json", "--quiet"]),
    "simulate": ("simulate", ["simulate", "ks", "--set", "n=32", "--t-total", "25", "--save-every", "0.25",
                              "--out", "{dir}/ks.h5", "--json", "--quiet"]),
    "plot": ("plot", ["plot", "{dir}/ks.h5", "--kind", "snapshot", "-o", "{dir}/snapshot.png"]),
    "bifurcation": ("bifurcation", ["bifurcation", "galerkin1", "--vary", "zeta1=9:9.5:0.5", "--t-transient", "1",
                                    "--t-record", "0.5", "--t-lyapunov", "0.5", "--n-initial", "1", "--json", "--quiet"]),
    "estimate": ("estimate", ["estimate", "{dir}/series.csv", "--json"]),
    "estimate --method kantz": ("estimate", ["estimate", "{dir}/series.csv", "--method", "kantz", "--json"]),
    "estimate --method spectrum": ("estimate", ["estimate", "{dir}/series.csv", "--method", "spectrum", "--dim", "1",
                                                "--json"]),
    "subsystems": ("subsystems", ["subsystems", "{dir}/ks.h5", "--field", "u", "--sizes", "1,2", "--placements", "2",
                                  "--json"]),
    "subsystems SYSTEM": ("subsystems", ["subsystems", "lorenz96", "--set", "n=8", "--sizes", "1,2", "--placements",
                                         "1", "--t-total", "1", "--t-transient", "1", "--t-align", "0.5", "--json"]),
    "scaling": ("scaling", ["scaling", "ks", "--lengths", "8,10", "--exponents", "2", "--t-total", "5",
                            "--t-transient", "1", "--t-align", "1", "--json", "--quiet"]),
    "reproduce": ("reproduce", ["reproduce", "segregated", "-o", "{dir}/reproduce", "--set", "n=32", "--set",
                                "save_every=0.1", "--t-total", "6", "--t-skip", "1", "--sizes", "1,2", "--placements",
                                "1", "--window-time", "1", "--exponents", "2", "--spectrum-time", "1", "--json",
                                "--quiet"]),
    "dispersion": ("dispersion", ["dispersion", "segregated", "--set", "n=8", "--points", "5", "--json"]),
    "stability-diagram": ("stability_diagram", ["stability-diagram", "segregated", "--vary", "B=1:2:1", "--vary",
                                                "zeta1=1:2:1", "--q", "1", "--json"]),
    "sweep": ("sweep", ["sweep", "lorenz63", "--vary", "rho=28", "--t-total", "5", "--t-transient", "1",
                        "--t-align", "1", "--workers", "1", "--out", "{dir}/sweep.h5", "--json", "--quiet"]),
    "sweep --measure simulate": ("sweep", ["sweep", "ks", "--measure", "simulate", "--vary", "length=10", "--set",
                                           "n=32", "--t-total", "1", "--workers", "1", "--out", "{dir}/sweep_sim.h5",
                                           "--json", "--quiet"]),
    "cost": ("cost", ["cost", "henon", "--knob", "t_total=100,200", "--t-total", "100", "--json", "--quiet"]),
    "phase-diagram": ("phase_diagram", ["phase-diagram", "segregated", "--vary", "zeta1=0.5", "--set", "n=32",
                                        "--t-total", "2", "--t-window", "1", "--t-align", "0.5", "--t-spectrum", "2",
                                        "--workers", "1", "--out", "{dir}/phase.h5", "--json", "--quiet"]),
    "check-model": ("check_model", ["check-model", "henon", "--states", "1", "--json"]),
}
NEEDS = {"plot": "simulate", "subsystems": "simulate"}  # cases that read a file another case writes
NO_JSON = {"plot"}  # commands without --json

# --- the pin: case -> {path: exact key set} -----------------------------------------------------------------
# A path names dicts inside the output: "" the object itself, "a.b" nested keys, "a[]" every element of the
# list a, "*" every value of a dict that is not null.

SPECTRUM_KEYS = {"system", "parameters", "exponents", "stderr", "n_positive", "kaplan_yorke_dimension", "ks_entropy",
                 "sum_check", "t_total", "wall_s", "units", "error_method", "stop_reason", "n_intervals", "numerics",
                 "status", "resolution", "convergence", "qr_interval_check", "warnings"}
CONVERGENCE = {"trustworthy", "reasons", "error_method", "n_intervals", "interval_time", "min_independent",
               "regime_level", "min_blocks", "exponents"}
CONVERGENCE_EXPONENT = {"index", "stderr", "error_method", "batch_stderr", "blocking_stderr", "plateau_reached",
                        "plateau_level", "plateau_blocks", "blocking_bound", "tau_int", "tau_int_time",
                        "tau_int_window", "decorrelation_time", "decorrelated", "n_independent", "halves_z",
                        "change_points"}
QR_INTERVAL_CHECK = {"spread_per_interval", "spread_per_interval_p95", "share_beyond_limit", "limit", "ok",
                     "suggested_qr_time"}
SPECTRUM_NUMERICS = {"scheme", "dt", "qr_every", "t_transient", "t_align", "t_total", "exponents", "tangent_dim",
                     "tangent_space", "seed", "tol", "scene"}
LINEAR_FIT = {"slope", "slope_stderr", "intercept", "intercept_stderr", "r2", "n"}
# scaling: the size study over chaotic members (stchaos.run.campaign.extensivity; also campaign summaries)
EXTENSIVITY = {"per_length", "fits_lengths", "fits", "verdict", "criteria", "weighted_fits", "rule", "symmetry_zeros",
               "chaos_rule"}
EXTENSIVITY_MEASURES = {"max_exponent", "n_positive", "zero_crossing", "kaplan_yorke_dimension", "ks_entropy"}
EXTENSIVITY_VALUES = EXTENSIVITY_MEASURES | {"zero_crossing_density", "kaplan_yorke_density"}
EXTENSIVITY_LENGTH = EXTENSIVITY_VALUES | {"length", "k", "k_choice", "n_members", "n_chaotic", "chaotic_members",
                                           "regimes", "regular_members", "near_zero", "exponents", "stderr"}
WEIGHTED_FIT = {"slope", "slope_stderr", "intercept", "intercept_stderr", "chi2", "dof", "p", "n"}
K_CHOICE = {"k", "tried", "reason"}
MEAN_SPREAD = {"mean", "spread", "values"}
TANGENT_SUBSYSTEMS = {"method", "sizes", "placements", "spectra", "spectra_stderr", "n_positive", "max_exponent",
                      "fits", "rescaled", "spectra_trustworthy", "warnings", "parameters_used", "units", "wall_s"}
TANGENT_SUBSYSTEMS_USED = {"source", "n_sites", "fields", "placements", "scheme", "dt", "qr_every", "t_transient",
                           "t_align", "t_total", "exponents", "tangent_dim", "tangent_space", "seed", "tol", "scene",
                           "parameters"}
ELASTOMER_PARAMETERS = {"B", "zeta1", "zeta2", "c", "chi0", "chi1", "chi2", "chi3", "D", "k", "alpha", "length", "n",
                        "order", "bc", "noise", "viscosity", "saturation", "mesh_feedback", "advection", "diffusion",
                        "turnover", "strain_unbinding"}
PHASE_CLASS = {"number", "roman", "name"}
RE_IM = {"re", "im"}
SWEEP_KEYS = {"target", "measure", "out", "vary", "n_points", "computed", "skipped", "n_failed", "scheduler",
              "workers", "wall_s", "points"}
ROSENSTEIN_KANTZ = {"method", "max_exponent", "uncertainty", "fit_region", "fit_r2", "saturated", "parameters_used",
                    "n_points", "wall_s", "units", "uncertainty_statistical", "uncertainty_systematic", "systematic",
                    "interval", "estimate_error", "warnings", "chaos_test"}
CHAOS_TEST = {"verdict", "reason", "p_value", "n_surrogates", "alpha", "statistic", "surrogate_method",
              "surrogate_statistics", "exponent_interval", "surrogates", "wall_s", "warnings"}
CHAOS_TEST_STATISTIC = {"name", "value", "dim", "delay", "horizon", "neighbours", "theiler", "n_references",
                        "embedding_choice"}
CHAOS_TEST_SURROGATES = {"end_matched", "max_iterations", "max_spectrum_mismatch", "seed"}
SYSTEMATIC = {"systematic": {"fit_region", "embedding"},
              "systematic.fit_region": {"regions", "exponents", "rms_deviation"},
              "systematic.embedding": {"alternatives", "rms_deviation"}}
CHAOS_TEST_KEYS = {"chaos_test": CHAOS_TEST, "chaos_test.statistic": CHAOS_TEST_STATISTIC,
                   "chaos_test.surrogates": CHAOS_TEST_SURROGATES}

KEYS = {
    "clv": {  # localisation (grid systems only; null here): ipr_mean, participation_sites, localisation_length, n_sites
        "": {"system", "parameters", "exponents", "exponents_qr", "stderr", "units", "t_total", "n_intervals",
             "n_samples", "numerics", "convergence", "angles", "domination", "localisation", "wall_s", "status",
             "warnings"},
        "parameters": {"sigma", "rho", "beta"},
        "numerics": SPECTRUM_NUMERICS | {"t_backward", "sample_every", "norm"},
        "convergence": {"groups", "sine", "worst", "tolerance", "ok"},
        "angles": {"units", "n_unstable", "unstable_stable", "pairwise_min", "adjacent_min", "adjacent_median"},
        "angles.unstable_stable": {"min", "q01", "q10", "median", "threshold", "fraction_below"},
        "domination": {"tau", "groups", "n_physical", "at_least", "blocks", "isolated_pairs", "nu_adjacent"},
    },
    "systems": {
        "*": {"description", "kind", "parameters", "schemes", "numerics"},
        "*.numerics": {"scheme", "dt", "t_transient", "t_align", "t_total", "qr_time", "exponents"},
    },
    "scenes": {
        "*": {"description", "system", "parameters", "numerics"},
    },
    "spectrum": {
        "": SPECTRUM_KEYS,
        "parameters": {"sigma", "rho", "beta"},
        "sum_check": {"exponent_sum", "mean_divergence", "difference", "ok"},
        "numerics": SPECTRUM_NUMERICS,
        "resolution": set(),
        "convergence": CONVERGENCE,
        "convergence.exponents[]": CONVERGENCE_EXPONENT,
        "qr_interval_check": QR_INTERVAL_CHECK,
    },
    "spectrum --ensemble": {
        "": SPECTRUM_KEYS | {"ensemble"},
        "parameters": {"a", "b"},
        "sum_check": {"exponent_sum", "mean_divergence", "difference", "ok"},
        "numerics": SPECTRUM_NUMERICS,
        "resolution": set(),
        "qr_interval_check": QR_INTERVAL_CHECK,
        "ensemble": {"n_members", "n_failed", "members", "batch_stderr", "spread_stderr", "chi2", "chi2_dof",
                     "chi2_p", "chi2_level", "regimes", "regime_rule"},
        "ensemble.members[]": {"index", "seed", "status", "regime", "trustworthy", "exponents", "stderr", "t_total",
                               "wall_s", "regime_features", "reused"},
        "ensemble.regimes[]": {"name", "n_members", "members", "exponents", "stderr", "features"},
    },
    "simulate": {
        "": {"out", "system", "scene", "status", "n_frames", "t_final", "wall_s", "numerics", "fields", "resolution"},
        "numerics": {"scheme", "dt", "t_total", "save_every", "seed"},
        "fields": {"u"},
        "fields.*": {"min", "max", "mean_last"},
        "resolution": {"u"},
        "resolution.*": {"resolved_from", "lost_at", "worst", "t_worst", "last"},
    },
    "bifurcation": {
        "": {"system", "parameter", "observable", "values", "parameters", "maxima", "n_distinct_maxima", "status",
             "final", "max_exponent", "max_exponent_stderr", "exponents", "exponent_stderr", "exponent_trustworthy",
             "exponent_positive", "exponent_reasons", "chaotic", "runaway", "runaway_detail", "hopf",
             "real_crossings", "origin_fixed_point", "origin_leading_real", "numerics", "wall_s"},
        "hopf[]": {"value", "period", "frequency", "direction", "unstable_below", "unstable_above"},
        "numerics": {"scheme", "dt", "t_transient", "t_record", "t_lyapunov", "qr_every", "sample_every",
                     "n_initial", "seed", "init_scale", "continuation", "runaway_threshold", "maxima_kept",
                     "distinct_tolerance"},
    },
    "estimate": {
        "": ROSENSTEIN_KANTZ,
        "parameters_used": {"dim", "delay", "channels", "dim_choice", "delay_choice", "theiler", "theiler_choice",
                            "neighbour_rank", "horizon", "horizon_choice", "fit_region", "fit_region_choice", "dt",
                            "n_batches", "norm", "plateau_level", "dt_source", "source"},
        **SYSTEMATIC,
        "systematic": {"fit_region", "embedding", "neighbour_distance"},
        "systematic.neighbour_distance": {"alternatives", "rms_deviation"},
        **CHAOS_TEST_KEYS,
    },
    "estimate --method kantz": {
        "": ROSENSTEIN_KANTZ,
        "parameters_used": {"dim", "delay", "channels", "dim_choice", "delay_choice", "theiler", "theiler_choice",
                            "eps", "eps_choice", "max_neighbours", "mean_neighbours", "n_reference", "horizon",
                            "horizon_choice", "fit_region", "fit_region_choice", "dt", "n_batches", "norm",
                            "plateau_level", "dt_source", "source"},
        **SYSTEMATIC,
        "systematic": {"fit_region", "embedding", "eps"},
        "systematic.eps": {"alternatives", "rms_deviation"},
        **CHAOS_TEST_KEYS,
    },
    "estimate --method spectrum": {
        "": {"method", "max_exponent", "exponents", "uncertainty", "uncertainty_statistical",
             "uncertainty_systematic", "exponents_uncertainty", "exponents_uncertainty_statistical", "systematic",
             "time_reversal", "n_positive", "kaplan_yorke_dimension", "fit_rms", "parameters_used", "n_points",
             "wall_s", "units", "interval", "estimate_error", "warnings", "chaos_test"},
        "parameters_used": {"dim", "delay", "channels", "dim_choice", "delay_choice", "state_dim", "step",
                            "step_choice", "neighbours", "neighbours_choice", "theiler", "align", "align_choice",
                            "n_steps", "n_batches", "dt", "norm", "channels_scaled_to_unit_variance", "systematic",
                            "dt_source", "source"},
        "systematic": {"neighbours", "step"},
        "systematic.neighbours": {"alternatives", "rms_deviation"},
        "systematic.step": {"alternatives", "rms_deviation"},
        "time_reversal": {"exponents", "stderr", "confirmed"},
        **CHAOS_TEST_KEYS,
    },
    "subsystems": {
        "": {"sizes", "placements", "spectra", "spectra_stderr", "n_positive", "max_exponent", "fits",
             "parameters_used", "units", "n_points", "wall_s", "chaos_test"},
        **CHAOS_TEST_KEYS,
        "n_positive": MEAN_SPREAD,
        "max_exponent": MEAN_SPREAD,
        "fits": {"n_positive", "max_exponent"},
        "fits.*": LINEAR_FIT,
        "parameters_used": {"placements", "periodic", "dim", "delay", "step", "neighbours", "theiler", "align",
                            "n_batches", "dt", "n_times", "n_sites", "norm", "positive_criterion", "dt_source",
                            "source", "skipped_rows"},
    },
    "subsystems SYSTEM": {
        "": TANGENT_SUBSYSTEMS,
        "n_positive": MEAN_SPREAD,
        "max_exponent": MEAN_SPREAD,
        "fits": {"n_positive", "max_exponent"},
        "fits.*": LINEAR_FIT,
        "rescaled[]": {"s", "j_over_s", "exponents"},
        "parameters_used": TANGENT_SUBSYSTEMS_USED,
        "parameters_used.parameters": {"n", "forcing"},
    },
    "scaling": {
        "": {"target", "lengths", "grid_points", "exponents", "stderr", "n_positive", "kaplan_yorke_dimension",
             "ks_entropy", "max_exponent", "fits", "density", "numerics", "wall_s", "reused", "k_choice",
             "extensivity"},
        "fits": {"n_positive", "kaplan_yorke_dimension", "ks_entropy", "max_exponent"},
        "fits.*": LINEAR_FIT,
        "density[]": {"i_over_L", "exponents"},
        "numerics[]": SPECTRUM_NUMERICS,
        "extensivity": EXTENSIVITY,
        "extensivity.per_length[]": EXTENSIVITY_LENGTH,
        **{f"extensivity.per_length[].{m}": {"value", "stderr"} for m in EXTENSIVITY_VALUES},
        "extensivity.per_length[].regimes[]": {"name", "members", "chaotic", "text"},
        "extensivity.per_length[].regular_members[]": {"index", "regime", "max_exponent", "stderr"},
        "extensivity.fits": EXTENSIVITY_MEASURES,
        "extensivity.criteria[]": {"measure", "name", "passed", "text"},
    },
    "reproduce": {
        "": {"scene", "parameters", "t_total", "t_skip", "simulation", "subsystems_data", "subsystems_tangent",
             "spectrum", "files", "wall_s", "provenance"},
        "parameters": ELASTOMER_PARAMETERS,
        "provenance": {"stchaos_version", "git_commit", "git_dirty", "python", "numpy", "numba", "h5py", "scipy",
                       "command"},
        "simulation": {"file", "frames", "save_every"},
        "subsystems_data": {"method", "field", "sizes", "spectra", "n_positive", "max_exponent", "fits", "units",
                            "parameters_used"},
        "subsystems_data.n_positive": MEAN_SPREAD,
        "subsystems_data.max_exponent": MEAN_SPREAD,
        "subsystems_data.fits": {"n_positive", "max_exponent"},
        "subsystems_data.fits.*": LINEAR_FIT,
        "subsystems_data.parameters_used": {"source"},
        "subsystems_tangent": TANGENT_SUBSYSTEMS,
        "subsystems_tangent.fits.*": LINEAR_FIT,
        "subsystems_tangent.rescaled[]": {"s", "j_over_s", "exponents"},
        "subsystems_tangent.parameters_used": TANGENT_SUBSYSTEMS_USED,
        "spectrum": SPECTRUM_KEYS,
        "spectrum.numerics": SPECTRUM_NUMERICS,
        "spectrum.resolution": {"eps", "rho"},
    },
    "dispersion": {
        "": {"scene", "parameters", "B_prime", "phase_class", "phase_class_basis", "most_unstable_q",
             "max_growth_rate", "q", "lambda_plus", "lambda_minus", "eigenvector_angle", "exceptional_points",
             "continuum", "discrete", "units"},
        "parameters": ELASTOMER_PARAMETERS,
        "phase_class": PHASE_CLASS,
        "lambda_plus": RE_IM,
        "lambda_minus": RE_IM,
        "continuum": {"phase_class", "most_unstable_q", "max_growth_rate", "most_unstable_at_q_max", "q_max",
                      "discriminant", "mode_class"},
        "continuum.phase_class": PHASE_CLASS,
        "discrete": {"q", "q2", "lambda_plus", "lambda_minus", "discriminant", "eigenvector_angle", "mode_class",
                     "phase_class", "most_unstable_q", "max_growth_rate", "m", "multiplicity"},
        "discrete.lambda_plus": RE_IM,
        "discrete.lambda_minus": RE_IM,
        "discrete.phase_class": PHASE_CLASS,
    },
    "stability-diagram": {
        "": {"scene", "parameters", "q", "x", "y", "phase_class", "phase_classes", "counts", "eigenvector_angle",
             "near_exceptional", "angle_threshold", "growth_rate", "layout", "wall_s"},
        "parameters": ELASTOMER_PARAMETERS,
        "x": {"name", "values"},
        "y": {"name", "values"},
        "phase_classes": {"1", "2", "3", "4", "5"},
        "phase_classes.*": PHASE_CLASS,
        "counts": {"i", "ii", "iii", "iv", "v"},
    },
    "sweep": {
        "": SWEEP_KEYS,
        "vary": {"rho"},
        "points[]": {"group", "values", "status", "wall_s", "computed", "max_exponent"},
    },
    "sweep --measure simulate": {
        "": SWEEP_KEYS,
        "vary": {"length"},
        "points[]": {"group", "values", "status", "wall_s", "computed"},
    },
    "cost": {
        "": {"target", "base", "leading", "reference", "rows", "digits_note"},
        "reference": {"kind", "settings", "wall_s", "check", "exponents", "uncertainty"},
        "rows[]": {"knob", "value", "error", "wall_s", "exponents", "stderr", "below_reference_uncertainty",
                   "status", "pareto"},
    },
    "phase-diagram": {
        "": {"target", "out", "vary", "n_points", "counts", "computed", "skipped", "workers", "scheduler", "wall_s",
             "thresholds", "points", "n_cells", "cell_counts", "cells"},
        "cells[]": {"values", "phase", "phases", "seeds", "groups", "complete", "lambda1", "lambda1_stderr", "speed"},
        "thresholds": {"homogeneous", "shape", "position_cells", "static_cells", "occupied", "empty",
                       "transient_fraction", "min_domain_cells", "lyapunov_sigmas"},
        "points[]": {"group", "values", "status", "wall_s", "phase", "rule", "reason", "notes", "features", "lambda1",
                     "lambda1_stderr", "speed", "collapse", "computed", "seed"},
        "points[].features": {"n_frames", "duration", "dx", "contrast_start", "contrast_end", "growing",
                              "shape_residual", "shape_residual_end", "speed", "displacement_cells",
                              "position_rms_cells", "max_step_cells", "step_limit_cells", "undersampled", "symmetry",
                              "symmetry_residual", "n_domains", "n_static_domains", "transient_fraction",
                              "free_coverage", "free_width", "moving_domains", "period"},
    },
    "check-model": {
        "": {"system", "ok", "n_checks", "n_failed", "checks", "summary"},
        "checks[]": {"name", "state", "error", "tolerance", "passed", "what"},
    },
}

REPRODUCE_FILES = {"simulation.h5", "kymograph.png", "subsystems_data.png", "subsystems_tangent.png",
                   "subsystems_tangent_rescaled.png", "spectrum.h5", "spectrum.png", "summary.json"}


# --- running the cases ----------------------------------------------------------------------------------------

def _strict_json(text: str):
    """JSON as the standard defines it: NaN and Infinity are not JSON."""
    def refuse(name):
        raise ValueError(f"{name} is not JSON")

    return json.loads(text, parse_constant=refuse)


class Runs:
    """Each case run once, on demand, in the module's scratch directory; ``runs[case]`` is (rc, stdout)."""

    def __init__(self, directory: Path):
        self.dir = directory
        self.done = {}

    def argv(self, case):
        return [a.replace("{dir}", str(self.dir)) for a in CASES[case][1]]

    def __getitem__(self, case):
        if case not in self.done:
            try:
                if case in NEEDS:
                    assert self[NEEDS[case]][0] == 0, f"{NEEDS[case]} (needed by {case}) failed"
                out = io.StringIO()
                with contextlib.redirect_stdout(out):
                    rc = main(self.argv(case))
                self.done[case] = (rc, out.getvalue())
            except Exception as err:  # a crash is reported by every test of the case, but runs once
                self.done[case] = err
                raise
        if isinstance(self.done[case], Exception):
            pytest.fail(f"stchaos {' '.join(self.argv(case))} raised {self.done[case]!r} (in an earlier test)")
        return self.done[case]

    def json(self, case):
        rc, out = self[case]
        assert rc == 0, f"{case}: exit status {rc}"
        return _strict_json(out)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    directory = tmp_path_factory.mktemp("json_contract")
    x = np.empty(3000)
    x[0] = 0.3
    for i in range(1, x.size):  # the logistic map at r = 4: lambda = ln 2 per sample
        x[i] = 4.0 * x[i - 1] * (1.0 - x[i - 1])
    np.savetxt(directory / "series.csv", x, header="x", comments="")
    return Runs(directory)


def _dicts_at(obj, path: str):
    """The dicts that ``path`` names in ``obj`` (see KEYS)."""
    nodes = [obj]
    for part in (path.split(".") if path else []):
        nxt = []
        for node in nodes:
            if part == "*":
                assert isinstance(node, dict), f"{path}: {part} of a {type(node).__name__}"
                nxt.extend(v for v in node.values() if v is not None)
            elif part.endswith("[]"):
                items = node[part[:-2]]
                assert isinstance(items, list) and items, f"{path}: {part[:-2]} is not a non-empty list"
                nxt.extend(items)
            else:
                nxt.append(node[part])
        nodes = nxt
    assert nodes, f"{path} names nothing"
    for node in nodes:
        assert isinstance(node, dict), f"{path} names a {type(node).__name__}, not a dict"
    return nodes


# --- every command has a pin ----------------------------------------------------------------------------------

def test_every_command_has_a_case_and_every_case_a_pin():
    assert {module for module, _ in CASES.values()} == set(COMMANDS)
    assert set(KEYS) == set(CASES) - NO_JSON
    assert set(NEEDS) <= set(CASES) and set(NEEDS.values()) <= set(CASES)


def test_every_command_but_plot_has_json():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    with_json = {name for name, p in sub.choices.items()
                 if any("--json" in a.option_strings for a in p._actions)}
    assert set(sub.choices) == {m.replace("_", "-") for m in COMMANDS}
    assert with_json == {m.replace("_", "-") for m in COMMANDS} - NO_JSON


# --- the shape: one strict JSON object, the exact keys ---------------------------------------------------------

@pytest.mark.parametrize("case", [c for c in CASES if c not in NO_JSON])
def test_prints_one_json_object(runs, case):
    rc, out = runs[case]
    assert rc == 0
    assert out.endswith("\n") and "\n" not in out.rstrip("\n"), f"{case}: more than one line on stdout"
    assert isinstance(_strict_json(out), dict)


@pytest.mark.parametrize("case, path", [(c, p) for c, paths in KEYS.items() for p in paths])
def test_keys(runs, case, path):
    expected = KEYS[case][path]
    for d in _dicts_at(runs.json(case), path):
        assert set(d) == expected, (f"{case} {path or '(top level)'}: missing {sorted(expected - set(d))}, "
                                    f"not pinned {sorted(set(d) - expected)}")


# --- what the main keys mean ----------------------------------------------------------------------------------

def _floats(values, n=None):
    assert isinstance(values, list) and all(isinstance(v, float) for v in values), values
    if n is not None:
        assert len(values) == n
    return values


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def test_plot_prints_the_path_of_the_picture(runs):
    rc, out = runs["plot"]
    png = runs.dir / "snapshot.png"
    assert rc == 0 and out == f"{png}\n"
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_systems_and_scenes(runs):
    from stchaos.models.scenes import scene_names
    from stchaos.models.systems import SYSTEMS

    systems = runs.json("systems")
    assert set(systems) == set(SYSTEMS)
    assert {"lorenz63", "rossler", "henon", "lorenz96", "ks", "elastomer", "galerkin1", "galerkin2"} <= set(systems)
    assert systems["henon"]["kind"] == "map" and systems["lorenz63"]["kind"] == "flow"
    assert systems["lorenz63"]["parameters"] == {"sigma": 10.0, "rho": 28.0, "beta": pytest.approx(8 / 3)}
    assert all(isinstance(s["schemes"], list) and s["schemes"] for s in systems.values())
    scenes = runs.json("scenes")
    assert set(scenes) == set(scene_names())
    assert {"kymchaos", "pulse", "wavetrain", "segregated", "simplified"} <= set(scenes)
    assert all(s["system"] in SYSTEMS for s in scenes.values())


def test_spectrum(runs):
    d = runs.json("spectrum")
    k = d["numerics"]["exponents"]
    assert _is_int(k) and k == 3 == d["numerics"]["tangent_dim"]
    exps = _floats(d["exponents"], k)
    _floats(d["stderr"], k)
    assert exps == sorted(exps, reverse=True)
    assert d["system"] == "lorenz63" and d["status"] == "complete" and d["stop_reason"] == "t_total"
    assert _is_int(d["n_positive"]) and 0 <= d["n_positive"] <= k
    assert d["ks_entropy"] == pytest.approx(sum(v for v in exps if v > 0))
    assert isinstance(d["kaplan_yorke_dimension"], float) and 2 < d["kaplan_yorke_dimension"] < 3
    assert d["sum_check"]["mean_divergence"] == pytest.approx(-(10 + 1 + 8 / 3))
    assert d["sum_check"]["exponent_sum"] == pytest.approx(sum(exps))
    assert d["t_total"] == 20.0 and _is_int(d["n_intervals"]) and d["n_intervals"] == 200
    assert d["units"] == "per time unit" and d["numerics"]["scheme"] == "rk4" and d["numerics"]["tol"] is None
    assert d["resolution"] == {} and d["wall_s"] > 0


def test_simulate(runs):
    d = runs.json("simulate")
    assert d["out"] == str(runs.dir / "ks.h5") and (runs.dir / "ks.h5").is_file()
    assert (d["system"], d["scene"], d["status"]) == ("ks", None, "complete")
    assert _is_int(d["n_frames"]) and d["n_frames"] == 101 and d["t_final"] == 25.0
    u = d["fields"]["u"]
    assert u["min"] <= u["mean_last"] <= u["max"]
    assert d["resolution"]["u"]["lost_at"] is None and 0 <= d["resolution"]["u"]["worst"] < 0.05


def test_bifurcation(runs):
    d = runs.json("bifurcation")
    assert (d["system"], d["parameter"], d["observable"]) == ("galerkin1", "zeta1", "eps1")
    assert d["values"] == [9.0, 9.5]
    for key in ("maxima", "n_distinct_maxima", "status", "final", "max_exponent", "max_exponent_stderr",
                "exponents", "exponent_stderr", "runaway", "runaway_detail", "origin_leading_real"):
        assert len(d[key]) == 2, key
    assert all(len(s) == d["numerics"]["n_initial"] == 1 for s in d["status"])
    assert d["runaway"] == [False, False] and d["origin_fixed_point"] is True
    (hopf,) = d["hopf"]
    assert 9.0 < hopf["value"] < 9.5 and hopf["period"] == pytest.approx(2 * math.pi / hopf["frequency"])


@pytest.mark.parametrize("case", ["estimate", "estimate --method kantz", "estimate --method spectrum"])
def test_estimate(runs, case):
    d = runs.json(case)
    method = case.split()[-1] if "--method" in case else "rosenstein"
    assert d["method"] == method
    assert d["max_exponent"] == pytest.approx(math.log(2), abs=0.05)  # the logistic map at r = 4
    assert isinstance(d["uncertainty"], float) and d["uncertainty"] >= 0
    assert _is_int(d["n_points"]) and d["n_points"] == 3000
    assert d["units"] == "per sample"  # the CSV has no time column
    assert d["parameters_used"]["dt_source"].startswith("none")
    t = d["chaos_test"]
    assert t["verdict"] == "chaotic" and t["p_value"] == pytest.approx(1 / 40) and t["n_surrogates"] == 39
    assert len(_floats(t["surrogate_statistics"])) == 39 and t["statistic"]["value"] < min(t["surrogate_statistics"])
    lo, hi = d["interval"]
    assert lo < d["max_exponent"] < hi and t["exponent_interval"] == d["interval"] and d["estimate_error"] is None
    if method == "spectrum":
        assert d["exponents"] == _floats(d["exponents"], 1) and d["exponents"][0] == d["max_exponent"]
        _floats(d["exponents_uncertainty"], 1)
        assert _is_int(d["n_positive"]) and d["n_positive"] == 1
        assert d["uncertainty"] == pytest.approx(math.hypot(d["uncertainty_statistical"], d["uncertainty_systematic"]))
        assert d["exponents_uncertainty_statistical"][0] == d["uncertainty_statistical"]
        assert len(d["time_reversal"]["confirmed"]) == len(d["exponents"])
    else:
        a, b = d["fit_region"]
        assert _is_int(a) and _is_int(b) and a < b
        assert isinstance(d["saturated"], bool) and 0 < d["fit_r2"] <= 1
        assert d["uncertainty"] == pytest.approx(math.hypot(d["uncertainty_statistical"], d["uncertainty_systematic"]))


def test_subsystems_from_data(runs):
    d = runs.json("subsystems")
    assert d["sizes"] == [1, 2] and [len(p) for p in d["placements"]] == [2, 2]
    assert [[len(s) for s in per_size] for per_size in d["spectra"]] == [[1, 1], [2, 2]]
    assert len(d["n_positive"]["mean"]) == len(d["max_exponent"]["values"]) == 2
    assert d["units"] == "per time unit"  # the simulate file's save_every
    assert _is_int(d["n_points"]) and d["n_points"] == 101 == d["parameters_used"]["n_times"]
    assert d["parameters_used"]["source"].endswith(":/u")


def test_subsystems_from_the_tangent_dynamics(runs):
    d = runs.json("subsystems SYSTEM")
    assert d["method"] == "tangent" and d["sizes"] == [1, 2]
    assert [[len(s) for s in per_size] for per_size in d["spectra"]] == [[1], [2]]
    assert [r["s"] for r in d["rescaled"]] == [1, 2]
    assert d["parameters_used"]["source"] == "lorenz96" and d["parameters_used"]["n_sites"] == 8


def test_scaling(runs):
    d = runs.json("scaling")
    assert d["target"] == "ks" and d["lengths"] == [8.0, 10.0] and d["reused"] == []
    for key in ("grid_points", "exponents", "stderr", "n_positive", "kaplan_yorke_dimension", "ks_entropy",
                "max_exponent", "density", "numerics"):
        assert len(d[key]) == 2, key  # one entry per length
    assert all(_is_int(n) for n in d["grid_points"]) and d["grid_points"][0] < d["grid_points"][1]
    assert all(len(_floats(e)) == 2 for e in d["exponents"])
    assert all(_is_int(n) for n in d["n_positive"])
    assert d["max_exponent"] == [e[0] for e in d["exponents"]]
    assert [x["exponents"] for x in d["density"]] == d["exponents"]


def test_reproduce(runs):
    d = runs.json("reproduce")
    out = runs.dir / "reproduce"
    assert set(d["files"]) == REPRODUCE_FILES and REPRODUCE_FILES <= {p.name for p in out.iterdir()}
    assert json.loads((out / "summary.json").read_text()) == d  # the printed summary is the file's
    assert d["scene"] == "segregated" and d["parameters"]["n"] == 32
    assert d["subsystems_data"]["sizes"] == d["subsystems_tangent"]["sizes"] == [1, 2]
    assert len(d["spectrum"]["exponents"]) == 2 and d["spectrum"]["status"] == "complete"


def test_dispersion(runs):
    d = runs.json("dispersion")
    assert d["scene"] == "segregated" and d["parameters"]["n"] == 8
    assert len(d["q"]) == 5 and all(len(d[k][part]) == 5 for k in ("lambda_plus", "lambda_minus") for part in RE_IM)
    assert len(d["eigenvector_angle"]) == 5
    assert d["phase_class"]["number"] in range(1, 6) and d["phase_class"] == d["discrete"]["phase_class"]
    assert isinstance(d["B_prime"], float) and isinstance(d["exceptional_points"], list)


def test_stability_diagram(runs):
    d = runs.json("stability-diagram")
    assert d["x"] == {"name": "B", "values": [1.0, 2.0]} and d["y"] == {"name": "zeta1", "values": [1.0, 2.0]}
    assert d["layout"] == "arrays are [y index][x index]"
    for key in ("phase_class", "eigenvector_angle", "near_exceptional", "growth_rate"):
        assert [len(row) for row in d[key]] == [2, 2], key
    assert sum(d["counts"].values()) == 4 and d["q"] == 1.0


@pytest.mark.parametrize("case", ["sweep", "sweep --measure simulate"])
def test_sweep(runs, case):
    d = runs.json(case)
    measure = "simulate" if "simulate" in case else "spectrum"
    assert d["measure"] == measure and d["out"].endswith(".h5")
    assert (d["n_points"], d["computed"], d["skipped"], d["n_failed"]) == (1, 1, 0, 0)
    assert d["scheduler"] == "local" and d["workers"] == 1
    (p,) = d["points"]
    assert p["status"] == "complete" and p["computed"] is True
    if measure == "spectrum":
        assert p["group"] == "rho=28" and p["values"] == {"rho": 28.0} and isinstance(p["max_exponent"], float)
    else:
        assert p["group"] == "length=10" and p["values"] == {"length": 10.0}


def test_cost(runs):
    d = runs.json("cost")
    assert d["target"] == "henon" and d["leading"] == 1
    assert [(r["knob"], r["value"]) for r in d["rows"]] == [("t_total", 100), ("t_total", 200)]
    assert all(r["status"] == "complete" and isinstance(r["pareto"], bool) for r in d["rows"])
    _floats(d["reference"]["exponents"])


def test_phase_diagram(runs):
    d = runs.json("phase-diagram")
    assert d["target"] == "segregated" and d["vary"] == {"zeta1": [0.5]}
    assert (d["n_points"], d["computed"], d["skipped"]) == (1, 1, 0)
    assert sum(d["counts"].values()) == 1
    (p,) = d["points"]
    assert p["group"] == "zeta1=0.5" and p["status"] == "complete" and p["phase"] in d["counts"]
    assert _is_int(p["rule"]) and isinstance(p["reason"], str) and isinstance(p["notes"], list)


def test_the_installed_entry_point_prints_the_same(runs):
    """``python -m stchaos`` in a fresh process (the package found from this checkout, as once installed)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    proc = subprocess.run([sys.executable, "-m", "stchaos", "systems", "--json"], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert _strict_json(proc.stdout) == runs.json("systems")
