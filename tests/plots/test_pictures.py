"""Pictures (issue 14, section 3): labelled colour bars, a strain map centred on zero, colour limits robust to a
spike, no error-0 point at 1e-17, the caveat of data-based subsystem spectra."""

from __future__ import annotations

import numpy as np
import pytest

from stchaos.plots.backend import pyplot
from stchaos.plots.cost import cost_figure
from stchaos.plots.fields import PERCENTILES, colour_scale, kymograph_figure
from stchaos.plots.subsystems import DATA_CAVEAT, subsystems_figure


def test_colour_limits_ignore_a_single_spike(rng):
    values = rng.uniform(0.0, 2.0, size=(200, 64))
    values[17, 3] = 1e6  # one spike
    scale = colour_scale(values)
    assert not scale["diverging"] and scale["cmap"] == "viridis"
    assert 1.9 < scale["vmax"] < 2.0 and 0.0 < scale["vmin"] < 0.1 and scale["extend"] == "both"
    assert np.isclose(scale["vmax"], np.percentile(values, PERCENTILES[1]))


def test_a_field_of_both_signs_is_centred_on_zero(rng):
    values = rng.normal(0.5, 1.0, size=(100, 32))  # mostly positive, some negative: a strain
    scale = colour_scale(values)
    assert scale["diverging"] and scale["cmap"] == "RdBu_r"
    assert scale["vmin"] == -scale["vmax"] and scale["vmax"] == pytest.approx(np.percentile(np.abs(values), 99.5))


def test_a_constant_field_gets_a_range():
    scale = colour_scale(np.full((5, 4), 3.0))
    assert scale["vmin"] < 3.0 < scale["vmax"] and scale["extend"] == "neither"


def test_kymograph_colour_bars_name_field_units_and_limits(rng):
    data = {"t": np.arange(20.0), "x": np.arange(16) + 0.5, "eps": rng.normal(0, 1, (20, 16)),
            "rho": rng.uniform(0.1, 3, (20, 16)), "attrs": {"field_names": ["eps", "rho"]}}
    fig = kymograph_figure(data, "test")
    try:
        meshes = [ax.collections[0] for ax in fig.axes if ax.get_title() in ("eps", "rho")]
        eps, rho = meshes
        assert eps.norm.vmin == -eps.norm.vmax and eps.get_cmap().name == "RdBu_r"
        assert rho.norm.vmin > 0 and rho.get_cmap().name == "viridis"
        labels = [ax.get_ylabel() for ax in fig.axes if ax.get_title() == ""]
        assert any(lab.startswith("eps (nondimensional)") and "centred on 0" in lab for lab in labels)
        assert any(lab.startswith("rho (nondimensional)") and "0.5-99.5 percentiles" in lab for lab in labels)
    finally:
        pyplot().close(fig)


def _cost(errors):
    rows = [{"knob": "dt", "value": v, "error": e, "wall_s": 0.1 * (i + 1), "exponents": [0.9], "stderr": [1e-4],
             "below_reference_uncertainty": False, "status": "complete", "pareto": True}
            for i, (v, e) in enumerate(zip((0.04, 0.02, 0.01), errors))]
    return {"target": "lorenz63", "leading": 1, "rows": rows, "reference": {"uncertainty": None}}


def test_cost_plot_draws_error_zero_on_the_edge_not_at_1e_minus_17():
    fig = cost_figure(_cost([2e-2, 3e-3, 0.0]))  # the last is the reference's own setting
    try:
        ax = fig.axes[0]
        assert ax.get_ylim()[0] > 1e-6  # the axis is not stretched down to a stand-in for 0
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert "error 0 (the reference's settings)" in labels
    finally:
        pyplot().close(fig)


def _subsystems(method):
    d = {"sizes": [1, 2], "n_positive": {"mean": [1, 2], "spread": [0, 0]},
         "max_exponent": {"mean": [0.1, 0.2], "spread": [0.01, 0.01]}, "fits": {"n_positive": None,
                                                                                 "max_exponent": None},
         "units": "per time unit", "parameters_used": {"source": "x.h5"}}
    if method:
        d["method"] = method
    return d


@pytest.mark.parametrize("method,caveat", [(None, True), ("data", True), ("tangent", False)])
def test_data_based_subsystem_plot_carries_the_caveat(method, caveat):
    fig = subsystems_figure(_subsystems(method))
    try:
        texts = [t.get_text() for t in fig.texts] + [fig._supxlabel.get_text() if fig._supxlabel else ""]
        assert any(DATA_CAVEAT in t for t in texts) == caveat
        assert "not the subsystem's own exponents" in DATA_CAVEAT
    finally:
        pyplot().close(fig)
