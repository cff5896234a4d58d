"""Drive the mountain car yourself: a JupyterLab widget that records your demonstrations.

Buttons step the car (accelerate left, coast, accelerate right), each click recording the pair
(state, action); "hold" + play repeats an action every ``hold_interval`` ms (held keys would need
``ipyevents``, not in the pinned stack); "new run", "clear" and "save" (.csv or .npz) manage the
record; ``demonstrations()`` hands it to ``BehavioralCloning``. Code clicks as a person does
(``buttons[2].click()``, ``drive([2, 2, 1])``, ``drive_with(policy)``), as tests and notebook do.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.patches import FancyArrowPatch
from PIL import Image

from chapter18._validation import (
    check_actions,
    check_array,
    check_callable,
    check_positive_int,
    check_rng,
)
from chapter18.data.demonstrations import Demonstrations
from chapter18.data.files import save_demonstrations
from chapter18.plotting.car import action_legend, draw_hill, new_figure, phase_axes
from chapter18.plotting.style import (
    ACTION_COLORS,
    ACTION_LABELS,
    ACTION_MARKERS,
    COLORS,
    book_style,
)
from chapter18.problems.mountain_car import MountainCar

__all__ = ["DrivingWidget"]


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


class DrivingWidget:
    """Step the car with buttons from ``start`` (``max_steps`` per run), record, save, clone.
    With ``rng`` (int seed or Generator) the car moves by the noisy ``transition``, else by step.
    Book: the demonstrations D of Section 18.1, collected from a person instead of pi_E."""

    def __init__(self, problem: MountainCar | None = None, start=(-0.5, 0.0), max_steps: int = 1000,
                 rng=None, path: str = "my-drive.csv", hold_interval: int = 250,
                 figsize=(11.0, 3.8), dpi: int = 72) -> None:
        import ipywidgets as w

        self.problem = MountainCar() if problem is None else problem
        if not isinstance(self.problem, MountainCar):
            raise TypeError(f"problem must be a MountainCar, got {type(self.problem).__name__}")
        self.start = check_array("start", start, shape=(2,)).copy()
        if not self.problem.in_bounds(self.start[None, :])[0]:
            raise ValueError(f"start must lie in the state box, got {tuple(self.start)}")
        self.max_steps = check_positive_int("max_steps", max_steps)
        self.rng = None if rng is None else check_rng("rng", rng)
        if not isinstance(path, str) or not path.strip():
            raise TypeError("path must be a non-empty file name (str)")
        hold_interval = check_positive_int("hold_interval", hold_interval)
        figsize = check_array("figsize", figsize, shape=(2,))
        if figsize.min() <= 0:
            raise ValueError(f"figsize must be two positive sizes in inches, got {tuple(figsize)}")
        dpi = check_positive_int("dpi", dpi)
        self._runs: list[tuple[list, list]] = []  # finished runs: (states, actions)
        self._states, self._actions = [self.start.copy()], []  # the current run
        self._quiet = 0  # > 0 inside hold_redraw()
        self.renders = 0  # how many times the picture was redrawn
        icons = ("arrow-left", "pause", "arrow-right")
        self.buttons = tuple(w.Button(description=text, icon=icon, layout=w.Layout(width="210px"))
                             for text, icon in zip(ACTION_LABELS, icons, strict=True))
        for a, button in enumerate(self.buttons):
            button.on_click(lambda _b, a=a: self.press(a))
        self.new_run_button, self.clear_button, self.save_button = (
            w.Button(description=text, icon=icon)
            for text, icon in (("new run", "undo"), ("clear", "trash"), ("save", "save")))
        self.new_run_button.on_click(lambda _b: self.new_run())
        self.clear_button.on_click(lambda _b: self.clear())
        self.save_button.on_click(lambda _b: self._save_clicked())
        self.path_text = w.Text(value=path, description="file", layout=w.Layout(width="260px"))
        self.hold = w.ToggleButtons(options=[("left", 0), ("coast", 1), ("right", 2)], value=2,
                                    description="hold")
        self.play = w.Play(value=0, min=0, max=self.max_steps, interval=hold_interval,
                           show_repeat=False)
        self.play.observe(self._tick, "value")
        self.status, self.image = w.HTML(), w.Image(format="png")
        self.box = w.VBox([
            self.image, w.HBox(list(self.buttons)), w.HBox([self.hold, self.play]),
            w.HBox([self.new_run_button, self.clear_button, self.path_text, self.save_button]),
            self.status])
        self._message = "Click a button to take one step."
        self._build_figure(tuple(figsize), dpi)
        self._refresh()

    state = property(lambda self: self._states[-1].copy())
    steps = property(lambda self: len(self._actions))
    at_goal = property(lambda self: bool(self.problem.is_terminal(self._states[-1][None, :])[0]))
    finished = property(lambda self: self.at_goal or self.steps >= self.max_steps)
    n_runs = property(lambda self: len(self._runs) + (1 if self._actions else 0))
    n_pairs = property(lambda self: sum(len(a) for _, a in self._runs) + len(self._actions))

    def demonstrations(self) -> Demonstrations:
        """Every recorded pair (s, a), runs in order. Book: the data set D of Section 18.1."""
        runs = [*self._runs, (self._states, self._actions)]
        states = [s for run_states, acts in runs for s in run_states[: len(acts)]]
        actions = [a for _, acts in runs for a in acts]
        return Demonstrations(np.reshape(states, (-1, 2)), np.array(actions, dtype=np.int64), 3)

    def trace(self) -> np.ndarray:
        """The states s_1 ... s_t of the current run, (t, 2). Book: Appendix F.4's car."""
        return np.array(self._states)

    def press(self, action: int) -> bool:
        """One recorded step with ``action`` (0, 1, 2), False if the run had ended. Book: F.4."""
        a = int(check_actions("action", np.array([action]), 3, 1)[0])
        if self.finished:
            self._message = "This run has ended: press <b>new run</b> to drive again."
            self._refresh(redraw=False)
            return False
        s = self._states[-1][None, :]
        car = self.problem
        nxt = car.step(s, [a]) if self.rng is None else car.transition(s, [a], self.rng)
        self._actions.append(a)
        self._states.append(nxt[0])
        self._message = ACTION_LABELS[a]
        if self.finished:
            self.play.playing = False
            self._message = (f"Goal! This run took {self.steps} steps." if self.at_goal
                             else f"Out of steps ({self.max_steps}): press <b>new run</b>.")
        self._refresh()
        return True

    def _tick(self, change) -> None:  # the Play widget's beat: take the held action
        if change["new"] and not self.finished:
            self.press(self.hold.value)

    def _click(self, next_action: Callable[[], int | None], limit: int) -> int:
        moved = 0
        with self.hold_redraw():
            while not self.finished and moved < limit and (a := next_action()) is not None:
                self.buttons[a].click()
                moved += 1
        return moved

    def drive(self, actions: Iterable[int]) -> int:
        """Click the buttons for ``actions`` until the run ends; the clicks. Book: Section 18.1."""
        acts = iter(check_actions("actions", np.asarray(list(actions), dtype=np.int64), 3).tolist())
        return self._click(lambda: next(acts, None), self.max_steps)

    def drive_with(self, policy: Callable, max_steps: int | None = None) -> int:
        """Click as ``policy(states) -> actions`` says until the run ends. Book: Example 18.1."""
        check_callable("policy", policy)
        limit = self.max_steps if max_steps is None else check_positive_int("max_steps", max_steps)
        return self._click(lambda: int(check_actions(
            "policy(states)", policy(self.trace()[-1:]), 3, 1)[0]), limit)

    def _restart(self, message: str) -> None:
        self._states, self._actions = [self.start.copy()], []
        self.play.playing, self.play.value = False, 0
        self._message = message
        self._refresh()

    def new_run(self) -> None:
        """Back to the start, keeping the pairs. Book: Section 18.1 (another demonstration)."""
        if self._actions:
            self._runs.append((self._states, self._actions))
        self._restart(f"Run {len(self._runs) + 1}: back at the start.")

    def clear(self) -> None:
        """Forget every recorded pair. Book: Section 18.1 (start the data set D afresh)."""
        self._runs = []
        self._restart("Cleared: nothing recorded.")

    def save(self, path=None) -> Path:
        """Write the pairs to ``path`` (default: the text box), .csv or .npz. Book: D of 18.1."""
        if self.n_pairs == 0:
            raise ValueError("nothing to save: no state-action pairs recorded yet")
        target = self.path_text.value.strip() if path is None else path
        out = Path(save_demonstrations(target, self.demonstrations()))
        self._message = f"Saved {_count(self.n_pairs, 'pair')} to {out.name}."
        self._refresh(redraw=False)
        return out

    def _save_clicked(self) -> None:
        try:
            self.save()
        except (TypeError, ValueError, OSError) as exc:  # shown to the person, not raised
            self._message = f"Not saved: {exc}"
            self._refresh(redraw=False)

    @contextlib.contextmanager
    def hold_redraw(self) -> Iterator[None]:
        """Clicks in this block update the record; one redraw at the end. Book: none (drawing)."""
        self._quiet += 1
        try:
            yield
        finally:
            self._quiet -= 1
            self._refresh()

    # Hill, axes and legend are drawn once and kept as a background; a click moves the animated
    # artists and draws them over a copy of it (blitting), a quarter of a full redraw's time.
    def _build_figure(self, figsize, dpi: int) -> None:
        with book_style():
            fig, axes = new_figure(*figsize, 1, 2)
            fig.set_dpi(dpi)
            canvas = FigureCanvasAgg(fig)
            hill, phase = axes[0]
            draw_hill(hill, self.problem)
            phase_axes(phase, self.problem)
            action_legend(phase, loc="upper left", fontsize=9)
            line = dict(linestyle="none", markersize=4)
            self._pairs = [phase.plot([], [], marker=ACTION_MARKERS[a], color=ACTION_COLORS[a],
                                      zorder=3, **line)[0] for a in range(3)]
            self._past = phase.plot([], [], color="0.75", lw=0.8, zorder=1)[0]  # earlier runs
            self._trace = phase.plot([], [], color="0.35", linewidth=1.0, zorder=2)[0]
            self._here = phase.plot([], [], "ko", markersize=9, zorder=5)[0]
            self._car = hill.plot([], [], "o", ms=14, color=COLORS["purple"], zorder=4)[0]
            arrow = dict(arrowstyle="->", mutation_scale=15, lw=2, zorder=5, color=COLORS["red"])
            self._arrow = hill.add_patch(FancyArrowPatch((0, 0), (0, 0), **arrow))
            hill.set_title(" ")  # room for the titles, which move with the rest
            phase.set_title(" ")
            self._dynamic = [self._past, self._trace, *self._pairs, self._here, self._car,
                             self._arrow, hill.title, phase.title]
            for artist in self._dynamic:
                artist.set_animated(True)
            canvas.draw()
            fig.set_layout_engine("none")  # keep the solved layout: the axes never move
            self._background = canvas.copy_from_bbox(fig.bbox)
        self._fig, self._hill_ax, self._phase_ax = fig, hill, phase

    def _move_artists(self) -> None:
        (x, v), y = self._states[-1], np.sin(3 * self._states[-1][0]) + 0.06
        slope = np.array([1.0, 3 * np.cos(3 * x)])
        self._car.set_data([x], [y])
        self._arrow.set_positions((x, y), (x, y) + 4.0 * v * slope / np.hypot(*slope))
        past = [np.vstack([run, [np.nan, np.nan]]) for run, _ in self._runs] or [np.empty((0, 2))]
        self._past.set_data(*np.vstack(past).T)
        D = self.demonstrations()
        for a, line in enumerate(self._pairs):
            line.set_data(*D.states[D.actions == a].T)
        self._trace.set_data(*self.trace().T)
        self._here.set_data([x], [v])
        self._hill_ax.set_title(f"step {self.steps}: x = {x:.3f}, v = {v:.4f}")
        self._phase_ax.set_title(f"your demonstrations: {_count(self.n_pairs, 'pair')} in "
                                 f"{_count(self.n_runs, 'run')}")

    def figure(self):
        """The picture as a plain Figure: the car, the (x, v) record. Book: Appendix F.4's car."""
        with book_style():
            self._move_artists()
        for artist in self._dynamic:
            artist.set_animated(False)  # a plain figure draws everything
        return self._fig

    def _refresh(self, redraw: bool = True) -> None:
        if self._quiet:
            return
        if redraw:
            canvas, buf = self._fig.canvas, io.BytesIO()
            canvas.restore_region(self._background)
            with book_style():
                self._move_artists()
                for artist in self._dynamic:
                    artist.set_animated(True)
                    self._fig.draw_artist(artist)
            size = canvas.get_width_height()
            image = Image.frombuffer("RGBA", size, canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
            image.convert("RGB").save(buf, format="png", compress_level=1)
            self.image.value = buf.getvalue()
            self.renders += 1
        for button in self.buttons:
            button.disabled = self.finished
        self.status.value = (f"{self._message} &nbsp;|&nbsp; run {len(self._runs) + 1}, "
                             f"step {self.steps}, {_count(self.n_pairs, 'pair')} recorded")

    def _repr_mimebundle_(self, **kwargs):
        bundle = dict(self.box._repr_mimebundle_(**kwargs))
        bundle["text/plain"] = repr(self)  # a short text form instead of the boxes' long repr
        return bundle

    def __repr__(self) -> str:
        x, v = self._states[-1]
        return f"DrivingWidget(runs={self.n_runs}, pairs={self.n_pairs}, state=({x:.3f}, {v:.4f}))"
