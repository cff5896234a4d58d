"""Drawing functions for GAIL (Section 18.6): Figure 18.3 and a run's ``GAILIteration`` records,
as computed (``runs``: label -> ``list(gail.iterates(...))``); none runs an experiment."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch
from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

from chapter18.algorithms.gail import GAIL, StateActionPairs, surrogate_reward
from chapter18.plotting import car
from chapter18.plotting.style import COLORS, FIELD_CMAP, cycle

__all__ = ["CURVES", "draw_discriminator", "figure_18_3", "gail_evolution_figure",
           "gail_iteration_figure", "gail_training_figure"]

_SIGN = ("-1", "0", "+1")


def _box(ax, xy, w, h, text, color):
    ax.add_patch(FancyBboxPatch(xy, w, h, boxstyle="round,pad=0.012,rounding_size=0.03",
                                facecolor=color + "22", edgecolor=color, linewidth=2.0))
    ax.text(xy[0] + w / 2, xy[1] + h - 0.035, text, ha="center", va="top", fontsize=12)


def _arrow(ax, a, b, color="0.25"):
    ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=18, lw=1.8, color=color))


def figure_18_3(policy_pairs, expert_pairs) -> Figure:
    """Figure 18.3 redrawn, with ``policy_pairs`` and ``expert_pairs`` ((states, actions)) in
    the pair boxes and the feedback -log C to the policy (our addition). Book: Figure 18.3."""
    fig = Figure(figsize=(12.5, 5.2))
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set(xlim=(0, 1), ylim=(0, 1))
    ax.axis("off")
    purple, blue, green, orange = (COLORS[k] for k in ("purple", "blue", "green", "orange"))
    _box(ax, (0.02, 0.58), 0.11, 0.2, "state\ns = (x, v)", "#777777")
    _box(ax, (0.19, 0.58), 0.15, 0.2, "policy\n" + r"$\pi_\theta(a \mid s)$", purple)
    _box(ax, (0.42, 0.47), 0.22, 0.40, "simulated state-action pairs", blue)
    _box(ax, (0.42, 0.03), 0.22, 0.40, "expert state-action pairs D", green)
    _box(ax, (0.74, 0.30), 0.23, 0.30, "discriminator\n$C_\\phi(s, a)$\n= P(simulated | s, a)",
         orange)
    for (x0, y0), pairs in (((0.455, 0.515), policy_pairs), ((0.455, 0.075), expert_pairs)):
        inset = ax.inset_axes([x0, y0, 0.17, 0.26], transform=ax.transData)
        car.draw_pairs(inset, *pairs, size=4.0, legend=False)
        car.phase_axes(inset).set(xticks=[], yticks=[])
        inset.set_xlabel("position x", fontsize=9, labelpad=1)
        inset.set_ylabel("speed v", fontsize=9, labelpad=1)
    _arrow(ax, (0.13, 0.68), (0.19, 0.68))
    _arrow(ax, (0.34, 0.68), (0.42, 0.68))
    ax.text(0.38, 0.70, "roll out", ha="center", va="bottom", fontsize=10.5, color="0.25")
    _arrow(ax, (0.64, 0.62), (0.74, 0.52), color=blue)
    _arrow(ax, (0.64, 0.28), (0.74, 0.38), color=green)
    ax.plot([0.855, 0.855, 0.265], [0.60, 0.94, 0.94], color=orange, lw=1.8, solid_capstyle="round")
    _arrow(ax, (0.265, 0.94), (0.265, 0.78), color=orange)  # feedback, routed above the boxes
    ax.text(0.56, 0.955, "surrogate reward $-\\log C_\\phi(s, a)$ (Exercise 18.6): a trust region "
            "step on $\\theta$", ha="center", va="bottom", fontsize=11, color=orange)
    car.action_legend(ax, loc="lower left", bbox_to_anchor=(0.02, 0.06),
                      title="actions in the pairs", fontsize=10.5, title_fontsize=11)
    ax.text(0.855, 0.27, "gradient ascent on $\\phi$\n(Eq. 18.19)", ha="center", va="top",
            fontsize=11, color=orange)
    return fig


def draw_discriminator(ax, gail: GAIL, phi, action: int = 2, resolution: int = 81,
                       reward: bool = False, vmax: float = 3.0):
    """Shade the (x, v) plane by C_phi(s, a) of one action (red: looks simulated), or by the
    surrogate reward -log C_phi(s, a) clipped at ``vmax``; pairwise inputs only; returns the
    image. Book: C_phi of Section 18.6; its surrogate reward, Exercise 18.6."""
    X, V, S = _pairwise_grid(gail, resolution)
    x, C = gail.inputs.pair_inputs(S, np.full(len(S), action)), gail.discriminator
    if reward:
        Z, kw = surrogate_reward(C, phi, x), {"cmap": FIELD_CMAP, "vmin": 0.0, "vmax": vmax}
    else:
        Z, kw = C.probability(phi, x), {"cmap": "RdBu_r", "vmin": 0.0, "vmax": 1.0}
    return _field(ax, gail.problem, Z.reshape(X.shape), **kw)


def _pairwise_grid(gail: GAIL, resolution: int):
    if not isinstance(gail.inputs, StateActionPairs):  # a window has no (x, v) map
        raise TypeError("the (x, v) maps need a pairwise discriminator (StateActionPairs)")
    return car.state_grid(gail.problem, resolution)


def _field(ax, problem, Z, **kw):
    image = ax.imshow(Z, origin="lower", aspect="auto", interpolation="nearest",
                      extent=(problem.x_min, problem.x_max, problem.v_min, problem.v_max), **kw)
    car.phase_axes(ax, problem)
    return image


def _draw_iteration(top, bottom, gail: GAIL, it, action: int, n_show: int, resolution: int):
    """C_phi(s, a) after the update on ``top``; on ``bottom``, pi(a | s) of the policy rolled out
    with ``n_show`` of its rollouts; axes drawn before are updated in place."""
    X, _, S = _pairwise_grid(gail, resolution)
    C = gail.discriminator.probability(it.phi, gail.inputs.pair_inputs(S, np.full(len(S), action)))
    P = np.asarray(gail.policy.probabilities(it.theta_before, S))[:, action]
    title = f"iteration {it.k}: accuracy {it.accuracy:.2f}"
    if gail.inputs.absorbing:
        goal = gail.discriminator.probability(it.phi, gail.inputs.absorbing_input())[0]
        title += f"\nC(goal) = {float(goal):.2f}"
    t = it.samples
    bottom_title = f"success {it.success_rate:.2f}, {it.steps:.0f} steps"
    if not top.images:  # the first call: the artists
        _field(top, gail.problem, C.reshape(X.shape), cmap="RdBu_r", vmin=0.0, vmax=1.0)
        top.set_title(title, fontsize=11)
        _field(bottom, gail.problem, P.reshape(X.shape), cmap=FIELD_CMAP, vmin=0.0, vmax=1.0)
        car.draw_trajectory_lines(bottom, t.select(slice(n_show)), color="white", linewidth=1.0,
                                  alpha=0.9)
        bottom.set_title(bottom_title, fontsize=11)
    top.images[0].set_data(C.reshape(X.shape))
    bottom.images[0].set_data(P.reshape(X.shape))
    for i, line in enumerate(bottom.lines[1:]):  # lines[0]: the goal
        line.set_data(*t.states[i, : t.steps[i] + 1].T)
    top.title.set_text(title)
    bottom.title.set_text(bottom_title)
    return top.images[0], bottom.images[0]


def gail_evolution_figure(gail: GAIL, history, iterations=(1, 4, 9, 30), action: int = 2,
                          n_show: int = 6, resolution: int = 81) -> Figure:
    """Per iteration k (1..k_max): top, C_phi(s, a) after its discriminator update; bottom,
    pi(a | s) of the policy it rolled out (``theta_before``) with ``n_show`` of its rollouts.
    Book: Section 18.6 (the alternation of Eq. 18.19's two players)."""
    if any(not 1 <= k <= len(history) for k in iterations):
        raise ValueError(f"iterations must lie in 1..{len(history)}, got {list(iterations)}")
    fig, axes = car.new_figure(max(6.0, 3.0 * len(iterations) + 1.0), 6.4, 2, len(iterations),
                               sharex=True, sharey=True)
    for j, k in enumerate(iterations):
        images = _draw_iteration(*axes[:, j], gail, history[k - 1], action, n_show, resolution)
        axes[0, j].set_xlabel("")
        if j:
            axes[0, j].set_ylabel("")
            axes[1, j].set_ylabel("")
    fig.colorbar(images[0], ax=axes[0, :], label=f"C(s, a = {_SIGN[action]})\nP(simulated)",
                 fraction=0.03, pad=0.01)
    fig.colorbar(images[1], ax=axes[1, :], label=f"policy P(a = {_SIGN[action]} | s)",
                 fraction=0.03, pad=0.01)
    return fig


def gail_iteration_figure(gail: GAIL, iteration, action: int = 2, n_show: int = 3,
                          resolution: int = 41, fig: Figure | None = None) -> Figure:
    """An explorer's two panels of one record: C_phi(s, a) after the update (red: simulated) and
    the policy rolled out, with ``n_show`` rollouts; ``fig`` (an earlier call's) is redrawn in
    place, and a fixed layout, few ticks and no colorbars keep that cheap. Book: Section 18.6."""
    if fig is None:
        fig, p = Figure(figsize=(8.0, 3.5)), gail.problem
        fig.subplots_adjust(left=0.1, right=0.98, bottom=0.14, top=0.84, wspace=0.08)
        for ax in fig.subplots(1, 2, sharey=True):
            ax.set(xticks=(-1.0, -0.5, 0.0, 0.5), yticks=(p.v_min, 0.0, p.v_max))
            ax.set_title("", y=1.0)  # a fixed position, not searched for at every draw
    left, right = fig.axes
    _draw_iteration(left, right, gail, iteration, action, n_show, resolution)
    right.set_ylabel("")
    left.title.set_text(f"C(s, a = {_SIGN[action]}), red = simulated\n"
                        + left.get_title().replace("\n", ", "))
    right.title.set_text(f"P(a = {_SIGN[action]} | s), dark = 1\n" + right.get_title())
    return fig


#: The per-iteration quantities ``gail_training_figure`` can draw (``GAILIteration`` attributes).
CURVES = {"accuracy": "discriminator accuracy", "success_rate": "success rate",
          "steps": "steps per rollout", "true_return": "true return (not used)",
          "switch_rate": "action switches per 100 steps", "entropy": "policy entropy (nats)",
          "surrogate_return": "surrogate return", "objective": "Eq. 18.19 after the update",
          "kl": "KL of the policy step"}


def gail_training_figure(runs: dict, expert: dict | None = None,
                         show=("accuracy", "success_rate", "steps")) -> Figure:
    """Per-iteration curves of GAIL runs (label -> records), a panel per quantity in ``show``
    (``CURVES``), ``expert`` values dotted, chance (0.5) marked; success, steps and true return
    use the problem's goal and reward, which GAIL never sees. Book: Section 18.6."""
    if not isinstance(runs, dict) or not runs:
        raise TypeError("runs must be a non-empty dict label -> list of GAILIteration records")
    unknown = [k for k in show if k not in CURVES]
    if unknown:
        raise ValueError(f"show must name curves among {sorted(CURVES)}, got {unknown}")
    expert = expert or {}
    fig, axes = car.new_figure(4.2 * len(show), 4.0, 1, len(show))
    for ax, key in zip(axes[0], show, strict=True):
        for i, (label, history) in enumerate(runs.items()):
            ax.plot([it.k for it in history], [getattr(it, key) for it in history], **cycle(i),
                    markersize=4, markevery=3, label=label)
        ax.set(xlabel="iteration", ylabel=CURVES[key])
        if key == "accuracy":
            ax.axhline(0.5, color="0.4", linestyle="--", linewidth=1.0)
            ax.text(1, 0.5, " chance", va="top", fontsize=10, color="0.3")
            ax.set_ylim(0.4, 1.02)
        if key == "success_rate":
            ax.set_ylim(-0.03, 1.03)
        if key == "switch_rate":  # log scale, plain tick labels
            ax.set_yscale("log")
            ax.yaxis.set_major_locator(FixedLocator([1, 2, 5, 10, 20, 50, 100]))
            ax.yaxis.set_major_formatter(ScalarFormatter())
            ax.yaxis.set_minor_formatter(NullFormatter())
        if key in expert and key != "success_rate":
            ax.axhline(expert[key], color="0.4", linestyle=":", linewidth=1.2)
            ax.text(1, expert[key], " expert", va="bottom", fontsize=10, color="0.3")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(runs), 3), fontsize=10.5)
    return fig
