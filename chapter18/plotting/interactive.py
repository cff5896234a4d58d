"""Drawing functions for DAgger and SMILe (Examples 18.3 and 18.4) that take their results:
``history`` is ``list(alg.iterates(...))``, a map is a grid of P(a = +1 | s) (``action_map``),
computed once so that an explorer only draws it.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from chapter18.plotting import car
from chapter18.plotting.style import ACTION_COLORS, ACTION_MARKERS, FIELD_CMAP, book_style, cycle
from chapter18.policies.mixture import mixing_probabilities, rollout_expert_probabilities

__all__ = ["IterationPanels", "action_map", "comparison_figure", "dagger_figure", "draw_map",
           "draw_mixing", "draw_rollouts", "smile_figure"]

X_TICKS = np.round(np.arange(-1.2, 0.61, 0.3), 1)  # position ticks of the (x, v) panels
BACKGROUND = "0.82"  # earlier data in D
MAP_LABEL = "P(a = +1 | s), accelerate right"
IMAGE = dict(origin="lower", extent=(-1.2, 0.6, -0.07, 0.07), aspect="auto",
             interpolation="nearest")
GREY = ListedColormap([BACKGROUND])


def _occupancy(states: np.ndarray) -> np.ma.MaskedArray:
    """The cells of a 120 x 90 grid over the state box that hold at least one of ``states``."""
    box = ((-0.07, 0.07), (-1.2, 0.6))
    H = np.histogram2d(states[:, 1], states[:, 0], bins=(90, 120), range=box)[0]
    return np.ma.masked_equal(H > 0, False)


def action_map(probabilities, resolution: int = 81) -> np.ndarray:
    """P(a = +1 | s) on a grid over the state box (rows: speed); ``probabilities``: states ->
    (n, 3). Book: the policy maps of Examples 18.3 and 18.4."""
    X, _, S = car.state_grid(None, resolution)
    return np.asarray(probabilities(S))[:, 2].reshape(X.shape)


def draw_map(ax: Axes, grid: np.ndarray):
    """A grid from ``action_map`` as an image over the (x, v) box. Book: Examples 18.3, 18.4."""
    car.phase_axes(ax).set_xticks(X_TICKS)
    return ax.imshow(grid, cmap=FIELD_CMAP, vmin=0.0, vmax=1.0, **IMAGE)


def draw_rollouts(ax: Axes, tau, background: np.ndarray | None = None, size: float = 5.0) -> None:
    """Rollouts in the (x, v) plane, each visited state colored by the action taken, over the
    grid cells holding ``background`` states (earlier data) in grey. Book: Examples 18.3, 18.4.
    """
    car.phase_axes(ax).set_xticks(X_TICKS)
    if background is not None and len(background):
        ax.imshow(_occupancy(background), cmap=GREY, **IMAGE, zorder=0)
    car.draw_trajectory_lines(ax, tau, color="0.45", linewidth=0.5, alpha=0.6)
    car.draw_pairs(ax, tau.visited_states(), tau.taken_actions(), size=size, legend=False)


def _reach(tau) -> str:
    return f"{int(tau.reached_goal.sum())}/{tau.m} reach the goal"


def _draw_rows(fig: Figure, rows, top: float, bottom: float, fontsize: float, legend_y: float,
               background: bool = False) -> Figure:
    """One row per (tau, grid, background states, titles): rollouts | map, placed by hand (no
    layout engine: quick for tall figures), one colorbar, and the action legend at ``legend_y``."""
    W, H = fig.get_size_inches()
    grid = fig.add_gridspec(len(rows), 2, left=0.8 / W, right=1 - 1.25 / W, top=1 - top / H,
                            bottom=bottom / H, hspace=0.62, wspace=0.16)
    images = []
    for r, (tau, image, states, titles) in enumerate(rows):
        left, right = fig.add_subplot(grid[r, 0]), fig.add_subplot(grid[r, 1])
        draw_rollouts(left, tau, background=states)
        images.append(draw_map(right, image))
        right.set_ylabel("")
        for ax, title in zip((left, right), titles, strict=True):
            ax.set_title(title, fontsize=fontsize)
            ax.set_xlabel("" if r < len(rows) - 1 else ax.get_xlabel())
    lo, hi = bottom / H, 1 - top / H
    cax = fig.add_axes((1 - 1.0 / W, lo + 0.25 * (hi - lo), 0.16 / W, 0.5 * (hi - lo)))
    fig.colorbar(images[0], cax=cax, label=MAP_LABEL)
    handles = car.action_handles()
    if background:
        handles.append(Line2D([], [], color=BACKGROUND, marker="s", linestyle="none",
                              label="earlier data in D"))
    fig.legend(handles=handles, loc="upper center", ncols=len(handles),
               bbox_to_anchor=(0.5, legend_y))
    return fig


def dagger_figure(history, maps, final_rollouts, width: float = 11.0,
                  row_height: float = 1.9) -> Figure:
    """Example 18.3: one row per DAgger iteration k, top to bottom. Left: the rollouts of the
    policy after iteration k (the states labelled in iteration k + 1; ``final_rollouts`` for the
    last policy, not labelled), colored by the action taken, over the data set it was fitted to
    (grey). Right: ``maps[k - 1]``, that policy's P(a = +1 | s). Book: Example 18.3.
    """
    K, rows = len(history), []
    for k, it in enumerate(history, start=1):
        tau = final_rollouts if k == K else history[k].rollouts
        role = "final policy, not labelled" if k == K else f"labelled in iteration {k + 1}"
        rows.append((tau, maps[k - 1], it.D.states, (
            f"after iteration {k}: {_reach(tau)} ({role})",
            f"after iteration {k}: P(a = +1 | s), fitted to |D| = {it.n_D}")))
    fig = Figure(figsize=(width, 1.3 + row_height * K))
    return _draw_rows(fig, rows, 0.75, 0.55, 11, 1.0, background=True)


class IterationPanels:
    """Two panels laid out once, updated in place (an explorer's move only renders): rollouts over
    grey data | a policy map, titles of up to two lines; ``m``: the most rollouts shown.
    Book: a row of Example 18.3 or 18.4."""

    def __init__(self, m: int, width: float = 7.0, height: float = 3.0) -> None:
        with book_style():
            self.fig = Figure(figsize=(width, height), layout="constrained")
            left, right = self.fig.subplots(1, 2)
            empty = _occupancy(np.zeros((0, 2)))
            self.background = left.imshow(empty, cmap=GREY, **IMAGE, zorder=0)
            self.lines = [left.plot([], [], color="0.45", linewidth=0.5, alpha=0.6)[0]
                          for _ in range(m)]
            self.points = [left.scatter(np.zeros(0), np.zeros(0), s=5.0, c=ACTION_COLORS[a],
                                        marker=ACTION_MARKERS[a], alpha=0.8, linewidths=0)
                           for a in range(3)]
            self.map = draw_map(right, np.zeros((2, 2)))
            for ax in (left, right):
                car.phase_axes(ax).set(xticks=X_TICKS[1::2], yticks=(-0.05, 0, 0.05))  # few labels
            right.set_ylabel("")
            right.tick_params(labelleft=False)  # the same speed axis as the left panel
            self.titles = (left.set_title("\n", fontsize=10), right.set_title("\n", fontsize=10))
            car.pin_layout(self.fig)  # laid out once: a move only renders

    def update(self, tau, grid: np.ndarray, background=None, titles=("", "")) -> Figure:
        """Show rollouts ``tau``, a map ``grid`` and ``background`` states; return the figure.
        Book: one row of Example 18.3 or 18.4."""
        states = np.zeros((0, 2)) if background is None else background
        self.background.set_data(_occupancy(states))
        for i, line in enumerate(self.lines):  # rollout i up to where it ended (none past tau.m)
            line.set_data(*(tau.states[i, : int(tau.steps[i]) + 1].T if i < tau.m else ([], [])))
        S, A = tau.visited_states(), tau.taken_actions()
        for a, points in enumerate(self.points):
            points.set_offsets(S[A == a])
        self.map.set_data(grid)
        for text, title in zip(self.titles, titles, strict=True):
            text.set_text(title)
        return self.fig


def draw_mixing(ax_expert: Axes, ax_weights: Axes, k_max: int, beta: float, history=None,
                indexing: str = "book") -> None:
    """SMILe's mixing: P(expert) in each iteration's rollouts (book and paper indexing; with
    ``history`` the fraction of expert steps in that run) and who acts in them.
    Book: Algorithm 18.3's (1 - beta)^(k-1) and Categorical((1 - beta)^(i-1)); the paper's.
    """
    ks = np.arange(1, k_max + 1)
    for j, (ix, label) in enumerate((("book", "book's code: 1, then (1 - β)^(k-2)"),
                                     ("paper", "paper: (1 - β)^(k-1)"))):
        st = cycle(j)
        ax_expert.plot(ks, rollout_expert_probabilities(k_max, beta, ix), color=st["color"],
                       marker=st["marker"], linestyle=st["linestyle"], label=label)
    if history is not None:
        ax_expert.plot(ks, [it.expert_fraction for it in history], linestyle="none", marker="x",
                       color="0.2", markersize=8, label=f"this run ({indexing}): fraction of "
                       "expert steps")
    ax_expert.set(xlabel="iteration k", ylabel="P(expert acts) in rollouts", ylim=(-0.03, 1.05),
                  xticks=ks)
    ax_expert.legend(loc="lower left", fontsize=9)
    ax_expert.set_title(f"the expert's share of iteration k's rollouts, β = {beta:g}", fontsize=11)
    shares = np.zeros((k_max, k_max))  # row 0: expert, row i: component i
    for k in ks:  # iteration k's rollouts follow the mixture of the k - 1 components so far
        p_e, w = mixing_probabilities(k - 1, beta, indexing)
        shares[0, k - 1], shares[1:k, k - 1] = p_e, (1 - p_e) * w
    for i in range(k_max):
        style = dict(color="0.25", label="expert") if i == 0 else dict(
            color=cycle(i - 1)["color"], label=f"component {i}", edgecolor="white",
            linewidth=0.5, hatch=("", "//", "..", "xx", "\\\\")[(i - 1) % 5])
        ax_weights.bar(ks, shares[i], bottom=shares[:i].sum(axis=0), width=0.7, **style)
    ax_weights.set(xlabel="iteration k", ylabel="probability of acting", xticks=ks, ylim=(0, 1.0))
    ax_weights.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=9)
    ax_weights.set_title(f"who acts in iteration k's rollouts ({indexing} indexing)", fontsize=11)


def smile_figure(history, maps, final_rollouts, learned_map, beta: float, indexing: str = "book",
                 width: float = 10.0, row_height: float = 1.7) -> Figure:
    """Example 18.4: SMILe's mixing (top), then one row per iteration k: its rollouts and
    ``maps[k - 1]``, the map of the mixture that drove them (expert included); the last row is the
    learned policy (Ps over the components, no expert): ``final_rollouts`` and ``learned_map``.
    Book: Example 18.4.
    """
    K, top = len(history), 4.2
    fig = Figure(figsize=(width, top + 0.55 + row_height * (K + 1)))
    H = fig.get_size_inches()[1]
    mix = fig.add_gridspec(1, 2, left=0.8 / width, right=1 - 1.9 / width, top=1 - 0.35 / H,
                           bottom=1 - 2.95 / H, wspace=0.28)
    draw_mixing(fig.add_subplot(mix[0, 0]), fig.add_subplot(mix[0, 1]), K, beta, history, indexing)
    rows = [(it.rollouts, maps[r], None, (
        f"iteration {it.k}: the expert took {100 * it.expert_fraction:.0f}% of steps; "
        f"{_reach(it.rollouts)}",
        f"its mixture, P(expert) = {it.pi.expert_probability:.2f}: P(a = +1 | s)"))
        for r, it in enumerate(history)]
    rows.append((final_rollouts, learned_map, None, (
        f"learned policy (no expert): {_reach(final_rollouts)}",
        f"learned policy, {K} components weighted by Ps: P(a = +1 | s)")))
    return _draw_rows(fig, rows, top, 0.55, 10, 1 - (top - 0.62) / H)


def comparison_figure(methods, success, steps, labels, eval_m: int, eval_d: int, beta: float,
                      width: float = 9.5, height: float = 5.6) -> Figure:
    """Learners compared: success rate and steps to the goal (failures counted at eval_d) against
    the iteration (left) and the expert labels used (right), from arrays (methods, seeds, k_max):
    mean over seeds, bands +- one standard error.
    Book: Sections 18.1 to 18.3 (the book compares the methods in words, not in a figure).
    """
    fig, axes = car.new_figure(width, height, 2, 2)
    n, k_max = success.shape[1], success.shape[2]
    ks = np.arange(1, k_max + 1)
    for row, (values, ylabel) in enumerate(((success, "success rate"),
                                            (steps, f"steps to the goal (failures: {eval_d})"))):
        mean = values.mean(axis=1)
        se = values.std(axis=1, ddof=1) / np.sqrt(n) if n > 1 else np.zeros_like(mean)
        for i, name in enumerate(methods):
            st = cycle(i)
            for ax, x in ((axes[row, 0], ks), (axes[row, 1], labels[i].mean(axis=0))):
                ax.fill_between(x, mean[i] - se[i], mean[i] + se[i], color=st["color"], alpha=0.2,
                                linewidth=0)
                ax.plot(x, mean[i], color=st["color"], marker=st["marker"],
                        linestyle=st["linestyle"], label=name)
        axes[row, 0].set_ylabel(ylabel)
        axes[row, 0].set_xticks(ks)
    for ax in axes[0]:
        ax.set_ylim(-0.03, 1.03)
    axes[1, 0].set_xlabel("iteration k")
    axes[1, 1].set_xlabel("expert labels used")
    axes[0, 0].legend(loc="lower right")
    axes[0, 0].set_title(f"against the iteration ({n} seeds, bands: +- 1 s.e.)", fontsize=10)
    axes[0, 1].set_title(f"against the labels used ({eval_m} evaluation rollouts, SMILe "
                         f"β = {beta:g})", fontsize=10)
    return fig
