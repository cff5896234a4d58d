"""Figures of maximum margin IRL (Section 18.4) from ``list(irl.iterates(...))``: the margin
geometry of Figure 18.2 and the hex world result. No pyplot. (Section 18.5's figures are in
``chapter18.plotting.max_entropy``.)
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Polygon

from chapter18.plotting.car import new_figure
from chapter18.plotting.hex import draw_hex_policy, draw_hex_rewards
from chapter18.plotting.style import COLORS, cycle
from chapter18.problems.hex_world import HexWorld

__all__ = ["convex_hull", "draw_margin_iteration", "hex_max_margin_figure",
           "margin_iterations_figure"]

EXPERT, POLICY, PHI = COLORS["red"], COLORS["blue"], COLORS["purple"]
TRAIL_NAMES = ("forest steps μ₁", "lakeside steps μ₂")
SUPERSCRIPT = str.maketrans("0123456789()", "⁰¹²³⁴⁵⁶⁷⁸⁹⁽⁾")  # plain text draws faster than TeX


def _sup(symbol: str, i: int) -> str:
    return symbol + f"({i})".translate(SUPERSCRIPT)


def _turn(a, b, c) -> float:  # > 0 for a left turn a -> b -> c
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def convex_hull(points) -> np.ndarray:
    """Vertices of the convex hull of 2-d points, counter-clockwise (Andrew's monotone chain).

    Book: none (geometry for Figure 18.2's reachable set).
    """
    P = np.unique(np.asarray(points, dtype=float), axis=0)
    if P.shape[0] < 3:
        return P

    def half(pts):
        out: list[np.ndarray] = []
        for p in pts:  # a few dozen points
            while len(out) >= 2 and _turn(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(P) + half(P[::-1]))


def _limits(points, pad: float = 1.5):
    P = np.concatenate([np.atleast_2d(p) for p in points])
    return (P[:, 0].min() - pad, P[:, 0].max() + pad), (P[:, 1].min() - pad, P[:, 1].max() + pad)


def _arrow(ax, tip, tail, style, color, width, size, zorder):
    props = {"arrowstyle": style, "color": color, "linewidth": width, "mutation_scale": size,
             "shrinkA": 0, "shrinkB": 0}
    ax.annotate("", xy=tip, xytext=tail, zorder=zorder, arrowprops=props)


def _label(ax, text, xy, offset, color, size=11, ha="left"):
    ax.annotate(text, xy, textcoords="offset points", xytext=offset, fontsize=size, color=color,
                ha=ha)


def draw_margin_iteration(ax: Axes, iterates, k: int, mu_E, *, reachable=None, limits=None,
                          feature_names=TRAIL_NAMES, legend: bool = True, phi_length: float = 3.0,
                          expert: str = "$\\mu_E$"):
    """Iteration k (0-based) of a two-feature run in the plane: mu_E, the policies 1..k+1 found,
    the max-margin separator (solid, halfway between the dashed lines through mu_E and the closest
    mu_i), phi perpendicular to it, the margin t, and the next policy's mu (open circle).
    ``iterates`` is ``list(irl.iterates(...))``; the hull of ``reachable`` points is shaded;
    ``expert`` names mu_E (plain text such as "μᴇ" draws faster). Book: Figure 18.2 (a row).
    """
    mu_E = np.asarray(mu_E, dtype=float)
    mus = np.array([it.mu for it in iterates[: k + 1]])
    if mu_E.shape != (2,) or mus.shape[1] != 2:
        raise ValueError("draw_margin_iteration draws problems with exactly two features")
    t, phi = float(iterates[k].t), np.asarray(iterates[k].phi, dtype=float)
    new_mu = iterates[k + 1].mu if k + 1 < len(iterates) else None
    hull = None if reachable is None else convex_hull(reachable)
    if hull is not None:
        ax.add_patch(Polygon(hull, facecolor="0.92", edgecolor="0.75", zorder=0,
                             label="reachable by some policy"))
    limits = limits or _limits([mu_E, mus] + [p for p in (new_mu, hull) if p is not None])
    (x0, x1), (y0, y1) = limits
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    if t > 0 and np.linalg.norm(phi) > 0:
        u = phi / np.linalg.norm(phi)
        v = np.array([-u[1], u[0]])  # along the lines
        span = 2.0 * max(x1 - x0, y1 - y0) * np.array([-1.0, 1.0])[:, None] * v
        for offset, solid in ((u @ mu_E, False), (u @ mu_E - t, False), (u @ mu_E - t / 2, True)):
            seg = offset * u + span
            ax.plot(seg[:, 0], seg[:, 1], "-" if solid else "--", color=PHI if solid else "0.45",
                    linewidth=2.2 if solid else 1.2, zorder=2,
                    label="max-margin separator" if solid else None)
        tip = mu_E + phi_length * u
        _arrow(ax, tip, mu_E, "-|>", PHI, 2.4, 20, 5)
        ax.text(*(tip + 0.5 * u), _sup("φ", k + 1), color=PHI, fontsize=14, ha="center",
                va="center")
        # the margin: a double arrow across the band beside the closest earlier mu, inside the axes
        support, shift = mus[np.argmax(mus @ u)], 0.14 * max(x1 - x0, y1 - y0)
        for side in (1.0, -1.0):
            base = support + side * shift * v
            ends = np.stack([base, base + t * u])
            if np.all((ends > [x0, y0]) & (ends < [x1, y1])):
                break
        _arrow(ax, base + t * u, base, "<|-|>", "0.2", 1.4, 12, 4)
        box = {"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none",
               "alpha": 0.85}
        ax.text(*(base + 0.5 * t * u + side * 0.35 * shift * v), f"t = {t:.2f}", fontsize=11,
                color="0.15", ha="left" if side * v[0] >= 0 else "right", va="center", bbox=box)
    ax.plot(mus[:, 0], mus[:, 1], "o", markersize=8, color=POLICY, zorder=6,
            label="earlier policies μ⁽ⁱ⁾")
    for i, mu in enumerate(mus):
        _label(ax, _sup("μ", i + 1), mu, (7, -13), POLICY)
    same = new_mu is not None and np.allclose(new_mu, mu_E)
    if new_mu is not None:
        ax.plot(*new_mu, "o", markersize=13 if same else 9, markerfacecolor="none",
                markeredgecolor=POLICY, markeredgewidth=1.8, zorder=8,
                label="RL's next policy, optimal for φ")
        _label(ax, _sup("μ", k + 2) + (f" = {expert}" if same else ""), new_mu,
               (12, -16) if same else (8, 5), POLICY)
    ax.plot(*mu_E, "*", markersize=17, color=EXPERT, markeredgecolor="white", zorder=7,
            label=f"expert {expert}")
    if not same:
        _label(ax, expert, mu_E, (-8, 8), EXPERT, size=12, ha="right")
    ax.set_aspect("equal")
    ax.set_xlabel(feature_names[0])
    ax.set_ylabel(feature_names[1])
    if legend:
        ax.legend(loc="lower left", fontsize=9, framealpha=0.9, frameon=True)
    return ax


def margin_iterations_figure(iterates, mu_E, iterations=(0, 1, 2), reachable=None,
                             feature_names=TRAIL_NAMES, width: float = 6.8,
                             height_per_row: float = 4.3):
    """Figure 18.2: the given iterations (0-based) of a two-feature run, top to bottom, on shared
    axes; ``iterates`` is ``list(irl.iterates(...))``. Book: Figure 18.2.
    """
    extra = [] if reachable is None else [reachable]
    limits = _limits([mu_E] + [it.mu for it in iterates] + extra)
    fig, axes = new_figure(width, height_per_row * len(iterations), nrows=len(iterations), ncols=1)
    for row, k in enumerate(iterations):
        draw_margin_iteration(axes[row, 0], iterates, k, mu_E, reachable=reachable, limits=limits,
                              feature_names=feature_names, legend=row == 0)
        axes[row, 0].set_title(f"iteration {k + 1}: margin t = {iterates[k].t:.2f}", loc="left")
    return fig


def hex_max_margin_figure(world: HexWorld, expert_pi, iterates, lam, mu_E, feature_names,
                          width: float = 13.0, height: float = 3.9):
    """Max-margin IRL on the hex world: the expert's policy, the mixture's heaviest policy, and
    the feature expectations of the expert, the mixture and the first policy (relative to the
    expert's). ``iterates`` is ``list(irl.iterates(...))``, ``lam`` the mixture weights.
    Book: Section 18.4 (the hex world of Appendix F.1).
    """
    fig, axes = new_figure(width, height, 1, 3, gridspec_kw={"width_ratios": [1, 1, 0.9]})
    mus, mu_E = np.array([it.mu for it in iterates]), np.asarray(mu_E, dtype=float)
    main = int(np.argmax(lam))
    panels = ((expert_pi, "expert policy (optimal for the true reward)"),
              (iterates[main].theta, f"largest mixture component, $\\lambda$ = {lam[main]:.2f}"))
    for ax, (pi, title) in zip(axes[0, :2], panels, strict=True):
        draw_hex_rewards(ax, world, colorbar=False, annotate=False)
        draw_hex_policy(ax, world, pi)
        ax.set_title(title, fontsize=11)
    ax, x = axes[0, 2], np.arange(len(feature_names))
    scale = np.where(np.abs(mu_E) > 0, mu_E, 1.0)
    series = (("expert $\\mu_E$", mu_E), ("mixture $\\mu_\\lambda$", lam @ mus),
              ("first (random) policy $\\mu^{(1)}$", mus[0]))
    for j, (label, mu) in enumerate(series):
        ax.bar(x + (j - 1) * 0.26, mu / scale, width=0.26, color=cycle(j)["color"], label=label,
               hatch=("", "//", "..")[j], edgecolor="white")
    ax.set_xticks(x, [n.replace(" the ", "\n") for n in feature_names], fontsize=9)
    ax.set_ylabel("feature expectation / expert's")
    ax.set_ylim(0, 1.35)
    ax.legend(fontsize=9, loc="upper left", ncols=2)
    gap = np.linalg.norm(mu_E - lam @ mus)
    ax.set_title(f"$\\|\\mu_E - \\mu_\\lambda\\|$ = {gap:.4f} after {len(iterates)} iterations",
                 fontsize=11)
    return fig
