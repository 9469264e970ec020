"""The paper's printed inner solutions of the boundary-layer pulse, transcribed for comparison.

:func:`printed_inner` gives eps0, rho0, eps1, rho1, eps2 as printed in the
paper's appendix, :func:`printed_rho2` its rho2 (as printed, or after the
three corrections that make it the derived one). Both are held against the
derived hierarchy :func:`stchaos.elastomer.pulse_boundary_layer.inner` in the
tests; docs/travelling-pulses.md lists the verdicts.

References
----------
.. [1] docs/travelling-pulses.md, "The boundary layer at second order": what
   the printed forms are held against, and the three corrections of rho2.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erf

from stchaos.elastomer.pulse_boundary_layer import resolved_parameters


def printed_inner(xi, c2: float, v: float, params: dict | None = None) -> dict:
    """The paper's printed inner solutions (its appendix) eps0, rho0, eps1, rho1, eps2 at the points ``xi``.

    Transcribed as printed, with its ``b`` read as B - c^2; its ``xi`` enters only through ``xi v / D``, so
    these are functions of X = xi |v| / D, to compare with :func:`inner` at the same X.
    """
    p = resolved_parameters(params)
    B, b, zeta1, D, R = p["B"], p["B"] - p["c"] ** 2, p["zeta1"], p["D"], p["R"]
    xi = np.asarray(xi, dtype=float)
    s = math.sqrt(c2 * v * v / D ** 2)
    G = np.exp(-c2 * xi ** 2 * v ** 2 / (2 * D ** 2))
    q = math.sqrt(c2) * xi * v / (math.sqrt(2) * D)
    sq2pi = math.sqrt(2 * math.pi)
    eps0 = -1 - c2 * v / D * xi
    rho0 = R * s * G / sq2pi
    eps1 = (-(b * c2 * xi ** 2 * v ** 2 / D ** 2 - zeta1 * R * s * erf(q) / math.sqrt(c2)) / (2 * v)
            - zeta1 * xi * R * s / (sq2pi * D))
    rho1 = (G * (-sq2pi * b * c2 * xi ** 3 * R * v ** 3 * s / (3 * D) - c2 * zeta1 * xi ** 2 * R ** 2 * v ** 4 / D ** 2
                 + 2 * zeta1 * R ** 2 * v ** 2 * G + sq2pi * math.sqrt(c2) * zeta1 * xi * R ** 2 * v ** 3 * erf(q) / D)
            / (4 * math.pi * D ** 2 * v) - zeta1 * R ** 2 * v * G / (2 * math.pi * D ** 2))
    eps2 = (-B ** 2 * c2 * xi ** 3 * v / (6 * D ** 3)
            + B * zeta1 * xi * R * s * erf(q) / (2 * math.sqrt(c2) * D * v)
            + B * zeta1 * xi ** 2 * R * s * G / (6 * sq2pi * D ** 2)
            - B * zeta1 * xi ** 2 * R * s / (2 * sq2pi * D ** 2)
            + 2 * math.sqrt(2 / math.pi) * B * zeta1 * R * s * G / (3 * c2 * v ** 2)
            - 2 * math.sqrt(2 / math.pi) * B * zeta1 * R * s / (3 * c2 * v ** 2)
            - c2 * xi ** 3 * v ** 3 / (6 * D ** 3)
            - zeta1 ** 2 * R ** 2 * G * erf(q) / (2 * sq2pi * math.sqrt(c2) * D ** 2)
            + zeta1 ** 2 * R ** 2 * erf(math.sqrt(c2) * xi * v / D) / (2 * math.sqrt(math.pi) * math.sqrt(c2) * D ** 2)
            - 3 * zeta1 ** 2 * R ** 2 * erf(q) / (4 * sq2pi * math.sqrt(c2) * D ** 2)
            + zeta1 ** 2 * xi * R ** 2 * v * G / (4 * math.pi * D ** 3)
            - xi ** 2 * v ** 2 / (2 * D ** 2))
    return {"eps0": eps0, "rho0": rho0, "eps1": eps1, "rho1": rho1, "eps2": eps2}


def printed_rho2(xi, c2: float, v: float, params: dict | None = None, *, as_printed: bool = False) -> np.ndarray:
    """The paper's printed rho_2 (its appendix) at the points ``xi``, corrected unless ``as_printed``.

    The printed bracket is ``R G / (24 pi^(3/2) D^4 s) [T1 + ... + T6 - zeta1 R v (-G^2) (P1 + P2 + P3 + P4 +
    P5)]`` with ``G = exp(-c2 xi^2 v^2 / (2 D^2))``, ``s = sqrt(c2 v^2 / D^2)``. As printed it does not solve the
    O(Delta^2) myosin equation. It equals the derived rho2 (to 1e-9 at three parameter sets, tested) after three
    corrections: P3 is a second copy of T6 (dropped); the parenthesis closes after P2, so P4 and P5 stand
    alone; and its factor is ``-zeta1 R v G^2``, not ``-zeta1 R v (-G^2)``.
    """
    p = resolved_parameters(params)
    b, zeta1, D, R = p["B"] - p["c"] ** 2, p["zeta1"], p["D"], p["R"]
    xi = np.asarray(xi, dtype=float)
    s = math.sqrt(c2 * v * v / D ** 2)
    u = c2 * xi ** 2 * v ** 2 / D ** 2  # = c2 X^2
    G = np.exp(-u / 2)
    E1, E2 = erf(math.sqrt(c2) * xi * v / (math.sqrt(2) * D)), erf(math.sqrt(c2) * xi * v / D)
    pi, r2, rpi = math.pi, math.sqrt(2), math.sqrt(math.pi)
    T6 = -3 * rpi * math.sqrt(c2) * zeta1 ** 2 * xi * R ** 2 * v ** 3 * G * ((u + 5) / G - 2) * E1 / D
    T = (pi * b ** 2 * c2 ** 3 * xi ** 6 * v ** 6 / (3 * r2 * D ** 4)
         + r2 * pi * b * zeta1 * R * s * (3 * c2 * D ** 2 * xi ** 2 * v ** 2 - c2 ** 2 * xi ** 4 * v ** 4 + 6 * D ** 4)
         * E1 / (math.sqrt(c2) * D ** 2)
         + 9 * r2 * zeta1 ** 2 * R ** 2 * v ** 2
         + 6 * math.sqrt(2 * pi) * math.sqrt(c2) * zeta1 ** 2 * xi * R ** 2 * v ** 3 * E2 / D
         + 3 * pi * zeta1 ** 2 * R ** 2 * v ** 2 * (u - 1) * E1 ** 2 / r2 + T6)
    P12 = 4 * rpi * b * D * xi * s * (4 / G ** 2 - 1 / G) + 9 * r2 * zeta1 * R * v * (2 / G - 1)
    P45 = (c2 ** 2 * xi ** 4 * v ** 4 * (zeta1 * R * v * (4 * rpi * b * D * xi * s + 3 * r2 * zeta1 * R * v)
                                        - 2 * r2 * pi * D ** 2 * (b ** 2 + v ** 2)) / (4 * D ** 4)
           + c2 * xi ** 2 * v ** 3 * G * (-2 * rpi * b * D * zeta1 * xi * R * s - r2 * v / G * (2 * pi * D * xi * v
                                                                                          - 3 * zeta1 ** 2 * R ** 2)
                                          - 3 * r2 * zeta1 ** 2 * R ** 2 * v) / D ** 2)
    if as_printed:
        bracket = T + zeta1 * R * v * G ** 2 * (P12 + T6 + P45)
    else:
        bracket = T - zeta1 * R * v * G ** 2 * P12 + P45
    return R * G / (24 * pi ** 1.5 * D ** 4 * s) * bracket
