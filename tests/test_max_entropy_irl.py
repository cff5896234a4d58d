"""Maximum entropy IRL (Algorithm 18.6) and the exact check of Eqs. 18.8 to 18.17 by enumeration."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from chapter18 import (
    DiscreteMDP,
    MaximumEntropyIRL,
    occupancy_measures,
    soft_value_iteration,
)
from chapter18.algorithms.max_entropy_irl import enumerate_trajectories
from chapter18.problems.mdp import DynamicProgrammingRL, TabularPolicy


def trajectory_rewards(R, states, actions, gamma):
    """Eq. 18.9 for every enumerated trajectory."""
    return R[states[:, :-1], actions] @ gamma ** np.arange(actions.shape[1])


def log_partition(R_tau):
    """Eq. 18.10, stably."""
    return R_tau.max() + np.log(np.exp(R_tau - R_tau.max()).sum())


def maxent_log_likelihood(phi, feats, demos):
    """Eq. 18.13 for a linear reward over the enumerated trajectories."""
    r = feats @ phi
    return r[demos].sum() - demos.size * log_partition(r)


def maxent_log_likelihood_gradient(phi, feats, demos):
    """Eq. 18.16 for a linear reward over the enumerated trajectories."""
    r = feats @ phi
    return feats[demos].sum(axis=0) - demos.size * (np.exp(r - log_partition(r)) @ feats)


def tiny_problem():
    """Three states on a ring, actions stay (0) or move on (1); three binary features."""
    S, A = 3, 2
    T = np.zeros((S, A, S))
    T[np.arange(S), 0, np.arange(S)] = 1.0
    T[np.arange(S), 1, (np.arange(S) + 1) % S] = 1.0
    rng = np.random.default_rng(0)
    F = (rng.random((S, A, 3)) < 0.5).astype(float)
    F[0, 0] = [1, 0, 1]  # make sure the features vary
    return T, F


def enumerated(T, F, H, gamma):
    states, actions = enumerate_trajectories(T, 0, H)
    w = gamma ** np.arange(H)
    feats = np.einsum(
        "nhk,h->nk", F[states[:, :-1], actions], w
    )  # discounted feature sums per trajectory
    return states, actions, feats


# --------------------------------------------------------------------------- the exact check


def test_enumeration_lists_every_trajectory():
    T, _F = tiny_problem()
    states, actions = enumerate_trajectories(T, 0, 4)
    assert states.shape == (16, 5) and actions.shape == (16, 4)
    assert len({tuple(a) for a in actions}) == 16
    np.testing.assert_array_equal(states[-1], [0, 1, 2, 0, 1])  # always move on
    np.testing.assert_array_equal(states[0], [0, 0, 0, 0, 0])  # always stay
    with pytest.raises(ValueError, match="deterministic"):
        enumerate_trajectories(np.full((2, 1, 2), 0.5), 0, 2)


@pytest.mark.parametrize("gamma", [1.0, 0.9])
def test_trajectory_distribution_sums_to_one_and_gradient_matches_finite_differences(gamma):
    T, F = tiny_problem()
    states, actions, feats = enumerated(T, F, 4, gamma)
    phi = np.array([0.3, -0.7, 1.1])
    R_tau = trajectory_rewards(F @ phi, states, actions, gamma)
    np.testing.assert_allclose(R_tau, feats @ phi, atol=1e-14)  # Eq. 18.9 is linear in phi
    P = np.exp(R_tau - log_partition(R_tau))  # Eq. 18.8
    assert P.sum() == pytest.approx(1.0, abs=1e-14)
    demos = np.array([3, 3, 7, 12, 15])
    grad = maxent_log_likelihood_gradient(phi, feats, demos)  # Eq. 18.16
    h = 1e-6
    fd = np.array(
        [
            (
                maxent_log_likelihood(phi + h * e, feats, demos)
                - maxent_log_likelihood(phi - h * e, feats, demos)
            )
            / (2 * h)
            for e in np.eye(3)
        ]
    )  # central differences of Eq. 18.13
    np.testing.assert_allclose(grad, fd, atol=1e-7)


def test_finite_horizon_soft_value_iteration_reproduces_eq_18_8():
    T, F = tiny_problem()
    H = 4
    states, actions, feats = enumerated(T, F, H, 1.0)
    phi = np.array([0.5, -1.0, 0.8])
    R = F @ phi
    _, _, pi = soft_value_iteration(T, R, 1.0, H)
    t = np.arange(H)
    P_soft = pi[t, states[:, :-1], actions].prod(axis=1)  # the policy's trajectory probabilities
    P_maxent = np.exp(feats @ phi - log_partition(feats @ phi))
    np.testing.assert_allclose(P_soft, P_maxent, atol=1e-14)
    # Eq. 18.17 in its time-indexed form equals the expectation in Eq. 18.16
    b = np.eye(3)[0]
    D, _ = occupancy_measures(T, pi, b, 1.0)
    model = np.einsum("ts,tsa,sak->k", D[:H], pi, F)
    np.testing.assert_allclose(model, P_maxent @ feats, atol=1e-13)


# --------------------------------------------------------------------------- Algorithm 18.6


def book_visitations(T, P, b, gamma, d):
    """The book's discounted_state_visitations, loop for loop."""
    S, A = P.shape
    b_sk = np.zeros((S, d))
    b_sk[:, 0] = b
    for k in range(1, d):
        for s2 in range(S):
            b_sk[s2, k] = gamma * sum(
                sum(b_sk[s, k - 1] * P[s, a] * T[s, a, s2] for s in range(S)) for a in range(A)
            )
    v = b_sk.mean(axis=1)
    return v / v.sum()


def book_gradient(T, P, F, b, gamma, d, trajectories):
    """The book's ∇f, loop for loop (normalized visitation, no rescaling)."""
    S, A, _ = F.shape
    bv = book_visitations(T, P, b, gamma, d)
    expert = sum(sum(gamma**i * F[s, a] for i, (s, a) in enumerate(tau)) for tau in trajectories)
    model = sum(bv[s] * sum(P[s, a] * F[s, a] for a in range(A)) for s in range(S))
    return expert - len(trajectories) * model


def random_case(rng, S=5, A=3, k=4):
    T = rng.random((S, A, S))
    T /= T.sum(axis=2, keepdims=True)
    F = (rng.random((S, A, k)) < 0.5).astype(float)
    mdp = DiscreteMDP(T, rng.normal(size=(S, A)), 0.9)
    policy = TabularPolicy(S, A)

    def grad_R(phi, s, a):
        return F[np.asarray(s), np.asarray(a)]

    RL = DynamicProgrammingRL(mdp, lambda s, a: F[np.asarray(s), np.asarray(a)], soft=True)
    return T, F, mdp, policy, grad_R, RL


def test_visitation_and_gradient_match_the_books_code(rng):
    T, F, mdp, policy, grad_R, RL = random_case(rng)
    d = 6
    D = mdp.sample_trajectories(rng.dirichlet(np.ones(3), size=5), 7, d, rng)
    theta = RL(np.array([0.2, -0.4, 0.1, 0.3]))
    irl = MaximumEntropyIRL(
        mdp, None, d, policy, policy.probability, grad_R, RL, 0.1, 3, rescale_visitation=False
    )
    b = irl.discounted_state_visitations(theta)
    np.testing.assert_allclose(b, book_visitations(T, theta, mdp.b, 0.9, d), atol=1e-15)
    assert b.sum() == pytest.approx(1.0)
    trajectories = [list(zip(s, a, strict=False)) for s, a in zip(*D.pairs(), strict=False)]
    phi = np.zeros(4)
    np.testing.assert_allclose(
        irl.gradient(D, phi, theta),
        book_gradient(T, theta, F, mdp.b, 0.9, d, trajectories),
        atol=1e-12,
    )
    # the list-of-trajectories form of D gives the same gradient
    np.testing.assert_allclose(
        irl.gradient(trajectories, phi, theta), irl.gradient(D, phi, theta), atol=1e-12
    )


def test_rescaled_gradient_is_expert_minus_exact_feature_expectations(rng):
    _T, F, mdp, policy, grad_R, RL = random_case(rng)
    d = 8
    D = mdp.sample_trajectories(policy.uniform(), 11, d, rng)
    theta = RL(np.array([1.0, 0.0, -1.0, 0.5]))
    irl = MaximumEntropyIRL(mdp, None, d, policy, policy.probability, grad_R, RL, 0.1, 3)
    s, a = D.pairs()
    expert = np.einsum("mdk,d->k", F[s, a], 0.9 ** np.arange(d))
    exact_model = mdp.feature_expectations(theta, F, depth=d)
    np.testing.assert_allclose(
        irl.gradient(D, np.zeros(4), theta), expert - D.m * exact_model, atol=1e-12
    )


def ragged(D, lengths):
    s, a = D.pairs()
    return [list(zip(s[i, :L], a[i, :L], strict=True)) for i, L in enumerate(lengths)]


@pytest.mark.parametrize("finite", [False, True])
def test_ragged_demonstrations_count_over_their_own_lengths(rng, finite):
    _T, F, mdp, policy, grad_R, _RL = random_case(rng)
    d = 7
    RL = DynamicProgrammingRL(mdp, lambda s, a: F[s, a], soft=True, horizon=d if finite else None)
    irl = MaximumEntropyIRL(
        mdp, None, d, policy, policy.probability, grad_R, RL, 0.1, 3, finite_horizon=finite
    )
    D = mdp.sample_trajectories(policy.uniform(), 9, d, rng)
    lengths = [7, 2, 5, 7, 1, 3, 3, 6, 4]
    trajs = ragged(D, lengths)
    phi = rng.normal(size=4)
    theta = RL(phi)
    whole = irl.gradient(trajs, phi, theta)
    parts = irl.gradient(trajs[:4], phi, theta) + irl.gradient(trajs[4:], phi, theta)
    np.testing.assert_allclose(whole, parts, atol=1e-10)  # D is the sum of its parts
    # and each part is exact: expert counts minus the depth-L feature expectations from b
    expert = sum(sum(0.9**t * F[s, a] for t, (s, a) in enumerate(tau)) for tau in trajs)
    model = sum(
        mdp.feature_expectations(theta[d - L :] if finite else theta, F, depth=L) for L in lengths
    )
    np.testing.assert_allclose(whole, expert - model, atol=1e-10)


def stochastic_case(rng, deterministic=False, S=6, A=3, k=4, d=5):
    if deterministic:
        T = np.zeros((S, A, S))
        T[np.arange(S)[:, None], np.arange(A), rng.integers(S, size=(S, A))] = 1.0
    else:
        T = rng.dirichlet(np.full(S, 0.7), size=(S, A))
    F = rng.normal(size=(S, A, k))
    mdp = DiscreteMDP(T, np.zeros((S, A)), 0.9)
    policy = TabularPolicy(S, A)
    D = mdp.sample_trajectories(rng.dirichlet(np.ones(A), size=S), 9, d, rng)
    b = np.bincount(D.states[:, 0], minlength=S) / D.m  # the demonstrations' starts
    RL = DynamicProgrammingRL(mdp, lambda s, a: F[s, a], soft=True, horizon=d)
    irl = MaximumEntropyIRL(
        mdp,
        b,
        d,
        policy,
        policy.probability,
        lambda phi, s, a: F[np.asarray(s), np.asarray(a)],
        RL,
        0.1,
        3,
        finite_horizon=True,
    )
    return irl, RL, D, rng.normal(size=k)


def central(f, x, h=1e-5):
    return np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(x.size)])


def test_finite_horizon_update_is_the_exact_gradient_on_stochastic_dynamics(rng):
    irl, RL, D, phi = stochastic_case(rng)
    update = irl.gradient(D, phi, RL(phi))
    fd = central(lambda p: irl.objective(D, p, RL(p)), phi)
    np.testing.assert_allclose(update, fd, atol=1e-6)
    # the causal log likelihood's exact gradient adds the dynamics term, nonzero here
    fd_causal = central(lambda p: irl.causal_log_likelihood(D, RL(p)), phi)
    exact = irl.causal_log_likelihood_gradient(D, phi, RL(phi))
    np.testing.assert_allclose(exact, fd_causal, atol=1e-6)
    assert np.abs(exact - update).max() > 1e-2
    trajs = ragged(D, [5, 2, 4, 5, 1, 3, 3, 5, 4])  # ragged, with b not the starts per length
    fd_causal = central(lambda p: irl.causal_log_likelihood(trajs, RL(p)), phi)
    np.testing.assert_allclose(
        irl.causal_log_likelihood_gradient(trajs, phi, RL(phi)), fd_causal, atol=1e-6
    )
    l2 = dataclasses.replace(irl, l2=0.3)
    np.testing.assert_allclose(l2.gradient(D, phi, RL(phi)), update - 0.3 * phi, atol=1e-12)
    fd = central(lambda p: l2.objective(D, p, RL(p)), phi)
    np.testing.assert_allclose(l2.gradient(D, phi, RL(phi)), fd, atol=1e-6)


def test_on_deterministic_dynamics_the_objective_is_the_causal_log_likelihood(rng):
    irl, RL, D, phi = stochastic_case(rng, deterministic=True)
    theta = RL(phi)
    causal = irl.causal_log_likelihood(D, theta)
    assert irl.objective(D, phi, theta) == pytest.approx(causal, abs=1e-9)
    fd_causal = central(lambda p: irl.causal_log_likelihood(D, RL(p)), phi)
    np.testing.assert_allclose(irl.gradient(D, phi, theta), fd_causal, atol=1e-6)
    np.testing.assert_allclose(
        irl.causal_log_likelihood_gradient(D, phi, theta), irl.gradient(D, phi, theta), atol=1e-10
    )


def test_finite_horizon_rl_step_and_likelihood_by_hand(rng):
    irl, RL, D, phi = stochastic_case(rng)
    theta = RL(phi)
    np.testing.assert_allclose(
        theta,
        irl.problem.soft_value_iteration(
            irl.problem.R + np.einsum("sak,k->sa", RL.features, phi), horizon=5
        )[2],
        atol=1e-12,
    )
    s, a = D.pairs()
    by_hand = sum(0.9**t * np.log(theta[t, s[:, t], a[:, t]]).sum() for t in range(5))
    assert irl.causal_log_likelihood(D, theta) == pytest.approx(by_hand, abs=1e-10)
    with pytest.raises(ValueError, match="theta"):
        irl.policy_table(theta[0])
    with pytest.raises(ValueError, match="at most d"):
        irl.gradient(ragged(D, [5] * 9) + [[(0, 0)] * 6], phi, theta)
    with pytest.raises(ValueError, match="rescale_visitation"):
        dataclasses.replace(irl, rescale_visitation=False)
    stationary = dataclasses.replace(irl, finite_horizon=False)
    with pytest.raises(ValueError, match="finite_horizon"):
        stationary.causal_log_likelihood_gradient(D, phi, theta[0])


def test_optimize_returns_phi_and_theta_without_mutation(rng):
    _T, _F, mdp, policy, grad_R, RL = random_case(rng)
    D = mdp.sample_trajectories(policy.uniform(), 5, 4, rng)
    irl = MaximumEntropyIRL(mdp, None, 4, policy, policy.probability, grad_R, RL, 0.05, 3)
    phi0 = np.zeros(4)
    phi, theta = irl.optimize(D, phi0, policy.uniform())
    np.testing.assert_array_equal(phi0, 0.0)
    its = list(irl.iterates(D, phi0, policy.uniform()))
    assert len(its) == 3
    np.testing.assert_allclose(phi, its[-1].phi)
    np.testing.assert_allclose(its[1].phi_used, its[0].phi)
    np.testing.assert_allclose(its[0].phi, 0.05 * its[0].gradient)
    np.testing.assert_allclose(theta, its[-1].theta)
    assert its[-1].causal_log_likelihood == pytest.approx(irl.causal_log_likelihood(D, theta))


def test_hex_world_learning_matches_the_expert_visitation():
    from chapter18 import HexWorld

    world = HexWorld()
    D = world.sample_trajectories(world.optimal_policy(), 200, 20, np.random.default_rng(5))
    b = np.bincount(D.states[:, 0], minlength=world.n_states) / D.m
    F = world.tile_features()
    policy = TabularPolicy(world.n_states, world.n_actions)
    RL = DynamicProgrammingRL(world, lambda s, a: F[s], soft=True, tol=1e-8)
    irl = MaximumEntropyIRL(
        world, b, 20, policy, policy.probability, lambda phi, s, a: F[s], RL, alpha=0.04, k_max=60
    )
    its = list(irl.iterates(D, np.zeros(world.n_tiles), policy.uniform()))
    gaps = np.array([it.visitation_gap for it in its])
    ll = np.array([it.causal_log_likelihood for it in its])
    assert gaps[0] > 0.5 and gaps[-1] < 0.05
    assert ll[-1] > ll[0] + 3 * D.m  # at least 3 nats per demonstration better
    literal = dataclasses.replace(irl, rescale_visitation=False, k_max=20)
    lit = list(literal.iterates(D, np.zeros(world.n_tiles), policy.uniform()))
    assert lit[-1].visitation_gap > lit[0].visitation_gap  # the book's code drifts
    prior_irl = dataclasses.replace(irl, l2=1.0)
    prior = prior_irl.optimize(D, np.zeros(world.n_tiles), policy.uniform())[0]
    assert np.abs(prior).max() < 0.5 * np.abs(its[-1].phi).max()  # the prior bounds the scale


def test_bad_inputs_name_the_argument(rng):
    _T, _F, mdp, policy, grad_R, RL = random_case(rng)
    args = {
        "problem": mdp,
        "b": None,
        "d": 4,
        "pi": policy,
        "P_pi": policy.probability,
        "grad_R": grad_R,
        "RL": RL,
        "alpha": 0.1,
        "k_max": 3,
    }
    for alpha in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="alpha"):
            MaximumEntropyIRL(**{**args, "alpha": alpha})
    with pytest.raises(ValueError, match="k_max"):
        MaximumEntropyIRL(**{**args, "k_max": 0})
    with pytest.raises(ValueError, match="b must be a probability distribution"):
        MaximumEntropyIRL(**{**args, "b": np.full(5, 0.5)})
    with pytest.raises(TypeError, match="grad_R"):
        MaximumEntropyIRL(**{**args, "grad_R": 3})
    irl = MaximumEntropyIRL(**args)
    theta = policy.uniform()
    with pytest.raises(ValueError, match="D must hold at least one trajectory"):
        irl.gradient([], np.zeros(4), theta)
    with pytest.raises(ValueError, match="D's states"):
        irl.gradient((np.full((2, 3), 9), np.zeros((2, 3), dtype=int)), np.zeros(4), theta)
    with pytest.raises(TypeError, match="D must be"):
        irl.gradient("trajectories", np.zeros(4), theta)
    D = mdp.sample_trajectories(theta, 3, 4, rng)
    bad_grad = MaximumEntropyIRL(**{**args, "grad_R": lambda phi, s, a: np.ones((len(s), 2))})
    with pytest.raises(ValueError, match="grad_R"):
        bad_grad.gradient(D, np.zeros(4), theta)
    bad_P = MaximumEntropyIRL(**{**args, "P_pi": lambda th, a, s: np.full(len(s), 0.9)})
    with pytest.raises(ValueError, match="P_pi"):
        bad_P.discounted_state_visitations(theta)
    with pytest.raises(ValueError, match="phi"):
        irl.gradient(D, np.full(4, np.nan), theta)


def test_drawing_functions_take_the_iterations(rng):
    from chapter18 import HexWorld
    from chapter18.plotting.max_entropy import (
        draw_maxent_curves,
        maxent_convergence_figure,
        maxent_reward_figure,
    )

    world = HexWorld()
    D = world.sample_trajectories(world.optimal_policy(), 20, 8, rng)
    F = world.tile_features()
    policy = TabularPolicy(world.n_states, world.n_actions)
    RL = DynamicProgrammingRL(world, lambda s, a: F[s], soft=True, tol=1e-8)
    irl = MaximumEntropyIRL(
        world, None, 8, policy, policy.probability, lambda phi, s, a: F[s], RL, alpha=0.05, k_max=4
    )
    its = list(irl.iterates(D, np.zeros(world.n_tiles), policy.uniform()))
    fig = maxent_convergence_figure({"a": its, "b": its[:2]}, n_demonstrations=D.m)
    ax_ll, ax_gap = fig.axes
    assert ax_ll.get_ylabel() == "causal log likelihood per demonstration"
    assert ax_gap.get_yscale() == "log" and len(ax_ll.lines) == 2
    np.testing.assert_allclose(
        ax_ll.lines[0].get_ydata(), [it.causal_log_likelihood / D.m for it in its]
    )
    ll, gap = draw_maxent_curves(fig.subplots(1, 2), its, D.m, log_axis=False)
    np.testing.assert_allclose(gap, [it.visitation_gap for it in its])
    pi = RL(its[-1].phi)
    fig = maxent_reward_figure(
        world, its[-1].phi, irl.expert_visitation(D), irl.discounted_state_visitations(pi)
    )
    assert len([ax for ax in fig.axes if ax.get_title()]) == 4
