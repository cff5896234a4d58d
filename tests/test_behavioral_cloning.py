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
    mountain_car_expert,
    mountain_car_features,
    rollout,
)

COST = np.array([[0, 1, 2], [1, 0, 1], [2, 1, 0]])  # |a_true - a_pred| over -1, 0, +1 (Ex. 18.2)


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
        g = np.mean([policy.grad_log_pi(theta, actions[i : i + 1], states[i : i + 1])[0]
                     for i in range(len(actions))], axis=0)
        theta = theta + 0.5 * g
    np.testing.assert_allclose(bc.optimize(demos, np.zeros((3, 7))), theta, atol=1e-12)


def test_bc_increases_the_log_likelihood(policy, demos):
    states, actions = demos
    bc = BehavioralCloning(0.5, 60, policy.grad_log_pi)
    history = list(bc.iterates(demos, np.zeros((3, 7))))
    assert [it.k for it in history] == list(range(1, 61))
    lls = [policy.log_likelihood(it.theta, states, actions) for it in history]
    start = policy.log_likelihood(np.zeros((3, 7)), states, actions)
    assert lls[0] > start
    assert np.all(np.diff(lls) > -1e-9)  # concave objective, small step: monotone ascent
    assert lls[-1] > start + 0.3 * abs(start)


def test_bc_records_are_the_books_steps(policy, demos):
    states, actions = demos
    bc = BehavioralCloning(0.5, 4, policy.grad_log_pi)
    theta = np.zeros((3, 7))
    for it in bc.iterates(demos, theta):
        grad = policy.grad_log_pi(theta, actions, states).mean(axis=0)
        assert it.gradient_norm == pytest.approx(np.linalg.norm(grad))
        np.testing.assert_allclose(it.theta, theta + 0.5 * grad, atol=1e-12)
        theta = it.theta
    np.testing.assert_array_equal(bc.optimize(demos, np.zeros((3, 7))), theta)
    longer = list(BehavioralCloning(0.5, 80, policy.grad_log_pi).iterates(demos, theta))
    assert longer[-1].gradient_norm < 0.5 * longer[0].gradient_norm  # ascent flattens out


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


def test_cost_sensitive_gradient_and_descent(policy, demos, rng):
    cs = CostSensitiveClassification(0.5, 1, policy, COST)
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
    long = CostSensitiveClassification(1.0, 100, policy, COST)
    assert long.expected_cost(demos, long.optimize(demos, theta)) < cs.expected_cost(demos, theta)


def test_cost_sensitive_iterates_descend_and_optimize_is_the_last(policy, demos, rng):
    cs = CostSensitiveClassification(1.0, 30, policy, COST)
    theta = rng.normal(size=(3, 7)) * 0.3
    history = list(cs.iterates(demos, theta))
    assert [it.k for it in history] == list(range(1, 31))
    costs = [cs.expected_cost(demos, it.theta) for it in history]
    assert costs[-1] < costs[0] < cs.expected_cost(demos, theta)
    np.testing.assert_array_equal(cs.optimize(demos, theta), history[-1].theta)


def test_cost_sensitive_callable_cost_equals_matrix(policy, demos):
    C = COST
    by_matrix = CostSensitiveClassification(1.0, 5, policy, C).optimize(demos, np.zeros((3, 7)))
    by_callable = CostSensitiveClassification(1.0, 5, policy, lambda s, a: C[a]).optimize(
        demos, np.zeros((3, 7)))
    np.testing.assert_allclose(by_matrix, by_callable)


def test_bad_cost_sensitive_inputs(policy):
    with pytest.raises(ValueError, match="cost"):
        CostSensitiveClassification(1.0, 5, policy, np.ones((3, 2)))
    with pytest.raises(TypeError, match="policy"):
        CostSensitiveClassification(1.0, 5, object(), COST)
    with pytest.raises(ValueError, match="alpha"):
        CostSensitiveClassification(-1.0, 5, policy, COST)


# ------------------------------------------------------------------ Section 18.1's figures
def _expert_run(mc, rng, m, d=300, noisy=True):
    expert = lambda s, r: mountain_car_expert(s)  # noqa: E731
    return rollout(mc, expert, mc.uniform_start, m, d, rng, noisy=noisy)


def test_example_18_1_figure_shows_the_demonstrations_and_the_fitted_table(rng):
    from chapter18 import DiscreteConditionalPolicy, StateBinning, book_style
    from chapter18.plotting.cloning import example_18_1_figure

    mc = MountainCar()
    demos = _expert_run(mc, rng, 3)
    binning = StateBinning((mc.x_min, mc.v_min), (mc.x_max, mc.v_max), (4, 5))
    table = DiscreteConditionalPolicy.fit(binning, demos.visited_states(), demos.taken_actions(), 3)
    with book_style():
        fig = example_18_1_figure(demos, table)
    left, right = fig.axes[:2]
    n = len(demos.taken_actions())
    assert left.get_title() == f"3 expert rollouts ({n} state-action pairs)"
    assert f"4 × 5 bins, {100 * table.coverage:.0f}% with data" in right.get_title()
    mesh = right.collections[0]  # the covered bins, P(a = +1 | s); uncovered ones masked
    uncovered = ~table.covered_cells.reshape(4, 5).T  # rows: speed bins
    np.testing.assert_array_equal(mesh.get_array().mask.ravel(), uncovered.ravel())


def test_mountain_car_figure_marks_the_start_the_turns_and_the_goal(rng):
    from chapter18 import book_style
    from chapter18.plotting.cloning import mountain_car_figure

    mc = MountainCar()
    expert = lambda s, r: mountain_car_expert(s)  # noqa: E731
    run = rollout(mc, expert, np.array([[-0.5, 0.0]]), 1, 400, rng, noisy=False)
    with book_style():
        fig = mountain_car_figure(mc, run)
    labels = [t.get_text() for t in fig.axes[0].texts if t.get_text()]  # (arrows are empty texts)
    assert labels == ["t = 0", "t = 40", "t = 96", "t = 177", "t = 218"]  # turns: v changes sign
    assert "218 steps" in fig.axes[1].get_title()


def test_cascading_errors_figure_draws_failures_first_and_the_rows_as_bars(rng):
    from chapter18 import DiscreteConditionalPolicy, StateBinning, book_style
    from chapter18.plotting.cloning import cascading_errors_figure

    mc = MountainCar()
    demos = _expert_run(mc, rng, 2)
    binning = StateBinning((mc.x_min, mc.v_min), (mc.x_max, mc.v_max), 10)
    table = DiscreteConditionalPolicy.fit(binning, demos.visited_states(), demos.taken_actions(), 3)
    shown = rollout(mc, lambda s, r: mountain_car_expert(s), mc.uniform_start, 12, 90, rng)
    n_fail = int((~shown.reached_goal).sum())
    assert 2 <= n_fail <= 10  # both kinds, so the order is tested
    rows = {"a": dict(cloned=0.5, expert=1.0, entered=0.25),
            "b": dict(cloned=0.75, expert=0.5, entered=1.0)}
    with book_style():
        fig = cascading_errors_figure(table, shown, "here", rows, n_lines=4)
    left, right = fig.axes[:2]
    styles = [line.get_linestyle() for line in left.lines]  # dashed: a rollout that failed
    assert styles == ["--", "--", "-", "-"]
    heights = [bar.get_height() for bar in right.patches]
    assert heights == [0.5, 0.75, 1.0, 0.5, 0.25, 1.0]  # per series, one bar per row


def test_bayes_net_figure_counts_the_policy_factors_and_draws_both_networks(rng):
    from chapter18 import DiscreteBayesianNetwork, book_style
    from chapter18.plotting.cloning import bayes_net_figure, policy_maps_figure

    net = DiscreteBayesianNetwork(("s1", "s2", "a1"), (3, 2, 3), {"a1": ("s1", "s2")})
    truth = net.fit(np.stack([rng.integers(0, c, 200) for c in (3, 2, 3)], axis=1))
    learned = net.fit(truth.sample(rng, 50))
    cases = [({"s1": 0}, "a1", "a1 | s1 = 0")]
    with book_style():
        fig = bayes_net_figure(truth, learned, {"s1": (0, 1), "s2": (1, 1), "a1": (0.5, 0)}, cases,
                               {"a1": ("l", "m", "r")}, 50)
        uniform = lambda S: np.full((len(S), 3), 1 / 3)  # noqa: E731
        maps = policy_maps_figure({"one": uniform, "two": uniform})
    assert "policy factors: 12 parameters" in fig.axes[0].get_title()  # (3 - 1) * 3 * 2
    heights = [bar.get_height() for bar in fig.axes[1].patches]
    np.testing.assert_allclose(heights[:3], truth.conditional(["a1"], {"s1": 0}))
    np.testing.assert_allclose(heights[3:], learned.conditional(["a1"], {"s1": 0}))
    assert [ax.get_title() for ax in maps.axes[:2]] == ["one", "two"]
    np.testing.assert_allclose(maps.axes[0].collections[0].get_array(), 1 / 3)
