"""Drawing functions of the summary (Section 18.7) and the exercises (Section 18.8): each takes
results computed in a notebook cell and returns a ``Figure`` (18.7's curves: ``plotting.gail``)."""

from __future__ import annotations

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrowPatch, Rectangle

from chapter18.plotting.car import new_figure, phase_axes
from chapter18.plotting.gail import draw_discriminator
from chapter18.plotting.style import COLORS, FIELD_CMAP, cycle

__all__ = ["comparison_figure", "elevator_figure", "generalization_figure", "lane_change_figure",
           "mean_and_se", "non_binary_figure", "policy_map_figure", "requirements_figure",
           "surrogate_reward_figure"]

_PANELS = {"success": "success rate", "steps_to_goal": "steps to the goal\n(successful rollouts)",
           "expert_labels": "expert labels used\n(solid: demonstrations, hatched: queries)",
           "simulator_rollouts": "learner rollouts in the simulator"}


def mean_and_se(values) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error (ddof 1; 0 for one value) on the last axis, NaNs out. Book: 18.7."""
    v = np.asarray(values, dtype=float)
    n = np.maximum((~np.isnan(v)).sum(axis=-1), 1)
    with np.errstate(invalid="ignore"):
        mean = np.where(np.isnan(v).all(axis=-1), np.nan, np.nansum(v, axis=-1) / n)
        sd = np.sqrt(np.nansum((v - mean[..., None]) ** 2, axis=-1) / np.maximum(n - 1, 1))
    return mean, np.where(n > 1, sd / np.sqrt(n), 0.0)


def comparison_figure(methods, scores: dict, expert: dict, title: str = "") -> Figure:
    """A bar per method and panel (``scores``, each (methods, seeds)): the mean, a standard error,
    a dot per seed; demonstrations + queries (hatched); ``expert`` dotted. Book: Section 18.7."""
    y, queries = np.arange(len(methods))[::-1], np.asarray(scores["expert_queries"], dtype=float)
    fig, axes = new_figure(13.0, 4.4, 1, 4, sharey=True)
    for ax, name in zip(axes[0], _PANELS, strict=True):
        split = name == "expert_labels"  # demonstration pairs, then the queries hatched
        vals = np.asarray(scores["demonstration_pairs" if split else name], dtype=float)
        (mean, se), bars = mean_and_se(vals + queries if split else vals), mean_and_se(vals)[0]
        for i in range(len(methods)):
            c = cycle(i)["color"]
            ax.barh(y[i], np.nan_to_num(bars[i]), color=c + "CC", edgecolor=c, height=0.62)
            if split:
                ax.barh(y[i], mean_and_se(queries)[0][i], left=bars[i], color="white", edgecolor=c,
                        hatch="///", height=0.62)
            else:
                ax.plot(vals[i], np.full(vals.shape[1], y[i]), marker=cycle(i)["marker"],
                        color="0.15", mfc="white", linestyle="none", markersize=5, zorder=3)
        if split or name == "success":
            ax.set_xlim(0, 1.15 * float(np.max(mean + se)) if split else 1.05)
        if name in expert:
            ax.axvline(expert[name], color="0.3", linestyle=":", linewidth=1.4)
            ax.text(expert[name], y[0] + 0.55, "expert", ha="center", va="bottom", fontsize=10,
                    color="0.25")
        ok = ~np.isnan(mean)
        ax.errorbar(mean[ok], y[ok], xerr=se[ok], fmt="none", ecolor="0.2", capsize=3, lw=1.2,
                    zorder=4)
        ax.set(xlabel=_PANELS[name], ylim=(-0.6, len(methods) - 0.1))
        ax.grid(axis="x", alpha=0.3)
    axes[0, 0].set_yticks(y, methods)
    fig.suptitle(title, fontsize=12)
    return fig


def requirements_figure(needs: dict, columns) -> Figure:
    """What each method needs (``needs``: method -> an entry per column): a disc for "yes", a
    half disc for a qualified yes (its words beside it), a circle for "no". Book: 18.7's table."""
    fig, axes = new_figure(12.0, 3.9)
    ax, kw = axes[0, 0], {"marker": "o", "linestyle": "none"}
    st = {"yes": {}, "part": {"fillstyle": "left", "markerfacecoloralt": "white"},
          "no": {"markerfacecolor": "white", "markeredgecolor": "0.6"}}
    for i, row in enumerate(needs.values()):
        y = len(needs) - 1 - i
        for j, need in enumerate(row):
            ax.plot(j, y, color=cycle(i)["color"], markersize=15, **kw, **st.get(need, st["part"]))
            if need not in st:
                ax.text(j + 0.17, y, need, va="center", fontsize=10, color="0.25")
    ax.set_xticks(range(len(columns)), [c.replace(" ", "\n", 1) for c in columns])
    ax.set_yticks(range(len(needs)), list(needs)[::-1])
    ax.xaxis.tick_top()
    ax.set(xlim=(-0.5, len(columns) - 0.2), ylim=(-0.6, len(needs) - 0.4))
    ax.spines[:].set_visible(False)
    ax.tick_params(length=0)
    labels = ("needed", "in part, or either", "not needed")
    handles = [Line2D([], [], color="0.35", markersize=11, label=text, **kw, **st[key])
               for key, text in zip(st, labels, strict=True)]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=3, fontsize=10,
              frameon=False)
    return fig


def policy_map_figure(P, trajectories=None, title: str = "", label: str = "P(a = +1 | s)"):
    """An explorer's map of ``P`` (r, r), one action's probability on ``state_grid(None, r)``, with
    rollouts as dark lines (one collection); few ticks keep redraws cheap. Book: Section 18.7."""
    fig = Figure(figsize=(6.0, 4.0))
    ax = fig.subplots()
    image = ax.imshow(P, origin="lower", aspect="auto", extent=(-1.2, 0.6, -0.07, 0.07),
                      cmap=FIELD_CMAP, vmin=0, vmax=1)
    phase_axes(ax).set(xticks=(-1.2, -0.6, 0.0, 0.6), yticks=(-0.07, 0.0, 0.07))
    tau = trajectories
    lines = [] if tau is None else [tau.states[i, : tau.steps[i] + 1] for i in range(tau.m)]
    ax.add_collection(LineCollection(lines, colors="0.15", linewidths=0.8))
    ax.set_title(title, fontsize=11, y=1.0)  # y: a fixed position, not searched at every draw
    fig.colorbar(image, ax=ax, label=label, fraction=0.05, pad=0.02, ticks=(0, 0.5, 1))
    return fig


def generalization_figure(n_bins, table_counts, params: dict, n_rollouts, train, test) -> Figure:
    """Free parameters against bins per axis (``params``: name -> count), and agreement with the
    expert on training pairs (solid) and fresh states (dashed) per model. Book: Exercise 18.1."""
    fig, axes = new_figure(12.5, 4.4, 1, 2)
    ax, names = axes[0, 0], list(train)
    ax.plot(n_bins, table_counts, color=cycle(0)["color"],
            label="one distribution per cell: (|A| − 1) n²")
    ax.axhline(params["softmax"], color=cycle(names.index("softmax"))["color"], linestyle="--",
               label=f"softmax over features: |A| k = {params['softmax']}")
    for name in (n for n in names if n != "softmax"):
        b, p, st = int(name.split()[1].split("x")[0]), params[name], cycle(names.index(name))
        ax.plot(b, p, marker=st["marker"], color=st["color"], linestyle="none", markersize=9)
        ax.annotate(f"{b}×{b}: {p}", (b, p), textcoords="offset points", xytext=(6, -12),
                    fontsize=10)
    ax.set(yscale="log", xlabel="bins per axis n (|S| = n² cells)", ylabel="free parameters")
    ax.legend(loc="upper left", fontsize=10)
    ax.set_title("Parameters to learn from the same demonstrations", fontsize=12)
    ax, N = axes[0, 1], np.asarray(n_rollouts)
    for i, name in enumerate(names):
        st = {k: cycle(i)[k] for k in ("color", "marker")}
        ax.plot(N, train[name], **st, label=f"{name}: training pairs")
        ax.plot(N, test[name], **st, mfc="white", linestyle="--", label=f"{name}: fresh states")
    ax.axhline(1 / 3, color="0.5", linestyle=":", linewidth=1.0)
    ax.text(N[-1], 1 / 3 - 0.01, "uniform guess", ha="right", va="top", fontsize=10, color="0.35")
    ax.set(xscale="log", ylim=(0.25, 1.03), xlabel="expert demonstrations (rollouts)",
           ylabel="agreement with the expert, mean π(a_E | s)")
    ax.set_xticks(N, [str(v) for v in N])
    ax.legend(loc="center right", bbox_to_anchor=(1.0, 0.42), fontsize=9)
    ax.set_title("The gap between training and fresh states", fontsize=12)
    return fig


def lane_change_figure(T, truck: int, policies: dict, features: dict, changes: dict,
                       feature_title: str, d: int, steps: int = 6) -> Figure:
    """The road (dense T (S, A, S)) and two policies' greedy paths from the truck's lane, their
    feature expectations (name -> mu) and their lane changes (name -> dict). Book: Exercise 18.3."""
    n = T.shape[0]
    fig, axes = new_figure(13.0, 4.2, 1, 3, width_ratios=(1.3, 0.7, 0.7))
    ax, colors = axes[0, 0], (COLORS["blue"], COLORS["red"])
    for k in range(n + 1):
        ax.axhline(0.5 - k, color="0.35", **({"lw": 2.0} if k in (0, n) else {"ls": (0, (6, 5))}))
    ax.add_patch(Rectangle((steps - 1.4, -truck - 0.3), 1.2, 0.6, fc="0.55", ec="0.2"))
    ax.text(steps - 0.8, -truck, "truck", ha="center", va="center", color="white", fontsize=10)
    for i, (name, pi) in enumerate(policies.items()):
        lanes = [truck]
        for _ in range(steps):  # follow the policy's greedy action on the deterministic road
            lanes.append(int(np.argmax(T[lanes[-1], int(np.argmax(pi[lanes[-1]]))])))
        y = -np.array(lanes) + (0.06, -0.06)[i]
        ax.plot(np.arange(steps + 1), y, **{**cycle(i), "color": colors[i]}, lw=2.2, label=name)
        ax.add_patch(FancyArrowPatch((steps - 0.1, y[-1]), (steps + 0.4, y[-1]), arrowstyle="-|>",
                                     mutation_scale=16, color=colors[i]))
    sides = {0: " (left)", n - 1: " (right)"}
    ax.set_yticks(-np.arange(n), [f"lane {k}" + sides.get(k, "") for k in range(n)])
    ax.set(xlim=(-0.3, steps + 0.6), ylim=(0.5 - n - 0.1, 1.25), xlabel="time step")
    ax.legend(loc="upper center", ncol=2, fontsize=10, frameon=False)
    ax.set_title("Starting behind the truck", fontsize=12)
    (name_e, mu_e), (name_l, mu_l) = features.items()
    ch_e, ch_l = ([c["left"], c["right"]] for c in changes.values())
    panels = ((["open road\nahead", "no lane\nchange"], list(mu_e), list(mu_l), feature_title),
              (["left\nchanges", "right\nchanges"], ch_e, ch_l, "behavior: mirrored"))
    for ax, (labels, ve, vl, title) in zip(axes[0, 1:], panels, strict=True):
        x = np.arange(len(labels))
        ax.bar(x - 0.19, ve, 0.36, color=colors[0], label=name_e)
        ax.bar(x + 0.19, vl, 0.36, color="white", edgecolor=colors[1], hatch="//", label=name_l)
        ax.set_xticks(x, labels)
        ax.set_ylim(0, 1.3 * max(ve + vl))
        ax.set_title(title, fontsize=12)
        ax.legend(loc="upper right", fontsize=10)
    axes[0, 1].set_ylabel(f"discounted count over {d} steps")
    return fig


def non_binary_figure(scale: dict, averaging: dict | None = None) -> Figure:
    """phi and the margin t as feature 2's scale grows (``scale``), then with ``averaging`` two
    traces and their mu raw and binned (without it the left panel alone). Book: Exercise 18.4."""
    fig, axes = (new_figure(13.0, 4.2, 1, 3, width_ratios=(1.1, 1.0, 1.0)) if averaging
                 else new_figure(5.0, 3.5))
    ax, s, error = axes[0, 0], scale["scales"], scale["relative_error"]
    for j in range(2):
        ax.plot(s, scale["phi"][:, j], **cycle(j),
                label=f"φ of feature {j + 1} (policy off by {100 * error[j]:.0f}%)")
    for i, side in ((0, "left"), (len(s) - 1, "right")):
        ax.annotate(f"t = {scale['t'][i]:.2f}", (s[i], 0.5), ha=side, va="center", fontsize=10,
                    color="0.25")
    ax.set(xscale="log", ylim=(-0.03, 1.38), yticks=np.linspace(0, 1, 6),
           xlabel="scale s of feature 2 (its values times s)",
           ylabel="weight φ (margin t at the ends)")
    ax.legend(loc="upper center", fontsize=10, frameon=False)
    ax.set_title("Scale decides where the weight goes", fontsize=12, y=None if averaging else 1.0)
    if averaging is None:
        return fig
    ax, k = axes[0, 1], np.arange(1, len(averaging["constant"]) + 1)
    ax.step(k, averaging["constant"], where="mid", color=cycle(2)["color"], linewidth=2.2,
            label="always 0.5")
    ax.step(k, averaging["alternating"], where="mid", color=cycle(3)["color"], linewidth=1.6,
            linestyle="--", label="0 and 1 in turn")
    for e in averaging["edges"]:
        ax.axhline(e, color="0.6", linewidth=0.8, linestyle=":")
    ax.set(ylim=(-0.08, 1.3), xlabel="step k", ylabel="feature value β(s_k, a_k)")
    ax.legend(loc="upper center", ncol=2, fontsize=10, frameon=False)
    ax.set_title("Two different behaviors", fontsize=12)
    ax = axes[0, 2]
    (mu_c, mu_a), (mu_cb, mu_ab) = averaging["mu_raw"], averaging["mu_binned"]
    vc, va, x = [mu_c[0], *mu_cb], [mu_a[0], *mu_ab], np.arange(4)
    ax.bar(x - 0.19, vc, 0.36, color=cycle(2)["color"], label="always 0.5")
    ax.bar(x + 0.19, va, 0.36, color="white", edgecolor=cycle(3)["color"], hatch="//",
           label="0 and 1 in turn")
    ax.axvline(0.5, color="0.5", linewidth=1.0)
    ax.set_xticks(x, ["raw", "bin low", "bin middle", "bin high"])
    top = max(vc + va)
    ax.text(0, top * 1.06, f"t = {averaging['t_raw']:.2f}", ha="center", fontsize=10)
    ax.text(2, top * 1.06, f"binned: t = {averaging['t_binned']:.2f}", ha="center", fontsize=10)
    ax.set(ylim=(0, top * 1.45), ylabel="feature expectation μ (γ = 1)")
    ax.legend(loc="upper center", ncol=2, fontsize=10, frameon=False)
    ax.set_title("Equal means, unless binned", fontsize=12)
    return fig


def elevator_figure(floors, panels: dict, overlay: tuple | None = None, title: str = "",
                    width: float = 13.0, height: float = 3.8) -> Figure:
    """Time per floor of each p (``panels``: title -> p), the last hatched, with the dots of
    ``overlay`` = (label, p). Book: Exercise 18.5."""
    fig, axes = new_figure(width, height, 1, len(panels), sharey=True)
    for i, (ax, (name, p)) in enumerate(zip(axes[0], panels.items(), strict=True)):
        last = i == len(panels) - 1
        c = COLORS["purple"] if last else (COLORS["blue"], COLORS["green"], COLORS["red"])[i % 3]
        ax.bar(floors, p, color=c + "AA", edgecolor=c, linewidth=1.5, hatch="//" if last else "")
        ax.set(xticks=floors, xlabel="floor")
        ax.set_title(name, fontsize=12)
    if overlay is not None:
        axes[0, -1].plot(floors, overlay[1], color=COLORS["green"], marker="o", linestyle="none",
                         label=overlay[0])
        axes[0, -1].legend(loc="upper right", fontsize=10)
    top = max(0.45, 1.1 * max(np.max(p) for p in panels.values()))
    axes[0, 0].set(ylabel="relative duration", ylim=(0, top))
    fig.suptitle(title, fontsize=12)
    return fig


def surrogate_reward_figure(gail, phis: dict, vmax: float = 3.0, resolution: int = 81) -> Figure:
    """-log C_phi(s, a) over the plane for a pairwise ``gail``, a column per action, a row per
    discriminator (``phis``: title -> phi). Book: Exercise 18.6."""
    fig, axes = new_figure(13.0, 3.4 * len(phis) + 0.4, len(phis), 3, sharex=True, sharey=True)
    for i, (title, phi) in enumerate(phis.items()):
        for a, ax in enumerate(axes[i]):
            image = draw_discriminator(ax, gail, phi, a, resolution, reward=True, vmax=vmax)
            ax.set_title(f"a = {('-1', '0', '+1')[a]}, {title}", fontsize=11)
            ax.set(**({"ylabel": ""} if a else {}), **({"xlabel": ""} if i < len(phis) - 1 else {}))
    fig.colorbar(image, ax=axes, label=r"$-\log C_\phi(s, a)$ (clipped at %g)" % vmax,
                 fraction=0.03, pad=0.01)
    return fig
