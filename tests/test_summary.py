"""The drawing functions of the summary and the exercises (chapter18.plotting.summary).

The experiments behind them live in the 18.7 and 18.8 notebooks (checked under strict nbval);
here each drawing function gets small hand-made results and must draw what it was given.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from chapter18.data.rollouts import rollout
from chapter18.plotting.summary import (
    comparison_figure,
    elevator_figure,
    generalization_figure,
    lane_change_figure,
    mean_and_se,
    non_binary_figure,
    policy_map_figure,
    requirements_figure,
    surrogate_reward_figure,
)
from chapter18.problems.irl_problems import LaneChange
from chapter18.problems.mountain_car import MountainCar, mountain_car_expert

METHODS = ("BC", "DAgger", "GAIL")


def test_mean_and_se_over_seeds_leave_out_nan():
    v = np.array(
        [[1.0, 2.0, 3.0], [4.0, np.nan, 6.0], [np.nan, np.nan, np.nan], [7.0, np.nan, np.nan]]
    )
    mean, se = mean_and_se(v)
    np.testing.assert_allclose(mean[:2], [2.0, 5.0])
    np.testing.assert_allclose(
        se[:2], [np.std([1, 2, 3], ddof=1) / np.sqrt(3), np.std([4, 6], ddof=1) / np.sqrt(2)]
    )
    assert np.isnan(mean[2]) and se[2] == 0.0
    assert mean[3] == 7.0 and se[3] == 0.0  # one value: no spread to estimate


def _scores():
    rng = np.random.default_rng(0)
    s = {
        name: rng.uniform(0, 1, (3, 2))
        for name in ("success", "demonstration_pairs", "expert_queries", "simulator_rollouts")
    }
    s["steps_to_goal"] = np.array(
        [[140.0, 150.0], [np.nan, np.nan], [130.0, np.nan]]
    )  # DAgger never arrived
    return s


def test_comparison_figure_draws_one_bar_per_method_and_the_expert():
    fig = comparison_figure(
        METHODS, _scores(), {"success": 1.0, "steps_to_goal": 135.0}, title="tiny"
    )
    assert isinstance(fig, Figure) and len(fig.axes) == 4
    success, steps, labels, rollouts = fig.axes
    assert [t.get_text() for t in success.get_yticklabels()] == list(METHODS)
    assert (
        len(success.patches) == 3 and len(labels.patches) == 6
    )  # labels: demonstrations + queries
    widths = [p.get_width() for p in steps.patches]
    assert widths[1] == 0.0 and widths[0] == pytest.approx(145.0)  # NaN mean: an empty bar
    assert any(
        line.get_xdata()[0] == 135.0 for line in steps.get_lines()
    )  # the expert's dotted line
    assert fig.get_suptitle() == "tiny"


def test_requirements_figure_marks_yes_no_and_qualified():
    needs = {"BC": ("yes", "no"), "DAgger": ("a few", "yes")}
    fig = requirements_figure(needs, ("demonstrations", "queries"))
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["DAgger", "BC"]
    assert [t.get_text() for t in ax.texts] == ["a few"]
    assert len(ax.get_lines()) == 4


def test_policy_map_figure_draws_the_given_probabilities_and_rollouts():
    car = MountainCar()
    tau = rollout(
        car, lambda s, _r: mountain_car_expert(s), car.valley_start, 3, 50, np.random.default_rng(1)
    )
    P = np.linspace(0, 1, 21 * 21).reshape(21, 21)
    fig = policy_map_figure(P, tau, title="expert")
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.images[0].get_array(), P)
    assert (
        len(ax.collections[0].get_segments()) == 3 and len(ax.get_lines()) == 1
    )  # rollouts, goal line
    np.testing.assert_allclose(
        ax.collections[0].get_segments()[1], tau.states[1, : tau.steps[1] + 1]
    )
    assert ax.get_title() == "expert"


def test_exercise_figures_draw_what_they_are_given():
    fig = generalization_figure(
        np.arange(2, 11),
        2 * np.arange(2, 11) ** 2,
        {"table 5x5": 50, "softmax": 21},
        (1, 2),
        {"table 5x5": [1.0, 1.0], "softmax": [0.9, 1.0]},
        {"table 5x5": [0.4, 0.6], "softmax": [0.8, 1.0]},
    )
    assert len(fig.axes) == 2 and len(fig.axes[1].get_legend().get_texts()) == 4
    road = LaneChange(3)
    fig = lane_change_figure(
        road.dense_T(),
        road.truck_lane,
        {"right": road.right_only(), "left": road.left_only()},
        {"expert": np.ones(2), "learned": np.ones(2)},
        {"e": {"left": 0.0, "right": 0.3}, "l": {"left": 0.3, "right": 0.0}},
        "equal",
        30,
    )
    paths = [line.get_ydata() for line in fig.axes[0].get_lines() if len(line.get_ydata()) == 7]
    assert paths[0][-1] == pytest.approx(-2 + 0.06) and paths[1][-1] == pytest.approx(
        -0.06
    )  # right, left
    scale = {
        "scales": np.array([1.0, 10.0]),
        "t": np.array([0.6, 1.0]),
        "phi": np.array([[1.0, 0.0], [0.5, 0.8]]),
        "relative_error": np.array([0.75, 0.1]),
    }
    assert len(non_binary_figure(scale).axes) == 1
    averaging = {
        "constant": np.full(4, 0.5),
        "alternating": np.array([0.0, 1, 0, 1]),
        "edges": np.array([0.3, 0.6]),
        "mu_raw": (np.array([2.0]), np.array([2.0])),
        "mu_binned": (np.array([0.0, 4, 0]), np.array([2.0, 0, 2])),
        "t_raw": 0.0,
        "t_binned": 4.0,
    }
    assert len(non_binary_figure(scale, averaging).axes) == 3
    p = np.full(10, 0.1)
    fig = elevator_figure(np.arange(1, 11), {"A": p, "max-ent": p}, overlay=("B", p), title="t")
    assert (
        len(fig.axes) == 2
        and len(fig.axes[1].patches) == 10
        and fig.axes[1].get_legend() is not None
    )


def test_surrogate_reward_figure_maps_each_discriminator_and_action():
    from chapter18.algorithms.gail import GAIL, StateActionPairs, surrogate_reward
    from chapter18.plotting.car import state_grid
    from chapter18.policies.softmax import SoftmaxPolicy
    from chapter18.problems.mountain_car import mountain_car_features

    car, pairs = MountainCar(), StateActionPairs(absorbing=True)
    gail = GAIL(car, car.valley_start, 20, 2, SoftmaxPolicy(mountain_car_features, 3, 7), pairs)
    rng = np.random.default_rng(3)
    phis = {
        "early": gail.discriminator.initial_phi(rng),
        "late": gail.discriminator.initial_phi(rng),
    }
    fig = surrogate_reward_figure(gail, phis, resolution=11)
    assert len(fig.axes) == 7  # 2 x 3 fields and a colorbar
    _, _, S = state_grid(car, 11)
    expected = surrogate_reward(
        gail.discriminator, phis["late"], pairs.pair_inputs(S, np.full(len(S), 2))
    )
    np.testing.assert_allclose(np.asarray(fig.axes[5].images[0].get_array()).ravel(), expected)
    assert fig.axes[5].get_title() == "a = +1, late"
