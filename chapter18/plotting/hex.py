"""Drawing the hex world on given axes: tiles shaded by a value, rewards, visitation, policies.

Tiles are pointy-top hexagons at ``HexWorld.centers()``; the terminal state is not drawn;
special tiles get a dark outline. Nothing here touches global matplotlib state.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.colors import Normalize, TwoSlopeNorm

from chapter18.plotting.style import FIELD_CMAP
from chapter18.problems.hex_world import DIRECTIONS, HexWorld

__all__ = ["REWARD_CMAP", "draw_hex_map", "draw_hex_policy", "draw_hex_rewards", "draw_hex_values",
           "draw_hex_visitation", "hex_axes", "hex_vertices", "tile_rewards"]

#: A diverging map for signed rewards (red negative, blue positive), centred at 0.
REWARD_CMAP = "RdBu"


def hex_vertices(centers: np.ndarray, radius: float = 1.0) -> np.ndarray:
    """The six corners of a pointy-top hexagon around each centre, (n, 6, 2).

    Book: drawing for the hex world of Appendix F.1.
    """
    angles = np.deg2rad(30.0 + 60.0 * np.arange(6))
    corners = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.asarray(centers, dtype=float)[:, None, :] + corners


def _world(world) -> HexWorld:
    if not isinstance(world, HexWorld):
        raise TypeError(f"world must be a HexWorld, got {type(world).__name__}")
    return world


def _tile_values(world: HexWorld, values, name: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape not in ((_world(world).n_tiles,), (world.n_states,)):
        raise ValueError(f"{name} must have one entry per tile ({world.n_tiles}) or state "
                         f"({world.n_states}), got {v.shape}")
    return v[: world.n_tiles]


def hex_axes(ax: Axes, world: HexWorld, margin: float = 1.2) -> Axes:
    """Equal aspect, no frame, limits around the map. Book: drawing the hex world (Appendix F.1)."""
    c = _world(world).centers()
    ax.set_aspect("equal")
    ax.set_xlim(c[:, 0].min() - margin, c[:, 0].max() + margin)
    ax.set_ylim(c[:, 1].min() - margin, c[:, 1].max() + margin)
    ax.set_axis_off()
    return ax


def draw_hex_map(ax: Axes, world: HexWorld, values, *, cmap=FIELD_CMAP, norm=None, vmin=None,
                 vmax=None, colorbar: bool = True, label: str = "", annotate: bool = True,
                 fmt: str = "{:.1f}", fontsize: float = 8.5, title: str | None = None):
    """Shade every tile by ``values`` (per tile, or per state with the terminal ignored) and
    return the ``PolyCollection``; ``annotate`` writes each value in its tile.
    Book: drawing for the hex world of Appendix F.1.
    """
    v = _tile_values(world, values, "values")
    if norm is None:
        norm = Normalize(np.min(v) if vmin is None else vmin, np.max(v) if vmax is None else vmax)
    special = np.isin(np.arange(world.n_tiles), world.special_states())
    coll = PolyCollection(hex_vertices(world.centers(), 0.97), array=v, cmap=cmap, norm=norm,
                          edgecolors=np.where(special, "0.1", "white").tolist(),
                          linewidths=np.where(special, 2.0, 0.8))
    ax.add_collection(coll)
    hex_axes(ax, world)
    if annotate:
        rgba = coll.to_rgba(v)
        light = rgba[:, :3] @ [0.299, 0.587, 0.114] > 0.55
        for (x, y), val, is_light in zip(world.centers(), v, light, strict=True):
            text = fmt.format(val)
            text = text[1:] if text.startswith("-") and float(text) == 0.0 else text  # no "-0"
            ax.text(x, y, text, ha="center", va="center", fontsize=fontsize,
                    color="0.1" if is_light else "white")
    if colorbar:
        ax.figure.colorbar(coll, ax=ax, label=label, fraction=0.04, pad=0.02, shrink=0.8)
    if title:
        ax.set_title(title)
    return coll


def draw_hex_values(ax: Axes, world: HexWorld, V, **kw):
    """Shade the tiles by a value function V (S,). Book: the hex world figures of Chapter 7."""
    return draw_hex_map(ax, world, V, **{"label": "value U(s)", **kw})


def tile_rewards(world: HexWorld) -> np.ndarray:
    """Each tile's reward for the maps: the special tiles' rewards, 0 elsewhere (bump costs aside).

    Book: Appendix F.1 (the special tiles' rewards).
    """
    r = np.zeros(_world(world).n_tiles)
    r[world.special_states()] = list(world.special.values())
    return r


def draw_hex_rewards(ax: Axes, world: HexWorld, rewards=None, *, limit: float | None = None, **kw):
    """Shade the tiles by a state reward (default ``tile_rewards(world)``) on a map centred at 0.

    Book: drawing for the hex world of Appendix F.1.
    """
    r = tile_rewards(world) if rewards is None else _tile_values(world, rewards, "rewards")
    lim = float(np.max(np.abs(r))) if limit is None else float(limit)
    lim = lim if lim > 0 else 1.0
    return draw_hex_map(ax, world, r, cmap=REWARD_CMAP, norm=TwoSlopeNorm(0.0, -lim, lim),
                        **{"label": "reward R(s)", **kw})


def draw_hex_visitation(ax: Axes, world: HexWorld, visitation, *, vmax: float | None = None, **kw):
    """Shade the tiles by a (discounted) state visitation, normalized over the tiles to sum 1.

    Book: Eq. 18.18's visitation drawn on the hex world.
    """
    x = np.clip(_tile_values(world, visitation, "visitation"), 0.0, None)
    x = x / x.sum() if x.sum() > 0 else x
    kw = {"label": "discounted visitation (share)", "fmt": "{:.2f}", **kw}
    return draw_hex_map(ax, world, x, vmin=0.0, vmax=float(x.max()) if vmax is None else vmax, **kw)


def draw_hex_policy(ax: Axes, world: HexWorld, pi, *, color: str = "0.1", length: float = 0.62,
                    min_probability: float = 0.1, width: float = 0.06):
    """Arrows from each tile's centre toward the neighbours, of length proportional to pi(a | s)
    (actions below ``min_probability`` and special tiles get none); returns the arrows.
    Book: drawing for the hex world of Appendix F.1.
    """
    P = np.asarray(pi, dtype=float)
    if P.shape != (_world(world).n_states, world.n_actions):
        raise ValueError(f"pi must be a policy table ({world.n_states}, 6), got {P.shape}")
    i, j = DIRECTIONS[:, 0], DIRECTIONS[:, 1]
    dirs = np.stack([np.sqrt(3.0) * (i + 0.5 * j), 1.5 * j], axis=1)
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    special = set(world.special_states().tolist())
    arrows = []
    for s, (x, y) in enumerate(world.centers()):  # one artist per arrow (matplotlib's API)
        for a in np.flatnonzero(P[s] >= min_probability) if s not in special else ():
            dx, dy = length * P[s, a] * dirs[a]
            arrows.append(ax.arrow(x - 0.15 * dx, y - 0.15 * dy, dx, dy, width=width,
                                   head_width=3.2 * width, head_length=3.0 * width,
                                   length_includes_head=True, color=color, zorder=3))
    return arrows
