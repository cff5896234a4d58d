"""The sparse grid world: transitions by hand, dense equivalence, max-ent IRL on it."""

from __future__ import annotations

import numpy as np
import pytest

from chapter18 import GridWorld, MaximumEntropyIRL
from chapter18.problems.grid_world import random_terrain
from chapter18.problems.mdp import DynamicProgrammingRL, TabularPolicy


@pytest.fixture(scope="module")
def small():
    terrain = np.array([[0, 1, 1, 2, 2], [0, 0, 1, 2, 2], [3, 3, 1, 1, 0], [3, 3, 0, 0, 0]])
    return GridWorld(terrain, phi_true=[-0.5, 0.0, 1.0, 0.4])


def test_shape_and_sparsity(small):
    assert small.is_sparse and small.T.shape == (20 * 5, 20)
    np.testing.assert_allclose(np.asarray(small.T.sum(axis=1)).ravel(), 1.0)
    assert small.T.nnz <= 20 * (4 * 3 + 1)


def test_transitions_by_hand(small):
    T = small.dense_T()
    N, _E, S_, _W, STAY = range(5)
    # corner (0, 0): north bumps (0.8 stay), slips east 0.1 to (0, 1), west 0.1 into the wall (stay)
    assert T[0, N, 0] == pytest.approx(0.9) and T[0, N, 1] == pytest.approx(0.1)
    # interior (1, 2) = state 7 going south: 0.8 to (2, 2), 0.1 to (1, 3) and (1, 1)
    assert (
        T[7, S_, 12] == pytest.approx(0.8)
        and T[7, S_, 8] == pytest.approx(0.1)
        and T[7, S_, 6] == pytest.approx(0.1)
    )
    np.testing.assert_array_equal(T[:, STAY], np.eye(20))
    np.testing.assert_allclose(
        small.R[:, 0], np.array([-0.5, 0.0, 1.0, 0.4])[small.terrain.ravel()]
    )


def test_dense_and_sparse_grid_agree(small):
    dense = small.to_dense()
    for a, b in zip(small.soft_value_iteration(), dense.soft_value_iteration(), strict=False):
        np.testing.assert_allclose(a, b, atol=1e-12)
    pi = small.optimal_policy()
    np.testing.assert_array_equal(pi, dense.optimal_policy())
    np.testing.assert_allclose(
        small.discounted_visitation(pi, depth=12),
        dense.discounted_visitation(pi, depth=12),
        atol=1e-14,
    )


def test_max_entropy_gradient_is_the_same_on_sparse_and_dense(small, rng):
    F = small.features()

    def grad_R(phi, s, a):
        return F[np.asarray(s)]

    policy = TabularPolicy(small.n_states, small.n_actions)
    D = small.sample_trajectories(small.optimal_policy(), 30, 10, rng)
    phi = np.array([0.1, 0.2, -0.3, 0.0])
    grads = []
    for mdp in (small, small.to_dense()):
        RL = DynamicProgrammingRL(mdp, lambda s, a: F[np.asarray(s)], soft=True)
        irl = MaximumEntropyIRL(mdp, None, 10, policy, policy.probability, grad_R, RL, 0.01, 2)
        grads.append(irl.gradient(D, phi, RL(phi)))
    np.testing.assert_allclose(grads[0], grads[1], atol=1e-10)


def test_random_terrain_and_bad_input():
    t = random_terrain(7, 9, 3, 4, np.random.default_rng(0))
    assert t.shape == (7, 9) and set(np.unique(t)) <= {0, 1, 2}
    assert np.all(t[:4, :4] == t[0, 0])
    with pytest.raises(ValueError, match="terrain"):
        GridWorld(np.array([[0, 5]]), phi_true=[0.0, 1.0])
    with pytest.raises(ValueError, match="p_intended"):
        GridWorld(np.zeros((2, 2), dtype=int), phi_true=[0.0], p_intended=2.0)
    big = GridWorld.random(100, 100)
    assert big.n_states == 10_000 and big.is_sparse
