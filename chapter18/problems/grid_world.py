"""A large grid world with a sparse transition model, for maximum entropy IRL at scale.

Algorithm 18.6 sweeps every state, so its cost grows with |S|; at 100 x 100 (10^4 states) a
dense (S, A, S) T of float64 would need 4.0 GB, so T is stored as the sparse (S*A, S) matrix.

Cells are numbered row-major, s = row * n_cols + col. Five actions: north, east, south, west
and stay. A move goes the intended way with probability ``p_intended`` and otherwise slips to
one of the two perpendicular directions (half the rest each); a move into a wall stays put;
"stay" always stays. Every cell has a terrain type; the reward is linear in the one-hot terrain
features, R(s, a) = phi_true[terrain(s)].
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from chapter18._validation import check_array, check_positive_int, check_probability, check_rng
from chapter18.problems.mdp import DiscreteMDP, check_pairs

__all__ = ["GRID_ACTION_NAMES", "GridWorld", "random_terrain"]

GRID_ACTION_NAMES = ("north", "east", "south", "west", "stay")
#: (d_row, d_col) of each action; north is row - 1.
_MOVES = np.array([(-1, 0), (0, 1), (1, 0), (0, -1), (0, 0)])


def random_terrain(n_rows: int, n_cols: int, n_types: int, block: int, rng) -> np.ndarray:
    """A patchwork terrain map (n_rows, n_cols): one random type per block x block square.
    Book: none (a test problem of this project)."""
    n_rows, n_cols = check_positive_int("n_rows", n_rows), check_positive_int("n_cols", n_cols)
    n_types, block = check_positive_int("n_types", n_types), check_positive_int("block", block)
    rng = check_rng("rng", rng)
    coarse = rng.integers(n_types, size=(-(-n_rows // block), -(-n_cols // block)))
    return np.kron(coarse, np.ones((block, block), dtype=np.int64))[:n_rows, :n_cols]


def _transitions(n_rows: int, n_cols: int, p_intended: float) -> sp.csr_array:
    S, A = n_rows * n_cols, len(_MOVES)
    r, c = np.divmod(np.arange(S), n_cols)
    p_side = (1.0 - p_intended) / 2.0
    # Outcomes of each move: intended, then the two perpendicular slips ((a +- 1) mod 4).
    rows, cols, vals = [], [], []
    for a in range(A):  # a loop over five actions; each body is vectorized over all cells
        outcomes = [(4, 1.0)] if a == 4 else [(a, p_intended), ((a + 1) % 4, p_side),
                                               ((a - 1) % 4, p_side)]
        for move, p in (o for o in outcomes if o[1] > 0.0):
            nr = np.clip(r + _MOVES[move, 0], 0, n_rows - 1)
            nc = np.clip(c + _MOVES[move, 1], 0, n_cols - 1)
            rows.append(np.arange(S) * A + a)
            cols.append(nr * n_cols + nc)
            vals.append(np.full(S, p))
    T = sp.coo_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                     shape=(S * A, S))
    return T.tocsr()  # duplicates (two outcomes into the same wall) are summed


class GridWorld(DiscreteMDP):
    """An n_rows x n_cols grid as a ``DiscreteMDP`` with a sparse (S*A, S) T.
    ``terrain`` (n_rows, n_cols) holds integer types 0..k-1 and ``phi_true`` (k,) the reward of
    each type; ``features()`` is the one-hot terrain map beta(s, a), (S, k). Starts b: uniform.
    Book: none (a 10^4-state problem for Algorithm 18.6; the book's examples are small)."""

    def __init__(self, terrain, phi_true, p_intended: float = 0.8, gamma: float = 0.9):
        terrain = np.asarray(terrain)
        if terrain.ndim != 2 or terrain.size == 0 or not np.issubdtype(terrain.dtype, np.integer):
            raise ValueError("terrain must be a non-empty 2-d array of integer terrain types")
        phi_true = check_array("phi_true", phi_true, ndim=1, nonempty=True)
        if terrain.min() < 0 or terrain.max() >= phi_true.size:
            raise ValueError(f"terrain types must lie in {{0, ..., {phi_true.size - 1}}} "
                             "(one phi_true entry each)")
        p_intended = check_probability("p_intended", p_intended)
        super().__init__(_transitions(*terrain.shape, p_intended), phi_true[terrain.ravel()], gamma)
        terrain, phi_true = terrain.astype(np.int64, copy=True), phi_true.copy()
        terrain.setflags(write=False)
        phi_true.setflags(write=False)
        object.__setattr__(self, "terrain", terrain)
        object.__setattr__(self, "phi_true", phi_true)
        object.__setattr__(self, "p_intended", p_intended)

    @classmethod
    def random(cls, n_rows: int = 100, n_cols: int = 100, phi_true=(-1.0, -0.3, 0.0, 0.6, 1.0),
               block: int = 10, rng: int | np.random.Generator = 0, **kw) -> GridWorld:
        """A grid with ``random_terrain`` (blocks of ``block`` cells) drawn with ``rng``.
        Book: none (a test problem of this project for Algorithm 18.6)."""
        phi_true = check_array("phi_true", phi_true, ndim=1, nonempty=True)
        terrain = random_terrain(n_rows, n_cols, phi_true.size, block, check_rng("rng", rng))
        return cls(terrain, phi_true, **kw)

    def __repr__(self) -> str:
        return (f"GridWorld({self.shape[0]} x {self.shape[1]}, {self.phi_true.size} terrain types, "
                f"p_intended={self.p_intended}, gamma={self.gamma})")

    shape = property(lambda self: tuple(self.terrain.shape))

    def features(self) -> np.ndarray:
        """One-hot terrain features per state, (S, k): beta(s, a) = features()[s].
        Book: binary features beta(s, a) as Section 18.5 uses them, for this grid."""
        return (self.terrain.ravel()[:, None] == np.arange(self.phi_true.size)).astype(float)

    def beta(self, states, actions) -> np.ndarray:
        """beta(s, a), (n, k): the terrain one-hot of each state (the action is not used).
        Book: beta(s, a) of Algorithms 18.4 to 18.6."""
        return self._F[check_pairs(states, actions, self.n_states, self.n_actions)[0]]

    @property
    def _F(self) -> np.ndarray:
        if "_features" not in self.__dict__:
            self.__dict__["_features"] = self.features()
            self.__dict__["_features"].setflags(write=False)
        return self.__dict__["_features"]
