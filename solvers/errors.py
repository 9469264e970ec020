"""Errors of the numerical core."""

from __future__ import annotations


class IntegrationError(RuntimeError):
    """The state or the tangent vectors stopped being finite.

    Attributes
    ----------
    time : float
        Time (or iteration) at the start of the interval that failed.
    completed : int
        Number of intervals completed before the failure.
    """

    def __init__(self, message: str, time: float, completed: int):
        super().__init__(message)
        self.time = time
        self.completed = completed
