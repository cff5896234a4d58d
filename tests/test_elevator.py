"""Exercise 18.5: the elevator's three policies match the same features (the answers, entropy
and the maximum-entropy distribution, are worked out in notebook 18.8 and checked by nbval)."""

from __future__ import annotations

import numpy as np
import pytest

from chapter18.problems.elevator import (
    ELEVATOR_FLOORS,
    ELEVATOR_TARGETS,
    elevator_features,
    elevator_policies,
)


def test_policies_match_the_same_feature_expectations():
    P = elevator_policies()
    assert set(P) == {"A", "B", "C"}
    for p in P.values():
        assert p.shape == (10,) and np.all(p >= 0) and p.sum() == pytest.approx(1.0)
        assert np.allclose(elevator_features().T @ p, ELEVATOR_TARGETS)
        assert p[0] == pytest.approx(0.2) and ELEVATOR_FLOORS @ p == pytest.approx(4.6)
    with pytest.raises(ValueError):
        P["A"][0] = 0.5  # read-only


def test_policies_differ_in_entropy():  # what the exercise turns on: same features, not alike
    H = {k: -np.sum(p[p > 0] * np.log(p[p > 0])) for k, p in elevator_policies().items()}
    assert len({round(h, 6) for h in H.values()}) == 3


def test_features_of_other_floors_and_bad_floors():
    np.testing.assert_array_equal(elevator_features([1, 3]), [[1.0, 1.0], [3.0, 0.0]])
    with pytest.raises(ValueError, match="floors"):
        elevator_features([])
    with pytest.raises(ValueError, match="floors"):
        elevator_features([[1, 2]])
