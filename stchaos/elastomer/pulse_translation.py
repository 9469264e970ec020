"""The translation instability: a two-mode Hermite-Gauss projection in a moving frame, derived and reduced.

The simplified model (chi = 1, the ``simplified`` scene's equations) on the
line,

    (1 - dx^2) eps_t = dx^2 sigma0,        sigma0 = (B - c^2) eps + S(rho),     sigma = sigma0 + eps_t
    rho_t = -dx(rho dx sigma) + D dx^2 rho + (1 - c eps) - k exp(alpha eps) rho,

is projected onto the Hermite-Gauss functions in a frame moved by a phase
``a(t)`` (y = x + a):

    eps = e0 psi0(y) + e1 psi1(y) + e2 psi2(y),      rho = r + p0 psi0(y) + p1 psi1(y),   r = 1/k,
    psi_n(y) = (2^n n! sqrt(pi))^(-1/2) exp(y^2/2) d^n/dy^n exp(-y^2)

(the paper's convention: psi_n = (-1)^n times the usual Hermite function).
The time derivative of the ansatz is ``sum (e_n' psi_n + a' e_n psi_n')``
(and the same for rho), so the six projections (eps onto psi0..psi2, rho onto
psi0..psi2) are linear in the six rates (e0', e1', e2', p0', p1', a'):
``M(q) q' = F(q)``. As in the paper the active stress is taken to first
order in zeta2, ``S = zeta1 rho (1 - zeta2 rho)``, and the unbinding to first
order in alpha, ``exp(alpha eps) ~ 1 + alpha eps`` (the lowest
nonlinearities); :func:`quadrature_residual` projects the same ansatz
numerically, with these approximations or with the exact ones.

The derivation (:func:`derive`) is symbolic: every field is a polynomial in
y and g = exp(-y^2/2), d/dy acts as d/dy + (-y g) d/dg, and the projection
integrals are Gaussian moments. The reduction then follows the paper:

1. **conservation of strain** eliminates e2. The integral of the ansatz is
   ``pi^(1/4) (sqrt(2) e0 + e2)`` (:func:`strain_integral`); the paper prints
   ``pi^(1/4) (e0 + sqrt(2) e2)`` (:data:`PRINTED_CONSERVATION`), which is not
   the integral of its own basis. The projected system does not conserve
   either combination (the constant is not in the span of psi0..psi2), so
   the reduction *imposes* it and drops the psi2 projection of the eps
   equation: 5 equations for (e0', e1', p0', p1', a');
2. a travelling pulse is a fixed point of the amplitudes with ``a' = v != 0``;
3. at the fixed point e0' = e1' = 0 gives e0, e1 in terms of (p0, p1, v)
   (linear: the eps equations are linear in e), leaving three equations in
   (p0, p1, v) whose solutions are the intersections of the (rho0, rho1)
   nullclines of the paper's reduced system g0, g1.

References
----------
.. [1] M. Abramowitz, I. A. Stegun, *Handbook of Mathematical Functions*,
   Sect. 22 (Hermite polynomials, their orthogonality and recurrences).
.. [2] P. E. Farrell, A. Birkisson, S. W. Funke, "Deflation techniques for finding distinct solutions of
   nonlinear partial differential equations", SIAM J. Sci. Comput. 37, A2026 (2015).
.. [3] docs/travelling-pulses.md: the derivation checked against the paper's
   claims (zeta1^trans = 16 at B = 5, the fixed point (0.822, 0.509), the
   speed 1.6 at zeta1 = 20).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import sympy

from stchaos.errors import InputError

#: the paper's parameters of the translation analysis (its Fig. on the translation instability; c is not given:
#: its printed nucleation equations have no c in the turnover, so c = 0 here)
PARAMETERS = {"B": 5.0, "zeta1": 20.0, "zeta2": 0.2, "c": 0.0, "D": 0.5, "k": 1.0, "alpha": 0.2}

#: the paper's stated results at B = 5: zeta1^trans, and at zeta1 = 20 the fixed point and speed
PAPER = {"zeta1_trans": 16.0, "rho0": 0.822, "rho1": 0.509, "speed": 1.6}

#: state amplitudes and rates, in the order of the projected system
STATE = ("e0", "e1", "e2", "p0", "p1")
RATES = ("de0", "de1", "de2", "dp0", "dp1", "da")
NAMES = ("B", "zeta1", "zeta2", "c", "D", "k", "alpha")

#: the combination the paper prints as the conserved strain: pi^(1/4) (e0 + sqrt(2) e2)
PRINTED_CONSERVATION = (1.0, math.sqrt(2.0))
#: the integral of the ansatz: pi^(1/4) (sqrt(2) e0 + e2)
DERIVED_CONSERVATION = (math.sqrt(2.0), 1.0)


def _params(params: dict | None) -> dict:
    p = dict(PARAMETERS)
    for key, value in (params or {}).items():
        if key not in PARAMETERS:
            raise InputError(f"{key}= is not a parameter of the translation reduction ({', '.join(PARAMETERS)})")
        try:
            p[key] = float(value)
        except (TypeError, ValueError):
            raise InputError(f"{key}={value!r} must be a number") from None
        if not math.isfinite(p[key]):
            raise InputError(f"{key}={value!r} must be finite")
    if p["k"] <= 0:
        raise InputError(f"k={p['k']:g} must be positive (the homogeneous density is r = 1/k)")
    return p


# --- the symbolic derivation --------------------------------------------------------------------------------------

_y, _g = sympy.symbols("y g", real=True)


def _d(f):
    """d/dy of a polynomial in y and g = exp(-y^2/2)."""
    return sympy.diff(f, _y) - _y * _g * sympy.diff(f, _g)


def _gauss_integral(f) -> sympy.Expr:
    """Integral over the line of a polynomial in y and g = exp(-y^2/2) (every term must hold g)."""
    total = sympy.Integer(0)
    for (a, b), coeff in sympy.Poly(sympy.expand(f), _y, _g).terms():
        if b == 0:
            raise ValueError("a term without a Gaussian factor has no finite integral")
        if a % 2:
            continue
        beta = sympy.Rational(b, 2)  # exp(-beta y^2)
        total += coeff * sympy.gamma(sympy.Rational(a + 1, 2)) / beta ** sympy.Rational(a + 1, 2)
    return total


def psi(n: int):
    """The paper's psi_n as a polynomial in y and g."""
    norm = 1 / sympy.sqrt(2 ** n * sympy.factorial(n) * sympy.sqrt(sympy.pi))
    return sympy.expand(norm * (-1) ** n * sympy.hermite(n, _y) * _g)


@functools.lru_cache(maxsize=None)
def derive():
    """The projected system ``M(q) q' = F(q)`` as sympy matrices.

    Returns
    -------
    M : sympy.Matrix, 6 x 6
        Rows: the eps equation projected onto psi0, psi1, psi2, then the rho equation onto psi0, psi1, psi2;
        columns: the rates :data:`RATES`.
    F : sympy.Matrix, 6 x 1
    symbols : dict
        name -> sympy symbol of the state, rates and parameters.
    """
    e = sympy.symbols("e0 e1 e2")
    p = sympy.symbols("p0 p1")
    q = sympy.symbols(" ".join(RATES))
    B, zeta1, zeta2, c, D, k, alpha = sympy.symbols(" ".join(NAMES))
    r = 1 / k
    ps = [psi(n) for n in range(3)]
    eps = sum(e[n] * ps[n] for n in range(3))
    drho_field = p[0] * ps[0] + p[1] * ps[1]
    rho = r + drho_field
    eps_t = sum(q[n] * ps[n] for n in range(3)) + q[5] * _d(eps)
    rho_t = q[3] * ps[0] + q[4] * ps[1] + q[5] * _d(rho)
    S = zeta1 * rho * (1 - zeta2 * rho)
    sigma0 = (B - c ** 2) * eps + S
    sigma = sigma0 + eps_t
    turnover = -(c + alpha) * eps - k * drho_field - k * alpha * eps * drho_field  # (1 - c eps) - k (1 + alpha eps) rho
    res_eps = eps_t - _d(_d(eps_t)) - _d(_d(sigma0))
    res_rho = rho_t - (-_d(rho * _d(sigma)) + D * _d(_d(rho)) + turnover)
    rows = [_gauss_integral(sympy.expand(ps[m] * res_eps)) for m in range(3)]
    rows += [_gauss_integral(sympy.expand(ps[m] * res_rho)) for m in range(3)]
    residual = sympy.Matrix(rows)
    M = residual.jacobian(sympy.Matrix(q))
    F = -residual.subs({qi: 0 for qi in q})
    names = dict(zip(STATE, (*e, *p)))
    names.update(zip(RATES, q))
    names.update(zip(NAMES, (B, zeta1, zeta2, c, D, k, alpha)))
    return M.applyfunc(sympy.expand), sympy.expand(F), names


@functools.lru_cache(maxsize=None)
def _compiled():
    M, F, s = derive()
    args = [s[n] for n in STATE] + [s[n] for n in NAMES]
    return sympy.lambdify(args, M, "numpy"), sympy.lambdify(args, F, "numpy")


def mass_and_force(state, params: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``M(q)`` (6 x 6) and ``F(q)`` (6,) of the projected system at the amplitudes ``state`` (e0, e1, e2, p0, p1)."""
    p = _params(params)
    fm, ff = _compiled()
    args = [float(v) for v in state] + [p[n] for n in NAMES]
    return np.array(fm(*args), dtype=float), np.array(ff(*args), dtype=float).ravel()


def rates(state, params: dict | None = None) -> np.ndarray:
    """The six rates (e0', e1', e2', p0', p1', a') of the full projected system."""
    M, F = mass_and_force(state, params)
    return np.linalg.solve(M, F)


def strain_integral(state) -> float:
    """The integral of the eps ansatz over the line: pi^(1/4) (sqrt(2) e0 + e2)."""
    return math.pi ** 0.25 * (math.sqrt(2.0) * state[0] + state[2])


# --- the same projection by quadrature (the check of the derivation) ------------------------------------------------

def hermite_functions(y, n_max: int) -> np.ndarray:
    """The paper's psi_0 .. psi_n_max at the points y (rows), by the three-term recurrence [1]_."""
    y = np.asarray(y, dtype=float)
    out = np.empty((n_max + 1, y.size))
    out[0] = math.pi ** -0.25 * np.exp(-y ** 2 / 2)
    if n_max >= 1:
        out[1] = math.sqrt(2.0) * y * out[0]
    for n in range(2, n_max + 1):  # usual h_n = sqrt(2/n) y h_{n-1} - sqrt((n-1)/n) h_{n-2}
        out[n] = math.sqrt(2.0 / n) * y * out[n - 1] - math.sqrt((n - 1) / n) * out[n - 2]
    sign = (-1.0) ** np.arange(n_max + 1)
    return out * sign[:, None]


def quadrature_residual(state, rate, params: dict | None = None, *, exact_nonlinearity: bool = False,
                        half_width: float = 16.0, n: int = 512) -> np.ndarray:
    """The six projections of the PDE residual of the ansatz, computed numerically.

    The ansatz and its time derivative are evaluated on a periodic grid of
    ``n`` points on ``[-half_width, half_width)``, the PDE operator is
    applied with spectral derivatives, and the projections onto psi0..psi2
    are sums over the grid (spectrally accurate for these Gaussians).

    Parameters
    ----------
    state : (e0, e1, e2, p0, p1)
    rate : (e0', e1', e2', p0', p1', a')
    params : dict, optional
    exact_nonlinearity : bool
        Use ``zeta1 rho / (1 + zeta2 rho)`` and ``exp(alpha eps)`` instead of their first-order forms.

    Returns
    -------
    ndarray, shape (6,)
        ``M(q) q' - F(q)`` of :func:`mass_and_force` when ``exact_nonlinearity`` is false.
    """
    p = _params(params)
    e0, e1, e2, p0, p1 = (float(v) for v in state)
    de0, de1, de2, dp0, dp1, da = (float(v) for v in rate)
    L = 2.0 * half_width
    y = -half_width + L * np.arange(n) / n
    kk = 2.0 * np.pi * np.fft.fftfreq(n, d=L / n)

    def dx(f):
        return np.real(np.fft.ifft(1j * kk * np.fft.fft(f)))

    ps = hermite_functions(y, 2)
    r = 1.0 / p["k"]
    eps = e0 * ps[0] + e1 * ps[1] + e2 * ps[2]
    drho = p0 * ps[0] + p1 * ps[1]
    rho = r + drho
    eps_t = de0 * ps[0] + de1 * ps[1] + de2 * ps[2] + da * dx(eps)
    rho_t = dp0 * ps[0] + dp1 * ps[1] + da * dx(rho)
    if exact_nonlinearity:
        S = p["zeta1"] * rho / (1.0 + p["zeta2"] * rho)
        unbind = p["k"] * np.exp(p["alpha"] * eps) * rho
    else:
        S = p["zeta1"] * rho * (1.0 - p["zeta2"] * rho)
        unbind = p["k"] * (1.0 + p["alpha"] * eps) * rho
    sigma0 = (p["B"] - p["c"] ** 2) * eps + S
    sigma = sigma0 + eps_t
    res_eps = eps_t - dx(dx(eps_t)) - dx(dx(sigma0))
    res_rho = rho_t - (-dx(rho * dx(sigma)) + p["D"] * dx(dx(rho)) + (1.0 - p["c"] * eps) - unbind)
    w = L / n
    return np.concatenate([ps @ res_eps * w, ps @ res_rho * w])


# --- the paper's reduction -----------------------------------------------------------------------------------------

def _conservation(conservation: str) -> tuple[float, float]:
    if conservation == "derived":
        return DERIVED_CONSERVATION
    if conservation == "printed":
        return PRINTED_CONSERVATION
    raise InputError(f"conservation={conservation!r} must be 'derived' or 'printed'")


def _e2(e0: float, s: float, weights) -> float:
    w0, w2 = weights
    return (s / math.pi ** 0.25 - w0 * e0) / w2


def reduced_rates(state4, params: dict | None = None, *, s: float = 0.0, conservation: str = "derived") -> np.ndarray:
    """Rates (e0', e1', p0', p1', a') of the reduced system: e2 from the conserved strain, the psi2 eps row dropped.

    Parameters
    ----------
    state4 : (e0, e1, p0, p1)
    s : float
        The conserved total strain (0 for a run from the homogeneous state).
    conservation : {"derived", "printed"}
        The relation eliminating e2: the integral of the ansatz, or the one the paper prints.
    """
    weights = _conservation(conservation)
    e0, e1, p0, p1 = (float(v) for v in state4)
    M, F = mass_and_force((e0, e1, _e2(e0, s, weights), p0, p1), params)
    # e2' = -(w0 / w2) e0': the columns of e0' and e2' merge
    T = np.zeros((6, 5))
    T[0, 0], T[2, 0], T[1, 1], T[3, 2], T[4, 3], T[5, 4] = 1.0, -weights[0] / weights[1], 1.0, 1.0, 1.0, 1.0
    rows = [0, 1, 3, 4, 5]
    return np.linalg.solve((M @ T)[rows], F[rows])


def _reduced_jacobian(state4, params, s, conservation, h=1e-6) -> np.ndarray:
    x = np.asarray(state4, dtype=float)
    J = np.empty((4, 4))
    for j in range(4):
        dx = np.zeros(4)
        dx[j] = h * max(1.0, abs(x[j]))
        J[:, j] = (reduced_rates(x + dx, params, s=s, conservation=conservation)[:4]
                   - reduced_rates(x - dx, params, s=s, conservation=conservation)[:4]) / (2 * dx[j])
    return J


@dataclass
class TranslationFixedPoint:
    """A fixed point of the reduced amplitudes (a pulse of constant shape) and its speed.

    Attributes
    ----------
    e0, e1, e2, p0, p1 : float
        Amplitudes (e2 from the conserved strain).
    speed : float
        a' at the fixed point; the pulse moves with x = -a + const, i.e. at -a' in the lab frame.
    eigenvalues : list of complex
        Of the reduced 4-dimensional system (e0, e1, p0, p1) at the fixed point (finite differences).
    stable : bool
        Every eigenvalue has a negative real part.
    residual : float
        Max |rate| of the reduced system there (the solver's accuracy).
    eps_row : float
        The dropped psi2 projection of the eps equation at the fixed point (0 only if the truncation
        were consistent with the imposed conservation).
    rho_min : float
        The smallest density of the ansatz ``r + p0 psi0 + p1 psi1`` (negative: not a physical state).
    eigenvalues_2d : list of complex
        Of the paper's two-dimensional system (g0, g1) in (p0, p1), e0 and e1 slaved by e0' = e1' = 0.
    stable_2d : bool
    """

    e0: float
    e1: float
    e2: float
    p0: float
    p1: float
    speed: float
    eigenvalues: list
    stable: bool
    residual: float
    eps_row: float
    rho_min: float = 0.0
    eigenvalues_2d: list = None
    stable_2d: bool = False

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("e0", "e1", "e2", "p0", "p1", "speed", "stable", "residual", "eps_row",
                                             "rho_min", "stable_2d")}
        out["eigenvalues"] = [[float(z.real), float(z.imag)] for z in self.eigenvalues]
        out["eigenvalues_2d"] = [[float(z.real), float(z.imag)] for z in (self.eigenvalues_2d or [])]
        return out


def slaved_rates(p0: float, p1: float, params: dict | None = None, *, s: float = 0.0, conservation: str = "derived",
                 guess=(0.0, 0.0)) -> tuple[float, float, float, float, float]:
    """The paper's reduced system: (g0, g1) = (p0', p1') with e0, e1 slaved by e0' = e1' = 0.

    With e0' = e1' = 0 the five rows (eps onto psi0, psi1; rho onto psi0, psi1, psi2) are five equations in
    (e0, e1, p0', p1', a'); they are solved by Newton from ``guess`` (e0, e1).

    Returns
    -------
    g0, g1, a', e0, e1 : float
    """
    from scipy.optimize import root  # lazy: only the solvers need scipy.optimize

    weights = _conservation(conservation)

    def rows(e):
        e0, e1 = e
        M, F = mass_and_force((e0, e1, _e2(e0, s, weights), p0, p1), params)
        # rates (0, 0, 0, p0', p1', a') from the rho rows, then the eps rows' residual
        sub = M[3:, 3:]
        dp0, dp1, da = np.linalg.solve(sub, F[3:])
        return (M[:2, 3:] @ np.array([dp0, dp1, da]) - F[:2]), (dp0, dp1, da)

    sol = root(lambda e: rows(e)[0], np.asarray(guess, dtype=float), method="hybr", options={"xtol": 1e-12})
    dp0, dp1, da = rows(sol.x)[1]
    return float(dp0), float(dp1), float(da), float(sol.x[0]), float(sol.x[1])


def _amplitudes_e(p0, p1, v, params, s, weights):
    """e0, e1 (and e2) at a fixed point of speed v: the psi0 and psi1 eps rows are linear in e0, e1."""
    def rows(e0, e1):
        M, F = mass_and_force((e0, e1, _e2(e0, s, weights), p0, p1), params)
        return (M[:, 5] * v - F)[:2]

    base = rows(0.0, 0.0)
    A = np.column_stack([rows(1.0, 0.0) - base, rows(0.0, 1.0) - base])
    e0, e1 = np.linalg.solve(A, -base)
    return float(e0), float(e1), _e2(float(e0), s, weights)


def _fixed_equations(x, params, s, weights):
    """The rho rows (psi0, psi1, psi2) at a fixed point (p0, p1, v), e0 and e1 solved from the eps rows."""
    p0, p1, v = x
    e0, e1, e2 = _amplitudes_e(p0, p1, v, params, s, weights)
    M, F = mass_and_force((e0, e1, e2, p0, p1), params)
    return (M[:, 5] * v - F)[3:]


def _deflated(x, params, s, weights):
    """The fixed-point residual divided away from the trivial family p0 = p1 = 0 (every v) [2]_."""
    return _fixed_equations(x, params, s, weights) * (1.0 + 1.0 / (x[0] ** 2 + x[1] ** 2))


def fixed_points(params: dict | None = None, *, s: float = 0.0, conservation: str = "derived",
                 starts=None) -> list[TranslationFixedPoint]:
    """The non-trivial moving fixed points of the reduced system (Newton from many starts, deflated).

    The origin p0 = p1 = 0 solves the equations for every v (a family), so the residual is deflated by the
    factor ``1 + 1/(p0^2 + p1^2)``; of each mirror pair (e1, p1, v) -> -(e1, p1, v) the one with v > 0 is kept.

    Parameters
    ----------
    params : dict, optional
        Overrides of :data:`PARAMETERS`.
    s : float
        The conserved strain.
    conservation : {"derived", "printed"}
    starts : iterable of (p0, p1, v), optional
        Initial guesses (default: a grid over p0 in [0.2, 3], p1 in [-2, 2], v in [0.3, 5]).

    Returns
    -------
    list of TranslationFixedPoint
        Distinct solutions with |v| > 1e-6 and p0^2 + p1^2 > 1e-8, sorted by p0.
    """
    from scipy.optimize import root  # lazy: only this solver needs scipy.optimize

    weights = _conservation(conservation)
    if starts is None:
        starts = [(a, b, v) for a in (0.2, 0.5, 0.8, 1.5, 3.0) for b in (-2.0, -0.5, 0.2, 0.5, 1.0, 2.0)
                  for v in (0.3, 1.0, 1.6, 3.0, 5.0)]
    found: list[TranslationFixedPoint] = []
    for x0 in starts:
        try:
            sol = root(_deflated, np.asarray(x0, dtype=float), args=(params, s, weights), method="hybr",
                       options={"xtol": 1e-12})
        except np.linalg.LinAlgError:
            continue
        if not np.all(np.isfinite(sol.x)):
            continue
        p0, p1, v = (float(z) for z in sol.x)
        if p0 ** 2 + p1 ** 2 < 1e-8 or abs(v) <= 1e-6:
            continue
        if np.max(np.abs(_fixed_equations(sol.x, params, s, weights))) > 1e-9:
            continue
        e0, e1, e2 = _amplitudes_e(p0, p1, v, params, s, weights)
        if v < 0:  # the mirror image x -> -x
            e1, p1, v = -e1, -p1, -v
        if any(abs(f.p0 - p0) + abs(f.p1 - p1) + abs(f.speed - v) < 1e-6 for f in found):
            continue
        state4 = (e0, e1, p0, p1)
        rate = reduced_rates(state4, params, s=s, conservation=conservation)
        eig = np.linalg.eigvals(_reduced_jacobian(state4, params, s, conservation))
        M, F = mass_and_force((e0, e1, e2, p0, p1), params)
        J2 = np.empty((2, 2))
        for j, h in enumerate((1e-6, 1e-6)):
            dp = np.zeros(2)
            dp[j] = h
            up = slaved_rates(p0 + dp[0], p1 + dp[1], params, s=s, conservation=conservation, guess=(e0, e1))
            dn = slaved_rates(p0 - dp[0], p1 - dp[1], params, s=s, conservation=conservation, guess=(e0, e1))
            J2[:, j] = (np.array(up[:2]) - np.array(dn[:2])) / (2 * h)
        eig2 = np.linalg.eigvals(J2)
        y = np.linspace(-8.0, 8.0, 1601)
        hf = hermite_functions(y, 1)
        rho_min = float(np.min(1.0 / _params(params)["k"] + p0 * hf[0] + p1 * hf[1]))
        found.append(TranslationFixedPoint(e0, e1, e2, p0, p1, v, [complex(z) for z in eig],
                                           bool(np.all(eig.real < 0)), float(np.max(np.abs(rate[:4]))),
                                           float(M[2, 5] * v - F[2]), rho_min, [complex(z) for z in eig2],
                                           bool(np.all(eig2.real < 0))))
    return sorted(found, key=lambda f: f.p0)


def _pulse_branch(points) -> TranslationFixedPoint | None:
    good = [f for f in points if f.stable_2d and f.rho_min > 0 and f.p0 > 0]
    return min(good, key=lambda f: f.speed) if good else None


def pulse_fixed_point(params: dict | None = None, *, s: float = 0.0, conservation: str = "derived",
                      starts=None) -> TranslationFixedPoint | None:
    """The travelling-pulse fixed point: moving, stable in the paper's (g0, g1) system, rho > 0, p0 > 0.

    None when there is none (below zeta1^trans). Of several, the slowest.
    """
    return _pulse_branch(fixed_points(params, s=s, conservation=conservation, starts=starts))


def _follow_down(p, cur, zeta1_start, step, zeta1_min, s, conservation, tol):
    """Continue the pulse fixed point ``cur`` at ``zeta1_start`` down in zeta1; bisect where it ends."""
    def follow(z, f):
        return pulse_fixed_point({**p, "zeta1": z}, s=s, conservation=conservation,
                                 starts=[(f.p0, f.p1, f.speed), (0.5 * f.p0, 0.5 * f.p1, f.speed)])

    hi = float(zeta1_start)
    while True:
        z = hi - step
        if z < zeta1_min:
            return float(zeta1_min), cur
        nxt = follow(z, cur)
        if nxt is None:
            break
        hi, cur = z, nxt
    lo = hi - step
    while hi - lo > tol:
        m = 0.5 * (lo + hi)
        nxt = follow(m, cur)
        if nxt is None:
            lo = m
        else:
            hi, cur = m, nxt
    return float(hi), cur


def translation_threshold(params: dict | None = None, *, zeta1_start: float = 20.0, step: float = 0.5,
                          zeta1_min: float = 0.5, s: float = 0.0, conservation: str = "derived",
                          tol: float = 1e-3, starts=None) -> float | None:
    """zeta1^trans: where the travelling-pulse fixed point (:func:`pulse_fixed_point`) ends, going down in zeta1.

    The fixed point at ``zeta1_start`` (found from the default grid of starts) is continued down in steps of
    ``step`` (each Newton solve starts from the previous solution; ``starts`` are the guesses at
    ``zeta1_start``, default the grid of :func:`fixed_points`); the bracket where it stops existing,
    becoming unstable in (g0, g1) or reaching p0 <= 0 is bisected to ``tol``.

    Returns
    -------
    float or None
        None when there is no pulse fixed point at ``zeta1_start``; ``zeta1_min`` when it persists down to it.
    """
    p = _params(params)
    cur = pulse_fixed_point({**p, "zeta1": zeta1_start}, s=s, conservation=conservation, starts=starts)
    if cur is None:
        return None
    return _follow_down(p, cur, zeta1_start, step, zeta1_min, s, conservation, tol)[0]


#: starts for the small-amplitude pulse just above onset (:func:`translation_onset`)
ONSET_STARTS = tuple((a, b, v) for a in (0.05, 0.2) for b in (-0.1, -0.3) for v in (0.8, 1.6, 2.5))


def translation_onset(params: dict | None = None, *, zeta1_values, starts=None, step: float = 0.25,
                      tol: float = 1e-3, s: float = 0.0,
                      conservation: str = "derived") -> tuple[float | None, TranslationFixedPoint | None]:
    """zeta1^trans found from below: the first of ``zeta1_values`` (increasing) with a pulse fixed point, then
    that point continued down (:func:`translation_threshold`'s continuation and bisection).

    Starting inside the branch matters: continued down from a large zeta1 the branch is lost where the
    slaved (g0, g1) system's Jacobian has a pole (at B = 5 between zeta1 = 27 and 28 an eigenvalue passes
    from -3800 to +370 through infinity, where the rho rows' rate matrix is singular), so a scan from
    zeta1 = 40 finds no stable pulse at all.

    Parameters
    ----------
    zeta1_values : increasing sequence of float
        Where to look (the first value should lie below the onset).
    starts : iterable of (p0, p1, v), optional
        Newton guesses at each value (default :data:`ONSET_STARTS`, small amplitudes; pass the onset point of
        a neighbouring B to follow the onset curve).

    Returns
    -------
    zeta1_trans : float or None
        None when no value holds a pulse fixed point.
    point : TranslationFixedPoint or None
        The pulse fixed point at ``zeta1_trans`` (its speed is the speed at onset).
    """
    p = _params(params)
    guesses = list(ONSET_STARTS if starts is None else starts)
    values = [float(z) for z in zeta1_values]
    if any(b <= a for a, b in zip(values, values[1:])):
        raise InputError("zeta1_values must increase")
    prev = None
    for z in values:
        found = pulse_fixed_point({**p, "zeta1": z}, s=s, conservation=conservation, starts=guesses)
        if found is not None:
            if prev is None:  # already at the first value: the onset lies below the scan
                return None, found
            return _follow_down(p, found, z, min(step, z - prev), prev, s, conservation, tol)
        prev = z
    return None, None


def continue_branch(params: dict | None = None, *, name: str = "zeta1", values, start,
                    s: float = 0.0, conservation: str = "derived") -> list[TranslationFixedPoint | None]:
    """A moving fixed point continued along ``values`` of the parameter ``name``, stable or not.

    Each Newton solve starts from the previous point (the first from ``start`` = (p0, p1, v)); of the
    solutions found the one nearest the previous point is kept. Unlike :func:`pulse_fixed_point` nothing is
    filtered: read ``stable_2d`` and ``rho_min`` of each point. Once a value is not reached the rest are None.

    Returns
    -------
    list of TranslationFixedPoint or None, one per value
    """
    if name not in PARAMETERS:
        raise InputError(f"{name}= is not a parameter of the translation reduction ({', '.join(PARAMETERS)})")
    p = _params(params)
    prev = tuple(float(z) for z in start)
    out: list[TranslationFixedPoint | None] = []
    for value in values:
        found = fixed_points({**p, name: float(value)}, s=s, conservation=conservation,
                             starts=[prev, (0.5 * prev[0], 0.5 * prev[1], prev[2])])
        if not found:
            return out + [None] * (len(values) - len(out))
        best = min(found, key=lambda f: abs(f.p0 - prev[0]) + abs(f.p1 - prev[1]) + abs(f.speed - prev[2]))
        out.append(best)
        prev = (best.p0, best.p1, best.speed)
    return out
