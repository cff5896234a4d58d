"""Be DAgger's expert (a person, as the caption of Algorithm 18.2 says): label the states of a
round yourself with three buttons. The widget never blocks the kernel (it works by callbacks);
``widget.buttons[2].click()`` labels the current state "accelerate right" from code.
"""

from __future__ import annotations

import io
from collections.abc import Callable

import numpy as np

from chapter18._validation import (
    check_actions,
    check_array,
    check_callable,
    check_positive_int,
    check_states,
)
from chapter18.data.demonstrations import Demonstrations
from chapter18.plotting.style import ACTION_COLORS, ACTION_MARKERS, COLORS, book_style
from chapter18.problems.mountain_car import MountainCar

__all__ = ["LabellingWidget"]

_ARROWS = ("\u25c0", "\u25cf", "\u25b6")  # left, dot, right


class LabellingWidget:
    """The mountain car on its hill and the state in the (x, v) plane, one state of ``states``
    (n, 2) at a time, one button per action; ``context`` (N, 2) is drawn in grey; ``expert`` only
    says how often you agreed with it. Attributes: ``buttons``, ``undo_button``, ``image``,
    ``status``, ``ui``. Book: Section 18.2, the caption of Algorithm 18.2 (a person as πE)."""

    def __init__(self, states, problem: MountainCar | None = None, context=None,
                 expert: Callable | None = None, figsize: tuple[float, float] = (10.0, 3.4),
                 dpi: int = 80) -> None:
        import ipywidgets as widgets  # imported here: ipywidgets is needed only by this tool

        self.problem = MountainCar() if problem is None else problem
        if not isinstance(self.problem, MountainCar):
            raise TypeError("problem must be a MountainCar (the widget draws the hill)")
        self.states = check_states("states", states, 2, nonempty=True).copy()
        self.states.setflags(write=False)
        self.n = int(self.states.shape[0])  # the number of states to label
        self.context = None if context is None else check_states("context", context, 2).copy()
        self.expert = None if expert is None else check_callable("expert", expert)
        if check_array("figsize", figsize, shape=(2,)).min() <= 0:
            raise ValueError(f"figsize must be two positive sizes in inches, got {figsize!r}")
        self.figsize, self.dpi = figsize, check_positive_int("dpi", dpi)
        self._labels: list[int] = []
        self._on_done: list[Callable] = []
        names, width = self.problem.action_names, widgets.Layout(width="190px")
        self.buttons = tuple(widgets.Button(description=f"{_ARROWS[a]} {names[a]}", layout=width,
                                            tooltip=f"action {a}: {names[a]}")
                             for a in range(self.problem.n_actions))
        for a, button in enumerate(self.buttons):
            button.on_click(lambda _button, a=a: self.label(a))
        self.undo_button = widgets.Button(description="undo", tooltip="take back the last label",
                                          layout=widgets.Layout(width="90px"))
        self.undo_button.on_click(lambda _button: self.undo())
        self.status, self.image = widgets.HTML(), widgets.Image(format="png")
        row = widgets.HBox([*self.buttons, self.undo_button])
        self.ui = widgets.VBox([self.status, self.image, row])
        self._refresh()

    n_labelled = property(lambda self: len(self._labels))  # the number of states labelled so far

    done = property(lambda self: self.n_labelled == self.n)  # whether every state has a label

    labels = property(lambda self: np.array(self._labels, dtype=np.int64))  # in state order
    labelled_states = property(lambda self: self.states[: self.n_labelled])  # (n_labelled, 2)

    def on_done(self, callback: Callable[[LabellingWidget], None]) -> None:
        """Call ``callback(widget)`` when the last state receives its label. Book: Section 18.2."""
        self._on_done.append(check_callable("callback", callback))

    def label(self, action: int) -> None:
        """Label the current state with ``action`` (what a button press does); ignored once done.
        Book: the caption of Algorithm 18.2 (a person answers the expert's query)."""
        A = self.problem.n_actions
        integer = isinstance(action, (int, np.integer)) and not isinstance(action, bool)
        if not integer or not 0 <= action < A:
            raise ValueError(f"action must be an action index in 0..{A - 1}, got {action!r}")
        if self.done:
            return
        self._labels.append(int(action))
        self._refresh()
        if self.done:
            for callback in self._on_done:
                callback(self)

    def undo(self) -> None:
        """Remove the last label (nothing happens when there is none). Book: Section 18.2."""
        if self._labels:
            self._labels.pop()
            self._refresh()

    def demonstrations(self, fallback: Callable | None = None) -> Demonstrations:
        """Your labels as a data set D, ready for behavioral cloning. Unlabelled states get
        ``fallback(states)`` (e.g. ``mountain_car_expert``), so a notebook run without clicks
        still trains; without a fallback an unfinished widget raises ValueError.
        Book: Algorithm 18.2's ``push!(D, (s, πE(s)))`` with you as πE."""
        labels, A = self.labels, self.problem.n_actions
        if not self.done:
            if fallback is None:
                raise ValueError(f"{self.n - self.n_labelled} of {self.n} states have no label "
                                 "yet: press a button for each, or pass fallback=an expert")
            rest = self.states[self.n_labelled:]
            answers = check_callable("fallback", fallback)(rest)
            answers = check_actions("fallback(states)", answers, A, len(rest))
            labels = np.concatenate([labels, answers])
        return Demonstrations(self.states, labels, A)

    def agreement(self) -> float | None:
        """The fraction of your labels the scripted expert shares (None without an expert).
        Book: Example 18.1's expert (accelerate in the direction of travel) as the reference."""
        if self.expert is None or not self._labels:
            return None
        return float(np.mean(self.labels == np.asarray(self.expert(self.labelled_states))))

    def _refresh(self) -> None:
        for button in self.buttons:
            button.disabled = self.done
        self.undo_button.disabled = not self._labels
        if self.done:
            agree = self.agreement()
            share = "" if agree is None else f" You agree with the scripted expert on {agree:.0%}."
            self.status.value = (f"<b>Done:</b> all {self.n} states labelled.{share}"
                                 " Run the next cell to train on your labels.")
        else:
            x, v = self.states[self.n_labelled]
            self.status.value = (f"<b>State {self.n_labelled + 1} of {self.n}</b>: position "
                                 f"x = {x:.3f}, speed v = {v:+.4f}. What would you do?")
        self.image.value = self.render_png()

    def _build_figure(self) -> None:
        """Draw the parts that never change once (hill, plane, context); keep the figure."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from chapter18.plotting.car import draw_hill, phase_axes

        with book_style():
            fig = Figure(figsize=self.figsize)
            FigureCanvasAgg(fig)
            W, H = self.figsize
            hill = fig.add_axes((0.75 / W, 0.6 / H, 0.5 - 1.05 / W, 1 - 1.0 / H))
            plane = fig.add_axes((0.5 + 0.8 / W, 0.6 / H, 0.5 - 1.0 / W, 1 - 1.0 / H))
            draw_hill(hill, self.problem)
            phase_axes(plane, self.problem)
            if self.context is not None and len(self.context):
                plane.scatter(self.context[:, 0], self.context[:, 1], s=3, c="0.8", linewidths=0)
            self._labelled = [plane.scatter([], [], s=30, c=ACTION_COLORS[a], linewidths=0,
                                            marker=ACTION_MARKERS[a], zorder=3)
                              for a in range(self.problem.n_actions)]
            (self._star,) = plane.plot([], [], linestyle="none", marker="*", markersize=15,
                                       color=COLORS["purple"], markeredgecolor="black",
                                       markeredgewidth=0.8, zorder=4)
            self._speed = hill.text(0.03, 0.9, "", transform=hill.transAxes, fontsize=11)
        self._fig, self._hill, self._plane, self._car = fig, hill, plane, ()

    def render_png(self) -> bytes:
        """The current drawing as PNG bytes (the car on the hill, and the (x, v) plane).
        Book: Appendix F.4's mountain car, drawn for Section 18.2's human expert."""
        from chapter18.plotting.car import draw_car

        if not hasattr(self, "_fig"):
            self._build_figure()
        for artist in (a for a in self._car if a is not None):  # the previous car and its arrow
            artist.remove()
        self._car = ()
        labels, done = self.labels, self.labelled_states
        for a, points in enumerate(self._labelled):
            points.set_offsets(done[labels == a] if len(done) else np.zeros((0, 2)))
        with book_style():
            if not self.done:
                x, v = (float(c) for c in self.states[self.n_labelled])
                # an arrow long enough to read even for slow cars: 0.3 + 5|v| along the slope
                scale = (0.3 + 5 * abs(v)) / abs(v) if v else 1.0
                self._car = draw_car(self._hill, x, v, arrow_scale=scale)
                moving = "at rest" if v == 0 else ("moving right" if v > 0 else "moving left")
                self._speed.set_text(f"v = {v:+.4f} ({moving})")
                self._star.set_data([x], [v])
            else:
                self._speed.set_text("")
                self._star.set_data([], [])
            self._hill.set_title("all states labelled" if self.done else "the car and its velocity")
            self._plane.set_title("your labels in the (x, v) plane" if self.done
                                  else "this state (star) in the (x, v) plane")
            buffer = io.BytesIO()
            self._fig.savefig(buffer, format="png", dpi=self.dpi, metadata={"Software": None},
                              bbox_inches=None)
        return buffer.getvalue()

    def _repr_mimebundle_(self, **kwargs):  # the widgets, with a short text form
        bundle = self.ui._repr_mimebundle_(**kwargs)
        return dict(bundle, **{"text/plain": repr(self)}) if isinstance(bundle, dict) else bundle

    def __repr__(self) -> str:
        return f"LabellingWidget({self.n_labelled} of {self.n} states labelled)"
