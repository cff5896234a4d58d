"""The hex world (book appendix F.1): a discrete MDP on a map of hexagonal tiles.

Tiles are addressed in axial coordinates (i, j); actions 0..5 (the book's 1..6) move east,
north-east, north-west, west, south-west and south-east. An action goes the intended way with
probability 0.7 and veers to the neighbouring direction (index +1 or -1, cyclically) with 0.15
each; a move off the map stays put and costs 1, so R(s, a) = -P(bump | s, a). From a special
tile every action collects its reward and leads to the absorbing terminal state, the LAST index.
"""

from __future__ import annotations

import numpy as np

from chapter18._validation import check_finite_float, check_probability
from chapter18.problems.mdp import DiscreteMDP

__all__ = ["ACTION_NAMES", "DIRECTIONS", "STANDARD_HEXES", "STANDARD_SPECIAL",
           "STRAIGHT_LINE_HEXES", "STRAIGHT_LINE_SPECIAL", "HexWorld"]

#: Axial offsets of the six actions: E, NE, NW, W, SW, SE.
DIRECTIONS = np.array([(1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1)])
ACTION_NAMES = ("east", "north-east", "north-west", "west", "south-west", "south-east")

#: The standard map's 24 tiles, in the book's problem-package order, and its special tiles.
# fmt: off
STANDARD_HEXES = (
    (0, 0), (1, 0), (2, 0), (3, 0), (0, 1), (1, 1), (2, 1), (-1, 2),
    (0, 2), (1, 2), (2, 2), (3, 2), (4, 2), (5, 2), (6, 2), (7, 2),
    (8, 2), (4, 1), (5, 0), (6, 0), (7, 0), (7, 1), (8, 1), (9, 0),
)
# fmt: on
STANDARD_SPECIAL = {(0, 1): 5.0, (2, 0): -10.0, (9, 0): 10.0}

#: The straight-line hex world: seven tiles in a row, +10 at the east end.
STRAIGHT_LINE_HEXES = tuple((i, 0) for i in range(7))
STRAIGHT_LINE_SPECIAL = {(6, 0): 10.0}


def _build(hexes, special, p_intended: float, bump_reward: float):
    n, A = len(hexes), len(DIRECTIONS)
    coords = np.array(hexes, dtype=np.int64)
    low = coords.min(axis=0) - 1  # a dense index grid over the padded bounding box
    grid = np.full(tuple(coords.max(axis=0) - low + 2), -1, dtype=np.int64)
    grid[tuple((coords - low).T)] = np.arange(n)
    target = coords[:, None, :] + DIRECTIONS - low
    nbr = grid[target[..., 0], target[..., 1]]  # (n, 6): the tile in direction a, -1 off the map
    off_map = nbr < 0
    nbr = np.where(off_map, np.arange(n)[:, None], nbr)
    dirs = np.arange(A)
    outcome = np.stack([dirs, (dirs + 1) % A, (dirs - 1) % A], axis=1)  # intended, veers (A, 3)
    p = np.array([p_intended, (1 - p_intended) / 2, (1 - p_intended) / 2])
    T, R = np.zeros((n + 1, A, n + 1)), np.zeros((n + 1, A))
    index = (np.arange(n)[:, None, None], dirs[None, :, None], nbr[:, outcome])
    np.add.at(T, index, np.broadcast_to(p, (n, A, 3)))
    R[:n] = bump_reward * (off_map[:, outcome] * p).sum(axis=2)
    for h, r in special.items():
        k = hexes.index(h)
        T[k], R[k] = 0.0, r
        T[k, :, n] = 1.0
    T[n, :, n] = 1.0  # the absorbing terminal state
    return T, R, coords, off_map


class HexWorld(DiscreteMDP):
    """The hex world as a ``DiscreteMDP``: T (25, 6, 25), R (25, 6), gamma 0.9 for the standard map.
    ``HexWorld()`` is the standard map (24 tiles plus the terminal state);
    ``HexWorld.straight_line()`` the seven-tile line. Starts b: uniform over the tiles. Extra
    attributes: ``hexes`` (axial coordinates in state order), ``coords`` (the same as an array),
    ``special`` (tile -> reward), ``off_map`` (n_tiles, 6): whether each direction leaves the map.
    Book: Appendix F.1 (the book's package has a bug that makes its straight line a copy of the
    standard map; the seven-tile line is the intent)."""

    def __init__(self, hexes=STANDARD_HEXES, special=None, p_intended: float = 0.7,
                 bump_reward: float = -1.0, gamma: float = 0.9):
        hexes = tuple((int(i), int(j)) for i, j in hexes)
        if not hexes or len(set(hexes)) != len(hexes):
            raise ValueError("hexes must list at least one tile, none twice")
        special = {(int(h[0]), int(h[1])): check_finite_float(f"special[{h}]", r)
                   for h, r in (STANDARD_SPECIAL if special is None else special).items()}
        missing = [h for h in special if h not in hexes]
        if missing:
            raise ValueError(f"special names tiles that are not on the map: {missing}")
        p_intended = check_probability("p_intended", p_intended)
        bump_reward = check_finite_float("bump_reward", bump_reward)
        T, R, coords, off_map = _build(hexes, special, p_intended, bump_reward)
        super().__init__(T, R, gamma, np.append(np.full(len(hexes), 1.0 / len(hexes)), 0.0))
        coords.setflags(write=False)
        off_map.setflags(write=False)
        for name, value in (("hexes", hexes), ("coords", coords), ("off_map", off_map),
                            ("special", special), ("p_intended", p_intended),
                            ("bump_reward", bump_reward)):
            object.__setattr__(self, name, value)

    @classmethod
    def straight_line(cls, gamma: float = 0.9, **kw) -> HexWorld:
        """The straight-line hex world: tiles (0, 0) to (6, 0), +10 at (6, 0), 8 states.
        Book: Appendix F.1 (the straight-line variant)."""
        return cls(STRAIGHT_LINE_HEXES, STRAIGHT_LINE_SPECIAL, gamma=gamma, **kw)

    def __repr__(self) -> str:
        return (f"HexWorld({len(self.hexes)} tiles + terminal, special={self.special}, "
                f"p_intended={self.p_intended}, gamma={self.gamma})")

    terminal = property(lambda self: self.n_states - 1,
                        doc="Index of the absorbing terminal state (the last one).")

    n_tiles = property(lambda self: len(self.hexes))

    def state_index(self, hex_) -> int:
        """The state index of tile (i, j). Book: Appendix F.1 (tiles in axial coordinates)."""
        key = (int(hex_[0]), int(hex_[1]))
        if key not in self.hexes:
            raise ValueError(f"hex_ {hex_} is not a tile of this map")
        return self.hexes.index(key)

    def special_states(self) -> np.ndarray:
        """Indices of the special tiles, in ``special`` order. Book: Appendix F.1."""
        return np.array([self.hexes.index(h) for h in self.special], dtype=np.int64)

    def centers(self) -> np.ndarray:
        """Cartesian centres of the tiles (pointy-top hexagons of unit radius), (n, 2).
        Book: Appendix F.1 (for drawing the map)."""
        i, j = self.coords[:, 0], self.coords[:, 1]
        return np.stack([np.sqrt(3.0) * (i + 0.5 * j), 1.5 * j], axis=1)

    def tile_features(self) -> np.ndarray:
        """One indicator per tile, the terminal state all zeros, (S, n_tiles): a state-only feature
        map for maximum entropy IRL. Book: Section 18.5 (features on Appendix F.1's world)."""
        return np.eye(self.n_states, self.n_tiles)
