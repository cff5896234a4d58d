"""Plotting functions shared by the notebooks and the registered figures.

Each function draws on a given ``matplotlib.axes.Axes`` and returns what it drew, so one function
serves the static figure, the notebook cell and the interactive explorer. None of them changes
global matplotlib state; wrap figure creation in ``chapter18.style.book_style()``.

Units: the book gives the mountain car's position and speed without units; the axes say
"position x" and "speed v (per step)" (v is the change of x per time step).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FixedFormatter, FixedLocator

from chapter18.plotting.style import (
    ACTION_COLORS,
    ACTION_LABELS,
    ACTION_MARKERS,
    COLORS,
    FIELD_CMAP,
)
from chapter18.policies.tabular import DiscreteConditionalPolicy
from chapter18.problems.mountain_car import MountainCar

__all__ = ["X_LABEL", "V_LABEL", "action_handles", "action_legend", "draw_action_probability",
           "draw_binned_policy", "draw_car", "draw_hill", "draw_pairs", "draw_trajectory_lines",
           "new_figure", "phase_axes", "pin_layout", "state_grid"]

X_LABEL = "position x"
V_LABEL = "speed v (per step)"
UNCOVERED_COLOR = "#CFE8F7"  # light blue: no training data (as Example 18.1's caption)
MAP_NAMES = ("P(a = -1 | s)", "P(a = 0 | s)", "P(a = +1 | s)")  # a colorbar's label, per action


def new_figure(width: float, height: float, nrows: int = 1, ncols: int = 1, **subplot_kw):
    """A pyplot-free ``Figure`` with a grid of axes (constrained layout).
    Book: none (figure plumbing)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **subplot_kw)
    return fig, axes


def pin_layout(fig: Figure, ticks: bool = True) -> Figure:
    """Lay ``fig`` out once and pin it, so that redrawing it only renders (an explorer's move): an
    Agg canvas that keeps its renderer, no layout engine, fixed axis labels, titles and (unless
    ``ticks=False``, for axes whose limits move) ticks. Book: none (figure plumbing)."""
    FigureCanvasAgg(fig)
    fig.draw_without_rendering()
    fig.set_layout_engine("none")
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if ticks:
                locs = axis.get_majorticklocs()
                axis.set_major_formatter(FixedFormatter(axis.major.formatter.format_ticks(locs)))
                axis.set_major_locator(FixedLocator(locs))
            xy = axis.label.get_transform().transform(axis.label.get_position())
            axis.set_label_coords(*ax.transAxes.inverted().transform(xy))
        ax.set_title(ax.get_title(), y=ax.title.get_position()[1], fontsize=ax.title.get_fontsize())
    return fig


def phase_axes(ax: Axes, problem: MountainCar | None = None) -> Axes:
    """Label and bound an axes as the (x, v) state plane of the mountain car.
    Book: the (x, v) plane of Examples 18.1, 18.3 and 18.4."""
    problem = problem or MountainCar()
    ax.set_xlim(problem.x_min, problem.x_max)
    ax.set_ylim(problem.v_min, problem.v_max)
    ax.set_xlabel(X_LABEL)
    ax.set_ylabel(V_LABEL)
    ax.axvline(problem.goal, color="0.3", linewidth=1.0, linestyle=":")
    return ax


def state_grid(problem: MountainCar | None = None,
               resolution: int = 101) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A regular grid over the state box: (X, V) meshes and the states (resolution^2, 2).
    Book: the (x, v) plane of Examples 18.1, 18.3 and 18.4."""
    problem = problem or MountainCar()
    xs = np.linspace(problem.x_min, problem.x_max, resolution)
    vs = np.linspace(problem.v_min, problem.v_max, resolution)
    X, V = np.meshgrid(xs, vs)
    return X, V, np.stack([X.ravel(), V.ravel()], axis=1)


def action_handles(actions=(0, 1, 2)) -> list[Line2D]:
    """Legend handles of the action colors and markers. Book: the actions of Appendix F.4."""
    return [Line2D([], [], color=ACTION_COLORS[a], marker=ACTION_MARKERS[a], linestyle="none",
                   label=ACTION_LABELS[a]) for a in actions]


def action_legend(ax: Axes, loc: str = "upper left", actions=(0, 1, 2), **kw) -> None:
    """A legend of the action colors and markers.
    Book: the actions of Appendix F.4, as the chapter's figures color them."""
    ax.legend(handles=action_handles(actions), loc=loc, **kw)


def draw_pairs(ax: Axes, states, actions, size: float = 8.0, alpha: float = 0.8,
               legend: bool = True):
    """Scatter state-action pairs in the (x, v) plane, colored and marked by action.
    Book: the demonstrations of Example 18.1."""
    states = np.asarray(states, dtype=float)
    actions = np.asarray(actions)
    artists = []
    for a in range(3):
        sel = actions == a
        if sel.any():
            artists.append(
                ax.scatter(states[sel, 0], states[sel, 1], s=size, c=ACTION_COLORS[a],
                           marker=ACTION_MARKERS[a], alpha=alpha, linewidths=0, rasterized=True)
            )
    if legend:
        action_legend(ax, actions=sorted(set(int(a) for a in np.unique(actions) if a >= 0)))
    return artists


def draw_trajectory_lines(ax: Axes, trajectories, color: str = "0.55", linewidth: float = 0.6,
                          alpha: float = 0.7):
    """Thin lines through each rollout's states, up to where it ended.
    Book: the rollouts of Examples 18.3 and 18.4."""
    lines = []
    for i in range(trajectories.m):
        n = int(trajectories.steps[i]) + 1
        pts = trajectories.states[i, :n]
        lines.extend(ax.plot(pts[:, 0], pts[:, 1], color=color, linewidth=linewidth, alpha=alpha,
                             zorder=1))
    return lines


def draw_action_probability(
    ax: Axes,
    probabilities: Callable[[np.ndarray], np.ndarray],
    problem: MountainCar | None = None,
    action: int = 2,
    resolution: int = 101,
    colorbar: bool = True,
):
    """Shade the (x, v) plane by pi(action | s); ``probabilities`` maps states to (n, 3).
    Book: the policy maps of Examples 18.3 and 18.4."""
    problem = problem or MountainCar()
    X, V, S = state_grid(problem, resolution)
    P = np.asarray(probabilities(S))[:, action].reshape(X.shape)
    mesh = ax.pcolormesh(X, V, P, cmap=FIELD_CMAP, vmin=0.0, vmax=1.0, shading="auto",
                         rasterized=True)
    phase_axes(ax, problem)
    if colorbar:
        ax.figure.colorbar(mesh, ax=ax, label=MAP_NAMES[action], fraction=0.05, pad=0.02)
    return mesh


def draw_binned_policy(ax: Axes, policy: DiscreteConditionalPolicy, action: int = 2,
                       colorbar: bool = True):
    """Draw a tabular policy bin by bin: pi(action | bin), uncovered bins in light blue, hatched.
    Book: Example 18.1's binned policy."""
    b = policy.binning
    if b.state_dim != 2:
        raise ValueError("draw_binned_policy draws two-dimensional binnings only")
    xe, ve = b.edges(0), b.edges(1)
    P = policy.table[:, action].reshape(b.n_bins).T  # rows: speed bins, columns: position bins
    covered = policy.covered_cells.reshape(b.n_bins).T
    mesh = ax.pcolormesh(xe, ve, np.ma.masked_where(~covered, P), cmap=FIELD_CMAP, vmin=0, vmax=1)
    ax.pcolormesh(xe, ve, np.ma.masked_where(covered, np.ones_like(P)), vmin=0, vmax=1, hatch="//",
                  cmap=ListedColormap([UNCOVERED_COLOR]), edgecolor="white", linewidth=0)
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ve[0], ve[-1])
    ax.set_xlabel(X_LABEL)
    ax.set_ylabel(V_LABEL)
    if colorbar:
        ax.figure.colorbar(mesh, ax=ax, label=MAP_NAMES[action], fraction=0.05, pad=0.02)
    return mesh


def draw_hill(ax: Axes, problem: MountainCar | None = None, color: str = "0.35"):
    """The hill y = sin(3x) over the position range, with the goal marked.
    Book: Appendix F.4's mountain car."""
    problem = problem or MountainCar()
    xs = np.linspace(problem.x_min, problem.x_max, 300)
    ys = np.sin(3 * xs)
    ax.fill_between(xs, ys, -1.15, color="0.9", zorder=0)
    ax.plot(xs, ys, color=color, linewidth=2.0, zorder=1)
    gy = np.sin(3 * problem.goal)
    ax.plot([problem.goal, problem.goal], [gy, gy + 0.35], color="0.2", linewidth=1.5)
    ax.fill([problem.goal, problem.goal + 0.07, problem.goal], [gy + 0.35, gy + 0.29, gy + 0.23],
            color=COLORS["green"])
    ax.set_xlim(problem.x_min - 0.02, problem.x_max + 0.1)
    ax.set_ylim(-1.15, 1.45)
    ax.set_xlabel(X_LABEL)
    ax.set_ylabel("height sin(3x)")
    return ax


def draw_car(ax: Axes, x: float, v: float = 0.0, color: str = COLORS["purple"],
             arrow_scale: float = 4.0):
    """The car at position x on the hill, with an arrow for its velocity along the slope.
    Book: Appendix F.4's mountain car."""
    y = float(np.sin(3 * x))
    car = ax.plot([x], [y + 0.06], marker="o", markersize=14, color=color, zorder=4)[0]
    slope = 3 * np.cos(3 * x)
    direction = np.array([1.0, slope]) / np.hypot(1.0, slope)
    dx, dy = arrow_scale * v * direction
    arrow = None
    if abs(v) > 1e-9:
        arrow = ax.annotate("", xy=(x + dx, y + 0.06 + dy), xytext=(x, y + 0.06), zorder=5,
                            arrowprops=dict(arrowstyle="->", color=COLORS["red"], linewidth=2.0))
    return car, arrow
