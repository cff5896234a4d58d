"""GAIL (Section 18.6): the discriminator, its inputs, the surrogate reward, runs, the drawings."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from chapter18 import (
    MountainCar,
    SoftmaxPolicy,
    mountain_car_expert,
    mountain_car_features,
    rollout,
)
from chapter18.algorithms.gail import (
    GAIL,
    Discriminator,
    StateActionPairs,
    TrajectoryWindows,
    action_switch_rate,
    expert_inputs,
    mountain_car_pair_features,
    surrogate_reward,
)
from chapter18.algorithms.trust_region import TrustRegionUpdate
from chapter18.plotting.gail import (
    draw_discriminator,
    figure_18_3,
    gail_evolution_figure,
    gail_training_figure,
)
from chapter18.plotting.style import book_style


def _sigmoid(z):
    return 1.0 / (1.0 + np.exp(-z))


@pytest.fixture
def expert_data(rng):
    mc = MountainCar()  # starts from which some rollouts reach the goal within 60 steps
    starts = np.array([[0.2, 0.05], [-0.5, 0.0], [0.4, 0.03], [-0.9, -0.02]])
    return rollout(mc, lambda s, r: mountain_car_expert(s), starts, 4, 60, rng)


# ------------------------------------------------------------------------------ discriminator
@pytest.mark.parametrize("n_hidden", [0, 3])
def test_discriminator_gradient_matches_finite_differences(rng, n_hidden):
    C = Discriminator(5, n_hidden)
    phi = C.initial_phi(rng) + 0.3 * rng.normal(size=C.n_params)
    Xp, Xe = rng.normal(size=(40, 5)), rng.normal(loc=0.5, size=(30, 5))
    g = C.gradient(phi, Xp, Xe)
    h = 1e-6
    fd = np.array(
        [
            (C.objective(phi + h * e, Xp, Xe) - C.objective(phi - h * e, Xp, Xe)) / (2 * h)
            for e in np.eye(C.n_params)
        ]
    )
    assert np.allclose(g, fd, atol=1e-7)


@pytest.mark.parametrize("n_hidden", [0, 4])
def test_objective_is_eq_18_19_by_hand(rng, n_hidden):
    C = Discriminator(3, n_hidden)
    phi = C.initial_phi(rng) + rng.normal(size=C.n_params)
    Xp, Xe = rng.normal(size=(10, 3)), rng.normal(size=(7, 3))
    cp, ce = _sigmoid(C.logits(phi, Xp)), _sigmoid(C.logits(phi, Xe))
    assert C.objective(phi, Xp, Xe) == pytest.approx(np.mean(np.log(cp)) + np.mean(np.log(1 - ce)))
    assert np.allclose(C.probability(phi, Xp), cp)
    assert np.allclose(surrogate_reward(C, phi, Xp), -np.log(cp))


def test_logistic_logits_by_hand(rng):
    C = Discriminator(4)
    phi = rng.normal(size=5)
    X = rng.normal(size=(6, 4))
    assert np.allclose(C.logits(phi, X), X @ phi[:4] + phi[4])


def test_log_probabilities_stay_finite_for_a_very_sure_discriminator():
    C = Discriminator(1)
    X = np.array([[-1.0], [0.0], [1.0]])
    for w in (1e3, 1e8, 1e300):
        logc, log1mc = C.log_probabilities(np.array([w, 0.0]), X)
        assert np.all(np.isfinite(logc)) and np.all(np.isfinite(log1mc))
        r = surrogate_reward(C, np.array([w, 0.0]), X)
        assert np.all(np.isfinite(r)) and np.all(r >= 0)
    assert np.isfinite(C.objective(np.array([1e300, 0.0]), X, X))


def test_training_increases_the_objective_and_separates(rng):
    C = Discriminator(2)
    Xp, Xe = rng.normal(loc=-1, size=(200, 2)), rng.normal(loc=1, size=(200, 2))
    phi0 = C.initial_phi()
    assert C.accuracy(phi0, Xp, Xe) == 0.5  # C = 1/2 everywhere: chance
    phi = C.train(phi0, Xp, Xe, alpha=1.0, k_max=50)
    assert C.objective(phi, Xp, Xe) > C.objective(phi0, Xp, Xe) + 0.3
    assert C.accuracy(phi, Xp, Xe) > 0.85
    assert np.array_equal(phi0, np.zeros(3))  # not mutated
    # identical data: the best discriminator stays at chance
    phi_same = C.train(phi0, Xp, Xp, alpha=1.0, k_max=50)
    assert C.accuracy(phi_same, Xp, Xp) == pytest.approx(0.5)


def test_network_needs_rng_and_starts_at_one_half(rng):
    with pytest.raises(ValueError, match="rng"):
        Discriminator(3, 4).initial_phi()
    C = Discriminator(3, 4)
    phi = C.initial_phi(rng)
    assert phi.shape == (C.n_params,) == (4 * 3 + 2 * 4 + 1,)
    assert np.allclose(C.probability(phi, rng.normal(size=(5, 3))), 0.5)


# --------------------------------------------------------------------------------- inputs
def test_pair_features_are_one_hot_blocks(rng):
    s = np.column_stack([rng.uniform(-1.2, 0.6, 9), rng.uniform(-0.07, 0.07, 9)])
    a = np.array([0, 1, 2] * 3)
    psi = mountain_car_pair_features(s, a).reshape(9, 3, 7)
    F = mountain_car_features(s)
    for i in range(9):
        for b in range(3):
            assert np.array_equal(psi[i, b], F[i] if b == a[i] else np.zeros(7))


def test_pair_inputs_mark_the_absorbing_goal(expert_data):
    D = expert_data
    assert D.reached_goal.any()  # the fixture's expert reaches the goal in some rollouts
    X, valid = StateActionPairs()(D)
    assert X.shape == (D.m, D.d, 22) and valid.all()
    act = D.active
    assert np.all(X[~act, :21] == 0) and np.all(X[~act, 21] == 1)
    assert np.all(X[act, 21] == 0)
    assert np.allclose(
        X[act, :21], mountain_car_pair_features(D.visited_states(), D.taken_actions())
    )
    Xn, valid_n = StateActionPairs(absorbing=False)(D)
    assert Xn.shape == (D.m, D.d, 21) and np.array_equal(valid_n, act)


def test_trajectory_windows_hold_the_last_pairs(expert_data):
    D = expert_data
    L = 3
    X1, _ = StateActionPairs()(D)
    XL, valid = TrajectoryWindows(L)(D)
    assert XL.shape == (D.m, D.d, 22 * L) and valid.all()
    for t in (0, 1, 2, 10, D.d - 1):
        for j in range(L):  # block j of the window at t is pair max(t - (L - 1) + j, 0)
            assert np.array_equal(XL[:, t, 22 * j : 22 * (j + 1)], X1[:, max(t - (L - 1) + j, 0)])


def test_action_switch_rate_by_hand():
    mc = MountainCar()
    starts = np.array([[-0.5, 0.0]])
    rng = np.random.default_rng(0)
    alternate = rollout(mc, lambda s, r: np.full(len(s), 0), starts, 1, 10, rng)
    assert action_switch_rate(alternate) == 0.0
    flip = iter([0, 2] * 10)
    tr = rollout(mc, lambda s, r: np.array([next(flip)]), starts, 1, 10, rng)
    assert action_switch_rate(tr) == pytest.approx(100.0)


# ----------------------------------------------------------------------------------- GAIL
def car_gail(rng, n_expert=20, d=250, m=20, k_max=30, epsilon=0.02, window=1, n_hidden=0, **kw):
    """A mountain-car GAIL and its expert data set D, as the 18.6 notebook builds them."""
    car = MountainCar()
    D = rollout(car, lambda s, r: mountain_car_expert(s), car.valley_start, n_expert, d, rng)
    inputs = StateActionPairs() if window == 1 else TrajectoryWindows(window)
    gail = GAIL(
        car,
        car.valley_start,
        d,
        m,
        SoftmaxPolicy(mountain_car_features, 3, 7),
        inputs,
        Discriminator(inputs.n_inputs, n_hidden),
        TrustRegionUpdate(epsilon=epsilon),
        k_max=k_max,
        **kw,
    )
    return gail, D


@pytest.fixture(scope="module")
def short_run():
    rng = np.random.default_rng(0)
    gail, D = car_gail(rng, m=12, k_max=14, epsilon=0.05)
    return gail, D, list(gail.iterates(D, gail.policy.initial_theta(), rng=rng))


def test_short_gail_run_learns_to_reach_the_goal(short_run):
    gail, D, history = short_run
    assert [it.k for it in history] == list(range(1, 15))
    assert all(it.theta.shape == (3, 7) and it.phi.shape == (23,) for it in history)
    assert all(it.kl <= 0.05 + 1e-12 for it in history)
    assert all(it.improvement > 0 for it in history if it.accepted)
    # measured with the true reward only: reached by the end, not at the start
    assert (
        history[0].success_rate == 0.0
        and history[0].steps == 250.0
        and history[0].true_return == -250.0
    )
    check = gail.simulate(history[-1].theta, np.random.default_rng(99))
    assert check.success_rate >= 0.8
    acc = np.array([it.accuracy for it in history])
    assert acc[-3:].mean() < acc[:3].mean() - 0.15


def test_records_chain_and_hold_what_they_measured(short_run):
    gail, D, history = short_run
    assert not history[0].theta_before.any()  # the uniform start
    for prev, it in zip(history, history[1:], strict=False):
        assert np.array_equal(
            it.theta_before, prev.theta
        )  # each iteration rolls out the last step's policy
    C = gail.discriminator
    X_expert = expert_inputs(gail.inputs, D)
    for it in (history[0], history[-1]):
        X, counts = gail.inputs(it.samples)
        X_policy = X[counts]
        assert it.accuracy == C.accuracy(it.phi, X_policy, X_expert)
        assert it.objective == pytest.approx(C.objective(it.phi, X_policy, X_expert))
        r = np.zeros(counts.shape)
        r[counts] = surrogate_reward(C, it.phi, X_policy)
        assert it.surrogate_return == pytest.approx(r.sum(axis=1).mean())
        assert it.switch_rate == action_switch_rate(it.samples)
        P = gail.policy.probabilities(it.theta_before, it.samples.visited_states())
        assert it.entropy == pytest.approx(np.mean(-(P * np.log(P)).sum(axis=1)))


def test_optimize_returns_the_last_theta_and_takes_a_seed(short_run):
    gail, D, history = short_run
    small, D_small = car_gail(np.random.default_rng(1), n_expert=3, d=50, m=4, k_max=3)
    theta = small.policy.initial_theta()
    by_seed = small.optimize(D_small, theta, rng=5)
    assert np.array_equal(by_seed, small.optimize(D_small, theta, rng=np.random.default_rng(5)))
    last = list(small.iterates(D_small, theta, rng=5))[-1]
    assert np.array_equal(by_seed, last.theta)


def test_gail_with_windows_and_network_runs(rng):
    gail, D = car_gail(rng, n_expert=3, d=60, m=4, k_max=2, window=3, n_hidden=4, lam=0.01)
    theta = gail.policy.initial_theta()
    history = list(gail.iterates(D, theta, rng=rng))
    assert history[-1].phi.shape == (gail.discriminator.n_params,)
    assert np.all(np.isfinite(history[-1].theta)) and np.array_equal(theta, np.zeros((3, 7)))


def test_optimize_is_reproducible_and_does_not_mutate(rng):
    gail, D = car_gail(np.random.default_rng(1), n_expert=3, d=50, m=4, k_max=3)
    states_before = D.states.copy()
    theta, phi = np.zeros((3, 7)), np.zeros(23)
    h1 = list(gail.iterates(D, theta, phi, rng=np.random.default_rng(5)))
    h2 = list(gail.iterates(D, theta, phi, rng=np.random.default_rng(5)))
    assert np.array_equal(h1[-1].theta, h2[-1].theta) and np.array_equal(h1[-1].phi, h2[-1].phi)
    assert np.array_equal(D.states, states_before) and not theta.any() and not phi.any()


def _gail(**kw):
    mc = MountainCar()
    base = dict(
        problem=mc, b=mc.valley_start, d=60, m=4, policy=SoftmaxPolicy(mountain_car_features, 3, 7)
    )
    base.update(kw)
    return GAIL(**base)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"alpha": -1.0}, "alpha"),
        ({"alpha": 0.0}, "alpha"),
        ({"gamma": 1.5}, "gamma"),
        ({"gamma": 0.0}, "gamma"),
        ({"lam": -0.1}, "lam"),
        ({"k_phi": -1}, "k_phi"),
        ({"k_max": 0}, "k_max"),
        ({"k_max": 2.5}, "k_max"),
        ({"d": 0}, "d"),
        ({"m": 0}, "m"),
        ({"discriminator": Discriminator(5)}, "discriminator.n_inputs"),
        ({"policy": object()}, "policy"),
        ({"inputs": "pairs"}, "inputs"),
        ({"trust_region": 0.01}, "trust_region"),
    ],
)
def test_bad_settings_are_named(kwargs, name):
    with pytest.raises((ValueError, TypeError), match=name):
        _gail(**kwargs)


def test_bad_demonstrations_and_parameters_are_named(rng, expert_data):
    gail = _gail(d=60)
    theta = np.zeros((3, 7))
    with pytest.raises(TypeError, match=r"^D"):
        gail.optimize((expert_data.visited_states(), expert_data.taken_actions()), theta, rng=rng)
    short = rollout(
        MountainCar(), lambda s, r: mountain_car_expert(s), MountainCar().valley_start, 2, 30, rng
    )
    with pytest.raises(ValueError, match=r"^D"):
        gail.optimize(short, theta, rng=rng)  # depth 30, rollouts of depth 60
    bad_actions = expert_data.actions.copy()
    bad_actions[0, 0] = 5
    broken = type(expert_data)(
        expert_data.states, bad_actions, expert_data.active, expert_data.rewards
    )
    with pytest.raises(ValueError, match=r"^D"):
        gail.optimize(broken, theta, rng=rng)  # an action index out of range
    flat = type(expert_data)(
        expert_data.states[:, :, :1], expert_data.actions, expert_data.active, expert_data.rewards
    )
    with pytest.raises(ValueError, match=r"^D"):
        gail.optimize(flat, theta, rng=rng)  # states with one column
    with pytest.raises(ValueError, match="theta"):
        gail.optimize(expert_data, np.zeros((3, 6)), rng=rng)
    with pytest.raises(ValueError, match="phi"):
        gail.optimize(expert_data, theta, np.zeros(5), rng=rng)
    with pytest.raises(TypeError, match="rng"):
        gail.optimize(expert_data, theta, rng=0.5)
    with pytest.raises(TypeError, match="inputs"):
        expert_inputs("pairs", expert_data)
    with pytest.raises(ValueError, match="X"):
        Discriminator(3).probability(np.zeros(4), np.zeros((2, 4)))
    with pytest.raises(ValueError, match="phi"):
        Discriminator(3).probability(np.zeros(3), np.zeros((2, 3)))


# ----------------------------------------------------------------------------- the drawings
def test_figure_18_3_draws_both_sets_of_pairs(expert_data):
    pairs = (expert_data.visited_states(), expert_data.taken_actions())
    with book_style():
        fig = figure_18_3(pairs, pairs)
    insets = fig.axes[0].child_axes
    assert isinstance(fig, Figure) and len(insets) == 2
    n_points = sum(len(c.get_offsets()) for c in insets[0].collections)
    assert n_points == len(pairs[1])


def test_draw_discriminator_maps_C_and_the_surrogate_reward(short_run):
    gail, D, history = short_run
    phi = history[-1].phi
    with book_style():
        fig = Figure()
        ax_c, ax_r = fig.subplots(1, 2)
        mesh_c = draw_discriminator(ax_c, gail, phi, action=0, resolution=11)
        mesh_r = draw_discriminator(ax_r, gail, phi, action=0, resolution=11, reward=True, vmax=5.0)
    C = np.asarray(mesh_c.get_array()).ravel()
    R = np.asarray(mesh_r.get_array()).ravel()
    assert C.size == R.size == 121 and np.all((0 < C) & (C < 1))
    assert np.allclose(R, -np.log(C)) and mesh_r.get_clim() == (0.0, 5.0)
    windows = GAIL(gail.problem, gail.b, gail.d, gail.m, gail.policy, TrajectoryWindows(2))
    with pytest.raises(TypeError, match="StateActionPairs"):
        draw_discriminator(ax_c, windows, np.zeros(windows.discriminator.n_params))


def test_evolution_and_training_figures_take_the_records(short_run):
    gail, D, history = short_run
    with book_style():
        fig = gail_evolution_figure(gail, history, iterations=(1, 14), n_show=3)
        assert len(fig.axes) == 4 + 2  # two columns of two maps, and two colorbars
        assert fig.axes[0].get_title().startswith("iteration 1: accuracy")
        assert len(fig.axes[2].lines) >= 3 + 1  # bottom left: three rollouts and the goal line
        fig = gail_training_figure(
            {"a": history, "b": history[:5]},
            expert={"steps": 120.0},
            show=("accuracy", "steps", "kl"),
        )
    panels = fig.axes[:3]
    assert [ax.get_ylabel() for ax in panels] == [
        "discriminator accuracy",
        "steps per rollout",
        "KL of the policy step",
    ]
    assert np.array_equal(panels[2].lines[0].get_ydata(), [it.kl for it in history])
    with pytest.raises(ValueError, match="iterations"):
        gail_evolution_figure(gail, history, iterations=(0,))
    windows = GAIL(gail.problem, gail.b, gail.d, gail.m, gail.policy, TrajectoryWindows(2))
    with pytest.raises(TypeError, match="StateActionPairs"):  # the same mistake, the same error
        gail_evolution_figure(windows, history, iterations=(1,))
    with pytest.raises(ValueError, match="show"):
        gail_training_figure({"a": history}, show=("loss",))
    with pytest.raises(TypeError, match="runs"):
        gail_training_figure({})
