"""The trust region step (Algorithm 12.5): KL bound, surrogate improvement, natural gradient."""

from __future__ import annotations

import numpy as np
import pytest

from chapter18 import SoftmaxPolicy
from chapter18.algorithms.trust_region import (
    TrustRegionUpdate,
    categorical_entropy,
    categorical_kl,
    conjugate_gradient,
)
from chapter18.policies.softmax import softmax


def _linear(s):
    return np.column_stack([s, np.ones(len(s))])


def small_problem(rng, n=200, A=3, dim=2, scale=1.0):
    """A softmax policy over features [s, 1] with (A, dim + 1) parameters and a sampled batch."""
    policy = SoftmaxPolicy(_linear, A, dim + 1)
    theta = scale * rng.normal(size=policy.theta_shape)
    states = rng.normal(size=(n, dim))
    actions = policy.sample(theta, states, rng)
    advantages = rng.normal(size=n)
    return policy, theta, states, actions, advantages


def surrogate_by_hand(policy, theta_old, theta_new, states, actions, advantages, lam=0.0):
    P_old = softmax(_linear(states) @ theta_old.T)
    P_new = softmax(_linear(states) @ theta_new.T)
    idx = np.arange(len(actions))
    value = np.mean(P_new[idx, actions] / P_old[idx, actions] * advantages)
    return value + lam * np.mean(-(P_new * np.log(P_new)).sum(axis=1))


def test_kl_and_entropy_known_values():
    p = np.array([[0.5, 0.5, 0.0], [1 / 3, 1 / 3, 1 / 3]])
    q = np.array([[0.25, 0.75, 0.0], [1 / 3, 1 / 3, 1 / 3]])
    kl = categorical_kl(p, q)
    assert kl[0] == pytest.approx(0.5 * np.log(2) + 0.5 * np.log(0.5 / 0.75))
    assert kl[1] == pytest.approx(0.0, abs=1e-15)
    assert np.allclose(categorical_entropy(p), [np.log(2), np.log(3)])
    # q = 0 where p > 0: large but finite (never inf or nan)
    assert np.isfinite(categorical_kl([[1.0, 0.0]], [[0.0, 1.0]])).all()


def test_conjugate_gradient_solves_spd_system(rng):
    M = rng.normal(size=(6, 6))
    A = M @ M.T + 0.1 * np.eye(6)
    b = rng.normal(size=6)
    x = conjugate_gradient(lambda v: A @ v, b, k_max=6)
    assert np.allclose(x, np.linalg.solve(A, b), atol=1e-8)


def test_fisher_matrix_is_the_hessian_of_the_mean_kl(rng):
    policy, theta, states, actions, adv = small_problem(rng, n=50)
    F = TrustRegionUpdate().fisher_matrix(policy, theta, states)
    P0 = policy.probabilities(theta, states)

    def mean_kl(flat):
        return categorical_kl(P0, policy.probabilities(flat.reshape(theta.shape), states)).mean()

    # central second differences of the KL at theta' = theta (where the KL is 0 and flat)
    h, p = 1e-4, theta.size
    t0 = theta.ravel()
    H = np.empty((p, p))
    for i in range(p):
        for j in range(p):
            ei, ej = np.eye(p)[i] * h, np.eye(p)[j] * h
            H[i, j] = (
                mean_kl(t0 + ei + ej)
                - mean_kl(t0 + ei - ej)
                - mean_kl(t0 - ei + ej)
                + mean_kl(t0 - ei - ej)
            ) / (4 * h * h)
    assert np.allclose(F, H, atol=1e-5)


def test_cg_natural_gradient_equals_explicit_fisher_solve(rng):
    policy, theta, states, actions, adv = small_problem(rng)
    tr = TrustRegionUpdate(cg_iterations=50, damping=1e-3)
    g, x = tr.natural_gradient(policy, theta, states, actions, adv)
    F = tr.fisher_matrix(policy, theta, states)
    x_explicit = np.linalg.solve(F + 1e-3 * np.eye(F.shape[0]), g)
    assert np.allclose(x, x_explicit, rtol=1e-6, atol=1e-8)
    # and g is the surrogate's gradient at theta' = theta (finite differences)
    h = 1e-6
    fd = np.array(
        [
            (
                surrogate_by_hand(
                    policy, theta, theta + h * e.reshape(theta.shape), states, actions, adv
                )
                - surrogate_by_hand(
                    policy, theta, theta - h * e.reshape(theta.shape), states, actions, adv
                )
            )
            / (2 * h)
            for e in np.eye(theta.size)
        ]
    )
    assert np.allclose(g, fd, atol=1e-7)


def test_entropy_term_gradient_matches_finite_differences(rng):
    policy, theta, states, actions, adv = small_problem(rng, n=80)
    lam = 0.7
    g, _ = TrustRegionUpdate().natural_gradient(policy, theta, states, actions, adv, lam=lam)
    h = 1e-6
    fd = np.array(
        [
            (
                surrogate_by_hand(
                    policy, theta, theta + h * e.reshape(theta.shape), states, actions, adv, lam
                )
                - surrogate_by_hand(
                    policy, theta, theta - h * e.reshape(theta.shape), states, actions, adv, lam
                )
            )
            / (2 * h)
            for e in np.eye(theta.size)
        ]
    )
    assert np.allclose(g, fd, atol=1e-7)


@pytest.mark.parametrize("epsilon", [1e-3, 1e-2, 0.1, 1.0, 5.0])
@pytest.mark.parametrize("seed", range(4))
def test_step_respects_kl_bound_and_never_decreases_surrogate(epsilon, seed):
    rng = np.random.default_rng(seed)
    policy, theta, states, actions, adv = small_problem(rng, scale=1.5)
    theta_before = theta.copy()
    tr = TrustRegionUpdate(epsilon=epsilon)
    step = tr.update(policy, theta, states, actions, adv)
    assert np.array_equal(theta, theta_before)  # not mutated
    kl = categorical_kl(
        policy.probabilities(theta, states), policy.probabilities(step.theta, states)
    ).mean()
    assert kl <= epsilon * (1 + 1e-12)
    assert step.kl == pytest.approx(kl)
    before = surrogate_by_hand(policy, theta, theta, states, actions, adv)
    after = surrogate_by_hand(policy, theta, step.theta, states, actions, adv)
    if step.accepted:
        assert after > before
        assert step.improvement == pytest.approx(after - before)
    else:
        assert np.array_equal(step.theta, theta)


def test_line_search_backtracks_when_the_quadratic_model_overshoots(rng):
    policy, theta, states, actions, adv = small_problem(rng, scale=2.0)
    step = TrustRegionUpdate(epsilon=3.0, k_max=20).update(policy, theta, states, actions, adv)
    assert step.accepted and step.backtracks >= 1
    assert step.step_fraction == pytest.approx(0.5**step.backtracks)
    assert step.kl <= 3.0


def test_full_step_lands_on_the_bound_for_small_epsilon(rng):
    # For a small epsilon the quadratic model of the KL is accurate: the full step has KL ~ epsilon.
    policy, theta, states, actions, adv = small_problem(rng)
    eps = 1e-4
    tr = TrustRegionUpdate(epsilon=eps, cg_iterations=30, damping=0.0)
    g, x = tr.natural_gradient(policy, theta, states, actions, adv)
    full = theta + (np.sqrt(2 * eps / (g @ x)) * x).reshape(theta.shape)
    kl = categorical_kl(
        policy.probabilities(theta, states), policy.probabilities(full, states)
    ).mean()
    assert kl == pytest.approx(eps, rel=0.05)
    step = tr.update(policy, theta, states, actions, adv)
    assert step.accepted and step.kl <= eps
    # the accepted step is the full one or a shrunk copy of it
    assert np.allclose(step.theta - theta, step.step_fraction * (full - theta))


def test_zero_advantages_give_no_step(rng):
    policy, theta, states, actions, _ = small_problem(rng)
    step = TrustRegionUpdate().update(policy, theta, states, actions, np.zeros(len(actions)))
    assert not step.accepted and np.array_equal(step.theta, theta) and step.improvement == 0.0


def test_entropy_bonus_alone_raises_entropy(rng):
    policy, theta, states, actions, _ = small_problem(rng, scale=2.0)
    step = TrustRegionUpdate(epsilon=0.05).update(
        policy, theta, states, actions, np.zeros(len(actions)), lam=1.0
    )
    H = lambda t: categorical_entropy(policy.probabilities(t, states)).mean()  # noqa: E731
    assert step.accepted and H(step.theta) > H(theta)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"epsilon": -0.1}, "epsilon"),
        ({"epsilon": 0.0}, "epsilon"),
        ({"epsilon": float("nan")}, "epsilon"),
        ({"alpha": 1.0}, "alpha"),
        ({"alpha": 0.0}, "alpha"),
        ({"alpha": 1.5}, "alpha"),
        ({"k_max": 0}, "k_max"),
        ({"cg_iterations": 0}, "cg_iterations"),
        ({"damping": -1.0}, "damping"),
    ],
)
def test_bad_settings_are_named(kwargs, name):
    with pytest.raises((ValueError, TypeError), match=name):
        TrustRegionUpdate(**kwargs)


def test_bad_batches_are_named(rng):
    policy, theta, states, actions, adv = small_problem(rng, n=20)
    tr = TrustRegionUpdate()
    with pytest.raises(ValueError, match="advantages"):
        tr.update(policy, theta, states, actions, adv[:-1])
    with pytest.raises(ValueError, match="advantages"):
        tr.update(policy, theta, states, actions, np.full(20, np.nan))
    with pytest.raises(ValueError, match="actions"):
        tr.update(policy, theta, states, actions[:-1], adv)
    with pytest.raises(ValueError, match="actions"):
        tr.update(policy, theta, states, np.full(20, 7), adv)
    with pytest.raises(ValueError, match="states"):
        tr.update(policy, theta, states[:, 0], actions, adv)
    with pytest.raises(ValueError, match="theta"):
        tr.update(policy, theta[:2], states, actions, adv)
    with pytest.raises(ValueError, match="lam"):
        tr.update(policy, theta, states, actions, adv, lam=-1.0)
    with pytest.raises(TypeError, match="policy"):
        tr.update(object(), theta, states, actions, adv)


class _Wrapped:
    """The same softmax policy behind the generic interface (not a SoftmaxPolicy instance)."""

    def __init__(self, policy):
        self.policy = policy

    def probabilities(self, theta, states):
        return self.policy.probabilities(theta, states)

    def log_probabilities(self, theta, states):
        return self.policy.log_probabilities(theta, states)

    def grad_log_pi(self, theta, actions, states):
        return self.policy.grad_log_pi(theta, actions, states)


@pytest.mark.parametrize("lam", [0.0, 0.3])
def test_softmax_fast_path_gives_the_generic_path_numbers(rng, lam):
    # SoftmaxPolicy's features are computed once per update; the numbers must not change.
    policy, theta, states, actions, adv = small_problem(rng, scale=1.5)
    tr = TrustRegionUpdate(epsilon=0.05)
    fast, generic = (
        tr.update(policy, theta, states, actions, adv, lam),
        tr.update(_Wrapped(policy), theta, states, actions, adv, lam),
    )
    assert np.array_equal(fast.theta, generic.theta) and fast.backtracks == generic.backtracks
    assert fast.kl == generic.kl and fast.surrogate_after == generic.surrogate_after
    assert np.array_equal(
        tr.fisher_matrix(policy, theta, states), tr.fisher_matrix(_Wrapped(policy), theta, states)
    )
