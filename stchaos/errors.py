"""Exceptions that carry a message meant for the user.

:class:`InputError` is a ``ValueError``: bad input from the user (unknown
system, bad parameter, impossible numerics). The CLI turns it into one line
and exit status 2. :class:`solvers.errors.IntegrationError` (re-exported
here) means the chosen numerics could not integrate the system.
"""

import difflib

from solvers.errors import IntegrationError


class InputError(ValueError):
    """Bad input, with a one-line message saying what is wrong and what would do."""


def did_you_mean(word, choices) -> str:
    """`` (did you mean 'x'?)`` for the choices closest to a misspelt ``word``, or ``""``.

    Case is ignored (``Lorenz63`` finds ``lorenz63``); closeness is
    :func:`difflib.get_close_matches` at its default cutoff, and choices as
    close as the closest are all named (``lorenz36``: ``lorenz63`` or
    ``lorenz96``).
    """
    by_lower = {str(c).lower(): str(c) for c in choices}
    word = str(word).lower()
    close = difflib.get_close_matches(word, list(by_lower), n=3)
    if not close:
        return ""
    best = difflib.SequenceMatcher(None, word, close[0]).ratio()
    names = sorted(by_lower[c] for c in close if difflib.SequenceMatcher(None, word, c).ratio() >= best - 1e-12)
    return f" (did you mean {' or '.join(repr(n) for n in names)}?)"


__all__ = ["InputError", "IntegrationError", "did_you_mean"]
