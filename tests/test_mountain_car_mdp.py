"""The discretized mountain car: a valid, absorbing MDP whose optimal policy drives the real car."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chapter18.data.rollouts import rollout
from chapter18.problems.mountain_car import MountainCar, mountain_car_expert
from chapter18.problems.mountain_car_grid import (
    MountainCarGrid,
    grid_act,
    rollout_assigned,
    rollout_mixture,
)


@pytest.fixture(scope="module")
def grid():
    return MountainCarGrid(n_x=20, n_v=21, n_sub=3)


def test_rows_are_distributions_and_the_goal_absorbs(grid):
    T = grid.mdp.dense_T()
    assert T.shape == (grid.n_states, 3, grid.n_states)
    assert np.all(T >= 0)
    np.testing.assert_allclose(T.sum(axis=2), 1.0, atol=1e-12)
    g = grid.goal_state
    np.testing.assert_array_equal(T[g, :, g], 1.0)
    assert grid.mdp.R[g].tolist() == [0.0, 0.0, 0.0]
    assert np.all(grid.mdp.R[:g] == -1.0)
    np.testing.assert_allclose(grid.mdp.b.sum(), 1.0)


def test_transitions_follow_the_car_sample_by_sample(grid):
    # Ulam's method: T(s' | s, a) is the fraction of the cell's sample points the car's own step
    # sends to s'. Recompute one row by brute force, point by point.
    car = MountainCar()
    T = grid.mdp.dense_T()
    pts = grid.sample_points()
    for cell, a in ((0, 0), (137, 2), (grid.n_cells - 1, 2), (205, 1)):
        counts = np.zeros(grid.n_states)
        for p in pts[cell]:
            nxt = car.step(p[None, :], np.array([a]))
            counts[grid.cells(nxt)[0]] += 1
        np.testing.assert_allclose(T[cell, a], counts / len(pts[cell]), atol=1e-12)


def test_only_cells_within_one_step_of_the_line_reach_the_goal(grid):
    T = grid.mdp.dense_T()
    into_goal = T[: grid.n_cells, :, grid.goal_state].max(axis=1) > 0
    dx = grid.cell_size[0]
    x = grid.centers[:, 0]
    assert into_goal.any()
    assert np.all(x[into_goal] > grid.car.goal - grid.car.v_max - dx)
    # at full speed next to the line most of the cell gets there, and pushing right helps
    cell = grid.cells(np.array([[0.6 - dx / 4, 0.069]]))[0]
    assert T[cell, 2, grid.goal_state] >= 0.5
    assert T[cell, 2, grid.goal_state] >= T[cell, 0, grid.goal_state]


def test_noise_is_integrated_by_quadrature():
    noisy = MountainCarGrid(n_x=10, n_v=11, n_sub=2, noise_std=1e-3)
    T = noisy.mdp.dense_T()
    np.testing.assert_allclose(T.sum(axis=2), 1.0, atol=1e-12)
    # noise spreads mass: at least as many reachable cells as without
    plain = MountainCarGrid(n_x=10, n_v=11, n_sub=2).mdp.dense_T()
    assert (T > 0).sum() >= (plain > 0).sum()


def test_cells_map_states_and_the_goal(grid):
    states = np.array([[-1.2, -0.07], [0.5999, 0.07], [0.6, 0.0], [-0.5, 0.0]])
    cells = grid.cells(states)
    assert cells[0] == 0
    assert cells[1] == grid.n_cells - 1
    assert cells[2] == grid.goal_state
    i, j = divmod(int(cells[3]), grid.n_v)
    assert j == grid.n_v // 2  # v = 0 is the centre row of an odd number of speed bins


def test_valley_distribution_covers_the_start_interval(grid):
    b = grid.valley_distribution()
    support = np.flatnonzero(b)
    centers = grid.centers[support]
    assert np.all(np.abs(centers[:, 1]) < grid.cell_size[1])
    assert (
        centers[:, 0].min() > -0.6 - grid.cell_size[0]
        and centers[:, 0].max() < -0.4 + grid.cell_size[0]
    )


def test_grid_optimal_policy_drives_the_continuous_car(rng):
    grid = MountainCarGrid()  # the summary's grid
    car, act = grid.car, grid_act(grid, grid.optimal_policy())
    expert = lambda s, _r: mountain_car_expert(s)  # noqa: E731
    starts = car.valley_start(rng, 40)
    on_grid, by_expert = (rollout(car, a, starts, 40, 400, rng) for a in (act, expert))
    assert on_grid.success_rate == 1.0 and by_expert.success_rate == 1.0
    # the grid's plan is no worse than the expert of Example 18.1 in the real car
    assert on_grid.steps.mean() <= by_expert.steps.mean() + 10
    s0 = np.array([[-0.5, 0.0]])
    assert (
        rollout(car, expert, s0, 1, 1000, rng, noisy=False).steps[0] == 218
    )  # the facts file's number
    assert rollout(car, act, s0, 1, 1000, rng, noisy=False).steps[0] < 1000


def test_expected_steps_match_a_monte_carlo_estimate_on_the_grid(grid, rng):
    pi = grid.optimal_policy()
    predicted = grid.expected_steps(pi)
    traj = grid.mdp.sample_trajectories(pi, 2000, 600, rng)
    steps = (traj.states[:, :-1] != grid.goal_state).sum(axis=1)
    assert abs(steps.mean() - predicted) < 4 * steps.std() / np.sqrt(2000) + 0.5


def test_trajectories_map_demonstrations_with_the_goal_absorbing(grid, rng):
    car = MountainCar()
    tau = rollout(car, lambda s, r: mountain_car_expert(s), car.valley_start, 5, 300, rng)
    D = grid.trajectories(tau)
    assert D.states.shape == (5, 301) and D.actions.shape == (5, 300)
    for i in range(5):
        n = int(tau.steps[i])
        assert np.all(D.states[i, n:] == grid.goal_state)
        assert np.all(D.states[i, :n] != grid.goal_state)
        np.testing.assert_array_equal(D.actions[i, :n], tau.actions[i, :n])
        assert np.all(D.actions[i, n:] == 1)


def test_tile_features_are_binary_one_hot(grid):
    beta = grid.tile_features(3, 3)
    F = beta(np.arange(grid.n_states), np.zeros(grid.n_states, dtype=int))
    assert F.shape == (grid.n_states, 10) and beta.n_features == 10
    assert set(np.unique(F)) <= {0.0, 1.0}
    np.testing.assert_array_equal(F.sum(axis=1), 1.0)
    assert F[grid.goal_state, -1] == 1.0 and F[: grid.n_cells, -1].sum() == 0
    with pytest.raises(ValueError, match="states"):
        beta(np.array([grid.n_states]), np.array([0]))


def test_grid_act_samples_the_cell_rows(grid, rng):
    table = np.zeros((grid.n_states, 3))
    table[:, 2] = 1.0
    act = grid_act(grid, table)
    states = grid.centers[:50]
    assert np.all(act(states, rng) == 2)
    soft = np.full((grid.n_states, 3), 1.0 / 3)
    counts = np.bincount(
        grid_act(grid, soft)(np.repeat(states[:1], 30000, axis=0), rng), minlength=3
    )
    np.testing.assert_allclose(counts / 30000, 1.0 / 3, atol=0.015)


def test_rollout_mixture_follows_one_component_per_rollout(rng):
    car = MountainCar()
    left = lambda s, r: np.zeros(len(s), dtype=int)  # noqa: E731
    right = lambda s, r: np.full(len(s), 2)  # noqa: E731
    tau = rollout_mixture(car, [left, right], [0.25, 0.75], car.valley_start, 400, 20, rng)
    acts = tau.actions[:, :20]
    assert np.all((acts == 0).all(axis=1) | (acts == 2).all(axis=1))
    share = (acts[:, 0] == 2).mean()
    assert abs(share - 0.75) < 4 * np.sqrt(0.75 * 0.25 / 400)


def test_rollout_assigned_matches_separate_rollouts_without_noise(rng):
    car = MountainCar()
    expert = lambda s, r: mountain_car_expert(s)  # noqa: E731
    coast = lambda s, r: np.ones(len(s), dtype=int)  # noqa: E731
    starts = car.valley_start(rng, 6)
    both = rollout_assigned(
        car, [expert, coast], np.array([0, 0, 0, 1, 1, 1]), starts, 300, rng, noisy=False
    )
    alone = rollout(car, expert, starts[:3], 3, 300, rng, noisy=False)
    np.testing.assert_array_equal(both.steps[:3], alone.steps)
    np.testing.assert_allclose(both.states[:3], alone.states)
    assert np.all(~both.reached_goal[3:])  # coasting never climbs out


def test_bad_input_is_refused(grid, rng):
    with pytest.raises(ValueError, match="n_x"):
        MountainCarGrid(n_x=1)
    with pytest.raises(TypeError, match="n_sub"):
        MountainCarGrid(n_sub=2.5)
    with pytest.raises(ValueError, match="gamma"):
        MountainCarGrid(gamma=1.0)
    with pytest.raises(ValueError, match="noise_std"):
        MountainCarGrid(noise_std=-1.0)
    with pytest.raises(ValueError, match="states"):
        grid.cells(np.zeros(2))
    with pytest.raises(ValueError, match="table"):
        grid_act(grid, np.ones((grid.n_states, 3)))
    with pytest.raises(ValueError, match="lam"):
        rollout_mixture(
            MountainCar(),
            [lambda s, r: np.ones(len(s), dtype=int)],
            [0.5],
            np.zeros((3, 2)),
            3,
            5,
            rng,
        )
    with pytest.raises(ValueError, match="assignment"):
        rollout_assigned(
            MountainCar(),
            [lambda s, r: np.ones(len(s), dtype=int)],
            np.array([0, 1]),
            np.zeros((2, 2)),
            5,
            rng,
        )
    with pytest.raises(ValueError, match="fill_action"):
        grid.trajectories(
            rollout(
                MountainCar(),
                lambda s, r: np.ones(len(s), dtype=int),
                np.zeros((1, 2)) - 0.5,
                1,
                3,
                rng,
            ),
            fill_action=3,
        )


@settings(max_examples=15, deadline=None)
@given(
    n_x=st.integers(2, 8),
    n_v=st.integers(2, 8),
    n_sub=st.integers(1, 3),
    noise=st.sampled_from([0.0, 1e-3, 1e-2]),
)
def test_every_grid_is_an_absorbing_mdp(n_x, n_v, n_sub, noise):
    grid = MountainCarGrid(n_x=n_x, n_v=n_v, n_sub=n_sub, noise_std=noise)
    T = grid.mdp.dense_T()
    assert np.all(T >= 0)
    np.testing.assert_allclose(T.sum(axis=2), 1.0, atol=1e-12)
    np.testing.assert_array_equal(T[grid.goal_state, :, grid.goal_state], 1.0)
    np.testing.assert_allclose(grid.valley_distribution().sum(), 1.0)
