"""Exercises 18.1, 18.3 and 18.4: the numbers behind their figures, against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from chapter18.figures.exercises_more import (
    constant_versus_alternating,
    generalization_gap,
    lane_change_exercise,
    parameter_counts,
    scale_study,
)


def test_parameter_counts_closed_form():
    c = parameter_counts(np.array([1, 10, 20]))
    np.testing.assert_array_equal(c["table"], [2, 200, 800])  # (|A| - 1) n^2
    assert c["softmax"] == 21 and c["softmax_identifiable"] == 14
    with pytest.raises(ValueError, match="n_bins"):
        parameter_counts(np.array([0]))


def test_scale_study_against_the_single_constraint_closed_form():
    # With one earlier policy and mu_E - mu_1 >= 0, the margin program's answer is the unit
    # vector along the difference, and t its length.
    res = scale_study(scales=(1, 10, 100))
    for s, t, phi in zip(res["scales"], res["t"], res["phi"]):
        diff = np.array([0.6, 0.05 * s])
        np.testing.assert_allclose(phi, diff / np.linalg.norm(diff), atol=1e-6)
        assert t == pytest.approx(np.linalg.norm(diff), rel=1e-6)
    assert res["phi"][0, 0] > 0.99 and res["phi"][-1, 1] > 0.99  # the weight changes sides
    np.testing.assert_allclose(res["relative_error"], [0.75, 0.1])
    with pytest.raises(ValueError, match="scales"):
        scale_study(scales=(0, 1))


def test_constant_and_alternating_features():
    res = constant_versus_alternating(d=10)
    (mu_c, mu_a), (mu_cb, mu_ab) = res["mu_raw"], res["mu_binned"]
    assert mu_c[0] == mu_a[0] == 5.0
    assert res["raw"][0] == 0.0 and np.all(res["raw"][1] == 0.0)
    np.testing.assert_array_equal(mu_cb, [0, 10, 0])
    np.testing.assert_array_equal(mu_ab, [5, 0, 5])
    # phi >= 0 on the unit ball: all weight on the middle bin, margin 10
    assert res["binned"][0] == pytest.approx(10.0, rel=1e-6)
    np.testing.assert_allclose(res["binned"][1], [0, 1, 0], atol=1e-6)
    with pytest.raises(ValueError, match="d"):
        constant_versus_alternating(d=1)


def test_lane_change_policies_match_features_and_mirror_behavior():
    res = lane_change_exercise(d=30)
    np.testing.assert_allclose(res["mu_right"], res["mu_left"], atol=1e-12)
    np.testing.assert_allclose(res["mu_learned"], res["mu_right"], atol=1e-9)
    assert res["result"].gap < 1e-6
    truck = res["road"].truck_lane
    assert res["expert"][truck].argmax() == 2 and res["learned"][truck].argmax() == 1
    assert res["changes_expert"]["left"] == 0.0 and res["changes_learned"]["right"] == 0.0
    assert res["changes_expert"]["right"] == pytest.approx(res["changes_learned"]["left"])


def test_generalization_gap_is_largest_for_the_table_with_few_demonstrations():
    res = generalization_gap(n_rollouts=(2, 10), bins=(20,), n_test=10)
    table_gap = res["train"]["table 20x20"] - res["test"]["table 20x20"]
    soft_gap = res["train"]["softmax"] - res["test"]["softmax"]
    assert np.all(res["train"]["table 20x20"] > 0.99)  # a deterministic expert: counts fit exactly
    assert table_gap[0] > table_gap[1] > 0  # more data, smaller gap
    assert np.all(soft_gap < table_gap)
    assert np.all(res["coverage"][20] < 1.0) and res["coverage"][20][1] > res["coverage"][20][0]
    assert res["params"] == {"table 20x20": 800, "softmax": 21}
    with pytest.raises(ValueError, match="n_rollouts"):
        generalization_gap(n_rollouts=())
