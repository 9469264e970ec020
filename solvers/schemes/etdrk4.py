"""ETDRK4 for stiff semilinear flows ``dy/dt = L y + N(y)``, with its exact tangent.

``L`` is a periodic finite-difference operator (one per field), hence
circulant and diagonal in the discrete Fourier basis: its exact exponential
is applied mode by mode through the FFT, and the stiffness of high
derivatives costs nothing. The nonlinear term and its tangent are jitted
kernels evaluated in real space.

The tangent step is the derivative of the ETDRK4 map: every stage is linear
in the previous stages except through ``N``, so the tangent block follows the
same stage formulas with ``N(u_s)`` replaced by ``dN(u_s) U_s``, evaluated at
the same stage states ``u_s``. State and tangent vectors travel together as
the columns of one block, so each stage costs one FFT call. The end of each
interval (finiteness, mean projection, QR) is the base's, as for every scheme.

References
----------
.. [1] S. M. Cox, P. C. Matthews, "Exponential time differencing for stiff
   systems", J. Comput. Phys. 176, 430 (2002).
.. [2] A.-K. Kassam, L. N. Trefethen, "Fourth-order time-stepping for stiff
   PDEs", SIAM J. Sci. Comput. 26, 1214 (2005): contour-integral evaluation
   of the coefficients.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.fft

from solvers.jit import compile_closure, source_fingerprint
from solvers.schemes.base import PythonStepper
from solvers.system import Kernels


def etdrk4_coefficients(symbol: np.ndarray, h: float, n_contour: int = 64):
    """ETDRK4 coefficients for the eigenvalues ``symbol`` of ``L`` and step ``h``.

    Returns ``E, E2, Q, f1, f2, f3`` (each shaped like ``symbol``), computed as
    means over a circle of radius 1 around each ``h L`` to avoid the
    cancellation of the direct formulas near ``h L = 0`` (Kassam–Trefethen).
    """
    z = h * np.asarray(symbol, dtype=complex)
    roots = np.exp(2j * np.pi * (np.arange(n_contour) + 0.5) / n_contour)
    lr = z[..., None] + roots
    ez = np.exp(lr)
    q = h * np.mean((np.exp(lr / 2) - 1) / lr, axis=-1)
    f1 = h * np.mean((-4 - lr + ez * (4 - 3 * lr + lr**2)) / lr**3, axis=-1)
    f2 = h * np.mean((2 + lr + ez * (-2 + lr)) / lr**3, axis=-1)
    f3 = h * np.mean((-4 - 3 * lr - lr**2 + ez * (4 - lr)) / lr**3, axis=-1)
    coeffs = [np.exp(z), np.exp(z / 2), q, f1, f2, f3]
    if np.isrealobj(symbol):
        coeffs = [c.real for c in coeffs]
    return coeffs


@functools.lru_cache(maxsize=None)
def _make_block(nonlinear, nonlinear_tangent, fingerprint):
    """Jitted ``N`` on column 0 of a block and ``dN`` (at that state) on the others."""

    def block(Y, p, out):
        key = fingerprint  # noqa: F841  (keys the disk cache on the kernel sources)
        y = Y[:, 0].copy()
        ny = np.empty(y.size)
        nonlinear(y, p, ny)
        out[:, 0] = ny
        nonlinear_tangent(y, p, Y[:, 1:], out[:, 1:])

    return compile_closure(block)


class _Block:
    """ETDRK4's working representation: the real block ``[y | V]`` and its transform."""

    def __init__(self, Y, vhat):
        self.Y = Y
        self.work = np.empty_like(Y)
        self.vhat = vhat


class ETDRK4(PythonStepper):
    """Fourth-order exponential time differencing (Cox–Matthews) with its exact tangent.

    Needs a semilinear model (``Kernels.nonlinear``, ``nonlinear_tangent`` and
    ``linear_symbol``) on a periodic grid. The step is Python around FFT
    calls; the interval loop, the finiteness check and the QR are the base's
    (:class:`~solvers.schemes.base.PythonStepper`).
    """

    name = "etdrk4"
    kinds = ("flow",)
    needs = ("nonlinear", "nonlinear_tangent", "linear_symbol")
    requirement = "a semilinear system (a linear Fourier symbol and a nonlinear term)"
    mask_unsupported = "its stages are not local"

    def __init__(self, kernels: Kernels, dt: float = 1.0):
        super().__init__(kernels, dt)
        fp = source_fingerprint(kernels.nonlinear, kernels.nonlinear_tangent, kernels.divergence)
        self._block = _make_block(kernels.nonlinear, kernels.nonlinear_tangent, fp)
        self._divergence = _make_divergence(kernels.divergence, fp)
        coeffs = etdrk4_coefficients(kernels.linear_symbol, self.dt)
        # shaped (fields, modes, 1) to broadcast over the block's columns
        self._E, self._E2, self._Q, self._f1, self._f2, self._f3 = (c[:, :, None] for c in coeffs)
        self._n = kernels.dim // kernels.n_fields

    def _nonlinear_hat(self, Y, work):
        """rfft of the block nonlinearity at the real block ``Y`` (fields*n, cols)."""
        self._block(Y, self.kernels.params, work)
        return scipy.fft.rfft(work.reshape(self.kernels.n_fields, self._n, -1), axis=1)

    def _to_real(self, Yhat):
        cols = Yhat.shape[-1]
        return np.ascontiguousarray(
            scipy.fft.irfft(Yhat, n=self._n, axis=1).reshape(self.kernels.dim, cols)
        )

    def _transform(self, Y):
        return scipy.fft.rfft(Y.reshape(self.kernels.n_fields, self._n, Y.shape[1]), axis=1)

    def _start(self, y, V):
        Y = np.empty((self.kernels.dim, 1 + V.shape[1]))
        Y[:, 0] = y
        Y[:, 1:] = V
        return _Block(Y, self._transform(Y))

    def _step(self, b: _Block) -> float:
        kern = self.kernels
        E, E2, Q, f1, f2, f3 = self._E, self._E2, self._Q, self._f1, self._f2, self._f3
        vhat, work = b.vhat, b.work
        for f in kern.mean_free_fields:
            vhat[f, 0, 1:] = 0.0
        div = self.dt * self._divergence(b.Y[:, 0].copy(), kern.params)
        Nv = self._nonlinear_hat(b.Y, work)
        ahat = E2 * vhat + Q * Nv
        Na = self._nonlinear_hat(self._to_real(ahat), work)
        bhat = E2 * vhat + Q * Na
        Nb = self._nonlinear_hat(self._to_real(bhat), work)
        chat = E2 * ahat + Q * (2.0 * Nb - Nv)
        Nc = self._nonlinear_hat(self._to_real(chat), work)
        b.vhat = E * vhat + f1 * Nv + 2.0 * f2 * (Na + Nb) + f3 * Nc
        b.Y = self._to_real(b.vhat)
        return div

    def _store(self, b: _Block, y, V):
        y[:] = b.Y[:, 0]
        V[:, :] = b.Y[:, 1:]

    def _load(self, b: _Block, y, V):
        b.Y[:, 1:] = V
        b.vhat = self._transform(b.Y)


@functools.lru_cache(maxsize=None)
def _make_divergence(divergence, fingerprint):
    """Jitted divergence of the full vector field (for the sum check)."""

    def call(y, p):
        key = fingerprint  # noqa: F841
        return divergence(y, p)

    return compile_closure(call)
