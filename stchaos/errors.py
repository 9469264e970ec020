"""Exceptions that carry a message meant for the user.

:class:`InputError` is a ``ValueError``: bad input from the user (unknown
system, bad parameter, impossible numerics). The CLI turns it into one line
and exit status 2. :class:`solvers.errors.IntegrationError` (re-exported
here) means the chosen numerics could not integrate the system.
"""

from solvers.errors import IntegrationError


class InputError(ValueError):
    """Bad input, with a one-line message saying what is wrong and what would do."""


__all__ = ["InputError", "IntegrationError"]
