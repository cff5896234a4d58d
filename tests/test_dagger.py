"""DAgger (Algorithm 18.2): aggregation, warm starts, the learner drives, the goal is reached."""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest

import chapter18 as c18
from chapter18.algorithms.dagger import DAggerIteration, DataSetAggregation, GeometricMixing
from chapter18.algorithms.smile import SMILe
from chapter18.data.demonstrations import Demonstrations

EXPERT = c18.mountain_car_expert


def _dagger(car_example, **changes):
    fields = dict(
        problem=car_example.problem,
        bc=car_example.bc,
        k_max=3,
        m=5,
        d=300,
        b=car_example.b,
        expert=EXPERT,
        policy=car_example.policy,
    )
    fields.update(changes)
    return DataSetAggregation(**fields)


def _start(car_example, rng):
    S = car_example.b(
        rng, 5
    )  # the initial D of Example 18.3: the expert's labels at 5 valley starts
    return Demonstrations(S, EXPERT(S), 3), car_example.policy.initial_theta()


def _history(alg, D, theta, rng):
    return list(alg.iterates(D, theta, rng))


# ------------------------------------------------------------------------- the algorithm
def test_first_fit_equals_plain_bc(car_example, rng):
    D0, theta0 = _start(car_example, rng)
    history = _history(_dagger(car_example), D0, theta0, rng)
    assert [it.k for it in history] == [1, 2, 3] and all(
        isinstance(it, DAggerIteration) for it in history
    )
    np.testing.assert_array_equal(history[0].theta, car_example.bc.optimize(D0, theta0))
    assert (
        history[0].rollouts is None
        and history[0].n_D == len(D0)
        and np.isnan(history[0].expert_fraction)
    )
    # k_max = 1 is behavioral cloning alone
    only = _dagger(car_example, k_max=1).optimize(D0, theta0, np.random.default_rng(0))
    np.testing.assert_array_equal(only, car_example.bc.optimize(D0, theta0))


def test_data_set_grows_by_exactly_the_visited_states_and_keeps_earlier_pairs(car_example, rng):
    D0, theta0 = _start(car_example, rng)
    history = _history(_dagger(car_example, k_max=4), D0, theta0, rng)
    previous = history[0].D
    for it in history[1:]:
        visited = it.rollouts.visited_states()
        assert visited.shape[0] == int(it.rollouts.active.sum()) > 0
        assert it.n_D == len(previous) + visited.shape[0]
        np.testing.assert_array_equal(it.D.states[: len(previous)], previous.states)
        np.testing.assert_array_equal(it.D.actions[: len(previous)], previous.actions)
        np.testing.assert_array_equal(it.D.states[len(previous) :], visited)
        np.testing.assert_array_equal(it.D.actions[len(previous) :], EXPERT(visited))
        # no terminal state is labelled: the goal is absorbing and ends a rollout
        assert not car_example.problem.is_terminal(visited).any()
        previous = it.D


def test_each_fit_is_warm_started_bc_on_the_whole_aggregated_set(car_example, rng):
    D0, theta0 = _start(car_example, rng)
    dagger = _dagger(car_example, k_max=4)
    history = _history(dagger, D0, theta0, rng)
    for before, it in zip(history, history[1:], strict=False):
        np.testing.assert_allclose(
            it.theta, car_example.bc.optimize(it.D, before.theta), rtol=0, atol=1e-12
        )
    # optimize consumes the same generator: the book's return value is the last theta
    rng2 = np.random.default_rng(20221)
    D0, theta0 = _start(car_example, rng2)
    np.testing.assert_array_equal(dagger.optimize(D0, theta0, rng2), history[-1].theta)


def test_an_int_seed_gives_what_default_rng_of_it_gives(car_example):
    D0, theta0 = _start(car_example, np.random.default_rng(1))
    a = _dagger(car_example).optimize(D0, theta0, 7)
    b = _dagger(car_example).optimize(D0, theta0, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)


def test_the_learner_drives_the_rollouts_with_the_books_zero_mixing(car_example, rng):
    D0, theta0 = _start(car_example, rng)
    history = _history(_dagger(car_example), D0, theta0, rng)
    for it in history[1:]:
        assert it.beta == 0.0 and it.expert_fraction == 0.0
        assert np.all(it.sources[it.rollouts.active] == 0)
        assert np.all(it.sources[~it.rollouts.active] == -2)
    # the first learned policy is nearly uniform, so its actions disagree with the expert often
    taken, visited = history[1].rollouts.taken_actions(), history[1].rollouts.visited_states()
    assert 0.2 < np.mean(taken == EXPERT(visited)) < 0.6


def test_rollouts_follow_the_learned_policy(car_example, rng):
    theta = np.zeros((3, 7))
    theta[2, 0] = theta[0, 1] = 8.0  # a sharp "accelerate in the direction of travel" policy
    dagger = _dagger(car_example, k_max=2, bc=SimpleNamespace(optimize=lambda D, th: theta))
    history = _history(dagger, _start(car_example, rng)[0], theta, np.random.default_rng(5))
    again = _history(dagger, _start(car_example, rng)[0], theta, np.random.default_rng(5))
    tau = history[1].rollouts
    np.testing.assert_array_equal(tau.states, again[1].rollouts.states)
    s, a = tau.visited_states(), tau.taken_actions()
    moving = s[:, 1] != 0
    assert np.mean(a[moving] == EXPERT(s[moving])) > 0.99


def test_final_policy_reaches_the_goal_from_the_valley(car_example):
    """Fixed seed: the final policy succeeds in >= 95% of 200 valley rollouts of depth 300."""
    rng = np.random.default_rng(20221)
    D0, theta0 = _start(car_example, rng)
    theta = _dagger(car_example, k_max=8).optimize(D0, theta0, rng)
    score = c18.rollout(
        car_example.problem,
        car_example.policy.sampler(theta),
        car_example.b,
        200,
        300,
        np.random.default_rng(7),
    )
    assert score.success_rate >= 0.95, score.success_rate
    # the untrained policy (uniform) almost never makes it, so the test can fail
    untrained = c18.rollout(
        car_example.problem,
        car_example.policy.sampler(theta0),
        car_example.b,
        200,
        300,
        np.random.default_rng(7),
    )
    assert untrained.success_rate < 0.2


def test_nothing_passed_in_is_modified(car_example, rng):
    D0, theta0 = _start(car_example, rng)
    states, actions = np.array(D0.states), np.array(D0.actions)
    theta = theta0.copy()
    history = _history(_dagger(car_example), (states, actions), theta, rng)
    np.testing.assert_array_equal(states, D0.states)
    np.testing.assert_array_equal(actions, D0.actions)
    np.testing.assert_array_equal(theta, theta0)
    assert len(history[-1].D) > len(D0)


def test_same_seed_same_result(car_example):
    def run(seed):
        rng = np.random.default_rng(seed)
        D0, theta0 = _start(car_example, rng)
        return _dagger(car_example).optimize(D0, theta0, rng)

    np.testing.assert_array_equal(run(11), run(11))
    assert not np.array_equal(run(11), run(12))


def test_the_inputs_are_checked_once_per_call(car_example, rng, monkeypatch):
    """The entry checks D and theta once; later iterations only check answers (expert, policy)."""
    import chapter18.algorithms.dagger as dagger_module

    calls = []
    real = dagger_module.policy_theta
    monkeypatch.setattr(
        dagger_module, "policy_theta", lambda *a, **k: calls.append(a[1:]) or real(*a, **k)
    )
    D0, theta0 = _start(car_example, rng)
    _history(_dagger(car_example, k_max=4), D0, theta0, rng)
    assert len(calls) == 1  # theta, at the entry; never again in the 3 later iterations


# ---------------------------------------------------------------- the paper's expert mixing
def test_geometric_mixing_schedule():
    mix = GeometricMixing(0.5)
    assert [mix(k) for k in (1, 2, 3, 4)] == [1.0, 0.5, 0.25, 0.125]
    assert GeometricMixing(0.0)(2) == 0.0
    with pytest.raises(ValueError, match="p"):
        GeometricMixing(1.0)
    with pytest.raises(ValueError, match="p"):
        GeometricMixing(-0.1)


def test_expert_mixing_acts_as_the_expert_with_probability_beta(car_example, rng):
    D0, theta0 = _start(car_example, rng)
    history = _history(_dagger(car_example, k_max=4, beta=GeometricMixing(0.5)), D0, theta0, rng)
    for it in history[1:]:
        n = int(it.rollouts.active.sum())
        assert it.beta == 0.5 ** (it.k - 1)
        # binomial: within 4 standard errors of beta_k
        assert abs(it.expert_fraction - it.beta) < 4 * np.sqrt(it.beta * (1 - it.beta) / n) + 1e-12
        by_expert = it.sources[it.rollouts.active] == -1
        taken, visited = it.rollouts.taken_actions(), it.rollouts.visited_states()
        np.testing.assert_array_equal(taken[by_expert], EXPERT(visited[by_expert]))
    # beta = 1: every action is the expert's, i.e. behavioral cloning on expert rollouts
    bc_like = _history(_dagger(car_example, k_max=2, beta=1.0), D0, theta0, rng)[1]
    assert bc_like.expert_fraction == 1.0
    np.testing.assert_array_equal(
        bc_like.rollouts.taken_actions(), EXPERT(bc_like.rollouts.visited_states())
    )


# --------------------------------------------------------------- a problem of another shape
@dataclass(frozen=True)
class Corridor:
    """A 4-d, 2-action toy problem (CartPole's shape): push s[0] past +-1 to finish."""

    state_dim = 4
    n_actions = 2
    noise: float = 0.01

    def is_terminal(self, states):
        return np.abs(np.asarray(states)[:, 0]) >= 1.0

    def reward(self, states, actions):
        return np.where(self.is_terminal(states), 0.0, -1.0)

    def step(self, states, actions):
        s = np.array(states, dtype=float)
        s[:, 0] += np.where(np.asarray(actions) == 1, 0.1, -0.1)
        s[:, 1:] *= 0.9
        return s

    def transition(self, states, actions, rng):
        s = self.step(states, actions)
        return (
            s + rng.normal(0.0, self.noise, size=s.shape) * (1 - self.is_terminal(states))[:, None]
        )


def corridor_expert(states):
    return (np.asarray(states)[:, 3] >= 0).astype(np.int64)  # push right when s[3] >= 0


def test_dagger_and_smile_run_unchanged_on_a_two_action_four_dimensional_problem(rng):
    problem = Corridor()
    policy = c18.SoftmaxPolicy(lambda s: np.column_stack([np.ones(len(s)), s]), 2, 5)
    bc = c18.BehavioralCloning(1.0, 30, policy.grad_log_pi)

    def b(rng_, m):
        s = rng_.normal(0.0, 0.2, size=(m, 4))
        s[:, 0] = 0.0
        return s

    S0 = b(rng, 4)
    D0 = Demonstrations(S0, corridor_expert(S0), 2)
    history = _history(
        DataSetAggregation(problem, bc, 3, 6, 40, b, corridor_expert, policy),
        D0,
        np.zeros((2, 5)),
        rng,
    )
    assert history[-1].theta.shape == (2, 5) and history[-1].n_D > history[0].n_D
    Ps, thetas = SMILe(problem, bc, 3, 6, 40, b, 0.3, corridor_expert, policy).optimize(
        np.zeros((2, 5)), rng
    )
    assert len(thetas) == 3 and np.isclose(Ps.sum(), 1.0)


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("name", ["k_max", "m", "d"])
@pytest.mark.parametrize("value", [0, -1, 2.5, "3", True, None])
def test_sizes_must_be_positive_integers(car_example, name, value):
    with pytest.raises(
        ValueError if isinstance(value, int) and not isinstance(value, bool) else TypeError,
        match=name,
    ):
        _dagger(car_example, **{name: value})


def test_numpy_integers_are_accepted(car_example):
    assert _dagger(car_example, k_max=np.int64(2)).k_max == 2


@pytest.mark.parametrize(
    "expert",
    [
        lambda s: np.full(len(s), 3),  # out of range
        lambda s: np.full(len(s), -1),
        lambda s: np.zeros(len(s) + 1, dtype=int),  # wrong length
        lambda s: np.full(len(s), 0.5),  # not an index
        lambda s: None,
    ],
)
def test_an_expert_returning_invalid_actions_is_named(car_example, rng, expert):
    D0, theta0 = _start(car_example, rng)
    with pytest.raises(ValueError, match="expert"):
        _dagger(car_example, expert=expert, d=20).optimize(D0, theta0, rng)


def test_an_expert_invalid_only_while_mixed_in_is_named(car_example, rng):
    D0, theta0 = _start(car_example, rng)
    broken = lambda s: np.full(len(s), 7)  # noqa: E731
    with pytest.raises(ValueError, match="expert"):
        # the labels come after the rollout: the error comes from the expert's mixed-in actions
        _dagger(car_example, expert=broken, beta=0.5, d=20).optimize(D0, theta0, rng)


@pytest.mark.parametrize(
    "b",
    [
        lambda rng, m: np.zeros((m, 3)),  # wrong state dimension
        lambda rng, m: np.zeros((m + 1, 2)),  # wrong number of states
        lambda rng, m: np.full((m, 2), np.nan),
        lambda rng, m: "valley",
        lambda rng, m: None,
    ],
)
def test_a_b_that_does_not_produce_states_is_named(car_example, rng, b):
    D0, theta0 = _start(car_example, rng)
    with pytest.raises(ValueError, match="b"):
        _dagger(car_example, b=b).optimize(D0, theta0, rng)


@pytest.mark.parametrize("b", [np.zeros((3, 2)), np.zeros((2, 5)), "valley", 3.0])
def test_an_array_b_is_checked_at_construction(car_example, b):
    with pytest.raises(ValueError, match="b"):
        _dagger(car_example, b=b, m=2)


def test_an_array_b_of_m_states_is_used_as_the_starts(car_example, rng):
    starts = np.array([[-0.5, 0.0], [-0.4, 0.01]])
    D0, theta0 = _start(car_example, rng)
    history = _history(_dagger(car_example, b=starts, m=2, k_max=2), D0, theta0, rng)
    np.testing.assert_array_equal(history[1].rollouts.states[:, 0], starts)


def test_other_bad_pieces_are_named(car_example, rng):
    D0, theta0 = _start(car_example, rng)
    with pytest.raises(TypeError, match="problem"):
        _dagger(car_example, problem=object())
    with pytest.raises(TypeError, match="bc"):
        _dagger(car_example, bc=lambda D, theta: theta)
    with pytest.raises(TypeError, match="expert"):
        _dagger(car_example, expert=3)
    with pytest.raises(TypeError, match="policy"):
        _dagger(car_example, policy=lambda theta, s: s)
    with pytest.raises(ValueError, match="beta"):
        _dagger(car_example, beta=1.5)
    with pytest.raises(TypeError, match="beta"):
        _dagger(car_example, beta="often")
    with pytest.raises(ValueError, match="beta"):
        _dagger(car_example, beta=lambda k: 2.0).optimize(D0, theta0, rng)
    with pytest.raises(TypeError, match="rng"):
        _dagger(car_example).optimize(D0, theta0, 42.0)
    with pytest.raises(ValueError, match="D"):
        _dagger(car_example).optimize((np.zeros((0, 2)), np.zeros(0, dtype=int)), theta0, rng)
    with pytest.raises(ValueError, match="D"):
        _dagger(car_example).optimize((np.zeros((4, 3)), np.zeros(4, dtype=int)), theta0, rng)
    with pytest.raises(ValueError, match="actions"):
        _dagger(car_example).optimize((np.zeros((4, 2)), np.full(4, 5)), theta0, rng)
    with pytest.raises(ValueError, match="theta"):
        _dagger(car_example).optimize(D0, np.full((3, 7), np.nan), rng)


def test_the_export_resolves():
    assert c18.DataSetAggregation is DataSetAggregation
    assert "Book: Algorithm 18.2" in DataSetAggregation.__doc__
    assert not hasattr(DataSetAggregation, "run")  # one shape: iterates + optimize
