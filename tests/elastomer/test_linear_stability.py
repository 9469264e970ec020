"""Linear stability of the elastomer's homogeneous state (stchaos.elastomer.linear_stability).

The discrete dispersion relation against the eigenvalues of the model's own
tangent operator; continuum against discrete as dx -> 0; each phase class
from a parameter set built so that the class follows analytically; an
exceptional point built from a vanishing discriminant; the CLI's user errors.
References: docs/model.md ("Exact properties to test against").
"""

import itertools
import json
import time

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from solvers.jit import jit
import stchaos.elastomer.linear_stability as ls
from stchaos.cli import main
from stchaos.models.scenes import load_scene
from stchaos.models.systems import get_system
from stchaos.models.systems.elastomer import EFFECTS, homogeneous_state

KYM = load_scene("kymchaos").system.values  # B = 2, zeta1 = 4.25, alpha = 3, k = 0.2, D = 1, ...


def _values(**over):
    v = dict(KYM)
    v.update(over)
    return v


def _match(numeric, exact):
    """Largest relative distance between two spectra after the best one-to-one matching."""
    cost = np.abs(numeric[:, None] - exact[None, :])
    rows, cols = linear_sum_assignment(cost)
    return (cost[rows, cols] / np.maximum(1.0, np.abs(exact[cols]))).max()


def _tangent_eigenvalues(system, compiled):
    kern = system.kernels
    y = homogeneous_state(system.values)
    I = np.eye(y.size)
    J = np.empty_like(I)
    (jit(kern.tangent) if compiled else kern.tangent)(y, kern.params, I, J)
    return np.linalg.eigvals(J)


# ---------------------------------------------------------------------------
# the discrete relation is the spectrum of the discretised model's tangent
@pytest.mark.parametrize("over", [
    {"order": 2},
    {"order": 4},
    {"order": 2, "zeta1": 17.0, "alpha": -2.32},  # slip bond, B' < 0
])
def test_discrete_eigenvalues_equal_compiled_tangent(over):
    system = get_system("elastomer", {"n": 32, "length": 10.0, **over})
    exact = ls.discrete_dispersion(system.values).eigenvalues()
    assert exact.size == 64
    assert _match(_tangent_eigenvalues(system, compiled=True), exact) < 1e-8


OFF_SETS = [(e,) for e in EFFECTS] + [tuple(EFFECTS), ("turnover", "advection"),
                                      ("viscosity", "diffusion", "saturation")]


@pytest.mark.parametrize("off", OFF_SETS, ids=lambda o: "-".join(o))
def test_discrete_eigenvalues_with_effects_off(off):
    """Effects switched off, n = 32, order 4: the same kernel code numba compiles, run as plain
    Python (each new effect combination would cost a ~25 s compilation; the compiled kernels
    are checked against this code for every combination in test_elastomer.py)."""
    over = {"n": 32, "length": 10.0, "order": 4, **{e: False for e in off}}
    system = get_system("elastomer", over)
    exact = ls.discrete_dispersion(system.values).eigenvalues()
    numeric = _tangent_eigenvalues(system, compiled=False)
    assert _match(numeric, exact) < 1e-8
    # the effect does change the spectrum (the comparison could fail)
    full = ls.discrete_dispersion(get_system("elastomer", {"n": 32, "length": 10.0, "order": 4}).values)
    assert _match(full.eigenvalues(), exact) > 1e-6


def test_discrete_eigenvalues_every_effect_combination():
    """All 2^7 combinations (n = 16, order 2, plain-Python kernels)."""
    worst = 0.0
    for combo in itertools.product((True, False), repeat=len(EFFECTS)):
        system = get_system("elastomer", {"n": 16, "length": 7.0, "alpha": -1.3, **dict(zip(EFFECTS, combo))})
        exact = ls.discrete_dispersion(system.values).eigenvalues()
        worst = max(worst, _match(_tangent_eigenvalues(system, compiled=False), exact))
    assert worst < 1e-8, worst


def test_closed_form_equals_numpy_eigvals_and_eigenvectors(rng):
    """Closed-form eigenvalues and eigenvector angle against numpy.linalg.eig on random 2x2 matrices."""
    m = rng.standard_normal((4, 2000))
    lp, lm, disc, angle = ls.eigen2(*m)
    M = m.T.reshape(-1, 2, 2)
    w, V = np.linalg.eig(M)
    mine = np.stack([lp, lm], axis=1)
    assert _match(w.ravel(), mine.ravel()) < 1e-12
    assert np.all(lp.real >= lm.real) and np.all(lp.imag >= 0)
    assert np.array_equal(disc < 0, np.abs(w[:, 0].imag) > 0)
    inner = np.abs(np.sum(np.conj(V[:, :, 0]) * V[:, :, 1], axis=1))
    np.testing.assert_allclose(angle, np.arccos(np.clip(inner, 0, 1)), atol=1e-7)


def test_continuum_and_discrete_agree_as_dx_goes_to_zero():
    """Mode m = 1 of L = 10: |lambda_disc - lambda(q_1)| falls like dx^order."""
    for order in (2, 4):
        errors = []
        for n in (16, 32, 64, 128):
            v = _values(n=n, length=10.0, order=order)
            d = ls.discrete_dispersion(v)
            c = ls.continuum_dispersion(v, [d.q[1]])
            errors.append(max(abs(d.lambda_plus[1] - c.lambda_plus[0]), abs(d.lambda_minus[1] - c.lambda_minus[0])))
        observed = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
        assert np.all(np.abs(observed - order) < 0.1), (order, errors, observed)
        assert errors[-1] < (1e-4 if order == 2 else 1e-7), (order, errors)


# ---------------------------------------------------------------------------
# phase classes, each from parameters whose class follows analytically
def _classes(values):
    q = np.linspace(0, 12, 6001)
    c = ls.continuum_dispersion(values, q)
    return c, ls.discrete_dispersion(values)


def _brute_force(values, q):
    coef = ls.coefficients(values)
    M = np.stack(ls.matrix_entries(coef, q**2), axis=-1).reshape(-1, 2, 2)
    return np.linalg.eigvals(M)


def test_class_i_monotonically_stable():
    """B = 1, zeta1 = 0.01: A + rho0 Z < 1, so M11 - M22 = k + q^2 - h (A + rho0 Z) >= k, while
    |4 M12 M21| <= 4 Z (alpha + c) < k^2: both eigenvalues real; tr <= -k + rho0 Z < 0 and
    det = h [A (k + q^2) - Z (alpha + c)] > 0: both negative."""
    v = _values(B=1.0, zeta1=0.01)
    coef = ls.coefficients(v)
    assert coef.A + coef.rho0 * coef.Z < 1 and 4 * coef.Z * (v["alpha"] + v["c"]) < v["k"] ** 2
    assert coef.A * v["k"] > coef.Z * (v["alpha"] + v["c"])
    c, d = _classes(v)
    assert c.phase_class == d.phase_class == 1
    ev = _brute_force(v, c.q[1:])
    assert np.all(ev.imag == 0) and np.all(ev.real < 0)


def test_class_ii_segregation():
    """Advection off: tr = -h A - k - D q^2 < 0 at every q, so a complex pair always decays and
    any growth is real; det = h [A (k + D q^2) - Z (alpha + c)] < 0 for small q, since
    Z (alpha + c) > A k: a real positive eigenvalue."""
    v = _values(advection=False)
    coef = ls.coefficients(v)
    assert coef.A > 0 and coef.Z * (v["alpha"] + v["c"]) > coef.A * v["k"]
    c, d = _classes(v)
    assert c.phase_class == d.phase_class == 2
    assert c.max_growth_rate > 0 and c.lambda_plus[np.argmax(c.lambda_plus.real)].imag == 0


def test_class_iii_growing_oscillations():
    """No mesh feedback (A = B - c^2), slip bond alpha + c < 0 so det > 0 at every q. Where
    tr > 0, tr < h (rho0 Z - A), hence tr^2 / 4 < h (rho0 Z - A)^2 / 4 < h Z |alpha + c| <= det
    when |alpha + c| > (rho0 Z - A)^2 / (4 Z): every growing mode is a complex pair. tr > 0 at
    q^2 = 1/2 since (rho0 Z - A) / 3 > k + D / 2."""
    v = _values(mesh_feedback=False, B=1.945, alpha=-2.5)
    coef = ls.coefficients(v)
    gap = coef.rho0 * coef.Z - coef.A
    assert coef.A > 0 and abs(v["alpha"] + v["c"]) > gap**2 / (4 * coef.Z) and gap / 3 > v["k"] + v["D"] / 2
    c, d = _classes(v)
    assert c.phase_class == d.phase_class == 3
    grows = c.lambda_plus.real > 0
    assert grows.any() and np.all(c.discriminant[grows] < 0)


def test_class_iv_damped_oscillations():
    """Advection and mesh feedback off, slip bond: tr = -h A - k - D q^2 < 0 and
    det = h [A (k + D q^2) + Z |alpha + c|] > 0 at every q > 0 (all modes decay), and at the q
    where h A = k + D q^2 (it exists for A = 4.99) disc = 4 h Z (alpha + c) < 0."""
    v = _values(advection=False, mesh_feedback=False, B=5.0, alpha=-2.0)
    x = np.roots([1.0, 1.0 + v["k"] - (v["B"] - v["c"] ** 2), v["k"]])  # h A = k + q^2 in x = q^2
    assert np.all(np.isreal(x)) and np.all(x.real > 0)
    c, d = _classes(v)
    assert c.phase_class == 4
    assert np.all(c.lambda_plus.real[1:] < 0) and np.any(c.discriminant < 0)
    q_star = np.sqrt(x.real.min())
    assert ls.discriminant_at(v, q_star) < 0


def test_class_v_mechanically_unstable():
    """B = 0.5 with kymchaos's activity: B' = B - c^2 - c chi1 zeta1 rho0 / (1 + zeta2 rho0) < 0."""
    v = _values(B=0.5)
    expected = 0.5 - 0.01 - 0.1 * 4.25 * 5 / (1 + 0.215 * 5)
    assert ls.coefficients(v).A == pytest.approx(expected, rel=1e-14) and expected < 0
    c, d = _classes(v)
    assert c.phase_class == d.phase_class == 5
    assert np.all(c.mode_class[1:] == 5)


def test_named_scenes_classes():
    """kymchaos, pulse and segregated are linearly unstable: all three (ii), on the grid and in the continuum."""
    got = {}
    for name in ("kymchaos", "pulse", "segregated", "wavetrain", "simplified"):
        r = ls.dispersion_report(load_scene(name).system.values, name)
        got[name] = (r.phase_class, r.continuum.phase_class)
    for name in ("kymchaos", "pulse", "segregated"):
        assert got[name][0] in (2, 3) and got[name][1] in (2, 3), got
    assert got == {"kymchaos": (2, 2), "pulse": (2, 2), "segregated": (2, 2), "wavetrain": (5, 5),
                   "simplified": (2, 2)}, got


# ---------------------------------------------------------------------------
# exceptional points
def test_eigenvector_angle_vanishes_at_a_constructed_exceptional_point():
    """Choose alpha so that disc = (M11 - M22)^2 + 4 M12 M21 = 0 at q0 = 1.5: M21 = -(M11 - M22)^2 / (4 M12)."""
    q0 = 1.5
    v = _values()
    coef = ls.coefficients(v)
    h = q0**2 / (1 + q0**2)
    m11, m12 = -h * coef.A, -h * coef.Z
    m22 = coef.rho0 * h * coef.Z - v["k"] - v["D"] * q0**2
    m21 = -((m11 - m22) ** 2) / (4 * m12)
    v["alpha"] = float(coef.rho0 * h * coef.A - m21 - v["c"])  # M21 = rho0 h A - (alpha + c)
    c = ls.continuum_dispersion(v, [q0 - 0.05, q0, q0 + 0.05])
    assert abs(c.discriminant[1]) < 1e-12 * m11**2
    assert c.eigenvector_angle[1] < 1e-6
    assert np.all(c.eigenvector_angle[[0, 2]] > 0.05)
    assert abs(c.lambda_plus[1] - c.lambda_minus[1]) < 1e-6
    q = np.linspace(0, 5, 1001)
    eps = ls.exceptional_points(v, q)
    assert min(abs(np.array(eps) - q0)) < 1e-9, eps
    # numpy's eigenvectors there are (nearly) parallel as well
    _, V = np.linalg.eig(np.array([[m11, m12], [m21, m22]]))
    assert 1 - abs(V[:, 0] @ V[:, 1]) < 1e-6


def test_touching_exceptional_points_of_a_triangular_matrix():
    """zeta1 = 0: M12 = 0, M is lower triangular with diagonal -h A and -k - q^2, which cross where
    x^2 + (1 + k - A) x + k = 0 (x = q^2); there disc = (M11 - M22)^2 touches 0 and, with
    M21 = rho0 h A - (alpha + c) != 0, the eigenvectors coalesce."""
    v = _values(zeta1=0.0, B=5.0)
    A = ls.coefficients(v).A
    x = np.sort(np.roots([1.0, 1.0 + v["k"] - A, v["k"]]).real)
    eps = ls.exceptional_points(v, np.linspace(0, 5, 1001))
    np.testing.assert_allclose(eps, np.sqrt(x), rtol=1e-7)
    assert np.all(ls.continuum_dispersion(v, eps).eigenvector_angle < 1e-6)
    assert ls.exceptional_points(_values(zeta1=0.0, B=1.0), np.linspace(0, 5, 1001)) == []  # no crossing


def test_kymchaos_exceptional_points_bound_the_complex_band():
    r = ls.dispersion_report(load_scene("kymchaos").system.values, "kymchaos")
    eps = r.exceptional_points
    assert len(eps) == 2
    inside = (r.continuum.q > eps[0]) & (r.continuum.q < eps[1])
    assert np.all(r.continuum.discriminant[inside] < 0) and np.all(r.continuum.discriminant[~inside] >= 0)
    for qe in eps:
        assert ls.continuum_dispersion(r.parameters, [qe]).eigenvector_angle[0] < 1e-5


# ---------------------------------------------------------------------------
# the stability diagram
def test_stability_diagram_matches_brute_force_and_is_fast():
    v = _values(k=1.0, alpha=1.0, D=1.0, c=0.1)
    B = np.linspace(0, 10, 200)
    z = np.linspace(0, 60, 200)
    ls.stability_diagram(v, "B", B, "zeta1", z, 2.0)  # warm
    t0 = time.perf_counter()
    dia = ls.stability_diagram(v, "B", B, "zeta1", z, 2.0)
    assert time.perf_counter() - t0 < 1.0
    assert set(np.unique(dia.phase_class)) == {1, 2, 3, 4, 5}
    # independent classification from numpy eigvals at every point (B' written out by hand)
    Bg, zg = np.meshgrid(B, z)
    grid = _values(k=1.0, alpha=1.0, B=Bg, zeta1=zg)
    M = np.stack(ls.matrix_entries(ls.coefficients(grid), 4.0), axis=-1).reshape(-1, 2, 2)
    w = np.linalg.eigvals(M)
    top = w[np.arange(w.shape[0]), np.argmax(w.real, axis=1)].reshape(Bg.shape)
    oscillating = np.abs(w[:, 0].imag).reshape(Bg.shape) > 0
    Ap = Bg - 0.01 - 0.1 * zg / (1 + 0.215)
    expected = np.where(Ap < 0, 5, np.where(top.real > 0, np.where(oscillating, 3, 2), np.where(oscillating, 4, 1)))
    clear = np.abs(dia.discriminant) > 1e-9 * np.abs(M).max(axis=(1, 2)).reshape(Bg.shape) ** 2
    clear &= np.abs(top.real) > 1e-12
    assert clear.mean() > 0.99
    assert np.array_equal(dia.phase_class[clear], expected[clear])
    assert dia.near_exceptional.any()
    assert np.all(np.abs(dia.discriminant[dia.near_exceptional]) < np.abs(dia.discriminant).max() * 0.01)


# ---------------------------------------------------------------------------
# command line
def _run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as e:  # argparse errors
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("argv", [
    ["--vary", "B=0:1", "--vary", "zeta1=0:1:0.1", "--q", "2"],
    ["--vary", "B0:1:0.1", "--vary", "zeta1=0:1:0.1", "--q", "2"],
    ["--vary", "nope=0:1:0.1", "--vary", "zeta1=0:1:0.1", "--q", "2"],
    ["--vary", "B=0:1:0", "--vary", "zeta1=0:1:0.1", "--q", "2"],
    ["--vary", "B=0:1:-0.1", "--vary", "zeta1=0:1:0.1", "--q", "2"],
    ["--vary", "B=0:1:0.1", "--vary", "zeta1=0:1:0.1", "--q", "0"],
    ["--vary", "B=0:1:0.1", "--vary", "zeta1=0:1:0.1", "--q", "-1"],
    ["--vary", "B=0:1:0.1", "--q", "2"],
    ["--vary", "B=0:1:0.1", "--vary", "zeta1=0:1:0.1", "--q", "2", "--set", "bogus=1"],
    ["--vary", "length=1:2:0.5", "--vary", "zeta1=0:1:0.1", "--q", "2"],
    ["--vary", "k=0:1:0.5", "--vary", "zeta1=0:1:0.1", "--q", "2"],
])
def test_stability_diagram_user_errors(capsys, argv):
    rc, out, err = _run(capsys, "stability-diagram", "kymchaos", *argv)
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "error" in err


@pytest.mark.parametrize("argv", [
    ["kymchaos", "--q-max", "0"],
    ["kymchaos", "--q-max", "-3"],
    ["kymchaos", "--set", "bogus=1"],
    ["no_such_scene"],
    ["lorenz63"],
])
def test_dispersion_user_errors(capsys, argv):
    rc, out, err = _run(capsys, "dispersion", *argv)
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "error" in err


def test_dispersion_json_and_plot(capsys, tmp_path):
    png = tmp_path / "d.png"
    rc, out, err = _run(capsys, "dispersion", "kymchaos", "--set", "n=64", "--json", "--plot", str(png))
    assert rc == 0, err
    d = json.loads(out)
    for key in ("scene", "parameters", "q", "lambda_plus", "lambda_minus", "discrete", "phase_class",
                "most_unstable_q", "max_growth_rate", "eigenvector_angle", "exceptional_points"):
        assert key in d
    assert d["phase_class"] == {"number": 2, "roman": "ii", "name": "segregation and growth"}
    assert len(d["discrete"]["q"]) == 33 and len(d["discrete"]["lambda_plus"]["re"]) == 33
    assert len(d["q"]) == len(d["lambda_plus"]["im"]) == len(d["eigenvector_angle"])
    assert d["parameters"]["n"] == 64 and d["scene"] == "kymchaos"
    assert png.stat().st_size > 10000


def test_stability_diagram_json_and_plot(capsys, tmp_path):
    png = tmp_path / "s.png"
    rc, out, err = _run(capsys, "stability-diagram", "kymchaos", "--vary", "B=0:10:0.5", "--vary",
                        "zeta1=0:60:2", "--q", "2", "--set", "k=1", "--set", "alpha=1", "--json", "--plot", str(png))
    assert rc == 0, err
    d = json.loads(out)
    assert d["x"]["name"] == "B" and len(d["x"]["values"]) == 21 and len(d["y"]["values"]) == 31
    assert np.array(d["phase_class"]).shape == (31, 21)
    assert sum(d["counts"].values()) == 21 * 31 and d["parameters"]["k"] == 1.0
    assert png.stat().st_size > 10000
