"""Property-based tests (hypothesis) for invariants that hold across the package.

Probabilities are distributions (softmax, tabular, SMILe's mixture, soft value iteration);
states stay in their box (the mountain car in its Gymnasium configuration, the Gymnasium
adapter); rollouts have the documented shapes and bookkeeping; ``optimize``/``run`` never change
their inputs; the dense and the sparse transition model give the same dynamic programs; the
max-margin programs return a margin and a mixture that satisfy their own constraints.
Properties already covered with hypothesis elsewhere are not repeated here (softmax of raw
logits, the book mountain car's noisy transition staying in the box, occupancy mass of the
module-level soft value iteration).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import chapter18 as c18
from chapter18 import (
    BehavioralCloning,
    CostSensitiveClassification,
    DiscreteConditionalPolicy,
    DiscreteMDP,
    Discriminator,
    DynamicProgrammingRL,
    HexWorld,
    MaximumEntropyIRL,
    MixedPolicy,
    MountainCar,
    SoftmaxPolicy,
    StateBinning,
    TabularPolicy,
    calc_policy_mixture,
    calc_weighting,
    mountain_car_expert,
    mountain_car_features,
    rollout,
)

seeds = st.integers(0, 2**32 - 1)
FAST = settings(deadline=None, max_examples=25)
SLOW = settings(deadline=None, max_examples=8)


@cache
def _policy() -> SoftmaxPolicy:
    return SoftmaxPolicy(mountain_car_features, 3, 7)


def _states(rng: np.random.Generator, n: int) -> np.ndarray:
    return MountainCar().uniform_start(rng, n)


def _assert_rows_are_distributions(P: np.ndarray, atol: float = 1e-12) -> None:
    assert np.all(np.isfinite(P)) and np.all(P >= 0.0)
    np.testing.assert_allclose(P.sum(axis=-1), 1.0, atol=atol)


# ------------------------------------------------------------------------------ probabilities
@FAST
@given(seed=seeds, n=st.integers(1, 40), scale=st.sampled_from([1e-3, 1.0, 30.0, 1e4]))
def test_softmax_policy_gives_distributions_and_zero_mean_scores(seed, n, scale):
    rng = np.random.default_rng(seed)
    policy, theta = _policy(), rng.normal(0.0, scale, size=(3, 7))
    s = _states(rng, n)
    P = policy.probabilities(theta, s)
    assert P.shape == (n, 3)
    _assert_rows_are_distributions(P)
    np.testing.assert_allclose(np.exp(policy.log_probabilities(theta, s)), P, atol=1e-12)
    # E_{a ~ pi}[grad log pi(a | s)] = 0 for every state (the score has mean zero)
    mean_score = sum(
        P[:, b, None, None] * policy.grad_log_pi(theta, np.full(n, b), s) for b in range(3)
    )
    assert mean_score.shape == (n, 3, 7)
    np.testing.assert_allclose(mean_score, 0.0, atol=1e-9)
    a = policy.sample(theta, s, rng)
    assert a.shape == (n,) and a.dtype == np.int64 and a.min() >= 0 and a.max() <= 2


@FAST
@given(seed=seeds, S=st.integers(1, 8), A=st.integers(1, 5), sparsity=st.floats(0.0, 0.8))
def test_tabular_policy_probabilities_sum_to_one_over_actions(seed, S, A, sparsity):
    rng = np.random.default_rng(seed)
    theta = rng.random((S, A)) * (rng.random((S, A)) >= sparsity)
    theta[np.arange(S), rng.integers(0, A, S)] += 0.1  # every row keeps some mass
    theta /= theta.sum(axis=1, keepdims=True)
    tab = TabularPolicy(S, A)
    s, a = np.repeat(np.arange(S), A), np.tile(np.arange(A), S)
    P = tab.probability(theta, a, s).reshape(S, A)
    _assert_rows_are_distributions(P)
    np.testing.assert_array_equal(P, theta)
    where = rng.integers(0, S, 50)
    drawn = tab(theta, where, rng)
    assert drawn.shape == (50,) and np.all(theta[where, drawn] > 0)  # never an impossible action


@FAST
@given(
    seed=seeds,
    n=st.integers(1, 60),
    bins=st.integers(1, 6),
    pseudocount=st.sampled_from([0.0, 0.5, 2.0]),
)
def test_discrete_conditional_policy_rows_are_distributions(seed, n, bins, pseudocount):
    rng = np.random.default_rng(seed)
    binning = StateBinning((-1.2, -0.07), (0.6, 0.07), (bins, bins))
    s = _states(rng, n)
    pol = DiscreteConditionalPolicy.fit(binning, s, rng.integers(0, 3, n), 3, pseudocount)
    _assert_rows_are_distributions(pol.table)
    query = np.concatenate([_states(rng, 20), [[-5.0, 1.0], [5.0, -1.0]]])  # outside the box too
    _assert_rows_are_distributions(pol.probabilities(query))


@FAST
@given(
    seed=seeds,
    k=st.integers(0, 5),
    beta=st.floats(0.01, 0.99),
    indexing=st.sampled_from(["book", "paper"]),
    n=st.integers(1, 30),
)
def test_smile_mixture_is_the_stated_distribution(seed, k, beta, indexing, n):
    rng = np.random.default_rng(seed)
    policy = _policy()
    thetas = [rng.normal(0.0, 3.0, size=(3, 7)) for _ in range(k)]
    mix = MixedPolicy.smile(policy, thetas, beta, mountain_car_expert, indexing)
    s = _states(rng, n)
    P = mix.probabilities(s)
    assert P.shape == (n, 3)
    _assert_rows_are_distributions(P)
    # independently: expert with (1 - beta)^(k-1) (book) or (1 - beta)^k (paper), else
    # component i with probability proportional to (1 - beta)^(i-1)
    p_e = 1.0 if k == 0 else (1 - beta) ** (k - 1 if indexing == "book" else k)
    w = (1 - beta) ** np.arange(k)
    expected = p_e * np.eye(3)[mountain_car_expert(s)]
    for wi, th in zip(w / max(w.sum(), 1e-300), thetas, strict=False):
        expected = expected + (1 - p_e) * wi * policy.probabilities(th, s)
    np.testing.assert_allclose(P, expected, atol=1e-12)
    a, src = mix.act_with_sources(s, rng)
    assert a.shape == src.shape == (n,) and set(np.unique(src)) <= set(range(-1, k))
    np.testing.assert_array_equal(a[src == -1], mountain_car_expert(s[src == -1]))
    if k:
        _assert_rows_are_distributions(
            MixedPolicy.learned(policy, w / w.sum(), thetas).probabilities(s)
        )


def _random_mdp(rng: np.random.Generator, S: int, A: int, zero_fraction: float = 0.5):
    T = rng.random((S, A, S)) * (rng.random((S, A, S)) >= zero_fraction)
    T[np.arange(S)[:, None], np.arange(A)[None, :], rng.integers(0, S, (S, A))] += 0.05
    T /= T.sum(axis=2, keepdims=True)
    return T, rng.normal(size=(S, A))


mdp_sizes = dict(seed=seeds, S=st.integers(1, 7), A=st.integers(1, 4))


@FAST
@given(**mdp_sizes, gamma=st.sampled_from([0.3, 0.8, 0.95]))
def test_stationary_soft_policy_rows_are_distributions(seed, S, A, gamma):
    rng = np.random.default_rng(seed)
    T, R = _random_mdp(rng, S, A)
    V, Q, pi = DiscreteMDP(T, 4 * R, gamma).soft_value_iteration()
    assert V.shape == (S,) and Q.shape == (S, A) and pi.shape == (S, A)
    _assert_rows_are_distributions(pi, atol=1e-10)
    np.testing.assert_allclose(
        V, np.log(np.exp(Q).sum(axis=1)), atol=1e-9
    )  # soft Bellman: V = logsumexp Q


# --------------------------------------------------------------------------- dense vs sparse
@FAST
@given(**mdp_sizes, gamma=st.sampled_from([0.5, 0.9, 1.0]), H=st.integers(1, 6))
def test_dense_and_sparse_transitions_give_the_same_dynamic_programs(seed, S, A, gamma, H):
    rng = np.random.default_rng(seed)
    T, R = _random_mdp(rng, S, A)
    b = rng.dirichlet(np.ones(S))
    dense = DiscreteMDP(T, R, gamma, b)
    sparse = DiscreteMDP(sp.csr_array(T.reshape(S * A, S)), R, gamma, b)
    assert sparse.is_sparse and not dense.is_sparse

    def same(x, y):
        xs, ys = (x if isinstance(x, tuple) else (x,)), (y if isinstance(y, tuple) else (y,))
        for u, v in zip(xs, ys, strict=True):
            u = u.toarray() if sp.issparse(u) else u
            v = v.toarray() if sp.issparse(v) else v
            np.testing.assert_allclose(u, v, atol=1e-10, rtol=1e-10)

    same(dense.value_iteration(horizon=H), sparse.value_iteration(horizon=H))
    soft = dense.soft_value_iteration(horizon=H)
    same(soft, sparse.soft_value_iteration(horizon=H))
    pi_t = soft[2]
    D, D_cum = sparse.occupancy_measures(pi_t)
    same((D, D_cum), dense.occupancy_measures(pi_t))
    np.testing.assert_allclose(D.sum(axis=1), 1.0, atol=1e-12)
    expected = H + 1 if gamma == 1.0 else (1 - gamma ** (H + 1)) / (1 - gamma)
    assert D_cum.sum() == pytest.approx(expected, rel=1e-10)
    pi = rng.dirichlet(np.ones(A), size=S)
    same(dense.state_visitations(pi, H), sparse.state_visitations(pi, H))
    same(dense.policy_transition(pi), sparse.policy_transition(pi))
    same(dense.discounted_visitation(pi, depth=H), sparse.discounted_visitation(pi, depth=H))
    same(dense.policy_evaluation(pi, horizon=H), sparse.policy_evaluation(pi, horizon=H))
    if gamma < 1.0:
        same(dense.value_iteration(), sparse.value_iteration())
        same(dense.soft_value_iteration(), sparse.soft_value_iteration())
        same(dense.policy_evaluation(pi), sparse.policy_evaluation(pi))
        same(dense.discounted_visitation(pi), sparse.discounted_visitation(pi))
        assert dense.discounted_visitation(pi).sum() == pytest.approx(1 / (1 - gamma), rel=1e-9)
        np.testing.assert_array_equal(dense.optimal_policy(), sparse.optimal_policy())


# -------------------------------------------------------------------------------- bounds
@FAST
@given(seed=seeds, steps=st.integers(1, 40), noise=st.sampled_from([0.0, 1e-3, 0.02]))
def test_gymnasium_configured_car_stays_in_its_box(seed, steps, noise):
    rng = np.random.default_rng(seed)
    car = MountainCar.gymnasium().with_noise(noise)
    s = np.concatenate([_states(rng, 100), [[-1.2, -0.07], [-1.2, 0.07], [0.6, 0.07], [0.5, 0.0]]])
    for _ in range(steps):
        s = car.transition(s, rng.integers(0, 3, len(s)), rng)
        assert car.in_bounds(s).all()
        if noise == 0.0:  # Gymnasium zeroes the speed at the wall (the noise comes after that)
            assert np.all(s[s[:, 0] == car.x_min, 1] >= 0.0)


@cache
def _gym(env_id: str):
    return c18.GymnasiumProblem(env_id)


@FAST
@given(seed=seeds, steps=st.integers(1, 30))
def test_gymnasium_mountain_car_adapter_keeps_states_in_bounds(seed, steps):
    rng = np.random.default_rng(seed)
    problem = _gym("MountainCar-v0")
    model = problem._model
    s = np.column_stack(
        [
            rng.uniform(model.min_position, model.max_position, 50),
            rng.uniform(-model.max_speed, model.max_speed, 50),
        ]
    )
    for _ in range(steps):
        nxt = problem.transition(s, rng.integers(0, 3, len(s)), rng)
        assert nxt.shape == s.shape
        assert np.all((nxt[:, 0] >= model.min_position) & (nxt[:, 0] <= model.max_position))
        assert np.all(np.abs(nxt[:, 1]) <= model.max_speed)
        done = problem.is_terminal(s)
        np.testing.assert_array_equal(nxt[done], s[done])  # terminal states are absorbing
        s = nxt


@FAST
@given(seed=seeds, steps=st.integers(1, 15))
def test_gymnasium_cartpole_adapter_steps_as_the_vector_env(seed, steps):
    import gymnasium

    rng = np.random.default_rng(seed)
    problem = _gym("CartPole-v1")
    vec = gymnasium.make_vec("CartPole-v1", num_envs=30)
    vec.reset(seed=seed)
    s = rng.uniform([-2.4, -3.0, -0.2, -3.0], [2.4, 3.0, 0.2, 3.0], size=(30, 4))
    for _ in range(steps):
        a = rng.integers(0, 2, len(s))
        vec.unwrapped.state, vec.unwrapped.prev_done = s.T.copy(), np.zeros(30, dtype=bool)
        _, r, term, _, _ = vec.step(a)
        nxt, live = problem.step(s, a), ~problem.is_terminal(s)
        np.testing.assert_array_equal(nxt[live], vec.unwrapped.state.T[live])
        np.testing.assert_array_equal(problem.is_terminal(nxt)[live], term[live])
        np.testing.assert_array_equal(problem.reward(s, a), np.where(live, r, 0.0))
        np.testing.assert_array_equal(nxt[~live], s[~live])  # terminal states are absorbing
        s = nxt
    vec.close()


# -------------------------------------------------------------------------------- shapes
@FAST
@given(seed=seeds, m=st.integers(1, 12), d=st.integers(1, 80), noisy=st.booleans())
def test_rollout_shapes_and_bookkeeping(seed, m, d, noisy):
    rng = np.random.default_rng(seed)
    car = MountainCar()
    starts = np.concatenate([_states(rng, m)[: m - 1], [[0.6, 0.0]]])  # the last starts at the goal
    tau = rollout(car, lambda s, g: g.integers(0, 3, len(s)), starts, m, d, rng, noisy=noisy)
    assert tau.states.shape == (
        m,
        d + 1,
        2,
    ) and tau.actions.shape == tau.active.shape == tau.rewards.shape == (m, d)
    np.testing.assert_array_equal(tau.actions == -1, ~tau.active)
    assert np.all(np.diff(tau.active.astype(int), axis=1) <= 0)  # once ended, a rollout stays ended
    np.testing.assert_array_equal(tau.rewards, np.where(tau.active, -1.0, 0.0))
    assert np.all(tau.steps <= d) and tau.reached_goal[-1] and tau.steps[-1] == 0
    for i in range(m):  # after the end the state repeats
        end = tau.steps[i]
        np.testing.assert_array_equal(
            tau.states[i, end:], np.broadcast_to(tau.states[i, end], (d + 1 - end, 2))
        )
    assert tau.visited_states().shape == (int(tau.active.sum()), 2)
    assert tau.taken_actions().shape == (int(tau.active.sum()),)
    assert car.in_bounds(tau.states.reshape(-1, 2)).all()


# ----------------------------------------------------------------------------- no mutation
def _frozen_copies(*arrays):
    return [np.array(a, copy=True) for a in arrays]


def _assert_unchanged(arrays, copies):
    for a, c in zip(arrays, copies, strict=False):
        np.testing.assert_array_equal(a, c)


@FAST
@given(seed=seeds, n=st.integers(1, 30), k_max=st.integers(1, 4))
def test_behavioral_cloning_and_cost_sensitive_leave_inputs_alone(seed, n, k_max):
    rng = np.random.default_rng(seed)
    policy = _policy()
    states, actions, theta = _states(rng, n), rng.integers(0, 3, n), rng.normal(size=(3, 7))
    C = rng.random((3, 3))
    inputs = (states, actions, theta, C)
    before = _frozen_copies(*inputs)
    out = BehavioralCloning(0.5, k_max, policy.grad_log_pi).optimize((states, actions), theta)
    out2 = CostSensitiveClassification(0.5, k_max, policy, C).optimize((states, actions), theta)
    _assert_unchanged(inputs, before)
    assert out.shape == out2.shape == (3, 7) and out is not theta and out2 is not theta
    assert np.all(np.isfinite(out)) and np.all(np.isfinite(out2))


@cache
def _interactive():
    car, policy = c18.MountainCar(), _policy()
    fields = dict(
        problem=car,
        bc=BehavioralCloning(0.1, 2, policy.grad_log_pi),
        k_max=2,
        m=2,
        d=30,
        b=car.valley_start,
        expert=mountain_car_expert,
        policy=policy,
    )
    return c18.DataSetAggregation(**fields), c18.SMILe(beta=0.3, **fields)


@SLOW
@given(seed=seeds, n=st.integers(1, 10))
def test_dagger_and_smile_leave_inputs_alone(seed, n):
    rng = np.random.default_rng(seed)
    dagger, smile = _interactive()
    states, theta = _states(rng, n), rng.normal(size=(3, 7))
    actions = mountain_car_expert(states)
    inputs = (states, actions, theta)
    before = _frozen_copies(*inputs)
    theta_dagger = dagger.optimize((states, actions), theta, rng)
    Ps, thetas = smile.optimize(theta, rng)
    _assert_unchanged(inputs, before)
    assert theta_dagger.shape == (3, 7) and len(thetas) == 2
    _assert_rows_are_distributions(Ps[None, :])


@FAST
@given(seed=seeds, q=st.integers(1, 6), hidden=st.sampled_from([0, 3]), k_max=st.integers(0, 5))
def test_discriminator_step_leaves_inputs_alone(seed, q, hidden, k_max):
    rng = np.random.default_rng(seed)
    C = Discriminator(q, hidden)
    phi = C.initial_phi(rng)
    Xp, Xe = rng.normal(size=(7, q)), rng.normal(1.0, 1.0, size=(5, q))
    before = _frozen_copies(phi, Xp, Xe)
    new = C.train(phi, Xp, Xe, 0.1, k_max)
    _assert_unchanged((phi, Xp, Xe), before)
    assert new.shape == phi.shape and new is not phi
    lp, lq = C.log_probabilities(new, Xp)
    assert np.all(lp <= 0) and np.all(lq <= 0)
    np.testing.assert_allclose(np.exp(lp) + np.exp(lq), 1.0, atol=1e-12)  # C and 1 - C


@cache
def _hex_maxent():
    world = HexWorld.straight_line()
    F = world.tile_features()
    tab = TabularPolicy(world.n_states, world.n_actions)
    beta = lambda s, a: F[np.asarray(s)]  # noqa: E731
    irl = MaximumEntropyIRL(
        world,
        None,
        6,
        tab,
        tab.probability,
        lambda phi, s, a: F[np.asarray(s)],
        DynamicProgrammingRL(world, beta, soft=True),
        0.05,
        2,
    )
    return world, tab, irl


@FAST
@given(seed=seeds, m=st.integers(1, 5))
def test_max_entropy_irl_leaves_inputs_alone(seed, m):
    rng = np.random.default_rng(seed)
    world, tab, irl = _hex_maxent()
    D = world.sample_trajectories(tab.uniform(), m, 6, rng)
    states, actions = np.array(D.states), np.array(D.actions)  # writeable copies to pass in
    phi, theta = rng.normal(size=world.n_tiles), tab.uniform()
    inputs = (states, actions, phi, theta)
    before = _frozen_copies(*inputs)
    new_phi, new_theta = irl.optimize((states, actions), phi, theta)
    _assert_unchanged(inputs, before)
    assert new_phi.shape == phi.shape
    _assert_rows_are_distributions(new_theta, atol=1e-10)
    b = irl.discounted_state_visitations(new_theta)
    assert b.shape == (world.n_states,) and np.all(b >= 0) and b.sum() == pytest.approx(1.0)


# ----------------------------------------------------------------------- max-margin programs
@SLOW
@given(seed=seeds, n=st.integers(1, 5), k=st.integers(1, 4))
def test_max_margin_programs_satisfy_their_constraints_and_leave_inputs_alone(seed, n, k):
    rng = np.random.default_rng(seed)
    mu_E, mus = rng.normal(size=k), rng.normal(size=(n, k))
    before = _frozen_copies(mu_E, mus)
    lam = calc_policy_mixture(mu_E, mus)
    t, phi = calc_weighting(mu_E, mus)
    _assert_unchanged((mu_E, mus), before)
    # lambda on the simplex, and no worse than any single policy or the uniform mixture
    assert lam.shape == (n,) and np.all(lam >= 0) and lam.sum() == pytest.approx(1.0, abs=1e-12)
    gap = np.linalg.norm(mu_E - lam @ mus)
    assert gap <= np.linalg.norm(mu_E - mus, axis=1).min() + 1e-7
    assert gap <= np.linalg.norm(mu_E - mus.mean(axis=0)) + 1e-7
    # the margin: t >= 0, phi in the unit ball (and >= 0, the book's code), every constraint met
    assert t >= 0.0 and phi.shape == (k,) and np.all(phi >= 0) and np.linalg.norm(phi) <= 1 + 1e-9
    assert np.min((mu_E - mus) @ phi) >= t - 1e-7


# ------------------------------------------------------- the network policy, trajectories of D
@FAST
@given(
    seed=seeds,
    n=st.integers(1, 30),
    hidden=st.sampled_from([(), (4,), (6, 3)]),
    scale=st.sampled_from([1e-3, 1.0, 1e3]),
)
def test_mlp_policy_gives_distributions_and_zero_mean_scores(seed, n, hidden, scale):
    from chapter18.policies.mlp import MLPPolicy

    rng = np.random.default_rng(seed)
    policy = MLPPolicy(mountain_car_features, 3, 7, hidden)
    theta, s = scale * policy.initial_theta(rng), _states(rng, n)
    P = policy.probabilities(theta, s)
    _assert_rows_are_distributions(P)
    mean_score = sum(P[:, b, None] * policy.grad_log_pi(theta, np.full(n, b), s) for b in range(3))
    np.testing.assert_allclose(mean_score, 0.0, atol=1e-8 * max(1.0, scale))


@FAST
@given(seed=seeds, n=st.integers(1, 40), k=st.integers(1, 6))
def test_trajectories_partition_D_and_keep_the_order(seed, n, k):
    rng = np.random.default_rng(seed)
    episode = rng.integers(0, k, n)
    D = c18.Demonstrations(rng.normal(size=(n, 2)), rng.integers(0, 3, n), 3, episode)
    parts = D.trajectories()
    assert len(parts) == np.unique(episode).size and sum(len(a) for _, a in parts) == n
    for (S, A), e in zip(parts, np.unique(episode), strict=False):
        np.testing.assert_array_equal(S, D.states[episode == e])
        np.testing.assert_array_equal(A, D.actions[episode == e])
