"""SMILe (Algorithm 18.3): the mixing formulas at every k, fresh data sets, the mixture."""

from __future__ import annotations

import numpy as np
import pytest

import chapter18 as c18
from chapter18.algorithms.smile import SMILe, SMILeIteration
from chapter18.policies.mixture import (
    EXPERT,
    MixedPolicy,
    mixing_probabilities,
    rollout_expert_probabilities,
)

BETA = 0.3


def _smile(car_example, **changes):
    fields = dict(
        problem=car_example.problem,
        bc=car_example.bc,
        k_max=3,
        m=5,
        d=300,
        b=car_example.b,
        beta=BETA,
        expert=c18.mountain_car_expert,
        policy=car_example.policy,
    )
    fields.update(changes)
    return SMILe(**fields)


# ------------------------------------------------------------------------------ the formulas
@pytest.mark.parametrize("indexing", ["book", "paper"])
@pytest.mark.parametrize("beta", [0.05, 0.3, 0.9])
def test_mixing_probabilities_follow_the_formulas_at_every_k(indexing, beta):
    assert mixing_probabilities(0, beta, indexing) == (1.0, pytest.approx(np.zeros(0)))
    for k in range(1, 9):
        p_e, w = mixing_probabilities(k, beta, indexing)
        exponent = k - 1 if indexing == "book" else k
        assert p_e == pytest.approx((1 - beta) ** exponent, rel=1e-12)
        raw = np.array([(1 - beta) ** (i - 1) for i in range(1, k + 1)])
        np.testing.assert_allclose(w, raw / raw.sum(), rtol=1e-12)
        assert w.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.all(np.diff(w) < 0) or k == 1  # older components weigh more
        if indexing == "paper":  # the paper's unnormalized beta (1 - beta)^(i-1), renormalized
            np.testing.assert_allclose((1 - p_e) * w, beta * raw, rtol=1e-12)


def test_book_indexing_keeps_iteration_two_pure_expert_paper_does_not():
    book = rollout_expert_probabilities(5, BETA, "book")
    paper = rollout_expert_probabilities(5, BETA, "paper")
    np.testing.assert_allclose(book, [1, 1, 0.7, 0.49, 0.343])
    np.testing.assert_allclose(paper, [1, 0.7, 0.49, 0.343, 0.2401])
    np.testing.assert_allclose(book[1:], paper[:-1])  # the book is one iteration behind


@pytest.mark.parametrize("indexing", ["book", "paper"])
def test_the_run_uses_those_mixtures_and_returns_the_books_Ps(car_example, rng, indexing):
    K = 4
    history = list(
        _smile(car_example, k_max=K, indexing=indexing).iterates(car_example.initial_theta(), rng)
    )
    assert [it.k for it in history] == [1, 2, 3, 4] and all(
        isinstance(it, SMILeIteration) for it in history
    )
    for k, it in enumerate(history, start=1):
        p_e, w = mixing_probabilities(k - 1, BETA, indexing)
        assert it.pi.k == k - 1 and len(it.thetas) == len(it.Ps) == k
        assert it.pi.expert_probability == pytest.approx(p_e, rel=1e-12)
        np.testing.assert_allclose(it.pi.weights, w, rtol=1e-12)
        for theta_mix, theta in zip(
            it.pi.thetas, it.thetas, strict=False
        ):  # the mixture holds the earlier components
            np.testing.assert_array_equal(theta_mix, theta)
        np.testing.assert_allclose(it.Ps, mixing_probabilities(k, BETA, indexing)[1], rtol=1e-12)
    raw = (1 - BETA) ** np.arange(K)
    np.testing.assert_allclose(history[-1].Ps, raw / raw.sum(), rtol=1e-12)
    # book: iterations 1 and 2 pure expert; paper: only iteration 1
    pure = [it.expert_fraction == 1.0 for it in history]
    assert pure[:2] == ([True, True] if indexing == "book" else [True, False])


def test_each_component_is_trained_on_its_own_fresh_data_set(car_example, rng):
    history = list(_smile(car_example).iterates(car_example.initial_theta(), rng))
    previous = car_example.initial_theta()
    for it in history:
        visited = it.rollouts.visited_states()
        np.testing.assert_array_equal(it.D.states, visited)  # fresh: only this iteration's states
        np.testing.assert_array_equal(it.D.actions, c18.mountain_car_expert(visited))
        np.testing.assert_allclose(
            it.thetas[-1], car_example.bc.optimize(it.D, previous), rtol=0, atol=1e-12
        )
        previous = it.thetas[-1]


def test_the_learned_policy_is_the_components_weighted_by_Ps_without_the_expert(car_example, rng):
    it = list(_smile(car_example).iterates(car_example.initial_theta(), rng))[-1]
    learned = it.learned_policy()
    assert learned.expert_probability == 0.0 and learned.k == 3
    np.testing.assert_array_equal(learned.weights, it.Ps)
    s = car_example.problem.uniform_start(rng, 20)
    expected = sum(
        w * car_example.policy.probabilities(th, s) for w, th in zip(it.Ps, it.thetas, strict=False)
    )
    np.testing.assert_allclose(learned.probabilities(s), expected, atol=1e-12)


def test_who_acted_is_recorded_and_the_expert_acts_as_the_expert(car_example, rng):
    for it in _smile(car_example, k_max=4, beta=0.5).iterates(car_example.initial_theta(), rng):
        active = it.rollouts.active
        assert np.all(it.sources[~active] == -2)
        src = it.sources[active]
        assert np.all((src >= EXPERT) & (src < max(it.pi.k, 1)))
        by_expert = src == EXPERT
        np.testing.assert_array_equal(
            it.rollouts.taken_actions()[by_expert], it.D.actions[by_expert]
        )
        n = int(active.sum())
        p = it.pi.expert_probability
        assert abs(it.expert_fraction - p) <= 4 * np.sqrt(p * (1 - p) / n) + 1e-12


def test_optimize_returns_Ps_and_thetas_and_modifies_nothing(car_example):
    theta0 = car_example.initial_theta()
    keep = theta0.copy()
    smile = _smile(car_example)
    Ps, thetas = smile.optimize(theta0, np.random.default_rng(4))
    last = list(smile.iterates(theta0, 4))[-1]  # an int seed: what default_rng(4) gives
    np.testing.assert_array_equal(Ps, last.Ps)
    for a, b in zip(thetas, last.thetas, strict=False):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(theta0, keep)
    assert isinstance(thetas, list) and len(thetas) == 3


# -------------------------------------------------------------------------- the mixed policy
def _mixture(car_example, k=3, p_e=0.4, seed=0):
    rng = np.random.default_rng(seed)
    thetas = [rng.normal(size=(3, 7)) for _ in range(k)]
    w = np.array([0.5, 0.3, 0.2])[:k]
    return MixedPolicy(car_example.policy, thetas, w / w.sum(), p_e, c18.mountain_car_expert)


def test_the_mixture_samples_its_sources_with_the_stated_frequencies(car_example):
    """n = 200 000 draws; every frequency within 4.5 binomial standard errors."""
    mix = _mixture(car_example)
    n = 200_000
    _, sources = mix.act_with_sources(np.tile([[-0.5, 0.02]], (n, 1)), np.random.default_rng(99))
    expected = {EXPERT: 0.4, 0: 0.6 * 0.5, 1: 0.6 * 0.3, 2: 0.6 * 0.2}
    for source, p in expected.items():
        freq = np.mean(sources == source)
        assert abs(freq - p) < 4.5 * np.sqrt(p * (1 - p) / n), (source, freq, p)
    assert set(np.unique(sources)) == set(expected)


def test_the_mixture_acts_with_its_stated_action_distribution(car_example):
    """Many copies of three states: action frequencies match ``probabilities`` (4.5 s.e.)."""
    mix = _mixture(car_example)
    states = np.array([[-0.5, 0.02], [-0.9, -0.03], [0.2, 0.0]])
    n = 40_000
    batch = np.repeat(states, n, axis=0)
    actions = mix.act(batch, np.random.default_rng(5)).reshape(3, n)
    P = mix.probabilities(states)
    np.testing.assert_allclose(P.sum(axis=1), 1.0)
    for i in range(3):
        freq = np.bincount(actions[i], minlength=3) / n
        tol = 4.5 * np.sqrt(P[i] * (1 - P[i]) / n) + 1e-12
        assert np.all(np.abs(freq - P[i]) < tol), (i, freq, P[i])
    # the expert's share shows: where the expert accelerates right, P(right) >= p_E
    assert P[0, 2] >= 0.4 and P[1, 0] >= 0.4


def test_pure_expert_and_learned_mixtures(car_example, rng):
    expert_only = MixedPolicy(car_example.policy, (), (), 1.0, c18.mountain_car_expert)
    s = car_example.problem.uniform_start(rng, 50)
    np.testing.assert_array_equal(expert_only.act(s, rng), c18.mountain_car_expert(s))
    learned = MixedPolicy.learned(car_example.policy, [1.0], [np.zeros((3, 7))])
    np.testing.assert_allclose(learned.probabilities(s), 1 / 3)
    assert learned.expert is None and learned.n_actions == 3


def test_the_mixture_does_not_change_what_it_was_given(car_example):
    thetas = [np.ones((3, 7)), np.zeros((3, 7))]
    w = np.array([0.7, 0.3])
    mix = MixedPolicy(car_example.policy, thetas, w)
    thetas[0][0, 0] = 5.0
    w[0] = 0.0
    assert mix.thetas[0][0, 0] == 1.0 and mix.weights[0] == 0.7
    with pytest.raises(ValueError):
        mix.thetas[1][0, 0] = 1.0  # read-only


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("beta", [0.0, 1.0, -0.1, 1.5, float("nan"), float("inf")])
def test_beta_must_lie_in_the_open_unit_interval(car_example, beta):
    with pytest.raises(ValueError, match="beta"):
        _smile(car_example, beta=beta)
    with pytest.raises(ValueError, match="beta"):
        mixing_probabilities(2, beta)


@pytest.mark.parametrize("name", ["k_max", "m", "d"])
@pytest.mark.parametrize("value", [0, -3, 1.5, "2", False])
def test_sizes_must_be_positive_integers(car_example, name, value):
    with pytest.raises(
        ValueError if isinstance(value, int) and not isinstance(value, bool) else TypeError,
        match=name,
    ):
        _smile(car_example, **{name: value})


def test_other_bad_input_is_named(car_example, rng):
    theta0 = car_example.initial_theta()
    with pytest.raises(ValueError, match="indexing"):
        _smile(car_example, indexing="Ross")
    with pytest.raises(ValueError, match="indexing"):
        mixing_probabilities(2, BETA, "ross")
    with pytest.raises(ValueError, match="expert"):
        _smile(car_example, expert=lambda s: np.full(len(s), 9), d=20).optimize(theta0, rng)
    with pytest.raises(ValueError, match="b"):
        _smile(car_example, b=lambda rng, m: np.zeros((m, 1))).optimize(theta0, rng)
    with pytest.raises(ValueError, match="D"):  # every start at the goal: nothing to label, D empty
        _smile(car_example, b=lambda rng, m: np.tile([0.6, 0.0], (m, 1))).optimize(theta0, rng)
    with pytest.raises(TypeError, match="problem"):
        _smile(car_example, problem="mountain car")
    with pytest.raises(TypeError, match="policy"):
        _smile(car_example, policy=None)
    with pytest.raises(TypeError, match="rng"):
        _smile(car_example).optimize(theta0, None)
    with pytest.raises(ValueError, match="theta"):
        _smile(car_example).optimize(np.array([]), rng)


def test_mixed_policy_bad_input_is_named(car_example):
    theta = [np.zeros((3, 7))]
    with pytest.raises(ValueError, match="weights"):
        MixedPolicy(car_example.policy, theta * 2, [0.5, 0.6])
    with pytest.raises(ValueError, match="weights"):
        MixedPolicy(car_example.policy, theta * 2, [1.0])
    with pytest.raises(ValueError, match="expert_probability"):
        MixedPolicy(car_example.policy, theta, [1.0], 1.5, c18.mountain_car_expert)
    with pytest.raises(ValueError, match="expert"):
        MixedPolicy(car_example.policy, theta, [1.0], 0.5)
    with pytest.raises(ValueError, match="expert_probability"):
        MixedPolicy(car_example.policy, (), (), 0.5, c18.mountain_car_expert)
    with pytest.raises(TypeError, match="thetas"):
        MixedPolicy(car_example.policy, np.zeros((2, 3, 7)), [0.5, 0.5])
    with pytest.raises(ValueError, match="thetas"):
        MixedPolicy(car_example.policy, [np.full((3, 7), np.nan)], [1.0])
    mix = MixedPolicy(car_example.policy, theta, [1.0])
    with pytest.raises(ValueError, match="states"):
        mix.act(np.zeros(2), np.random.default_rng(0))
    with pytest.raises(ValueError, match="states"):
        mix.probabilities(np.full((2, 2), np.nan))
    with pytest.raises(TypeError, match="rng"):
        mix.act_with_sources(np.zeros((3, 2)), rng=1.5)


def test_the_exports_resolve():
    assert c18.SMILe is SMILe and c18.MixedPolicy is MixedPolicy and not hasattr(SMILe, "run")
    for obj in (SMILe, MixedPolicy, mixing_probabilities):
        assert "Book: Algorithm 18.3" in obj.__doc__
