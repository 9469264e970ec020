"""Domain tracking on synthetic fields with known motion."""

import numpy as np
import pytest

from analysis.domains import domains_in_frame, track_domains


def _bumps(centres, n=128, length=10.0, width=0.4):
    x = (np.arange(n) + 0.5) * length / n
    row = np.full(n, 0.1)
    for c in centres:
        d = (x - c + length / 2) % length - length / 2
        row += np.exp(-(d / width) ** 2)
    return row


def test_travelling_bump_speed_across_the_boundary():
    t = np.linspace(0, 20, 201)
    field = np.array([_bumps([(1.0 + 0.7 * ti) % 10.0]) for ti in t])
    tr = track_domains(field, t, 10.0)
    assert np.all(tr.counts == 1)
    assert tr.speed == pytest.approx(0.7, rel=1e-3)
    assert tr.speed_spread < 0.01


def test_counts_two_domains_and_one_split_by_the_boundary():
    assert len(domains_in_frame(_bumps([2.0, 7.0]))) == 2
    assert len(domains_in_frame(_bumps([0.0]))) == 1  # straddles x = 0


def test_rejects_bad_shapes():
    with pytest.raises(ValueError):
        track_domains(np.zeros((2, 8)), np.arange(2.0), 1.0)
