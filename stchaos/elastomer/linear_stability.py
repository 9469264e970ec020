"""Linear stability of the homogeneous state of the active elastomer: M(q), phase classes.

Linearising the elastomer (docs/model.md) about ``eps = 0, rho = rho0 = 1/k``,
a Fourier mode of wavenumber q obeys ``d/dt [eps, rho] = M(q) [eps, rho]``::

    M(q) = [[ -h A,                            -h Z                               ],
            [ a_rho rho0 h A - t (alpha + c),  a_rho rho0 h Z - t k - D q^2       ]]

    A = B' = B - c^2 - c chi1 zeta1 rho0 / (1 + zeta2 rho0)      (effective modulus)
    Z      = zeta1 chi0 / (1 + zeta2 rho0)^2                    (active stress per myosin)
    h      = q^2 / (1 + q^2)

with ``a_rho = 1`` (advection) and ``t = 1`` (turnover) when those effects are on.
The eigenvalues ``lambda_+ >= lambda_-`` (by real part; for a complex pair
``lambda_+`` has ``Im > 0``) come in closed form from the trace, the
determinant and the discriminant ``(M11 - M22)^2 + 4 M12 M21``, vectorised
over any array of wavenumbers or parameters.

How each effect a scene switches off enters (the same removals as the
finite-difference kernels of :mod:`stchaos.models.systems.elastomer`):

* ``viscosity`` off: no Helmholtz solve, ``h = q^2``.
* ``saturation`` off: no ``1/(1 + zeta2 rho0)`` factors,
  ``A = B - c^2 - c chi1 zeta1 rho0`` and ``Z = zeta1 chi0``.
* ``mesh_feedback`` off: ``chi = chi0``, so ``chi1 = 0`` in A (``A = B - c^2``).
* ``advection`` off: no ``rho0 h A`` and ``rho0 h Z`` in the second row.
* ``diffusion`` off: ``D = 0``.
* ``turnover`` off: no ``-(alpha + c)`` and no ``-k`` in the second row; the
  state about which one linearises keeps ``rho0 = 1/k`` (the conserved mean,
  as :func:`~stchaos.models.systems.elastomer.homogeneous_state`).
* ``strain_unbinding`` off: ``alpha = 0`` (the unbinding rate is ``k``).

The discrete relation (the scene's grid) is the same matrix at the allowed
wavenumbers ``q_m = 2 pi m / L``, ``m = 0 .. n // 2`` (no-flux: ``q_m = pi m / L``,
``m = 0 .. n - 1``), with every ``q^2``
(in h and in ``D q^2``) replaced by the symbol of the discrete ``-Div Grad``
(:func:`~stchaos.models.systems.elastomer.laplacian_symbol`): the tangent operator
of the discretised model at the homogeneous state has exactly these
eigenvalues (periodic: twice each, once for m = 0 and the Nyquist mode;
no-flux: once each).

Phase classes (the source paper's classification of the homogeneous state)
--------------------------------------------------------------------------
At one wavenumber q > 0:

1. (i) monotonically stable: ``Re lambda_+ <= 0`` and both eigenvalues real;
2. (ii) segregation and growth: ``Re lambda_+ > 0``, ``Im lambda_+ = 0``;
3. (iii) growing oscillations: ``Re lambda_+ > 0``, ``Im lambda_+ != 0``;
4. (iv) damped oscillations: ``Re lambda_+ <= 0``, ``Im lambda_+ != 0``;
5. (v) mechanically unstable: ``B' = A < 0``. This overrides (i)-(iv) at every
   q: a negative effective modulus makes the mesh unstable by itself.

"Im != 0" means a negative discriminant (computed as
``(M11 - M22)^2 + 4 M12 M21``, so a triangular M is never called complex by
round-off). The class of a set of modes (a scene's grid, or the continuum on
a grid of q > 0; the mode q = 0, with the conserved mean strain, is left out):

* (v) if ``A < 0``;
* otherwise, if some mode grows (``max Re lambda_+ > 0``): the class, (ii) or
  (iii), of the most unstable mode, the one with the largest ``Re lambda_+``;
* otherwise (every mode decays): (iv) if any mode has a complex pair, else (i).

The last rule departs from "the class of the least stable mode" on purpose:
when every mode decays, the least stable one is the longest wave, whose rate
tends to 0 with q because the mean strain is conserved, and (with turnover)
it is always real; (iv) would then never be reported.

Exceptional points
------------------
Where the discriminant vanishes and M is not a multiple of the identity, M is
a Jordan block: its two eigenvalues and its two eigenvectors coalesce. :func:`eigen2` returns the angle between the
two eigenvectors (``[0, pi/2]``, complex vectors compared by
``|u^H v| / (|u| |v|)``, computed as ``atan2(|u x v|, |u^H v|)`` so that it
is accurate near zero); it vanishes like ``|disc|^(1/2)`` at an exceptional
point, where a pair of real eigenvalues turns into a complex pair.

References
----------
.. [1] docs/model.md, "Exact properties to test against": the linear
   operator M(q) and its discrete counterpart.
.. [2] The source paper (renewable active matter: an elastic actin mesh on
   which myosin binds, contracts and unbinds under strain), its linear
   stability analysis of the homogeneous state: the dispersion relation, the
   five phase classes and the exceptional points where the eigenvectors of
   M(q) coalesce.
.. [3] T. Kato, *Perturbation Theory for Linear Operators*, Springer (1966),
   Ch. II: exceptional points, where eigenvalues and eigenvectors coalesce.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from stchaos.errors import InputError, did_you_mean

#: class number -> (roman numeral, name)
PHASE_CLASSES = {
    1: ("i", "monotonically stable"),
    2: ("ii", "segregation and growth"),
    3: ("iii", "growing oscillations"),
    4: ("iv", "damped oscillations"),
    5: ("v", "mechanically unstable"),
}

#: parameters that enter M(q) (chi2, chi3 only act beyond linear order; n, length, order only on a grid)
LINEAR_PARAMS = ("B", "zeta1", "zeta2", "c", "chi0", "chi1", "D", "k", "alpha")

def phase_class_info(number: int) -> dict:
    """``{"number", "roman", "name"}`` of a phase class."""
    roman, name = PHASE_CLASSES[int(number)]
    return {"number": int(number), "roman": roman, "name": name}


# ---------------------------------------------------------------------------
# the 2x2 problem, vectorised
@dataclass
class Coefficients:
    """The effect-resolved coefficients of M(q); each may be an array (they broadcast).

    Attributes
    ----------
    rho0 : the homogeneous myosin density, 1/k.
    A : B', the effective modulus (``h A`` is the elastic relaxation rate).
    Z : active stress per unit myosin density at the homogeneous state.
    feedback : ``alpha + c`` with turnover (alpha = 0 without strain unbinding), else 0.
    k : the unbinding rate in the second row (0 without turnover).
    D : diffusion constant (0 without diffusion).
    advection, viscosity : the two switches that change the form of M.
    """

    rho0: np.ndarray
    A: np.ndarray
    Z: np.ndarray
    feedback: np.ndarray
    k: np.ndarray
    D: np.ndarray
    advection: bool = True
    viscosity: bool = True


def _flag(values, name) -> bool:
    return bool(values.get(name, True))


def coefficients(values: dict) -> Coefficients:
    """The coefficients of M(q) for a parameter dict (values may be NumPy arrays).

    Parameters
    ----------
    values : dict
        The elastomer's parameters (``Scene.system.values``); missing effects
        count as switched on.

    Returns
    -------
    Coefficients
    """
    f = {name: np.asarray(values[name], dtype=float) for name in LINEAR_PARAMS}
    rho0 = 1.0 / f["k"]
    sat = 1.0 + f["zeta2"] * rho0 if _flag(values, "saturation") else np.ones_like(rho0)
    chi1 = f["chi1"] if _flag(values, "mesh_feedback") else np.zeros_like(f["chi1"])
    A = f["B"] - f["c"] ** 2 - f["c"] * chi1 * f["zeta1"] * rho0 / sat
    Z = f["zeta1"] * f["chi0"] / sat**2
    turnover = _flag(values, "turnover")
    alpha = f["alpha"] if _flag(values, "strain_unbinding") else np.zeros_like(f["alpha"])
    feedback = alpha + f["c"] if turnover else np.zeros_like(alpha)
    k = f["k"] if turnover else np.zeros_like(f["k"])
    D = f["D"] if _flag(values, "diffusion") else np.zeros_like(f["D"])
    return Coefficients(rho0=rho0, A=A, Z=Z, feedback=feedback, k=k, D=D,
                        advection=_flag(values, "advection"), viscosity=_flag(values, "viscosity"))


def matrix_entries(coef: Coefficients, q2):
    """``M11, M12, M21, M22`` of M with ``q2`` standing for q^2 (broadcast with the coefficients)."""
    q2 = np.asarray(q2, dtype=float)
    h = q2 / (1.0 + q2) if coef.viscosity else q2
    m11 = -h * coef.A
    m12 = -h * coef.Z
    adv = coef.rho0 * h if coef.advection else 0.0 * h
    m21 = adv * coef.A - coef.feedback
    m22 = adv * coef.Z - coef.k - coef.D * q2
    return np.broadcast_arrays(m11, m12, m21, m22)


def eigen2(m11, m12, m21, m22):
    """Eigenvalues, discriminant and eigenvector angle of stacked real 2x2 matrices.

    Parameters
    ----------
    m11, m12, m21, m22 : array_like
        The entries, broadcast to a common shape.

    Returns
    -------
    lam_plus, lam_minus : complex ndarray
        ``lambda_+`` has the larger real part; for a complex pair, ``Im > 0``.
    disc : ndarray
        ``(m11 - m22)^2 + 4 m12 m21`` (negative: a complex pair).
    angle : ndarray
        Angle in radians, in [0, pi/2], between the two eigenvectors; 0 at an
        exceptional point, NaN where M is a multiple of the identity.

    Notes
    -----
    A real pair is computed without cancellation: the eigenvalue of larger
    modulus as ``(tr + sign(tr) sqrt(disc)) / 2``, the other as ``det`` over it.
    """
    m11, m12, m21, m22 = (np.asarray(x, dtype=float) for x in np.broadcast_arrays(m11, m12, m21, m22))
    tr = m11 + m22
    det = m11 * m22 - m12 * m21
    disc = (m11 - m22) ** 2 + 4.0 * m12 * m21
    real = disc >= 0
    root = np.sqrt(np.abs(disc))
    # real pair
    big = 0.5 * (tr + np.where(tr >= 0, 1.0, -1.0) * root)
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.where(big != 0, det / np.where(big != 0, big, 1.0), 0.0)
    r_plus = np.maximum(big, small)
    r_minus = np.minimum(big, small)
    lam_plus = np.where(real, r_plus + 0j, 0.5 * tr + 0.5j * root)
    lam_minus = np.where(real, r_minus + 0j, 0.5 * tr - 0.5j * root)
    return lam_plus, lam_minus, disc, _angle(m11, m12, m21, m22, lam_plus, lam_minus)


def _eigenvector(m11, m12, m21, m22, lam):
    """An eigenvector of each matrix for ``lam``: the larger of (m12, lam - m11) and (lam - m22, m21)."""
    u1, u2 = m12 + 0j, lam - m11
    w1, w2 = lam - m22, m21 + 0j
    use_u = np.abs(u1) ** 2 + np.abs(u2) ** 2 >= np.abs(w1) ** 2 + np.abs(w2) ** 2
    return np.where(use_u, u1, w1), np.where(use_u, u2, w2)


def _angle(m11, m12, m21, m22, lam_plus, lam_minus):
    p1, p2 = _eigenvector(m11, m12, m21, m22, lam_plus)
    n1, n2 = _eigenvector(m11, m12, m21, m22, lam_minus)
    inner = np.abs(np.conj(p1) * n1 + np.conj(p2) * n2)
    cross = np.abs(p1 * n2 - p2 * n1)
    with np.errstate(invalid="ignore"):
        angle = np.arctan2(cross, inner)
    return np.where((inner == 0) & (cross == 0), np.nan, angle)


def classify(A, lam_plus, disc):
    """Phase class (1..5) of each mode, see the module docstring (arrays broadcast)."""
    growing = lam_plus.real > 0
    complex_pair = disc < 0
    cls = np.where(growing, np.where(complex_pair, 3, 2), np.where(complex_pair, 4, 1))
    return np.where(np.asarray(A) < 0, 5, cls).astype(int)


def classify_modes(A: float, lam_plus, disc) -> int:
    """Phase class of a set of modes q > 0 (the scene's grid or the continuum), see the module docstring."""
    if A < 0:
        return 5
    if lam_plus.size == 0:
        raise InputError("no mode with q > 0 to classify")
    j = int(np.argmax(lam_plus.real))
    if lam_plus.real[j] > 0:
        return 3 if disc[j] < 0 else 2
    return 4 if np.any(disc < 0) else 1


# ---------------------------------------------------------------------------
# dispersion relations
@dataclass
class Dispersion:
    """Eigenvalues of M on a set of wavenumbers, their class and the most unstable mode.

    Attributes
    ----------
    kind : "continuum" or "discrete".
    q : wavenumbers (discrete: ``2 pi m / L``).
    q2 : what stands for q^2 (continuum: q^2; discrete: the symbol of ``-Div Grad``).
    lambda_plus, lambda_minus : complex eigenvalues, ``Re lambda_+ >= Re lambda_-``.
    discriminant : negative where the eigenvalues are a complex pair.
    eigenvector_angle : radians, 0 at an exceptional point.
    mode_class : phase class of each mode (see :func:`classify`).
    phase_class : class of the modes with q > 0 (see :func:`classify_modes`).
    most_unstable_q, max_growth_rate : the mode q > 0 with the largest ``Re lambda_+``, and that value.
    m, multiplicity : discrete only: mode numbers and how often each appears
        among the real Fourier modes of the grid (1 for m = 0 and the Nyquist mode, else 2).
    """

    kind: str
    q: np.ndarray
    q2: np.ndarray
    lambda_plus: np.ndarray
    lambda_minus: np.ndarray
    discriminant: np.ndarray
    eigenvector_angle: np.ndarray
    mode_class: np.ndarray
    phase_class: int
    most_unstable_q: float
    max_growth_rate: float
    m: np.ndarray | None = None
    multiplicity: np.ndarray | None = None

    def eigenvalues(self) -> np.ndarray:
        """Every eigenvalue with its multiplicity (discrete: the spectrum of the tangent operator)."""
        mult = np.ones(self.q.size, dtype=int) if self.multiplicity is None else self.multiplicity
        return np.concatenate([np.repeat(self.lambda_plus, mult), np.repeat(self.lambda_minus, mult)])

    def to_dict(self) -> dict:
        d = {
            "q": _list(self.q), "q2": _list(self.q2),
            "lambda_plus": _complex(self.lambda_plus), "lambda_minus": _complex(self.lambda_minus),
            "discriminant": _list(self.discriminant), "eigenvector_angle": _list(self.eigenvector_angle),
            "mode_class": [int(c) for c in self.mode_class],
            "phase_class": phase_class_info(self.phase_class),
            "most_unstable_q": float(self.most_unstable_q), "max_growth_rate": float(self.max_growth_rate),
        }
        if self.m is not None:
            d["m"] = [int(x) for x in self.m]
            d["multiplicity"] = [int(x) for x in self.multiplicity]
        return d


def _list(x) -> list:
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(x, dtype=float).ravel()]


def _complex(z) -> dict:
    return {"re": _list(np.real(z)), "im": _list(np.imag(z))}


def _dispersion(values, kind, q, q2, **extra) -> Dispersion:
    coef = coefficients(values)
    lp, lm, disc, angle = eigen2(*matrix_entries(coef, q2))
    A = float(coef.A)
    pos = q > 0
    j = np.flatnonzero(pos)[int(np.argmax(lp.real[pos]))]
    return Dispersion(
        kind=kind, q=q, q2=q2, lambda_plus=lp, lambda_minus=lm, discriminant=disc, eigenvector_angle=angle,
        mode_class=classify(A, lp, disc), phase_class=classify_modes(A, lp[pos], disc[pos]),
        most_unstable_q=float(q[j]), max_growth_rate=float(lp.real[j]), **extra,
    )


def continuum_dispersion(values: dict, q) -> Dispersion:
    """M(q) of the continuum at the wavenumbers ``q`` (at least one q > 0).

    Parameters
    ----------
    values : dict
        Elastomer parameters and effects (``Scene.system.values``).
    q : array_like
        Wavenumbers, q >= 0.

    Returns
    -------
    Dispersion
    """
    q = np.atleast_1d(np.asarray(q, dtype=float))
    if q.ndim != 1 or not np.all(np.isfinite(q)) or np.any(q < 0) or not np.any(q > 0):
        raise InputError("wavenumbers must be finite, non-negative, and include some q > 0")
    return _dispersion(values, "continuum", q, q**2)


def discrete_dispersion(values: dict) -> Dispersion:
    """M(q) on the scene's grid, q^2 -> the discrete symbol: periodic modes ``q_m = 2 pi m / L``
    (``m = 0 .. n // 2``), or for ``bc = "no-flux"`` the cosine modes ``q_m = pi m / L`` (``m = 0 .. n - 1``,
    the even modes of the mirror-doubled grid, once each).

    Parameters
    ----------
    values : dict
        Elastomer parameters including ``n``, ``length`` and ``order``.

    Returns
    -------
    Dispersion
        With ``m`` and ``multiplicity``; :meth:`Dispersion.eigenvalues` is the
        spectrum of the tangent operator at the homogeneous state.
    """
    from stchaos.models.systems.elastomer import laplacian_symbol

    n, length = int(values["n"]), float(values["length"])
    if values.get("bc", "periodic") == "no-flux":
        m = np.arange(n)
        q = np.pi * m / length
        q2 = laplacian_symbol(2 * n, length / n, int(values["order"]))[:n]
        mult = np.ones(n, dtype=int)
    else:
        m = np.arange(n // 2 + 1)
        q = 2.0 * np.pi * m / length
        q2 = laplacian_symbol(n, length / n, int(values["order"]))
        mult = np.where((m == 0) | ((n % 2 == 0) & (m == n // 2)), 1, 2)
    return _dispersion(values, "discrete", q, q2, m=m, multiplicity=mult)


def discriminant_at(values: dict, q):
    """The discriminant of M(q) of the continuum (negative: complex pair)."""
    return eigen2(*matrix_entries(coefficients(values), np.asarray(q, dtype=float) ** 2))[2]


def exceptional_points(values: dict, q, disc=None) -> list[float]:
    """Wavenumbers q > 0 of the continuum's exceptional points within the range of the grid ``q``.

    An exceptional point is a zero of the discriminant where M is not a
    multiple of the identity (its eigenvectors coalesce). Each sign change of
    the discriminant between neighbours of the grid is refined by Brent's
    method; a zero the discriminant only touches (a local minimum of
    ``|disc|`` without a sign change, as for a triangular M where its two
    diagonal entries cross) is refined by a bounded minimisation and counted
    when it reaches 0 to within 1e-10 of the square of the largest entry.
    """
    from scipy.optimize import brentq, minimize_scalar

    q = np.asarray(q, dtype=float)
    coef = coefficients(values)
    disc = discriminant_at(values, q) if disc is None else disc

    def f(x):
        return float(discriminant_at(values, x))

    def scale(x):
        return float(np.abs(np.array(matrix_entries(coef, x * x), dtype=float)).max()) ** 2

    s = np.sign(disc)
    out = [float(q[i]) for i in np.flatnonzero(disc == 0) if q[i] > 0]
    for i in np.flatnonzero(s[:-1] * s[1:] < 0):
        if q[i] > 0:
            out.append(float(brentq(f, q[i], q[i + 1], xtol=1e-14, rtol=1e-14)))
    a = np.abs(disc)
    for i in range(1, q.size - 1):
        if q[i - 1] > 0 and a[i] <= a[i - 1] and a[i] <= a[i + 1] and a[i] > 0 and s[i - 1] == s[i] == s[i + 1]:
            res = minimize_scalar(lambda x: abs(f(x)), bounds=(q[i - 1], q[i + 1]), method="bounded",
                                  options={"xatol": 1e-12})
            if abs(f(res.x)) <= 1e-10 * scale(res.x):
                out.append(float(res.x))
    return sorted(out)


@dataclass
class DispersionReport:
    """The linear stability of a scene's homogeneous state: continuum and discrete relations.

    ``phase_class``, ``most_unstable_q`` and ``max_growth_rate`` are those of
    the scene's own grid (``discrete``): the modes the simulation has. The
    continuum's are in ``continuum``; ``most_unstable_at_q_max`` says whether
    the continuum's most unstable mode lies at the end of its q range (it
    may then lie beyond, e.g. without diffusion).
    """

    scene: str
    parameters: dict
    B_prime: float
    continuum: Dispersion
    discrete: Dispersion
    exceptional_points: list[float]
    q_max: float
    most_unstable_at_q_max: bool = False
    phase_class: int = field(init=False)

    def __post_init__(self):
        self.phase_class = self.discrete.phase_class

    def to_dict(self) -> dict:
        c = self.continuum
        return {
            "scene": self.scene,
            "parameters": dict(self.parameters),
            "B_prime": self.B_prime,
            "phase_class": phase_class_info(self.phase_class),
            "phase_class_basis": "the scene's grid: modes q_m = 2 pi m / L, m >= 1, q^2 -> discrete symbol",
            "most_unstable_q": self.discrete.most_unstable_q,
            "max_growth_rate": self.discrete.max_growth_rate,
            "q": _list(c.q),
            "lambda_plus": _complex(c.lambda_plus),
            "lambda_minus": _complex(c.lambda_minus),
            "eigenvector_angle": _list(c.eigenvector_angle),
            "exceptional_points": list(self.exceptional_points),
            "continuum": {
                "phase_class": phase_class_info(c.phase_class),
                "most_unstable_q": c.most_unstable_q,
                "max_growth_rate": c.max_growth_rate,
                "most_unstable_at_q_max": self.most_unstable_at_q_max,
                "q_max": self.q_max,
                "discriminant": _list(c.discriminant),
                "mode_class": [int(x) for x in c.mode_class],
            },
            "discrete": self.discrete.to_dict(),
            "units": "rates per unit time (binding rate); q per unit length (sqrt(viscosity/friction))",
        }


def default_q_max(values: dict) -> float:
    """The smaller of 10 and the grid's Nyquist wavenumber ``pi / dx``."""
    return min(10.0, math.pi * float(values["n"]) / float(values["length"]))


def dispersion_report(values: dict, scene: str = "", q_max: float | None = None,
                      points: int = 2001) -> DispersionReport:
    """Continuum and discrete dispersion relations, phase class and exceptional points.

    Parameters
    ----------
    values : dict
        Elastomer parameters and effects (``Scene.system.values``).
    scene : str
        Name reported with the result.
    q_max : float, optional
        End of the continuum's q grid (default :func:`default_q_max`).
    points : int
        Points of the continuum's q grid ``linspace(0, q_max, points)``.

    Returns
    -------
    DispersionReport
    """
    q_max = default_q_max(values) if q_max is None else float(q_max)
    if not (math.isfinite(q_max) and q_max > 0):
        raise InputError(f"q_max={q_max:g}: must be a positive number")
    if points < 3:
        raise InputError(f"the q grid needs at least 3 points, got {points}")
    q = np.linspace(0.0, q_max, int(points))
    cont = continuum_dispersion(values, q)
    disc = discrete_dispersion(values)
    return DispersionReport(
        scene=scene, parameters=dict(values), B_prime=float(coefficients(values).A), continuum=cont, discrete=disc,
        exceptional_points=exceptional_points(values, q, cont.discriminant), q_max=q_max,
        most_unstable_at_q_max=bool(cont.most_unstable_q >= q[-1] and cont.max_growth_rate > 0),
    )


# ---------------------------------------------------------------------------
# stability diagram
#: default threshold (radians) on the eigenvector angle below which a point counts as near an exceptional point
ANGLE_THRESHOLD = 0.1


@dataclass
class StabilityDiagram:
    """The phase class of M(q) at one q over a grid of two parameters.

    Arrays have shape ``(len(y_values), len(x_values))`` (rows follow the
    second parameter, as an image).
    """

    scene: str
    parameters: dict
    q: float
    x_name: str
    x_values: np.ndarray
    y_name: str
    y_values: np.ndarray
    phase_class: np.ndarray
    eigenvector_angle: np.ndarray
    discriminant: np.ndarray
    growth_rate: np.ndarray
    angle_threshold: float
    wall_s: float = 0.0

    @property
    def near_exceptional(self) -> np.ndarray:
        """Where the eigenvector angle is below ``angle_threshold`` (and M is not triangular)."""
        return np.nan_to_num(self.eigenvector_angle, nan=np.inf) < self.angle_threshold

    def counts(self) -> dict:
        return {PHASE_CLASSES[c][0]: int(np.sum(self.phase_class == c)) for c in PHASE_CLASSES}

    def to_dict(self) -> dict:
        return {
            "scene": self.scene,
            "parameters": dict(self.parameters),
            "q": self.q,
            "x": {"name": self.x_name, "values": _list(self.x_values)},
            "y": {"name": self.y_name, "values": _list(self.y_values)},
            "phase_class": [[int(c) for c in row] for row in self.phase_class],
            "phase_classes": {str(c): phase_class_info(c) for c in PHASE_CLASSES},
            "counts": self.counts(),
            "eigenvector_angle": [_list(row) for row in self.eigenvector_angle],
            "near_exceptional": [[bool(b) for b in row] for row in self.near_exceptional],
            "angle_threshold": self.angle_threshold,
            "growth_rate": [_list(row) for row in self.growth_rate],
            "layout": "arrays are [y index][x index]",
            "wall_s": self.wall_s,
        }


def check_varied(name: str, values_range: np.ndarray) -> None:
    """A varied parameter must enter M(q) and stay in its admissible range."""
    from stchaos.models.systems.elastomer import SPEC

    known = {p.name: p for p in SPEC.params}
    if name not in known:
        raise InputError(f"unknown parameter '{name}' for elastomer; parameters of M(q): "
                         f"{', '.join(LINEAR_PARAMS)}")
    if name not in LINEAR_PARAMS:
        raise InputError(f"parameter '{name}' does not enter M(q) of the continuum; vary one of "
                         f"{', '.join(LINEAR_PARAMS)}")
    for v in (float(np.min(values_range)), float(np.max(values_range))):
        try:
            known[name].parse(v)
        except InputError as err:
            raise InputError(f"the range of {name}: {err}") from None


def stability_diagram(values: dict, x_name: str, x_values, y_name: str, y_values, q: float, scene: str = "",
                      angle_threshold: float = ANGLE_THRESHOLD) -> StabilityDiagram:
    """Phase class of the continuum's M(q) at one q over a grid of two parameters.

    Parameters
    ----------
    values : dict
        Base parameters and effects (``Scene.system.values``).
    x_name, y_name : str
        The two varied parameters (distinct, from :data:`LINEAR_PARAMS`).
    x_values, y_values : array_like
        Their values.
    q : float
        The wavenumber, q > 0.
    scene : str
        Name reported with the result.
    angle_threshold : float
        Eigenvector angle (radians) below which a point is marked as near an
        exceptional point (default :data:`ANGLE_THRESHOLD`, about 5.7 degrees).

    Returns
    -------
    StabilityDiagram
    """
    import time

    t0 = time.perf_counter()
    if not (math.isfinite(q) and q > 0):
        raise InputError(f"q={q:g}: must be a positive number")
    if x_name == y_name:
        raise InputError(f"vary two different parameters, got {x_name} twice")
    if not (math.isfinite(angle_threshold) and angle_threshold > 0):
        raise InputError(f"the angle threshold must be positive, got {angle_threshold:g}")
    x_values = np.asarray(x_values, dtype=float)
    y_values = np.asarray(y_values, dtype=float)
    check_varied(x_name, x_values)
    check_varied(y_name, y_values)
    grid = dict(values)
    grid[x_name], grid[y_name] = np.meshgrid(x_values, y_values)
    coef = coefficients(grid)
    lp, lm, disc, angle = eigen2(*matrix_entries(coef, q * q))
    shape = (y_values.size, x_values.size)
    A = np.broadcast_to(coef.A, shape)
    return StabilityDiagram(
        scene=scene, parameters=dict(values), q=float(q), x_name=x_name, x_values=x_values, y_name=y_name,
        y_values=y_values, phase_class=classify(A, lp, disc), eigenvector_angle=angle, discriminant=disc,
        growth_rate=lp.real, angle_threshold=float(angle_threshold), wall_s=time.perf_counter() - t0,
    )


def is_elastomer(system) -> bool:
    """The system this analysis is for (M(q) is the elastomer's linearisation)."""
    return system.name == "elastomer"


def scene_values(target: str, overrides: dict | None = None) -> tuple[str, dict]:
    """(name, parameter values) of an elastomer scene (name or .toml path) or of the system ``elastomer``."""
    from stchaos.models.scenes import is_scene, load_scene, scene_names

    if is_scene(target):
        scene = load_scene(target, overrides)
        if scene.system.name != "elastomer":
            raise InputError(f"scene {scene.name} is a {scene.system.name} scene; the linear stability "
                             "analysis is for the elastomer")
        return scene.name, dict(scene.system.values)
    if target == "elastomer":
        from stchaos.models.systems import get_system

        return "elastomer", dict(get_system("elastomer", overrides).values)
    raise InputError(f"'{target}' is not an elastomer scene ({', '.join(scene_names())}, or a .toml path) "
                     f"nor the system elastomer{did_you_mean(target, [*scene_names(), 'elastomer'])}")
