"""Batched rollouts, demonstrations, and the Bayesian network of Figure 18.1."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest

from chapter18 import (
    Demonstrations,
    DiscreteBayesianNetwork,
    demonstration_arrays,
    mountain_car_expert,
    rollout,
)


def expert(states, rng):
    return mountain_car_expert(states)


def test_rollout_equals_a_scalar_loop(mountain_car, rng):
    starts = mountain_car.uniform_start(rng, 7)
    batch = rollout(mountain_car, expert, starts, 7, 250, rng, noisy=False)
    for i in range(7):
        s = starts[i : i + 1]
        for t in range(250):
            if mountain_car.is_terminal(s)[0]:
                assert not batch.active[i, t:].any() and np.all(batch.actions[i, t:] == -1)
                break
            assert batch.active[i, t]
            a = mountain_car_expert(s)
            assert batch.actions[i, t] == a[0]
            s = mountain_car.step(s, a)
            np.testing.assert_array_equal(batch.states[i, t + 1], s[0])
        assert batch.steps[i] == t or (t == 249 and batch.steps[i] == 250)


def test_trajectory_accessors(mountain_car, rng):
    run = rollout(mountain_car, expert, mountain_car.valley_start, 5, 400, rng)
    assert run.states.shape == (5, 401, 2) and run.actions.shape == (5, 400)
    assert run.reached_goal.all() and run.success_rate == 1.0
    n = int(run.steps.sum())
    assert run.visited_states().shape == (n, 2) and run.taken_actions().shape == (n,)
    np.testing.assert_array_equal(run.returns, -run.steps)
    # the visited states are exactly the non-terminal states at which actions were taken
    assert not mountain_car.is_terminal(run.visited_states()).any()
    final = run.states[np.arange(5), run.steps]
    assert mountain_car.is_terminal(final).all()
    for rows in (slice(2), np.array([4, 0]), run.steps > np.median(run.steps)):
        part = run.select(rows)  # a subset of the rollouts, every array cut alike
        for name in ("states", "actions", "active", "rewards"):
            np.testing.assert_array_equal(getattr(part, name), getattr(run, name)[rows])
        np.testing.assert_array_equal(part.steps, run.steps[rows])


def test_rollout_is_reproducible(mountain_car):
    a = rollout(mountain_car, expert, mountain_car.uniform_start, 4, 100, np.random.default_rng(5))
    b = rollout(mountain_car, expert, mountain_car.uniform_start, 4, 100, np.random.default_rng(5))
    np.testing.assert_array_equal(a.states, b.states)


def test_bad_rollout_inputs(mountain_car, rng):
    with pytest.raises(ValueError, match="b"):
        rollout(mountain_car, expert, lambda r, m: np.zeros((m, 3)), 2, 5, rng)
    with pytest.raises(ValueError, match="b"):
        rollout(mountain_car, expert, lambda r, m: np.zeros((m + 1, 2)), 2, 5, rng)
    with pytest.raises(ValueError, match="b"):
        rollout(mountain_car, expert, np.zeros((3, 2)), 2, 5, rng)
    with pytest.raises(ValueError, match="act"):
        rollout(mountain_car, lambda s, r: np.full(len(s), 7), mountain_car.valley_start, 2, 5, rng)
    with pytest.raises(TypeError, match="act"):
        rollout(mountain_car, "expert", mountain_car.valley_start, 2, 5, rng)
    with pytest.raises(ValueError, match="m"):
        rollout(mountain_car, expert, mountain_car.valley_start, 0, 5, rng)
    with pytest.raises(ValueError, match="d"):
        rollout(mountain_car, expert, mountain_car.valley_start, 2, 0, rng)
    with pytest.raises(TypeError, match="rng"):
        rollout(mountain_car, expert, mountain_car.valley_start, 2, 5, None)


def test_demonstrations_are_immutable_and_append_makes_new(rng):
    s, a = rng.random((4, 2)), np.array([0, 1, 2, 1])
    D = Demonstrations(s, a)
    s[0, 0] = 99.0
    assert D.states[0, 0] != 99.0
    with pytest.raises(ValueError):
        D.states[0, 0] = 1.0
    E = D.append(np.zeros((2, 2)), np.array([2, 2]))
    assert len(D) == 4 and len(E) == 6
    np.testing.assert_array_equal(E.actions, [0, 1, 2, 1, 2, 2])
    assert len(D.subset(D.actions == 1)) == 2


def test_demonstrations_keep_their_trajectories(mountain_car, rng):
    run = rollout(mountain_car, expert, mountain_car.valley_start, 4, 400, rng)
    D = run.demonstrations(3)
    np.testing.assert_array_equal(D.states, run.visited_states())
    np.testing.assert_array_equal(D.actions, run.taken_actions())
    np.testing.assert_array_equal(np.bincount(D.episode), run.steps)
    for i, (s, a) in enumerate(D.trajectories()):  # rollout i, in order, up to the goal
        np.testing.assert_array_equal(s, run.states[i, : run.steps[i]])
        np.testing.assert_array_equal(a, run.actions[i, : run.steps[i]])
    # appending numbers the new trajectories after the old ones; subsets keep their episodes
    E = D.append(run.visited_states()[:5], run.taken_actions()[:5], [0, 0, 1, 1, 1])
    np.testing.assert_array_equal(E.episode[-5:], [4, 4, 5, 5, 5])
    assert len(E.trajectories()) == 6 and len(D.append(np.zeros((1, 2)), [1]).trajectories()) == 5
    np.testing.assert_array_equal(D.subset(D.episode == 2).episode, np.full(run.steps[2], 2))
    # None is one trajectory; pairs of one episode need not be contiguous (grouped, order kept)
    assert len(Demonstrations(np.zeros((3, 2)), [0, 1, 2]).trajectories()) == 1
    F = Demonstrations(np.arange(8.0).reshape(4, 2), [0, 1, 2, 0], 3, [1, 0, 1, 0])
    np.testing.assert_array_equal(F.trajectories()[1][1], [0, 2])
    np.testing.assert_array_equal(F.trajectories()[0][0], [[2.0, 3.0], [6.0, 7.0]])


def test_bad_episodes():
    for bad, error, message in [
        ([0.5, 0], TypeError, "episode must hold integer episode numbers, got dtype float64"),
        (["a", "b"], TypeError, "episode must hold integer episode numbers"),
        ([True, False], TypeError, "episode must hold integer episode numbers, got dtype bool"),
        ([0], ValueError, "episode must have shape (2,), one episode number per pair, got (1,)"),
        ([0, -1], ValueError, "episode must hold episode numbers >= 0, found -1"),
    ]:
        with pytest.raises(error, match="^" + re.escape(message)):
            Demonstrations(np.zeros((2, 2)), [0, 1], 3, bad)
    np.testing.assert_array_equal(
        Demonstrations(np.zeros((2, 2)), [0, 1], 3, [1.0, 3.0]).episode, [1, 3]
    )


def test_bad_demonstrations():
    with pytest.raises(ValueError, match="actions"):
        Demonstrations(np.zeros((2, 2)), np.array([0, 3]))
    with pytest.raises(ValueError, match="actions"):
        Demonstrations(np.zeros((2, 2)), np.array([0]))
    with pytest.raises(ValueError, match="states"):
        Demonstrations(np.zeros(2), np.array([0, 1]))
    with pytest.raises(ValueError, match="states"):
        Demonstrations(np.array([[np.nan, 1.0]]), np.array([0]))
    with pytest.raises(ValueError, match="empty"):
        demonstration_arrays((np.zeros((0, 2)), np.zeros(0, dtype=int)))
    with pytest.raises(ValueError, match="states"):
        Demonstrations(np.zeros((2, 2)), np.array([0, 1])).append(np.zeros((1, 3)), np.array([0]))


# ------------------------------------------------------------------ Bayesian network (Fig 18.1)
@pytest.fixture
def network():
    return DiscreteBayesianNetwork(("s1", "s2", "a"), (2, 3, 2), {"a": ("s1", "s2")})


def test_fit_equals_counts(network, rng):
    data = np.stack(
        [rng.integers(0, 2, 400), rng.integers(0, 3, 400), rng.integers(0, 2, 400)], axis=1
    )
    fitted = network.fit(data)
    for i, j in itertools.product(range(2), range(3)):
        rows = data[(data[:, 0] == i) & (data[:, 1] == j)]
        np.testing.assert_allclose(
            fitted.cpts["a"][i, j], np.bincount(rows[:, 2], minlength=2) / len(rows)
        )
    np.testing.assert_allclose(fitted.cpts["s2"], np.bincount(data[:, 1], minlength=3) / 400)
    assert network.n_parameters() == 1 + 2 + 6


def test_inference_equals_brute_force(rng):
    net = DiscreteBayesianNetwork(
        ("s1", "s2", "s3", "a1", "a2"),
        (2, 2, 3, 2, 3),
        {"a1": ("s1", "s2"), "a2": ("s1", "s2", "s3")},
    )
    fitted = net.fit(np.stack([rng.integers(0, c, 300) for c in (2, 2, 3, 2, 3)], axis=1))
    cp = fitted.cpts
    # P(a2 | s1 = 1, s2 = 0) with s3 unobserved, by summing the product of CPTs by hand
    want = np.zeros(3)
    for s3 in range(3):
        for a1 in range(2):
            want += (
                cp["s1"][1] * cp["s2"][0] * cp["s3"][s3] * cp["a1"][1, 0, a1] * cp["a2"][1, 0, s3]
            )
    want /= want.sum()
    np.testing.assert_allclose(fitted.conditional(["a2"], {"s1": 1, "s2": 0}), want)
    joint = fitted.conditional(["a1", "a2"], {"s1": 0, "s2": 1, "s3": 2})
    np.testing.assert_allclose(joint, np.outer(cp["a1"][0, 1], cp["a2"][0, 1, 2]))
    assert fitted.joint().sum() == pytest.approx(1.0)


def test_ancestral_sampling_frequencies(network, rng):
    cpts = {
        "s1": np.array([0.3, 0.7]),
        "s2": np.array([0.2, 0.3, 0.5]),
        "a": np.tile([0.9, 0.1], (2, 3, 1)),
    }
    net = DiscreteBayesianNetwork(network.names, network.cardinalities, network.parents, cpts)
    x = net.sample(rng, 20000)
    np.testing.assert_allclose(
        np.bincount(x[:, 1], minlength=3) / 20000, [0.2, 0.3, 0.5], atol=0.015
    )
    np.testing.assert_allclose((x[:, 2] == 0).mean(), 0.9, atol=0.01)


def test_bad_network_inputs(network):
    with pytest.raises(ValueError, match="parents"):
        DiscreteBayesianNetwork(("a", "s"), (2, 2), {"a": ("s",)})
    with pytest.raises(ValueError, match="cardinalities"):
        DiscreteBayesianNetwork(("a", "s"), (2,), {})
    with pytest.raises(ValueError, match="data"):
        network.fit(np.zeros((3, 2), dtype=int))
    with pytest.raises(ValueError, match="data"):
        network.fit(np.array([[0, 0, 2]]))
    with pytest.raises(TypeError, match="data"):
        network.fit(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="fit"):
        network.joint()
    fitted = network.fit(np.array([[0, 0, 1], [1, 2, 0]]))
    with pytest.raises(ValueError, match="evidence"):
        fitted.conditional(["a"], {"s1": 5})
    with pytest.raises(ValueError, match="query"):
        fitted.conditional(["b"], {})
