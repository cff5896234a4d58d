"""The drive-it-yourself widget, clicked in code: it steps the car, records, saves, feeds BC."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("ipywidgets")

from chapter18 import (  # noqa: E402
    BehavioralCloning,
    MountainCar,
    SoftmaxPolicy,
    load_demonstrations,
    mountain_car_expert,
    mountain_car_features,
)
from chapter18.widgets.driving import DrivingWidget  # noqa: E402


@pytest.fixture
def widget():
    return DrivingWidget(dpi=30)


def test_each_click_is_one_step_of_the_dynamics(widget):
    car = MountainCar()
    s = np.array([[-0.5, 0.0]])
    for a in (2, 2, 0, 1):
        widget.buttons[a].click()
        s = car.step(s, [a])
        np.testing.assert_array_equal(widget.state, s[0])
    D = widget.demonstrations()
    np.testing.assert_array_equal(D.actions, [2, 2, 0, 1])
    np.testing.assert_array_equal(D.states[0], [-0.5, 0.0])  # the pair is (state before, action)
    np.testing.assert_array_equal(D.states[1:], widget.trace()[1:4])
    assert widget.steps == 4 and widget.n_pairs == 4 and widget.n_runs == 1


def test_clicks_redraw_the_picture(widget):
    first, renders = widget.image.value, widget.renders
    assert first[:8] == b"\x89PNG\r\n\x1a\n"
    widget.buttons[2].click()
    assert widget.renders == renders + 1 and widget.image.value != first
    assert "1 pair recorded" in widget.status.value


def test_scripted_drive_is_the_expert_reaching_the_goal(widget):
    renders = widget.renders
    steps = widget.drive_with(mountain_car_expert)
    assert widget.at_goal and widget.finished
    assert widget.renders == renders + 1  # one redraw for the whole drive
    assert steps == 218  # Example 18.1's expert from (-0.5, 0) with the deterministic step
    D = widget.demonstrations()
    np.testing.assert_array_equal(D.actions, mountain_car_expert(D.states))
    assert all(b.disabled for b in widget.buttons)
    assert widget.press(2) is False and widget.n_pairs == 218  # a finished run takes no more steps
    assert "Goal" in widget.status.value or "ended" in widget.status.value


def test_new_run_keeps_the_record_and_clear_forgets_it(widget):
    widget.drive([2, 2, 2])
    widget.new_run()
    np.testing.assert_array_equal(widget.state, [-0.5, 0.0])
    assert (
        "Run 2: back at the start." in widget.status.value
        and "run 2, step 0, 3 pairs" in widget.status.value
    )
    widget.drive([0, 0])
    assert widget.n_pairs == 5 and widget.n_runs == 2 and widget.steps == 2
    np.testing.assert_array_equal(widget.demonstrations().actions, [2, 2, 2, 0, 0])
    widget.clear()
    assert widget.n_pairs == 0 and widget.n_runs == 0 and len(widget.demonstrations()) == 0
    assert not any(b.disabled for b in widget.buttons)


def test_held_action_steps_on_each_tick(widget):
    widget.hold.value = 0
    for tick in range(1, 6):
        widget.play.value = tick  # what the Play widget does every hold_interval ms
    np.testing.assert_array_equal(widget.demonstrations().actions, [0] * 5)
    widget.hold.value = 2
    widget.play.value = 6
    assert widget.demonstrations().actions[-1] == 2


def test_max_steps_ends_a_run():
    w = DrivingWidget(max_steps=3, dpi=30)
    assert w.drive([1] * 10) == 3
    assert w.finished and not w.at_goal and w.n_pairs == 3
    assert "Out of steps" in w.status.value


def test_noisy_driving_uses_rng():
    one = DrivingWidget(rng=np.random.default_rng(0), dpi=30)
    two = DrivingWidget(rng=np.random.default_rng(0), dpi=30)
    one.drive([2] * 5), two.drive([2] * 5)
    np.testing.assert_array_equal(one.trace(), two.trace())
    plain = DrivingWidget(dpi=30)
    plain.drive([2] * 5)
    assert not np.array_equal(one.trace(), plain.trace())


@pytest.mark.parametrize("name", ["drive.csv", "drive.npz"])
def test_save_button_writes_a_file_that_loads_back(widget, tmp_path, name):
    widget.drive([2, 2, 1, 0])
    widget.path_text.value = str(tmp_path / name)
    widget.save_button.click()
    assert "Saved 4 pairs" in widget.status.value
    D = load_demonstrations(tmp_path / name)
    np.testing.assert_array_equal(D.states, widget.demonstrations().states)
    np.testing.assert_array_equal(D.actions, [2, 2, 1, 0])


def test_save_button_reports_problems_instead_of_raising(widget, tmp_path):
    widget.path_text.value = str(tmp_path / "nothing.csv")
    widget.save_button.click()
    assert "Not saved: nothing to save" in widget.status.value
    widget.drive([2])
    widget.path_text.value = str(tmp_path / "drive.txt")
    widget.save_button.click()
    assert "Not saved: path must end in .npz or .csv" in widget.status.value
    with pytest.raises(ValueError, match="path must end in"):
        widget.save(tmp_path / "drive.txt")


def test_recorded_drive_feeds_behavioral_cloning(widget):
    widget.drive_with(mountain_car_expert)
    D = widget.demonstrations()
    policy = SoftmaxPolicy(mountain_car_features, 3, 7)
    theta = BehavioralCloning(2.0, 200, policy.grad_log_pi).optimize(D, policy.initial_theta())
    agreement = np.mean(policy.probabilities(theta, D.states).argmax(axis=1) == D.actions)
    assert agreement > 0.95


def test_figure_shows_the_car_and_the_trace(widget):
    widget.drive([2, 2])
    fig = widget.figure()
    hill, phase = fig.axes[:2]
    assert hill.get_title() == f"step 2: x = {widget.state[0]:.3f}, v = {widget.state[1]:.4f}"
    assert phase.get_title() == "your demonstrations: 2 pairs in 1 run"
    assert phase.get_xlabel() == "position x"
    widget.buttons[0].click()  # the widget keeps drawing after figure() was used
    assert "step 3" in hill.get_title()


def test_the_widget_displays_as_its_box(widget):
    bundle = widget._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    assert bundle["application/vnd.jupyter.widget-view+json"]["model_id"] == widget.box.model_id
    assert (
        bundle["text/plain"]
        == repr(widget)
        == "DrivingWidget(runs=0, pairs=0, state=(-0.500, 0.0000))"
    )


def test_bad_arguments_are_refused(widget):
    with pytest.raises(TypeError, match="problem"):
        DrivingWidget(problem="mountain car")
    with pytest.raises(ValueError, match="start"):
        DrivingWidget(start=(-0.5,))
    with pytest.raises(ValueError, match="start"):
        DrivingWidget(start=(2.0, 0.0))
    with pytest.raises(ValueError, match="start"):
        DrivingWidget(start=(np.nan, 0.0))
    with pytest.raises(ValueError, match="max_steps"):
        DrivingWidget(max_steps=0)
    with pytest.raises(TypeError, match="rng"):
        DrivingWidget(rng=1.0)
    with pytest.raises(TypeError, match="path"):
        DrivingWidget(path="")
    with pytest.raises(ValueError, match="figsize"):
        DrivingWidget(figsize=(0, 3))
    with pytest.raises(ValueError, match="hold_interval"):
        DrivingWidget(hold_interval=0)
    with pytest.raises(ValueError, match="action"):
        widget.press(3)
    with pytest.raises(TypeError, match="action"):
        widget.press(1.5)
    with pytest.raises(ValueError, match="actions"):
        widget.drive([0, 5])
    with pytest.raises(TypeError, match="policy"):
        widget.drive_with("expert")
    with pytest.raises(ValueError, match="policy\\(states\\)"):
        widget.drive_with(lambda s: np.array([7]))
    assert widget.n_pairs == 0  # nothing was recorded by the refused calls
