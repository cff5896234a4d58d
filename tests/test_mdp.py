"""The discrete MDP toolkit: dynamic programs against loop translations, closed forms, sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from chapter18 import DiscreteMDP, occupancy_measures, soft_value_iteration
from chapter18.problems.mdp import DynamicProgrammingRL, TabularPolicy, feature_table, greedy_policy


def random_mdp(rng, S=5, A=3, sparse_rows=False):
    T = rng.random((S, A, S))
    if sparse_rows:
        T *= rng.random((S, A, S)) < 0.4
        T[:, :, 0] += 1e-3  # keep every row non-empty
    T /= T.sum(axis=2, keepdims=True)
    return T, rng.normal(size=(S, A))


# --------------------------------------------------------------------------- loop translations


def soft_vi_loops(T, R, gamma, H):
    """Ziebart's recursion written state by state (the independent reference)."""
    S, A = R.shape
    V = np.zeros((H, S))
    Q = np.zeros((H, S, A))
    for t in reversed(range(H)):
        for s in range(S):
            for a in range(A):
                cont = 0.0 if t == H - 1 else sum(T[s, a, s2] * V[t + 1, s2] for s2 in range(S))
                Q[t, s, a] = R[s, a] + gamma * cont
            V[t, s] = math.log(sum(math.exp(Q[t, s, a]) for a in range(A)))
    pi = np.exp(Q - V[:, :, None])
    return V, Q, pi


def occupancy_loops(T, pi, b, gamma):
    H, S, A = pi.shape
    D = np.zeros((H + 1, S))
    D[0] = b
    for t in range(H):
        for s2 in range(S):
            D[t + 1, s2] = sum(
                D[t, s] * pi[t, s, a] * T[s, a, s2] for s in range(S) for a in range(A)
            )
    return D, sum(gamma**t * D[t] for t in range(H + 1))


# --------------------------------------------------------------------------- the two fixed APIs


def test_soft_value_iteration_matches_loop_translation(rng):
    T, R = random_mdp(rng)
    V, Q, pi = soft_value_iteration(T, R, 0.9, 6)
    V0, Q0, pi0 = soft_vi_loops(T, R, 0.9, 6)
    assert V.shape == (6, 5) and Q.shape == (6, 5, 3) and pi.shape == (6, 5, 3)
    np.testing.assert_allclose(V, V0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(Q, Q0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pi, pi0, rtol=1e-12, atol=1e-12)


def test_soft_value_iteration_conventions(rng):
    T, R = random_mdp(rng, S=6, A=4)
    V, Q, pi = soft_value_iteration(T, R, 0.8, 5)
    np.testing.assert_array_equal(Q[-1], R)  # no continuation value at the last step
    np.testing.assert_allclose(pi.sum(axis=2), 1.0, atol=1e-12)
    assert np.all(pi > 0)
    np.testing.assert_allclose(V, np.log(np.exp(Q).sum(axis=2)), atol=1e-12)
    np.testing.assert_allclose(Q[:-1], R + 0.8 * np.einsum("sat,ht->hsa", T, V[1:]), atol=1e-12)


def test_state_reward_is_broadcast_over_actions(rng):
    T, _ = random_mdp(rng)
    r = rng.normal(size=5)
    a = soft_value_iteration(T, r, 0.9, 4)
    b = soft_value_iteration(T, np.repeat(r[:, None], 3, axis=1), 0.9, 4)
    for x, y in zip(a, b, strict=False):
        np.testing.assert_array_equal(x, y)


def test_large_rewards_stay_finite_and_exact():
    # |R| ~ 1e3 takes the max-shifted log-sum-exp; it must agree with a shifted reference.
    rng = np.random.default_rng(3)
    T, R = random_mdp(rng, S=4, A=3)
    R = 1e3 * R
    V, Q, pi = soft_value_iteration(T, R, 0.95, 8)
    assert np.all(np.isfinite(V)) and np.all(np.isfinite(pi))
    from scipy.special import logsumexp

    np.testing.assert_allclose(V, logsumexp(Q, axis=2), rtol=1e-13)
    np.testing.assert_allclose(pi.sum(axis=2), 1.0, atol=1e-12)


def test_occupancy_matches_loop_translation(rng):
    T, R = random_mdp(rng)
    _, _, pi = soft_value_iteration(T, R, 0.9, 5)
    b = rng.dirichlet(np.ones(5))
    D, D_cum = occupancy_measures(T, pi, b, 0.9)
    D0, D_cum0 = occupancy_loops(T, pi, b, 0.9)
    assert D.shape == (6, 5)
    np.testing.assert_allclose(D, D0, atol=1e-14)
    np.testing.assert_allclose(D_cum, D_cum0, atol=1e-14)


@pytest.mark.parametrize("gamma", [1.0, 0.9, 0.5])
def test_occupancy_sums(rng, gamma):
    T, R = random_mdp(rng, S=7, A=2)
    H = 9
    _, _, pi = soft_value_iteration(T, R, gamma, H)
    D, D_cum = occupancy_measures(T, pi, np.full(7, 1 / 7), gamma)
    np.testing.assert_allclose(D.sum(axis=1), 1.0, atol=1e-12)
    expected = H + 1 if gamma == 1.0 else (1 - gamma ** (H + 1)) / (1 - gamma)
    assert D_cum.sum() == pytest.approx(expected, rel=1e-12)


@settings(max_examples=25, deadline=None)
@given(
    S=st.integers(1, 6),
    A=st.integers(1, 4),
    H=st.integers(1, 7),
    seed=st.integers(0, 2**16),
    gamma=st.sampled_from([0.3, 0.9, 1.0]),
)
def test_soft_policy_rows_and_occupancy_mass_property(S, A, H, seed, gamma):
    rng = np.random.default_rng(seed)
    T, R = random_mdp(rng, S, A)
    _, _, pi = soft_value_iteration(T, 5 * R, gamma, H)
    np.testing.assert_allclose(pi.sum(axis=2), 1.0, atol=1e-12)
    _D, D_cum = occupancy_measures(T, pi, rng.dirichlet(np.ones(S)), gamma)
    expected = H + 1 if gamma == 1.0 else (1 - gamma ** (H + 1)) / (1 - gamma)
    assert D_cum.sum() == pytest.approx(expected, rel=1e-10)


def test_sparse_transition_gives_the_same_numbers(rng):
    T, R = random_mdp(rng, S=8, A=3, sparse_rows=True)
    Ts = sp.csr_array(T.reshape(24, 8))
    dense, sparse = soft_value_iteration(T, R, 0.9, 7), soft_value_iteration(Ts, R, 0.9, 7)
    for a, b in zip(dense, sparse, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-13)
    pi = soft_value_iteration(T, R, 0.9, 7)[2]
    b0 = np.full(8, 1 / 8)
    dense, sparse = occupancy_measures(T, pi, b0, 0.9), occupancy_measures(Ts, pi, b0, 0.9)
    for a, b in zip(dense, sparse, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-14)


def test_inputs_are_not_mutated(rng):
    T, R = random_mdp(rng)
    T0, R0 = T.copy(), R.copy()
    _, _, pi = soft_value_iteration(T, R, 0.9, 4)
    pi0 = pi.copy()
    b = np.full(5, 0.2)
    occupancy_measures(T, pi, b, 0.9)
    np.testing.assert_array_equal(T, T0)
    np.testing.assert_array_equal(R, R0)
    np.testing.assert_array_equal(pi, pi0)
    np.testing.assert_array_equal(b, np.full(5, 0.2))


# --------------------------------------------------------------------------- bad input


def test_bad_inputs_name_the_argument(rng):
    T, R = random_mdp(rng)
    bad_T = T.copy()
    bad_T[1, 2] *= 1.1
    with pytest.raises(ValueError, match=r"T rows must sum to 1: T\(\. \| s=1, a=2\)"):
        soft_value_iteration(bad_T, R, 0.9, 3)
    neg = T.copy()
    neg[0, 0, 0] = -0.1
    neg[0, 0, 1] += 0.1
    with pytest.raises(ValueError, match="T must contain non-negative"):
        DiscreteMDP(neg, R, 0.9)
    nan_T = T.copy()
    nan_T[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="T must contain only finite"):
        soft_value_iteration(nan_T, R, 0.9, 3)
    with pytest.raises(ValueError, match=r"T must have shape \(S, A, S\)"):
        soft_value_iteration(T[:, :, :4], R, 0.9, 3)
    with pytest.raises(ValueError, match="sparse matrix must have shape"):
        soft_value_iteration(sp.csr_array(np.ones((7, 5)) / 5), R, 0.9, 3)
    with pytest.raises(ValueError, match="R must have shape"):
        soft_value_iteration(T, R[:, :2], 0.9, 3)
    with pytest.raises(ValueError, match="R must contain only finite"):
        soft_value_iteration(T, np.full((5, 3), np.nan), 0.9, 3)
    with pytest.raises(ValueError, match="horizon"):
        soft_value_iteration(T, R, 0.9, 0)
    with pytest.raises(TypeError, match="horizon"):
        soft_value_iteration(T, R, 0.9, 2.5)
    for g in (0.0, -0.5, 1.5, np.nan):
        with pytest.raises(ValueError, match="gamma"):
            soft_value_iteration(T, R, g, 3)
    pi = soft_value_iteration(T, R, 0.9, 3)[2]
    with pytest.raises(ValueError, match="b must be a probability distribution"):
        occupancy_measures(T, pi, np.full(5, 0.3), 0.9)
    with pytest.raises(ValueError, match="b must have length 5"):
        occupancy_measures(T, pi, np.full(4, 0.25), 0.9)
    with pytest.raises(ValueError, match=r"pi must be time-indexed"):
        occupancy_measures(T, pi[0], np.full(5, 0.2), 0.9)
    with pytest.raises(ValueError, match="pi rows"):
        occupancy_measures(T, 2 * pi, np.full(5, 0.2), 0.9)
    with pytest.raises(ValueError, match="b must be a probability distribution"):
        DiscreteMDP(T, R, 0.9, b=np.array([1.0, 1.0, 0, 0, 0]))


# --------------------------------------------------------------------------- DiscreteMDP methods


def test_value_iteration_policy_evaluation_and_greedy_agree(rng):
    T, R = random_mdp(rng, S=6, A=3)
    mdp = DiscreteMDP(T, R, 0.9)
    V, Q = mdp.value_iteration()
    pi = greedy_policy(Q)
    np.testing.assert_allclose(mdp.policy_evaluation(pi), V, atol=1e-8)
    np.testing.assert_allclose(V, (R + 0.9 * T @ V).max(axis=1), atol=1e-9)  # Bellman optimality
    # finite horizon: H steps of backups from zero, Q_{H-1} = R
    Vh, Qh = mdp.value_iteration(horizon=4)
    np.testing.assert_array_equal(Qh[-1], R)
    np.testing.assert_allclose(Vh[0], Qh[0].max(axis=1))


def test_value_iteration_gamma_one_needs_absorption():
    T = np.zeros((2, 1, 2))
    T[:, 0, 1] = 1.0  # state 1 absorbing
    mdp = DiscreteMDP(T, np.array([[1.0], [0.0]]), 1.0)
    np.testing.assert_allclose(mdp.value_iteration()[0], [1.0, 0.0])
    loop = DiscreteMDP(T, np.array([[1.0], [1.0]]), 1.0)  # reward forever: no fixed point
    with pytest.raises(ValueError, match="did not converge"):
        loop.value_iteration(k_max=50)
    with pytest.raises(ValueError, match="gamma must be < 1"):
        mdp.soft_value_iteration()


def test_greedy_policy_ties_go_to_the_lowest_action():
    Q = np.array([[1.0, 1.0, 0.5], [0.0, 2.0, 2.0 + 1e-12], [3.0, 1.0, 3.0]])
    np.testing.assert_array_equal(greedy_policy(Q).argmax(axis=1), [0, 1, 0])


def test_infinite_soft_value_iteration_is_a_fixed_point(rng):
    T, R = random_mdp(rng, S=6, A=3)
    mdp = DiscreteMDP(T, R, 0.85)
    V, _Q, pi = mdp.soft_value_iteration(tol=1e-12)
    np.testing.assert_allclose(V, np.log(np.exp(R + 0.85 * T @ V).sum(axis=1)), atol=1e-10)
    np.testing.assert_allclose(pi.sum(axis=1), 1.0, atol=1e-12)
    # a long finite horizon approaches the infinite one at the first step
    Vh = mdp.soft_value_iteration(horizon=250)[0]
    np.testing.assert_allclose(Vh[0], V, atol=1e-9)


def test_discounted_visitation_and_feature_expectations(rng):
    T, R = random_mdp(rng, S=6, A=3)
    mdp = DiscreteMDP(T, R, 0.9)
    pi = rng.dirichlet(np.ones(3), size=6)
    x = mdp.discounted_visitation(pi)
    assert x.sum() == pytest.approx(10.0)
    x40 = mdp.discounted_visitation(pi, depth=400)
    np.testing.assert_allclose(x40, x, atol=1e-12)
    x3 = mdp.discounted_visitation(pi, depth=3)
    D = mdp.state_visitations(pi, 2)
    np.testing.assert_allclose(x3, D[0] + 0.9 * D[1] + 0.81 * D[2])
    # expected return is the reward's "feature expectation"
    F = R[:, :, None]
    assert mdp.feature_expectations(pi, F)[0] == pytest.approx(mdp.b @ mdp.policy_evaluation(pi))
    # a time-indexed constant policy gives the same depth-d answer
    piH = np.broadcast_to(pi, (5, 6, 3))
    np.testing.assert_allclose(
        mdp.feature_expectations(piH, F, depth=5), mdp.feature_expectations(pi, F, depth=5)
    )


def test_dense_and_sparse_mdps_agree(rng):
    T, R = random_mdp(rng, S=9, A=4, sparse_rows=True)
    dense = DiscreteMDP(T, R, 0.9)
    sparse = dense.to_sparse()
    assert sparse.is_sparse and not dense.is_sparse
    np.testing.assert_allclose(sparse.dense_T(), T)
    np.testing.assert_allclose(dense.value_iteration()[0], sparse.value_iteration()[0], atol=1e-12)
    for a, b in zip(dense.soft_value_iteration(), sparse.soft_value_iteration(), strict=False):
        np.testing.assert_allclose(a, b, atol=1e-12)
    pi = dense.soft_value_iteration()[2]
    np.testing.assert_allclose(
        dense.policy_evaluation(pi), sparse.policy_evaluation(pi), atol=1e-10
    )
    np.testing.assert_allclose(
        dense.discounted_visitation(pi), sparse.discounted_visitation(pi), atol=1e-10
    )
    np.testing.assert_allclose(
        dense.discounted_visitation(pi, depth=7),
        sparse.discounted_visitation(pi, depth=7),
        atol=1e-14,
    )
    np.testing.assert_allclose(
        dense.policy_transition(pi), sparse.policy_transition(pi).toarray(), atol=1e-15
    )


def test_sampled_next_states_follow_T(rng):
    T, R = random_mdp(rng, S=4, A=2, sparse_rows=True)
    for mdp in (DiscreteMDP(T, R, 0.9), DiscreteMDP(T, R, 0.9).to_sparse()):
        n = 40_000
        s = np.full(n, 2)
        a = np.full(n, 1)
        freq = np.bincount(mdp.sample_next_states(s, a, rng), minlength=4) / n
        # 5 standard errors of a binomial proportion
        se = np.sqrt(T[2, 1] * (1 - T[2, 1]) / n)
        assert np.all(np.abs(freq - T[2, 1]) <= 5 * se + 1e-12)
        assert np.all(freq[T[2, 1] == 0] == 0)


def test_rollout_feature_expectations_converge_to_exact(rng):
    T, R = random_mdp(rng, S=5, A=3)
    mdp = DiscreteMDP(T, R, 0.9)
    pi = rng.dirichlet(np.ones(3), size=5)
    F = (rng.random((5, 3, 2)) < 0.5).astype(float)
    exact = mdp.feature_expectations(pi, F, depth=15)
    tr = mdp.sample_trajectories(pi, 20_000, 15, rng)
    s, a = tr.pairs()
    per = np.einsum("mdk,d->mk", F[s, a], 0.9 ** np.arange(15))
    se = per.std(axis=0) / np.sqrt(tr.m)
    assert np.all(np.abs(per.mean(axis=0) - exact) <= 5 * se)
    np.testing.assert_allclose(tr.rewards, R[s, a])
    assert tr.discounted_returns(0.9).mean() == pytest.approx(
        mdp.feature_expectations(pi, R[:, :, None], depth=15)[0],
        abs=5 * tr.discounted_returns(0.9).std() / np.sqrt(tr.m),
    )


def test_sample_trajectories_policy_forms_and_errors(rng):
    T, R = random_mdp(rng, S=4, A=2)
    mdp = DiscreteMDP(T, R, 0.9)
    det = np.zeros((4, 2))
    det[:, 1] = 1.0
    tr = mdp.sample_trajectories(det, 5, 6, rng, starts=np.arange(4).tolist() + [0])
    assert np.all(tr.actions == 1) and tr.states.shape == (5, 7)
    tr2 = mdp.sample_trajectories(lambda s, g: np.zeros(s.shape[0], dtype=np.int64), 3, 4, rng)
    assert np.all(tr2.actions == 0)
    timed = np.stack([det, det[:, ::-1]] * 2)
    tr3 = mdp.sample_trajectories(timed, 3, 4, rng)
    np.testing.assert_array_equal(tr3.actions, np.tile([1, 0, 1, 0], (3, 1)))
    with pytest.raises(TypeError, match="rng"):
        mdp.sample_trajectories(det, 3, 4, rng=0.5)
    with pytest.raises(ValueError, match="policy"):
        mdp.sample_trajectories(det[:3], 3, 4, rng)
    with pytest.raises(ValueError, match="policy\\(states, rng\\)"):
        mdp.sample_trajectories(lambda s, g: np.full(s.shape[0], 7), 3, 4, rng)
    with pytest.raises(ValueError, match="starts"):
        mdp.sample_trajectories(det, 3, 4, rng, starts=[0, 1])


def test_tabular_policy_and_dynamic_programming_rl(rng):
    T, R = random_mdp(rng, S=5, A=3)
    mdp = DiscreteMDP(T, R, 0.9)
    pol = TabularPolicy(5, 3)
    theta = pol.uniform()
    np.testing.assert_allclose(pol.probability(theta, np.array([0, 2]), np.array([1, 4])), 1 / 3)
    with pytest.raises(ValueError, match="theta"):
        pol.table(np.ones((5, 3)))

    def beta(s, a):
        return np.stack([R[s, a], np.ones(s.shape[0])], axis=1)

    F = feature_table(beta, 5, 3)
    assert F.shape == (5, 3, 2)
    hard = DynamicProgrammingRL(mdp, beta)(np.array([1.0, 0.0]))
    np.testing.assert_array_equal(hard, mdp.optimal_policy())
    soft = DynamicProgrammingRL(mdp, beta, soft=True)(np.array([1.0, 0.0]))
    np.testing.assert_allclose(soft, mdp.soft_value_iteration()[2], atol=1e-9)
    with pytest.raises(ValueError, match="phi"):
        DynamicProgrammingRL(mdp, beta)(np.array([1.0]))
    with pytest.raises(ValueError, match="beta"):
        feature_table(lambda s, a: np.ones(s.shape[0]), 5, 3)


def test_the_same_index_mistake_gets_the_same_exception_everywhere(rng):
    from chapter18 import BehavioralCloning, SoftmaxPolicy, mountain_car_features

    T = rng.dirichlet(np.ones(3), size=(3, 2))
    mdp, tab = DiscreteMDP(T, np.zeros((3, 2)), 0.9), TabularPolicy(3, 2)
    bc = BehavioralCloning(1.0, 1, SoftmaxPolicy(mountain_car_features, 3, 7).grad_log_pi)
    fractional = np.array([0.5, 1.0])  # not an index: TypeError; out of range: ValueError
    calls = {
        "states": lambda s: mdp.sample_next_states(s, [0, 1], rng),
        "actions": lambda a: tab.probability(tab.uniform(), a, [0, 1]),
        "D": lambda a: bc.optimize((np.zeros((2, 2)), a), np.zeros((3, 7))),
    }
    for name, call in calls.items():
        with pytest.raises(TypeError, match=name):
            call(fractional)
        with pytest.raises(ValueError, match=name if name != "D" else "action"):
            call(np.array([0, 7]))
        call(np.array([0.0, 1.0]))  # whole floats are indices (read from a CSV, say)
