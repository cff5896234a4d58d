"""Softmax and tabular policies: probabilities, gradients, sampling, the closed-form MLE."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from chapter18 import (
    DiscreteConditionalPolicy,
    MountainCar,
    SoftmaxPolicy,
    StateBinning,
    mountain_car_features,
    sample_categorical,
)
from chapter18.policies.softmax import log_softmax, softmax


@pytest.fixture
def policy():
    return SoftmaxPolicy(mountain_car_features, 3, 7)


@settings(max_examples=50, deadline=None)
@given(arrays(float, (6, 4), elements=st.floats(-1e6, 1e6)))
def test_softmax_rows_are_distributions_even_for_huge_logits(logits):
    p = softmax(logits)
    assert np.all(np.isfinite(p)) and np.all(p >= 0)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-12)
    lp = log_softmax(logits)
    assert np.all(np.isfinite(lp)) and np.all(lp <= 1e-12)


def test_large_thetas_stay_finite(policy, rng):
    states = MountainCar().uniform_start(rng, 50)
    theta = rng.normal(size=(3, 7)) * 1e5
    p = policy.probabilities(theta, states)
    assert np.all(np.isfinite(p)) and np.allclose(p.sum(axis=1), 1)
    assert np.all(np.isfinite(policy.log_probabilities(theta, states)))


def test_grad_log_pi_matches_finite_differences(policy, rng):
    states = MountainCar().uniform_start(rng, 5)
    actions = rng.integers(0, 3, 5)
    theta = rng.normal(size=(3, 7))
    grads = policy.grad_log_pi(theta, actions, states)
    assert grads.shape == (5, 3, 7)
    eps = 1e-6
    for i in range(5):
        fd = np.zeros((3, 7))
        for j in np.ndindex(3, 7):
            tp, tm = theta.copy(), theta.copy()
            tp[j] += eps
            tm[j] -= eps
            fd[j] = (
                policy.log_probabilities(tp, states[i : i + 1])[0, actions[i]]
                - policy.log_probabilities(tm, states[i : i + 1])[0, actions[i]]
            ) / (2 * eps)
        np.testing.assert_allclose(grads[i], fd, atol=1e-7)


def test_sampling_frequencies_match_probabilities(rng):
    p = np.array([[0.1, 0.6, 0.3]])
    draws = sample_categorical(np.repeat(p, 30000, axis=0), rng)
    freq = np.bincount(draws, minlength=3) / draws.size
    # binomial standard error <= 0.003; 5 standard errors
    np.testing.assert_allclose(freq, p[0], atol=0.015)


def test_softmax_sample_uses_the_policy(policy, rng):
    theta = np.zeros((3, 7))
    theta[2, 0] = 50.0  # v > 0 -> accelerate right almost surely
    states = np.tile([-0.5, 0.02], (100, 1))
    assert np.all(policy.sample(theta, states, rng) == 2)
    act = policy.sampler(theta)
    theta[2, 0] = -50.0  # the sampler copied theta: later changes do not leak in
    assert np.all(act(states, rng) == 2)


def test_log_likelihood_sums_log_probabilities(policy, rng):
    states = MountainCar().uniform_start(rng, 20)
    actions = rng.integers(0, 3, 20)
    theta = rng.normal(size=(3, 7))
    lp = policy.log_probabilities(theta, states)
    assert policy.log_likelihood(theta, states, actions) == pytest.approx(
        lp[np.arange(20), actions].sum()
    )


def test_binning_indices_and_edges():
    b = StateBinning((-1.2, -0.07), (0.6, 0.07), 10)
    assert b.n_bins == (10, 10) and b.n_cells == 100
    s = np.array([[-1.2, -0.07], [0.6, 0.07], [-1.11, -0.07], [-1.2, -0.056], [5.0, -9.0]])
    np.testing.assert_array_equal(b.multi_index(s), [[0, 0], [9, 9], [0, 0], [0, 1], [9, 0]])
    np.testing.assert_array_equal(b.index(s), [0, 99, 0, 1, 90])
    c = b.centers()
    assert c.shape == (100, 2)
    np.testing.assert_array_equal(b.index(c), np.arange(100))


def test_tabular_mle_equals_counts(rng):
    b = StateBinning((0.0, 0.0), (1.0, 1.0), (2, 2))
    states = np.array([[0.1, 0.1], [0.2, 0.2], [0.1, 0.3], [0.9, 0.1], [0.9, 0.2]])
    actions = np.array([0, 0, 2, 1, 1])
    pol = DiscreteConditionalPolicy.fit(b, states, actions, 3)
    np.testing.assert_array_equal(pol.counts, [[2, 0, 1], [0, 0, 0], [0, 2, 0], [0, 0, 0]])
    np.testing.assert_allclose(pol.table[0], [2 / 3, 0, 1 / 3])
    np.testing.assert_allclose(pol.table[1], [1 / 3, 1 / 3, 1 / 3])  # no data: uniform
    np.testing.assert_allclose(pol.table[2], [0, 1, 0])
    assert pol.coverage == 0.5
    np.testing.assert_array_equal(pol.covered(np.array([[0.1, 0.9], [0.6, 0.1]])), [False, True])
    smoothed = DiscreteConditionalPolicy.fit(b, states, actions, 3, pseudocount=1.0)
    np.testing.assert_allclose(smoothed.table[0], [3 / 6, 1 / 6, 2 / 6])
    with pytest.raises(ValueError):
        pol.counts[0, 0] = 5  # read-only: the fitted parameters cannot be changed in place


def test_tabular_mle_maximizes_the_likelihood(rng):
    # Eq. 18.1: no other table gives the data a higher log likelihood
    b = StateBinning((0.0,), (1.0,), 3)
    states = rng.random((60, 1))
    actions = rng.integers(0, 3, 60)
    pol = DiscreteConditionalPolicy.fit(b, states, actions, 3)
    cells = b.index(states)

    def loglik(table):
        return np.log(table[cells, actions]).sum()

    best = loglik(pol.table)
    for _ in range(50):
        other = rng.dirichlet(np.ones(3), size=3)
        assert loglik(other) <= best + 1e-12


def test_bad_policy_inputs(policy, rng):
    s = np.zeros((3, 2))
    with pytest.raises(ValueError, match="theta"):
        policy.probabilities(np.zeros((3, 6)), s)
    with pytest.raises(ValueError, match="theta"):
        policy.probabilities(np.full((3, 7), np.nan), s)
    with pytest.raises(ValueError, match="states"):
        policy.probabilities(np.zeros((3, 7)), np.array([[np.nan, 0.0]]))
    with pytest.raises(ValueError, match="states"):
        policy.probabilities(np.zeros((3, 7)), np.zeros(2))
    with pytest.raises(ValueError, match="actions"):
        policy.grad_log_pi(np.zeros((3, 7)), np.array([0, 1, 3]), s)
    with pytest.raises(ValueError, match="actions"):
        policy.grad_log_pi(np.zeros((3, 7)), np.array([0, 1]), s)
    with pytest.raises(TypeError, match="features"):
        SoftmaxPolicy("not callable", 3, 7)
    with pytest.raises(ValueError, match="n_actions"):
        SoftmaxPolicy(mountain_car_features, 0, 7)
    bad = SoftmaxPolicy(lambda s: np.ones((len(s), 5)), 3, 7)
    with pytest.raises(ValueError, match="features"):
        bad.probabilities(np.zeros((3, 7)), s)
    with pytest.raises(ValueError, match="probs"):
        sample_categorical(np.array([[0.5, 0.6]]), rng)
    with pytest.raises(TypeError, match="rng"):
        policy.sample(np.zeros((3, 7)), s, rng=4.2)


def test_bad_tabular_inputs():
    b = StateBinning((0.0,), (1.0,), 2)
    with pytest.raises(ValueError, match="low"):
        StateBinning((1.0,), (0.0,), 2)
    with pytest.raises(ValueError, match="n_bins"):
        StateBinning((0.0,), (1.0,), 0)
    with pytest.raises(ValueError, match="states"):
        DiscreteConditionalPolicy.fit(b, np.zeros((0, 1)), np.zeros(0, dtype=int), 3)
    with pytest.raises(ValueError, match="actions"):
        DiscreteConditionalPolicy.fit(b, np.zeros((2, 1)), np.array([0, 5]), 3)
    with pytest.raises(ValueError, match="actions"):
        DiscreteConditionalPolicy.fit(b, np.zeros((2, 1)), np.array([0]), 3)
    with pytest.raises(ValueError, match="states"):
        b.index(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="counts"):
        DiscreteConditionalPolicy(b, -np.ones((2, 3)))
    with pytest.raises(TypeError, match="binning"):
        DiscreteConditionalPolicy("bins", np.ones((2, 3)))
