"""The cells of a phase diagram: the points that differ only in the seed of the initial noise, combined.

A phase diagram over a varied ``seed`` (``vary={"zeta1": ..., "B": ...,
"seed": [0, 1]}``) runs every (zeta1, B) pair from several seeds; the pair's
*cell* takes the seeds' class when they agree, else :data:`MULTISTABLE`,
keeping each seed's class beside it. Points come as the dicts of
:class:`stchaos.elastomer.phase_diagram.PhaseDiagram` (``group``, ``values``,
``phase``, ``seed``, ``lambda1``, ``lambda1_stderr``, ``speed``, ...); this
module only combines them and counts classes.

References
----------
.. [1] docs/phase-diagrams.md, "Seeds and cells": why the seeds of a
   cell may disagree (several attractors, or one state classified either side
   of a threshold) and how a cell is drawn.
"""

from __future__ import annotations

#: the class of a point that failed without a classification (worker died, ...)
FAILED = "failed"

#: the class of a grid point not (yet) in the file (:func:`stchaos.elastomer.phase_diagram.stored_diagram`)
PENDING = "pending"

#: the numerics option whose values repeat one cell of a diagram (``vary={"seed": [0, 1]}``):
#: :func:`combine_cells` combines them by :func:`combine_seeds`
REPLICA = "seed"

#: the class of a cell whose seeds reached different classes (each seed's class is kept beside it)
MULTISTABLE = "multistable"


def combine_seeds(phases) -> str:
    """The class of one cell of a diagram from the classes its seeds reached.

    Every seed the same class: that class. Different classes: :data:`MULTISTABLE`
    (the long-time state depends on the initial noise: several attractors, or
    one state classified either side of a threshold; the caller keeps each
    seed's class). Seeds that failed (:data:`FAILED`) or are not computed yet
    (:data:`PENDING`) do not vote; with no other seed the cell is
    :data:`FAILED` if one failed, else :data:`PENDING`.

    Examples
    --------
    >>> combine_seeds(["travelling pulse", "travelling pulse"])
    'travelling pulse'
    >>> combine_seeds(["segregated", "coexistence"])
    'multistable'
    >>> combine_seeds(["pending", "wavetrain"])
    'wavetrain'
    """
    phases = list(phases)
    voting = {p for p in phases if p not in (FAILED, PENDING)}
    if not voting:
        return FAILED if FAILED in phases else PENDING
    return voting.pop() if len(voting) == 1 else MULTISTABLE


def combine_cells(points, varied) -> list:
    """The cells of the ``points`` of a grid over the names ``varied``: the points that differ only in :data:`REPLICA`.

    Parameters
    ----------
    points : iterable of dict
        The points in grid order, each with ``group``, ``values``, ``phase``
        and optionally ``seed``, ``lambda1``, ``lambda1_stderr``, ``speed``.
    varied : iterable of str
        The varied names of the grid (the seed among them or not).

    Returns
    -------
    list of dict
        One per combination of the varied values other than the seed, in
        the order of their first point: ``values`` (without the seed),
        ``phase`` (:func:`combine_seeds`), ``phases``, ``seeds`` and ``groups``
        (one entry per seed, in grid order), ``complete`` (every seed
        classified: none pending or failed), and, for the picture,
        ``lambda1``, ``lambda1_stderr`` (of the seed with the largest
        exponent) and ``speed`` (of the first seed with one; the sign is the
        direction that seed's pulse or train chose). Without a varied seed
        every point is its own cell.
    """
    names = [k for k in varied if k != REPLICA]
    groups: dict = {}
    for p in points:
        groups.setdefault(tuple(p["values"].get(k) for k in names), []).append(p)
    out = []
    for key, pts in groups.items():
        phases = [p["phase"] for p in pts]
        lead = max((p for p in pts if p.get("lambda1") is not None), key=lambda p: p["lambda1"], default=None)
        speed = next((p["speed"] for p in pts if p.get("speed") is not None), None)
        out.append({"values": dict(zip(names, key)), "phase": combine_seeds(phases), "phases": phases,
                    "seeds": [p.get("seed") for p in pts], "groups": [p["group"] for p in pts],
                    "complete": all(ph not in (FAILED, PENDING) for ph in phases),
                    "lambda1": None if lead is None else lead["lambda1"],
                    "lambda1_stderr": None if lead is None else lead["lambda1_stderr"], "speed": speed})
    return out


def class_counts(items) -> dict:
    """class -> how many of ``items`` (points or cells: dicts with a ``phase``) have it, in order of first appearance.

    Examples
    --------
    >>> class_counts([{"phase": "wavetrain"}, {"phase": MULTISTABLE}, {"phase": "wavetrain"}])
    {'wavetrain': 2, 'multistable': 1}
    """
    out: dict = {}
    for item in items:
        out[item["phase"]] = out.get(item["phase"], 0) + 1
    return out
