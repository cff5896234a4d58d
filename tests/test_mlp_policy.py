"""MLPPolicy (Section 18.1's neural-network policy): backpropagation, stability, and cloning."""

from __future__ import annotations

import numpy as np
import pytest

from chapter18 import (
    GAIL,
    BehavioralCloning,
    DataSetAggregation,
    Demonstrations,
    MountainCar,
    SMILe,
    SoftmaxPolicy,
    mountain_car_expert,
    mountain_car_features,
    rollout,
)
from chapter18.policies.mlp import MLPPolicy


def scaled_state(states):
    """(x, v) mapped to [-1, 1] over the mountain car's box: the network's raw input."""
    return np.column_stack([(states[:, 0] + 0.3) / 0.9, states[:, 1] / 0.07])


@pytest.mark.parametrize("hidden", [(), (5,), (7, 4)])
def test_gradients_match_finite_differences(rng, hidden):
    policy = MLPPolicy(mountain_car_features, 3, 7, hidden)
    theta = policy.initial_theta(rng) + rng.normal(0, 0.3, policy.theta_shape)
    states, actions = MountainCar().uniform_start(rng, 6), rng.integers(0, 3, 6)
    G = policy.grad_log_pi(theta, actions, states)
    assert G.shape == (6, theta.size)
    numeric = np.empty_like(G)
    for j in range(theta.size):
        e = np.zeros_like(theta)
        e[j] = 1e-6
        up, down = (
            policy.log_probabilities(theta + sign * e, states)[np.arange(6), actions]
            for sign in (1, -1)
        )
        numeric[:, j] = (up - down) / 2e-6
    np.testing.assert_allclose(G, numeric, atol=1e-7)


def test_no_hidden_layer_is_the_linear_softmax_with_biases(rng):
    mlp, linear = (
        MLPPolicy(mountain_car_features, 3, 7, ()),
        SoftmaxPolicy(mountain_car_features, 3, 7),
    )
    W = rng.normal(size=(3, 7))
    states = MountainCar().uniform_start(rng, 10)
    theta = np.concatenate([W.ravel(), np.zeros(3)])
    np.testing.assert_allclose(
        mlp.probabilities(theta, states), linear.probabilities(W, states), atol=1e-14
    )
    a = rng.integers(0, 3, 10)
    np.testing.assert_allclose(
        mlp.grad_log_pi(theta, a, states)[:, :21], linear.grad_log_pi(W, a, states).reshape(10, 21)
    )


def test_rows_are_distributions_even_for_huge_weights(rng):
    policy = MLPPolicy(mountain_car_features, 3, 7, (8,))
    states = MountainCar().uniform_start(rng, 50)
    for scale in (1e-3, 1.0, 1e3, 1e8):
        theta = rng.normal(0, scale, policy.theta_shape)
        P = policy.probabilities(theta, states)
        assert P.shape == (50, 3) and np.all(P >= 0) and np.allclose(P.sum(axis=1), 1.0)
        assert np.all(np.isfinite(policy.log_probabilities(theta, states)))
        assert np.all(np.isfinite(policy.grad_log_pi(theta, np.zeros(50, int), states)))


def test_initial_theta_and_layout(rng):
    policy = MLPPolicy(mountain_car_features, 3, 7, (4, 5))
    assert policy.layers == [(7, 4), (4, 5), (5, 3)] and policy.theta_shape == (
        (7 + 1) * 4 + (4 + 1) * 5 + (5 + 1) * 3,
    )
    np.testing.assert_array_equal(
        policy.initial_theta(3), policy.initial_theta(np.random.default_rng(3))
    )
    assert not np.array_equal(policy.initial_theta(3), policy.initial_theta(4))
    theta = policy.initial_theta(0)
    (W1, b1), _, (W3, b3) = policy.weights(theta)
    assert W1.shape == (4, 7) and b3.shape == (3,) and np.all(b1 == 0)
    assert np.shares_memory(W3, theta)  # views: a flat theta is the only copy
    before = theta.copy()
    policy.grad_log_pi(theta, [0, 1], MountainCar().uniform_start(rng, 2))
    policy.sampler(theta)(MountainCar().uniform_start(rng, 2), rng)
    np.testing.assert_array_equal(theta, before)


def test_bad_arguments():
    for hidden, error in (
        ((0,), ValueError),
        ((2.5,), TypeError),
        ("32", TypeError),
        (3, TypeError),
    ):
        with pytest.raises(error, match="hidden"):
            MLPPolicy(mountain_car_features, 3, 7, hidden)
    policy = MLPPolicy(mountain_car_features, 3, 7, (4,))
    with pytest.raises(ValueError, match=r"theta must have shape \(47\)"):
        policy.probabilities(np.zeros(46), np.zeros((1, 2)))
    with pytest.raises(TypeError, match="rng"):
        policy.initial_theta(None)
    with pytest.raises(ValueError, match="actions"):
        policy.grad_log_pi(policy.initial_theta(0), [3], np.zeros((1, 2)))


def _expert_demonstrations(car, rng, m):
    return rollout(
        car, lambda s, r: mountain_car_expert(s), car.valley_start, m, 300, rng
    ).demonstrations(3)


def test_behavioral_cloning_with_the_network_clones_the_expert(rng):
    car = MountainCar()
    policy = MLPPolicy(scaled_state, 3, 2, hidden=(32,))
    D = _expert_demonstrations(car, rng, 10)  # 10 demonstrations from the valley
    bc = BehavioralCloning(alpha=1.0, k_max=100, grad_log_pi=policy.grad_log_pi)
    theta0 = policy.initial_theta(rng)
    theta = bc.optimize(D, theta0)
    assert theta.shape == theta0.shape
    assert policy.log_likelihood(theta, D.states, D.actions) > 0.5 * policy.log_likelihood(
        theta0, D.states, D.actions
    )
    success = rollout(car, policy.sampler(theta), car.valley_start, 200, 300, rng).success_rate
    assert success >= 0.9


# DAgger, SMILe and GAIL take the network as their policy unchanged: a short run of each.
@pytest.fixture
def network_setup(rng):
    car = MountainCar()
    policy = MLPPolicy(scaled_state, 3, 2, hidden=(8,))
    return car, policy, BehavioralCloning(alpha=1.0, k_max=5, grad_log_pi=policy.grad_log_pi)


def test_dagger_accepts_the_network(network_setup, rng):
    car, policy, bc = network_setup
    starts = car.valley_start(rng, 5)
    dagger = DataSetAggregation(
        car, bc, k_max=2, m=2, d=50, b=car.valley_start, expert=mountain_car_expert, policy=policy
    )
    theta = dagger.optimize(
        Demonstrations(starts, mountain_car_expert(starts), 3), policy.initial_theta(0), rng
    )
    assert np.shape(theta) == policy.theta_shape and np.all(np.isfinite(theta))


def test_smile_accepts_the_network(network_setup, rng):
    car, policy, bc = network_setup
    smile = SMILe(
        car,
        bc,
        k_max=2,
        m=2,
        d=50,
        b=car.valley_start,
        beta=0.5,
        expert=mountain_car_expert,
        policy=policy,
    )
    Ps, thetas = smile.optimize(policy.initial_theta(0), rng)
    assert len(thetas) == 2 and all(np.shape(t) == policy.theta_shape for t in thetas)


def test_gail_accepts_the_network(network_setup, rng):
    car, policy, _ = network_setup
    D = rollout(car, lambda s, r: mountain_car_expert(s), car.valley_start, 3, 60, rng)
    gail = GAIL(problem=car, b=car.valley_start, d=60, m=3, policy=policy, k_max=2)
    out = gail.optimize(D, policy.initial_theta(0), rng=rng)
    theta = getattr(out, "theta", out)
    assert np.shape(theta) == policy.theta_shape and np.all(np.isfinite(theta))
