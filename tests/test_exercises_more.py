"""Exercises 18.1, 18.3 and 18.4: the facts the 18.8 notebook states, from the package's parts.

The notebook sets each experiment up in its cells (and strict nbval checks its numbers); these
tests rebuild the same facts from the same package pieces against closed forms.
"""

from __future__ import annotations

import numpy as np
import pytest

from chapter18.algorithms.behavioral_cloning import BehavioralCloning
from chapter18.algorithms.max_margin_irl import InverseReinforcementLearning, calc_weighting
from chapter18.data.rollouts import rollout
from chapter18.policies.softmax import SoftmaxPolicy
from chapter18.policies.tabular import DiscreteConditionalPolicy
from chapter18.problems.binning import StateBinning
from chapter18.problems.irl_problems import LaneChange
from chapter18.problems.mdp import DynamicProgrammingRL, TabularPolicy, feature_table
from chapter18.problems.mountain_car import MountainCar, mountain_car_expert, mountain_car_features


def test_scale_decides_the_margin_as_the_single_constraint_closed_form():
    # With one earlier policy and mu_E - mu_1 >= 0, the margin program's answer is the unit
    # vector along the difference, and t its length (the notebook's explorer uses this).
    mu_E, mu_1 = np.array([0.8, 0.5]), np.array([0.2, 0.45])
    phis = []
    for s in (1, 10, 100):
        t, phi = calc_weighting(mu_E * [1, s], [mu_1 * [1, s]])
        diff = np.array([0.6, 0.05 * s])
        np.testing.assert_allclose(phi, diff / np.linalg.norm(diff), atol=1e-6)
        assert t == pytest.approx(np.linalg.norm(diff), rel=1e-6)
        phis.append(phi)
    assert phis[0][0] > 0.99 and phis[-1][1] > 0.99  # the weight changes sides


def test_a_constant_feature_equals_alternating_ones_unless_binned():
    d = 10
    constant, alternating = np.full(d, 0.5), np.arange(d) % 2 * 1.0
    edges = np.array([1 / 3, 2 / 3])
    binned = lambda trace: np.eye(3)[np.searchsorted(edges, trace, side="right")]  # noqa: E731
    assert constant.sum() == alternating.sum() == 5.0
    t, phi = calc_weighting(constant.sum(keepdims=True), [alternating.sum(keepdims=True)])
    assert t == 0.0 and np.all(phi == 0.0)
    mu_c, mu_a = binned(constant).sum(axis=0), binned(alternating).sum(axis=0)
    np.testing.assert_array_equal(mu_c, [0, 10, 0])
    np.testing.assert_array_equal(mu_a, [5, 0, 5])
    t, phi = calc_weighting(mu_c, [mu_a])  # phi >= 0 on the unit ball: all weight on the middle bin
    assert t == pytest.approx(10.0, rel=1e-6)
    np.testing.assert_allclose(phi, [0, 1, 0], atol=1e-6)


def test_max_margin_irl_matches_a_right_only_driver_with_a_left_only_one():
    road, d = LaneChange(3), 30
    F = feature_table(road.beta, road.n_states, 3)
    expert = road.right_only()
    mu_E = road.feature_expectations(expert, F, depth=d)
    np.testing.assert_allclose(
        mu_E, road.feature_expectations(road.left_only(), F, depth=d), atol=1e-12
    )
    tabular = TabularPolicy(road.n_states, 3)
    irl = InverseReinforcementLearning(
        road,
        None,
        d,
        1,
        tabular,
        road.beta,
        mu_E,
        DynamicProgrammingRL(road, road.beta),
        epsilon=1e-6,
        exact=True,
    )
    lam, tables = irl.optimize(tabular.uniform())
    learned = tables[int(np.argmax(lam))]
    np.testing.assert_allclose(road.feature_expectations(learned, F, depth=d), mu_E, atol=1e-9)
    truck = road.truck_lane
    assert expert[truck].argmax() == 2 and learned[truck].argmax() == 1  # right against left
    e, m = road.lane_change_counts(expert, d), road.lane_change_counts(learned, d)
    assert e["left"] == 0.0 and m["right"] == 0.0 and e["right"] == pytest.approx(m["left"])


def test_the_table_generalizes_worse_than_the_softmax_with_few_demonstrations():
    car = MountainCar()
    act = lambda s, _rng: mountain_car_expert(s)  # noqa: E731
    pool = rollout(car, act, car.uniform_start, 10, 300, np.random.default_rng(1881))
    fresh = rollout(car, act, car.uniform_start, 10, 300, np.random.default_rng(1882))
    S_f, a_f = fresh.visited_states(), fresh.taken_actions()
    softmax = SoftmaxPolicy(mountain_car_features, 3, 7)
    bc = BehavioralCloning(2.0, 300, softmax.grad_log_pi)
    agree = lambda P, a: float(P[np.arange(len(a)), a].mean())  # noqa: E731
    table_gap, soft_gap, cover = [], [], []
    for N in (2, 10):
        S, A = pool.states[:N, :-1][pool.active[:N]], pool.actions[:N][pool.active[:N]]
        table = DiscreteConditionalPolicy.fit(
            StateBinning((car.x_min, car.v_min), (car.x_max, car.v_max), 20), S, A, 3
        )
        assert agree(table.probabilities(S), A) > 0.99  # a deterministic expert: counts fit exactly
        table_gap.append(agree(table.probabilities(S), A) - agree(table.probabilities(S_f), a_f))
        theta = bc.optimize((S, A), softmax.initial_theta())
        soft_gap.append(
            agree(softmax.probabilities(theta, S), A)
            - agree(softmax.probabilities(theta, S_f), a_f)
        )
        cover.append(float(table.covered(S_f).mean()))
    assert table_gap[0] > table_gap[1] > 0  # more data, smaller gap
    assert np.all(np.array(soft_gap) < np.array(table_gap))
    assert cover[0] < cover[1] < 1.0
