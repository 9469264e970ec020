"""Errors of the numerical core."""

from __future__ import annotations


class IntegrationError(RuntimeError):
    """The state or the tangent vectors stopped being finite.

    Parameters
    ----------
    message : str
        What failed, and where.
    time : float
        Time (or iteration) at the start of the interval that failed.
    completed : int
        Number of intervals completed before the failure.
    partial : object, optional
        What the run had computed before the failure (for the QR engine a
        :class:`~solvers.lyapunov.LyapunovResult` of the completed intervals),
        or None when there is nothing to report.

    Attributes
    ----------
    time, completed, partial
        As given.
    """

    def __init__(self, message: str, time: float, completed: int, partial=None):
        super().__init__(message)
        self.time = time
        self.completed = completed
        self.partial = partial

    def __reduce__(self):
        # the default pickling re-calls __init__ with the message alone (fails across processes)
        return type(self), (str(self), self.time, self.completed, self.partial)
