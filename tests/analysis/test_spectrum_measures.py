"""Derived measures: Kaplan-Yorke dimension, KS entropy, positive count."""

import numpy as np
import pytest

from analysis.spectrum_measures import count_positive, kaplan_yorke_dimension, ks_entropy


def test_kaplan_yorke_lorenz63_reference():
    # docs/references.md (Sprott): exponents 0.9056, 0, -14.5723 give D_KY = 2.06215
    assert kaplan_yorke_dimension([0.9056, 0.0, -14.5723]) == pytest.approx(2.06215, abs=1e-5)


def test_kaplan_yorke_edge_cases():
    assert kaplan_yorke_dimension([-0.1, -1.0]) == 0.0
    assert kaplan_yorke_dimension([0.5, 0.1]) is None  # need more exponents
    assert kaplan_yorke_dimension([1.0, -2.0]) == pytest.approx(1.5)
    assert kaplan_yorke_dimension([-2.0, 1.0]) == pytest.approx(1.5)  # order does not matter


def test_ks_entropy_and_positive_count():
    lam = np.array([0.3, 0.01, 0.0, -1.0])
    assert ks_entropy(lam) == pytest.approx(0.31)
    assert count_positive(lam) == 2
    assert count_positive(lam, stderr=[0.01, 0.01, 0.01, 0.01]) == 1
