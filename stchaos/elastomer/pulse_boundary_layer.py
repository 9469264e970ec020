"""The travelling pulse as a boundary layer: the inner solution to second order, the outer tails, the fit.

In the comoving frame ``xi = x + v t`` (a right-moving pulse has v < 0) the
simplified model without turnover and with a linear active stress
``zeta1 rho`` integrates once to

    v eps'' = v eps - A eps' - zeta1 rho',        (D / v) rho' = rho (1 + eps),        A = B - c^2.

With ``Delta = D / |v|`` small, the **inner** region is written in the
stretched ``X = xi / Delta``: ``rho_X = sgn(v) rho (1 + eps)`` (no Delta) and
``v eps_XX = Delta^2 v eps - Delta (A eps_X + zeta1 rho_X)``. Expanding
``eps = eps0 + Delta eps1 + Delta^2 eps2`` and ``rho = rho0 + Delta rho1 +
Delta^2 rho2`` gives, for v < 0:

    eps0 = -1 + c2 X,                      rho0 = c3 exp(-c2 X^2 / 2),  c3 = R sqrt(c2) / (Delta sqrt(2 pi))
    v eps1_X = -(A eps0 + zeta1 rho0) + K1,              rho1 = rho0 w1,   w1_X = -eps1
    v eps2_XX = v eps0 - A eps1_X - zeta1 rho1_X,        rho2 = rho0 w2,   w2_X = -(w1 eps1 + eps2)

(``rho = rho0 exp(-int (eps - eps0))`` expanded; c3 from the total myosin
``int rho dxi = R``). The integration constants are fixed as the paper's
printed solutions fix them: ``eps_n(0) = eps_n'(0) = 0`` and ``w_n(0) = 0``
for n >= 1 (so K1 = zeta1 c3 - A). :func:`inner` evaluates the hierarchy's
closed forms, which sympy derives once per process (integration by parts in
the polynomials of X, exp(-c2 X^2 / 2), erf(sqrt(c2 / 2) X), erf(sqrt(c2) X)),
or integrates it numerically (``method="ode"``, DOP853 at rtol 1e-11);
:mod:`stchaos.elastomer.pulse_boundary_layer_printed` evaluates the paper's
printed closed forms for comparison (rho2 only after three corrections).

The **outer** regions hold ``rho = 0`` and ``v eps'' = v eps - A eps'``:
``eps = eps_min exp(lambda1 (xi + xi_min))`` for ``xi < -xi_min`` and
``eps_max exp(lambda2 (xi - xi_max))`` for ``xi > xi_max``, with
``lambda_{1,2} = (-A -/+ sqrt(A^2 + 4 v^2)) / (2 v)``. The six constants
(c2, v, eps_min, xi_min, eps_max, xi_max) solve the five matching
conditions (eps, eps' at -xi_min and xi_max, eps'' at xi_max) and
``int eps dxi = 0``; :func:`fit` solves them by least squares, :func:`solve`
by Newton. :func:`order_homotopy` follows the first-order solution as the
second-order terms are switched on: at the paper's parameters the branch turns
back at a weight of 0.954, before the second order.

References
----------
.. [1] C. M. Bender, S. A. Orszag, *Advanced Mathematical Methods for
   Scientists and Engineers*, Springer (1999), Ch. 9 (boundary layers,
   inner and outer expansions, matching).
.. [2] docs/travelling-pulses.md: the paper's printed solutions and fitted
   constants held against these.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.special import erf

from stchaos.errors import InputError

#: the paper's parameters of the boundary-layer figure (c is not given; c = 0)
PARAMETERS = {"B": 5.0, "c": 0.0, "zeta1": 4.0, "D": 0.5, "R": 10.0}

#: the paper's fitted constants at B = 5, zeta1 = 4, D = 0.5, R = 10
PAPER = {"v": -5.3, "c2": 8.03, "eps_min": -3.61, "xi_min": 0.26, "eps_max": 2.77, "xi_max": 0.13}

#: the fitted constants, in the order of :func:`conditions`
CONSTANTS = ("c2", "v", "eps_min", "xi_min", "eps_max", "xi_max")


def resolved_parameters(params: dict | None) -> dict:
    """:data:`PARAMETERS` with the overrides ``params`` (floats); InputError for an unknown name, D or R <= 0."""
    p = dict(PARAMETERS)
    for key, value in (params or {}).items():
        if key not in PARAMETERS:
            raise InputError(f"{key}= is not a parameter of the boundary layer ({', '.join(PARAMETERS)})")
        p[key] = float(value)
    if not (p["D"] > 0 and p["R"] > 0):
        raise InputError(f"D={p['D']:g} and R={p['R']:g} must be positive")
    return p


def decay_rates(v: float, A: float) -> tuple[float, float]:
    """lambda1 (> 0, left tail) and lambda2 (< 0, right tail) of ``v eps'' = v eps - A eps'`` for v < 0."""
    root = math.sqrt(A * A + 4.0 * v * v)
    return (-A - root) / (2.0 * v), (-A + root) / (2.0 * v)


def _rhs(X, y, c2, c3, v, A, zeta1):
    eps1, eps2, deps2, w1, w2, i0, i1, i2 = y
    eps0 = -1.0 + c2 * X
    rho0 = c3 * math.exp(-0.5 * c2 * X * X)
    deps1 = (-(A * eps0 + zeta1 * rho0) + zeta1 * c3 - A) / v
    drho1 = rho0 * (-c2 * X * w1 - eps1)
    dd_eps2 = eps0 - (A * deps1 + zeta1 * drho1) / v
    return [deps1, deps2, dd_eps2, -eps1, -(w1 * eps1 + eps2), eps0, eps1, eps2]


# The closed forms.  Every order is a polynomial in Y = sqrt(c2) X, g = exp(-Y^2/2), e1 = erf(Y/sqrt(2)) and
# e2 = erf(Y), a ring closed under d/dY (g' = -Y g, e1' = sqrt(2/pi) g, e2' = (2/sqrt(pi)) g^2); integration by
# parts maps each monomial Y^n g^k e1^m e2^j of the hierarchy's integrands back into it. Written here because
# sympy's integrate leaves such integrals unevaluated (Y g e1, e1^2, Y^3 g e1 with sympy 1.14.0: measured).


def _ring_integral(sp, f, gens):
    """An antiderivative in Y of the polynomial ``f`` in ``gens`` = (Y, g, e1, e2), by parts on each monomial."""
    Y, g, e1, e2 = gens
    k1, k2 = sp.sqrt(2 / sp.pi), 2 / sp.sqrt(sp.pi)
    memo: dict = {}

    def d(h):
        return sp.expand(sp.diff(h, Y) - Y * g * sp.diff(h, g) + k1 * g * sp.diff(h, e1) + k2 * g ** 2 * sp.diff(h, e2))

    def mono(n, k, m, j):
        if (n, k, m, j) in memo:
            return memo[n, k, m, j]
        u = e1 ** m * e2 ** j
        if k == 0:  # u dv with dv = Y^n dY
            prim = Y ** (n + 1) / (n + 1)
            out = prim * u - poly(prim * d(u)) if (m or j) else prim
        elif n >= 1:  # dv = Y g^k dY, v = -g^k / k
            out = -g ** k * Y ** (n - 1) * u / k + poly(g ** k * d(Y ** (n - 1) * u) / k)
        elif k == 1 and j == 0:  # g = e1' / k1
            out = e1 ** (m + 1) / ((m + 1) * k1)
        elif k == 2 and m == 0:  # g^2 = e2' / k2
            out = e2 ** (j + 1) / ((j + 1) * k2)
        else:  # not met by the hierarchy to second order
            raise NotImplementedError(f"int Y^{n} g^{k} e1^{m} e2^{j} dY is not in the ring")
        memo[n, k, m, j] = out = sp.expand(out)
        return out

    def poly(h):
        h = sp.expand(h)
        return sp.Integer(0) if h == 0 else sp.expand(sum(c * mono(*e) for e, c in sp.Poly(h, *gens).terms()))

    return poly(f), d


@functools.lru_cache(maxsize=1)
def _closed_forms():
    """The hierarchy's closed forms (sympy, once per process), as a NumPy function of
    (Y, g, e1, e2, c2, c3, A, zeta1, v) returning eps1, eps2, w1, w2, their first and second X-derivatives
    (eps only) and int_0^X eps1, eps2 dX, with the integration constants of :func:`inner`."""
    import sympy as sp  # lazy: the derivation runs once, on the first closed-form inner solution

    gens = Y, g, e1, e2 = sp.symbols("Y g e1 e2")
    c2, c3, A, zeta1 = sp.symbols("c2 c3 A zeta1", positive=True)
    v = sp.Symbol("v", negative=True)
    r = sp.sqrt(c2)
    _, dY = _ring_integral(sp, sp.Integer(0), gens)

    def integral(f):  # int_0^X f dX, X = Y / sqrt(c2)
        F = _ring_integral(sp, f, gens)[0] / r
        return sp.expand(F - F.subs({Y: 0, g: 1, e1: 0, e2: 0}))

    eps0 = -1 + r * Y
    deps1 = (-A * r * Y + zeta1 * c3 * (1 - g)) / v  # K1 = zeta1 c3 - A makes eps1'(0) = 0
    eps1 = integral(deps1)
    w1 = integral(-eps1)
    drho1 = r * dY(c3 * g * w1)
    d2eps2 = sp.expand(eps0 - (A * deps1 + zeta1 * drho1) / v)
    deps2 = integral(d2eps2)
    eps2 = integral(deps2)
    w2 = integral(-(w1 * eps1 + eps2))
    out = (eps1, eps2, w1, w2, deps1, deps2, r * dY(deps1), d2eps2, integral(eps1), integral(eps2))
    return sp.lambdify((Y, g, e1, e2, c2, c3, A, zeta1, v), out, modules="numpy", cse=True)


@dataclass
class Inner:
    """The inner solution on a grid of X (both directions from X = 0).

    Attributes
    ----------
    X : ndarray
    eps0, eps1, eps2, rho0, rho1, rho2 : ndarray
        The orders, in the stretched coordinate.
    deps : ndarray, shape (3, len(X))
        d eps_n / dX; ``d2eps`` the second derivatives.
    integral : ndarray, shape (3, len(X))
        int_0^X eps_n dX.
    delta, c3 : float
    """

    X: np.ndarray
    eps0: np.ndarray
    eps1: np.ndarray
    eps2: np.ndarray
    rho0: np.ndarray
    rho1: np.ndarray
    rho2: np.ndarray
    deps: np.ndarray
    d2eps: np.ndarray
    integral: np.ndarray
    delta: float
    c3: float

    def eps(self, order: int = 2) -> np.ndarray:
        """eps0 + Delta eps1 + Delta^2 eps2 truncated at ``order``."""
        return sum(self.delta ** n * f for n, f in enumerate((self.eps0, self.eps1, self.eps2)[:order + 1]))

    def rho(self, order: int = 2) -> np.ndarray:
        return sum(self.delta ** n * f for n, f in enumerate((self.rho0, self.rho1, self.rho2)[:order + 1]))


def inner(X, c2: float, v: float, params: dict | None = None, *, method: str = "closed") -> Inner:
    """The inner hierarchy to second order at the points ``X`` (any order, both signs), for v < 0.

    Parameters
    ----------
    method : {"closed", "ode"}
        "closed": the closed forms, derived once per process by sympy (integration by parts in the ring of
        polynomials in X, exp(-c2 X^2 / 2), erf(sqrt(c2 / 2) X) and erf(sqrt(c2) X)), evaluated in NumPy:
        about 0.4 ms a call. "ode": the hierarchy integrated numerically from X = 0 (DOP853, rtol 1e-11), the
        independent check (the two agree to 1e-9 relative on |X| <= 2, tested; 1e-11 measured).

    Raises
    ------
    InputError
        v >= 0 (the formulas are for the right-moving pulse; its mirror image has -v), c2 <= 0, or an
        unknown ``method``.
    """
    p = resolved_parameters(params)
    if not (v < 0 and c2 > 0):
        raise InputError(f"the inner solution is for a right-moving pulse: need v < 0 and c2 > 0, got v={v:g}, "
                         f"c2={c2:g}")
    if method not in ("closed", "ode"):
        raise InputError(f"method={method!r} is not a way to the inner solution (closed, ode)")
    A, zeta1 = p["B"] - p["c"] ** 2, p["zeta1"]
    delta = p["D"] / abs(v)
    c3 = p["R"] * math.sqrt(c2) / (delta * math.sqrt(2.0 * math.pi))
    X = np.asarray(X, dtype=float)
    eps0 = -1.0 + c2 * X
    rho0 = c3 * np.exp(-0.5 * c2 * X * X)
    if method == "closed":
        Yc = math.sqrt(c2) * X
        eps1, eps2, w1, w2, deps1, deps2, d2eps1, d2eps2, int1, int2 = (
            np.broadcast_to(np.asarray(f, dtype=float), X.shape) for f in _closed_forms()(
                Yc, np.exp(-0.5 * Yc * Yc), erf(Yc / math.sqrt(2.0)), erf(Yc), c2, c3, A, zeta1, v))
        integral = np.array([-X + 0.5 * c2 * X * X, int1, int2])
    else:
        eps1, eps2, deps2, w1, w2, integral = _integrate(X, c2, c3, v, A, zeta1)
        deps1 = (-(A * eps0 + zeta1 * rho0) + zeta1 * c3 - A) / v
        drho0 = -c2 * X * rho0
        drho1 = rho0 * (-c2 * X * w1 - eps1)
        d2eps1 = -(A * c2 + zeta1 * drho0) / v
        d2eps2 = eps0 - (A * deps1 + zeta1 * drho1) / v
    return Inner(X=X, eps0=eps0, eps1=eps1, eps2=eps2, rho0=rho0, rho1=rho0 * w1, rho2=rho0 * w2,
                 deps=np.array([np.full_like(X, c2), deps1, deps2]), d2eps=np.array([np.zeros_like(X), d2eps1,
                                                                                       d2eps2]),
                 integral=integral, delta=delta, c3=c3)


def _integrate(X, c2, c3, v, A, zeta1):
    """The hierarchy integrated from X = 0 to each point (both directions): eps1, eps2, eps2', w1, w2, int eps_n."""
    from scipy.integrate import solve_ivp  # lazy: only the "ode" inner solution needs the ODE solver

    Y = np.zeros((8, X.size))
    for sign in (1.0, -1.0):
        sel = np.where(sign * X > 0)[0]
        if sel.size == 0:
            continue
        order = sel[np.argsort(sign * X[sel])]
        sol = solve_ivp(_rhs, (0.0, float(X[order[-1]])), np.zeros(8), method="DOP853", t_eval=X[order],
                        args=(c2, c3, v, A, zeta1), rtol=1e-11, atol=1e-13)
        if not sol.success:
            raise InputError(f"the inner solution did not integrate at c2={c2:g}, v={v:g}: {sol.message}")
        Y[:, order] = sol.y
    return (*Y[:5], Y[5:8])


def conditions(constants, params: dict | None = None, order: int = 2, *, weight2: float = 1.0) -> np.ndarray:
    """The six matching conditions (zero when satisfied) at ``constants`` = (c2, v, eps_min, xi_min, eps_max, xi_max).

    1-2: inner eps = outer eps at -xi_min and xi_max; 3-4: the same for eps'; 5: eps'' at xi_max;
    6: ``int eps dxi`` over the line (inner part plus the two exponential tails). ``weight2`` multiplies the
    second-order terms (order 2 only): from 0 (the first-order conditions) to 1, a homotopy between the orders.
    """
    p = resolved_parameters(params)
    c2, v, e_min, x_min, e_max, x_max = (float(z) for z in constants)
    A = p["B"] - p["c"] ** 2
    lam1, lam2 = decay_rates(v, A)
    sol = inner(np.array([-x_min, x_max]) * abs(v) / p["D"], c2, v, params)
    d = sol.delta
    w = np.array([d ** n for n in range(3)])
    w[order + 1:] = 0.0
    w[2] *= weight2
    eps = w @ np.array([sol.eps0, sol.eps1, sol.eps2])
    deps = (w @ sol.deps) / d
    d2eps = (w @ sol.d2eps) / d ** 2
    integral = d * (w @ (sol.integral[:, 1] - sol.integral[:, 0]))
    tails = e_min / lam1 - e_max / lam2
    return np.array([eps[0] - e_min, eps[1] - e_max, deps[0] - lam1 * e_min, deps[1] - lam2 * e_max,
                     d2eps[1] - lam2 ** 2 * e_max, integral + tails])


@dataclass
class BoundaryLayerFit:
    """The least-squares solution of the six conditions.

    Attributes
    ----------
    constants : dict
        c2, v, eps_min, xi_min, eps_max, xi_max.
    residual : ndarray, shape (6,)
        The conditions at the solution (all ~0 when the fit solves them).
    cost : float
        Half the sum of squares of ``residual``.
    success : bool
        scipy's verdict and every condition below 1e-6.
    rho_max : float
        The inner density's maximum (to the fitted order).
    """

    constants: dict
    residual: np.ndarray
    cost: float
    success: bool
    rho_max: float

    def to_dict(self) -> dict:
        return {"constants": dict(self.constants), "residual": [float(x) for x in self.residual],
                "cost": self.cost, "success": self.success, "rho_max": self.rho_max}


def fit(params: dict | None = None, *, start=None, order: int = 2) -> BoundaryLayerFit:
    """Solve the six conditions by least squares (scipy.optimize.least_squares, trust region, bounded).

    Parameters
    ----------
    start : sequence of 6 floats, optional
        Initial (c2, v, eps_min, xi_min, eps_max, xi_max) (default: the paper's constants).
    order : {0, 1, 2}
        The inner solution's order.
    """
    from scipy.optimize import least_squares  # lazy: only the fit needs it

    x0 = np.array([PAPER[k] for k in CONSTANTS] if start is None else start, dtype=float)
    lower = [1e-6, -np.inf, -np.inf, 0.0, -np.inf, 0.0]
    upper = [np.inf, -1e-6, np.inf, np.inf, np.inf, np.inf]
    res = least_squares(conditions, x0, bounds=(lower, upper), args=(params, order), xtol=1e-14, ftol=1e-14,
                        gtol=1e-14, max_nfev=2000)
    consts = dict(zip(CONSTANTS, (float(z) for z in res.x)))
    p = resolved_parameters(params)
    X = np.linspace(-consts["xi_min"], consts["xi_max"], 201) * abs(consts["v"]) / p["D"]
    sol = inner(X, consts["c2"], consts["v"], params)
    return BoundaryLayerFit(consts, res.fun, float(res.cost), bool(res.success and np.max(np.abs(res.fun)) < 1e-6),
                            float(np.max(sol.rho(order))))


def _admissible(x) -> bool:
    c2, v, _, x_min, _, x_max = x
    return bool(np.all(np.isfinite(x)) and c2 > 0 and v < 0 and x_min >= 0 and x_max >= 0)


def solve(params: dict | None = None, *, start, order: int = 1) -> BoundaryLayerFit | None:
    """The six conditions solved as six equations by Powell's hybrid method from ``start`` (a nearby solution).

    Unlike :func:`fit` (least squares, which also stops at minima of the residual that are not solutions) this
    only returns a root: None when the iteration fails, ends with a condition above 1e-9, or leaves the
    admissible region (c2 > 0, v < 0, xi_min, xi_max >= 0).
    """
    from scipy.optimize import root  # lazy: only the solvers need scipy.optimize

    x0 = np.asarray(start, dtype=float)
    try:
        sol = root(conditions, x0, args=(params, order), method="hybr", options={"xtol": 1e-12})
    except InputError:  # the iteration stepped to v >= 0 or c2 <= 0
        return None
    if not _admissible(sol.x):
        return None
    res = conditions(sol.x, params, order)
    if not np.max(np.abs(res)) < 1e-9:
        return None
    consts = dict(zip(CONSTANTS, (float(z) for z in sol.x)))
    p = resolved_parameters(params)
    X = np.linspace(-consts["xi_min"], consts["xi_max"], 201) * abs(consts["v"]) / p["D"]
    rho = inner(X, consts["c2"], consts["v"], params).rho(order)
    return BoundaryLayerFit(consts, res, float(0.5 * res @ res), True, float(np.max(rho)))


def speed_curve(name: str, values, params: dict | None = None, *, start=None, order: int = 1,
                max_halvings: int = 6) -> list[BoundaryLayerFit | None]:
    """The solution continued along ``values`` of the parameter ``name`` (natural-parameter continuation).

    The first value is solved by :func:`fit` from ``start`` (default the paper's constants); each next one
    by :func:`solve` from the previous solution, with the step halved (up to ``max_halvings`` times, the
    intermediate points solved and dropped) where Newton does not converge. Once a value is not reached the
    rest are None: the branch is lost or ends there.

    Why not :func:`fit` at every point: least squares from the previous point, with steps of 2 in zeta1, stops
    at minima of the residual that are not solutions (c2 -> 0, xi_max -> 250, where each inner integration
    runs over a long interval and one fit took over a minute).

    Returns
    -------
    list of BoundaryLayerFit or None, one per value
    """
    values = [float(z) for z in values]
    if name not in PARAMETERS:
        raise InputError(f"{name}= is not a parameter of the boundary layer ({', '.join(PARAMETERS)})")
    base = dict(params or {})
    first = fit({**base, name: values[0]}, start=start, order=order)
    out: list[BoundaryLayerFit | None] = [first if first.success else None]
    if not first.success:
        return out + [None] * (len(values) - 1)
    x, cur = np.array([first.constants[k] for k in CONSTANTS]), values[0]
    for target in values[1:]:
        step, halvings, f = target - cur, 0, None
        while halvings <= max_halvings:
            nxt = cur + step
            f = solve({**base, name: nxt}, start=x, order=order)
            if f is None:
                step, halvings = 0.5 * step, halvings + 1
                continue
            x, cur = np.array([f.constants[k] for k in CONSTANTS]), nxt
            if abs(cur - target) < 1e-12 * max(1.0, abs(target)):
                break
            step = target - cur
        if f is None or abs(cur - target) > 1e-12 * max(1.0, abs(target)):
            return out + [None] * (len(values) - len(out))
        out.append(f)
    return out


@dataclass
class OrderHomotopy:
    """The solutions of the conditions with the second-order terms weighted by s (``conditions(..., weight2=s)``),
    followed from the first-order solution (s = 0) by pseudo-arclength continuation.

    Attributes
    ----------
    s : ndarray
        The weight at each point of the branch.
    constants : ndarray, shape (len(s), 6)
        The constants there, in the order of :data:`CONSTANTS`.
    fold : float or None
        The largest s of the branch where it turns back (None when it reaches s = 1 first).
    fold_constants : dict or None
        The constants at the fold (interpolated).
    second_order : BoundaryLayerFit or None
        The second-order solution (s = 1) when the branch reaches it.
    """

    s: np.ndarray
    constants: np.ndarray
    fold: float | None
    fold_constants: dict | None
    second_order: BoundaryLayerFit | None


def order_homotopy(params: dict | None = None, *, start=None, ds: float = 0.02,
                   max_steps: int = 400) -> OrderHomotopy:
    """Follow the first-order solution (:func:`solve` from ``start``, or :func:`fit` from the paper's constants)
    as the second-order terms are switched on, s from 0 to 1. The branch either reaches s = 1 (a second-order
    solution, polished by :func:`solve`) or turns back at a fold s* < 1, past which (near it) there is none.

    Pseudo-arclength continuation in (constants, s): tangent the null vector of the finite-difference Jacobian,
    corrector Powell's hybrid method on the conditions and the arclength equation; steps halved on failure [3]_.
    The fold is found again in steps of 1e-3 and placed by a parabola in arclength through three points. It
    stops at s = 1, a fold followed by 0.05 of decrease in s, ``max_steps``, or an inadmissible point.

    References
    ----------
    .. [3] H. B. Keller, "Numerical solution of bifurcation and nonlinear eigenvalue problems", in
       *Applications of Bifurcation Theory*, Academic Press (1977), 359-384.
    """
    from scipy.optimize import root  # lazy: only the solvers need scipy.optimize

    first = fit(params, order=1) if start is None else solve(params, start=start, order=1)
    if first is None or not first.success:
        raise InputError("no first-order solution to start the homotopy from: give start= near one")
    z = np.array([first.constants[k] for k in CONSTANTS] + [0.0])

    def F(y):
        return conditions(y[:6], params, 2, weight2=y[6])

    def tangent(y, prev):
        f0, J = F(y), np.empty((6, 7))
        for i in range(7):
            h = 1e-7 * max(1.0, abs(y[i]))
            J[:, i] = (F(y + h * np.eye(7)[i]) - f0) / h
        t = np.linalg.svd(J)[2][-1]
        return t * (np.sign(t[6]) if prev is None else np.sign(t @ prev))

    path, t, fold, fold_c, done, cap = [z], tangent(z, None), None, None, None, 0.05
    for _ in range(max_steps):
        try:
            sol = root(lambda y: np.append(F(y), (y - z) @ t - ds), z + ds * t, method="hybr",
                       options={"xtol": 1e-12})
            ok = sol.success and _admissible(sol.x[:6]) and np.max(np.abs(F(sol.x))) < 1e-9
            t_new = tangent(sol.x, t) if ok else None  # its differences may step across v = 0 or c2 = 0 too
        except InputError:  # stepped to v >= 0 or c2 <= 0
            ok = False
        if not ok:
            ds *= 0.5
            if ds < 1e-6:
                break
            continue
        z_new = sol.x
        if z_new[6] >= 1.0 > z[6]:  # crossed s = 1: polish there
            frac = (1.0 - z[6]) / (z_new[6] - z[6])
            done = solve(params, start=(z + frac * (z_new - z))[:6], order=2)
            path.append(z_new)
            break
        if fold is None and t_new[6] < 0 <= t[6] and cap > 1e-3:  # s turned back: again in steps of 1e-3
            ds = cap = 1e-3
            continue
        if fold is None and t_new[6] < 0 <= t[6]:  # the fold, by a parabola through 3 points
            a, b, c = path[-2] if len(path) > 1 else z, z, z_new
            arc = np.cumsum([0.0, np.linalg.norm(b - a), np.linalg.norm(c - b)])
            k = np.polyfit(arc, [a[6], b[6], c[6]], 2)
            m = float(np.clip(-k[1] / (2 * k[0]), 0.0, arc[2]))
            fold = float(np.polyval(k, m))
            fold_c = dict(zip(CONSTANTS, (float(np.interp(m, arc, [a[i], b[i], c[i]])) for i in range(6))))
            cap = 0.05
        path.append(z_new)
        z, t, ds = z_new, t_new, min(1.3 * ds, cap)
        if fold is not None and z[6] < fold - 0.05:
            break
    P = np.array(path)
    return OrderHomotopy(P[:, 6], P[:, :6], fold, fold_c, done)


def profile(constants: dict, params: dict | None = None, xi=None, order: int = 2) -> dict:
    """The matched strain and density on ``xi`` (default: 801 points on [-3, 3]): inner between -xi_min and
    xi_max, exponential tails outside (rho = 0 there). Returns ``xi``, ``eps``, ``rho``."""
    p = resolved_parameters(params)
    xi = np.linspace(-3.0, 3.0, 801) if xi is None else np.asarray(xi, dtype=float)
    v = constants["v"]
    lam1, lam2 = decay_rates(v, p["B"] - p["c"] ** 2)
    mid = (xi >= -constants["xi_min"]) & (xi <= constants["xi_max"])
    eps = np.where(xi < -constants["xi_min"], constants["eps_min"] * np.exp(lam1 * (xi + constants["xi_min"])),
                   constants["eps_max"] * np.exp(lam2 * (xi - constants["xi_max"])))
    rho = np.zeros_like(xi)
    if np.any(mid):
        sol = inner(xi[mid] * abs(v) / p["D"], constants["c2"], v, params)
        eps[mid] = sol.eps(order)
        rho[mid] = sol.rho(order)
    return {"xi": xi, "eps": eps, "rho": rho}
