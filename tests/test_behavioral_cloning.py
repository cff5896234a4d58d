"""Algorithm 18.1 and cost-sensitive classification (Exercise 18.2)."""

from __future__ import annotations

import numpy as np
import pytest

from chapter18 import (
    BehavioralCloning,
    CostSensitiveClassification,
    Demonstrations,
    MountainCar,
    SoftmaxPolicy,
    mountain_car_cost,
    mountain_car_expert,
    mountain_car_features,
    rollout,
)


@pytest.fixture
def policy():
    return SoftmaxPolicy(mountain_car_features, 3, 7)


@pytest.fixture
def demos(rng):
    mc = MountainCar()
    run = rollout(mc, lambda s, r: mountain_car_expert(s), mc.uniform_start, 6, 200, rng)
    states = run.visited_states()
    actions = run.taken_actions().copy()
    flip = rng.random(actions.size) < 0.2  # some label noise so the optimum is interior
    actions[flip] = rng.integers(0, 3, flip.sum())
    return states, actions


def test_bc_matches_the_books_loop_over_pairs(policy, demos):
    states, actions = demos
    bc = BehavioralCloning(0.5, 3, policy.grad_log_pi)
    theta = np.zeros((3, 7))
    for _ in range(3):  # the book: theta += alpha * mean(grad log pi(theta, a, s) for (s, a) in D)
        g = np.mean([policy.grad_log_pi(theta, actions[i : i + 1], states[i : i + 1])[0] for i in range(len(actions))], axis=0)
        theta = theta + 0.5 * g
    np.testing.assert_allclose(bc.optimize(demos, np.zeros((3, 7))), theta, atol=1e-12)


def test_bc_increases_the_log_likelihood(policy, demos):
    states, actions = demos
    bc = BehavioralCloning(0.5, 60, policy.grad_log_pi)
    lls = [policy.log_likelihood(t, states, actions) for t in bc.iterates(demos, np.zeros((3, 7)))]
    start = policy.log_likelihood(np.zeros((3, 7)), states, actions)
    assert lls[0] > start
    assert np.all(np.diff(lls) > -1e-9)  # concave objective, small step: monotone ascent
    assert lls[-1] > start + 0.3 * abs(start)


def test_bc_mutates_nothing(policy, demos):
    states, actions = demos
    s0, a0 = states.copy(), actions.copy()
    theta = np.ones((3, 7))
    t0 = theta.copy()
    out = BehavioralCloning(1.0, 5, policy.grad_log_pi).optimize((states, actions), theta)
    np.testing.assert_array_equal(states, s0)
    np.testing.assert_array_equal(actions, a0)
    np.testing.assert_array_equal(theta, t0)
    assert out is not theta and not np.shares_memory(out, theta)
    D = Demonstrations(states, actions)
    BehavioralCloning(1.0, 5, policy.grad_log_pi).optimize(D, theta)
    np.testing.assert_array_equal(D.states, s0)


def test_bc_clones_the_expert(policy, rng):
    mc = MountainCar()
    run = rollout(mc, lambda s, r: mountain_car_expert(s), mc.uniform_start, 10, 300, rng)
    D = (run.visited_states(), run.taken_actions())
    theta = BehavioralCloning(2.0, 300, policy.grad_log_pi).optimize(D, policy.initial_theta())
    test = mc.uniform_start(rng, 2000)
    test = test[np.abs(test[:, 1]) > 1e-3]
    agree = (policy.probabilities(theta, test).argmax(axis=1) == mountain_car_expert(test)).mean()
    assert agree > 0.98


@pytest.mark.parametrize("alpha", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_alpha(policy, alpha):
    with pytest.raises(ValueError, match="alpha"):
        BehavioralCloning(alpha, 10, policy.grad_log_pi)


def test_bad_bc_inputs(policy, demos):
    states, actions = demos
    with pytest.raises(TypeError, match="alpha"):
        BehavioralCloning("1", 10, policy.grad_log_pi)
    for k in (0, -3):
        with pytest.raises(ValueError, match="k_max"):
            BehavioralCloning(1.0, k, policy.grad_log_pi)
    for k in (1.5, True):
        with pytest.raises(TypeError, match="k_max"):
            BehavioralCloning(1.0, k, policy.grad_log_pi)
    with pytest.raises(TypeError, match="grad_log_pi"):
        BehavioralCloning(1.0, 10, np.zeros(3))
    bc = BehavioralCloning(1.0, 2, policy.grad_log_pi)
    theta = np.zeros((3, 7))
    with pytest.raises(ValueError, match="empty"):
        bc.optimize((np.zeros((0, 2)), np.zeros(0, dtype=int)), theta)
    with pytest.raises(ValueError, match="states"):
        bc.optimize((np.full((2, 2), np.nan), np.array([0, 1])), theta)
    with pytest.raises(ValueError, match="states"):
        bc.optimize((np.zeros(4), np.array([0, 1])), theta)
    with pytest.raises(ValueError, match="actions"):
        bc.optimize((states, actions[:-1]), theta)
    with pytest.raises(ValueError, match="actions"):
        bc.optimize((states[:2], np.array([0, 3])), theta)
    with pytest.raises(ValueError, match="actions"):
        bc.optimize((states[:2], np.array([0, -1])), theta)
    with pytest.raises(TypeError, match="actions"):
        bc.optimize((states[:2], np.array([0.5, 1.0])), theta)
    with pytest.raises(TypeError, match="D"):
        bc.optimize([states, actions, 1], theta)
    with pytest.raises(ValueError, match="theta"):
        bc.optimize(demos, np.full((3, 7), np.nan))
    wrong = BehavioralCloning(1.0, 2, lambda th, a, s: np.zeros((len(a), 2)))
    with pytest.raises(ValueError, match="grad_log_pi"):
        wrong.optimize(demos, theta)


def test_mountain_car_cost_matrix():
    np.testing.assert_array_equal(mountain_car_cost(), [[0, 1, 2], [1, 0, 1], [2, 1, 0]])


def test_cost_sensitive_gradient_and_descent(policy, demos, rng):
    cs = CostSensitiveClassification(0.5, 1, policy, mountain_car_cost())
    theta = rng.normal(size=(3, 7)) * 0.3
    # one step of size alpha equals theta - alpha * numerical gradient of the expected cost
    eps = 1e-6
    fd = np.zeros((3, 7))
    for j in np.ndindex(3, 7):
        tp, tm = theta.copy(), theta.copy()
        tp[j] += eps
        tm[j] -= eps
        fd[j] = (cs.expected_cost(demos, tp) - cs.expected_cost(demos, tm)) / (2 * eps)
    np.testing.assert_allclose(cs.optimize(demos, theta), theta - 0.5 * fd, atol=1e-7)
    long = CostSensitiveClassification(1.0, 100, policy, mountain_car_cost())
    assert long.expected_cost(demos, long.optimize(demos, theta)) < cs.expected_cost(demos, theta)


def test_cost_sensitive_callable_cost_equals_matrix(policy, demos):
    C = mountain_car_cost()
    by_matrix = CostSensitiveClassification(1.0, 5, policy, C).optimize(demos, np.zeros((3, 7)))
    by_callable = CostSensitiveClassification(1.0, 5, policy, lambda s, a: C[a]).optimize(demos, np.zeros((3, 7)))
    np.testing.assert_allclose(by_matrix, by_callable)


def test_bad_cost_sensitive_inputs(policy):
    with pytest.raises(ValueError, match="cost"):
        CostSensitiveClassification(1.0, 5, policy, np.ones((3, 2)))
    with pytest.raises(TypeError, match="policy"):
        CostSensitiveClassification(1.0, 5, object(), mountain_car_cost())
    with pytest.raises(ValueError, match="alpha"):
        CostSensitiveClassification(-1.0, 5, policy, mountain_car_cost())
