"""Small discrete problems for the IRL sections (the book gives none for them).

``ForkedTrail`` has exactly two binary features, so every mu lives in the plane (Figure 18.2).
``LaneChange`` is mirror-symmetric, so mirrored policies have equal mu (Exercise 18.3).
``hex_margin_features`` are binary features of the hex world for maximum margin IRL.
Each problem is a ``DiscreteMDP`` whose reward R = phi_true . beta is the expert's hidden one.
"""

from __future__ import annotations

import numpy as np

from chapter18._validation import check_array, check_positive_int
from chapter18.problems.hex_world import HexWorld
from chapter18.problems.mdp import DiscreteMDP, check_pairs

__all__ = [
    "FOREST_LAKE_PHI",
    "FORKS",
    "HEX_MARGIN_FEATURE_NAMES",
    "LANE_ACTIONS",
    "ForkedTrail",
    "LaneChange",
    "hex_margin_features",
]

#: (forest cells, lakeside cells) on the two branches of each fork of the default trail.
FORKS = ((4, 1), (4, 2), (4, 4), (3, 1), (1, 4), (3, 3))
#: The expert hiker's reward weights on (forest, lake): it prefers the lake, 4 to 3.
FOREST_LAKE_PHI = (0.6, 0.8)


def _read_only(*arrays):
    for arr in arrays:
        arr.setflags(write=False)


class ForkedTrail(DiscreteMDP):
    """A trail of forks: at fork i the hiker takes the forest (action 0) or the lake branch (1).
    Each branch has ``branch_length`` cells; fork i's forest branch has its first f_i cells in the
    forest and its lake branch its first l_i cells by the lake (``forks`` lists (f_i, l_i)). The
    branches rejoin at the next fork; after the last one the trail ends in an absorbing state
    without features. Deterministic, starts at the first fork; with gamma = 1 a policy's mu counts
    (forest steps, lakeside steps) over ``trail_length`` steps.
    Book: none (designed for Figure 18.2, whose caption describes the geometry only)."""

    def __init__(self, forks=FORKS, branch_length: int = 4, phi_true=FOREST_LAKE_PHI,
                 gamma: float = 1.0):
        forks = tuple((int(f), int(g)) for f, g in forks)
        L = check_positive_int("branch_length", branch_length)
        if not forks or any(not (0 <= c <= L) for fork in forks for c in fork):
            raise ValueError(f"forks must list forks with cell counts in 0..branch_length = {L}")
        phi_true = check_array("phi_true", phi_true, shape=(2,)).copy()
        n, block = len(forks), 1 + 2 * L  # a block: fork cell, forest branch, lake branch
        S = n * block + 1
        forks_cells = np.arange(n) * block
        T, F = np.zeros((S, 2, S)), np.zeros((S, 2))
        for side in (0, 1):  # forest, lake
            T[forks_cells, side, forks_cells + 1 + side * L] = 1.0  # take the branch
            for p in range(L):  # the cells of one branch, vectorized over forks
                cell = forks_cells + 1 + side * L + p
                T[cell, :, cell + 1 if p < L - 1 else np.append(forks_cells[1:], S - 1)] = 1.0
                F[cell, side] = p < np.array(forks)[:, side]
        T[S - 1, :, S - 1] = 1.0
        super().__init__(T, np.repeat((F @ phi_true)[:, None], 2, axis=1), gamma, np.eye(S)[0])
        _read_only(F, phi_true)
        for name, value in (("forks", forks), ("branch_length", L), ("phi_true", phi_true),
                            ("state_features", F)):
            object.__setattr__(self, name, value)

    def __repr__(self) -> str:
        return (f"ForkedTrail(forks={self.forks}, branch_length={self.branch_length}, "
                f"gamma={self.gamma})")

    trail_length = property(lambda self: len(self.forks) * (self.branch_length + 1),
                            doc="Steps from the first fork to the end: the depth d covering it.")

    def beta(self, states, actions) -> np.ndarray:
        """(in the forest, by the lake) of each state, (n, 2); binary; the action is not used.
        Book: the binary features beta(s, a) of Section 18.4 (Figure 18.2's problem)."""
        return self.state_features[check_pairs(states, actions, self.n_states, self.n_actions)[0]]

    def fork_policy(self, choices) -> np.ndarray:
        """The deterministic policy (S, 2) that takes branch ``choices[i]`` (0 forest, 1 lake) at
        fork i.
        Book: none (a deterministic policy on Figure 18.2's trail)."""
        c = np.asarray(choices)
        if c.shape != (len(self.forks),) or not np.isin(c, (0, 1)).all():
            n = len(self.forks)
            raise ValueError(f"choices must hold 0 (forest) or 1 (lake) for each of the {n} forks")
        pi = np.repeat([[1.0, 0.0]], self.n_states, axis=0)
        pi[np.arange(len(self.forks)) * (1 + 2 * self.branch_length)] = np.eye(2)[c]
        return pi

    def all_fork_policies_mu(self) -> np.ndarray:
        """mu of all 2^n deterministic fork choices, (2^n, 2): their convex hull is every
        policy's reachable set. Book: Figure 18.2 (the feature expectations policies can reach)."""
        n = len(self.forks)
        F = np.repeat(self.state_features[:, None, :], 2, axis=1)
        choices = (np.arange(2**n)[:, None] >> np.arange(n)) & 1
        d = self.trail_length
        return np.array([self.feature_expectations(self.fork_policy(c), F, depth=d)
                         for c in choices])


#: Actions of the lane-change problem.
LANE_ACTIONS = ("keep lane", "change left", "change right")


class LaneChange(DiscreteMDP):
    """A road with ``n_lanes`` lanes (0 = leftmost) and a slow truck in the middle lane.
    Actions: keep lane, change left, change right (a change off the road keeps the lane).
    Deterministic, starts uniform over the lanes. Binary features beta(s, a): "open road ahead"
    (not the truck's lane) and "no lane change". Road and features are mirror-symmetric, so
    ``right_only`` and ``left_only`` have equal mu. The default phi_true (0.8, 0.6) makes
    leaving the truck's lane worth one lane change.
    Book: Exercise 18.3 (the left-only and right-only lane changers of its solution)."""

    def __init__(self, n_lanes: int = 3, phi_true=(0.8, 0.6), gamma: float = 0.9):
        n = check_positive_int("n_lanes", n_lanes)
        if n < 3 or n % 2 == 0:
            raise ValueError("n_lanes must be an odd number >= 3 (the truck takes the middle lane)")
        phi_true = check_array("phi_true", phi_true, shape=(2,)).copy()
        lanes = np.arange(n)
        target = np.stack([lanes, np.maximum(lanes - 1, 0), np.minimum(lanes + 1, n - 1)], axis=1)
        T = np.zeros((n, 3, n))
        T[lanes[:, None], np.arange(3), target] = 1.0
        open_road = np.broadcast_to((lanes != n // 2)[:, None], (n, 3))
        F = np.stack([open_road, target == lanes[:, None]], axis=2).astype(float)
        super().__init__(T, F @ phi_true, gamma)
        _read_only(F, phi_true)
        for name, value in (("truck_lane", n // 2), ("phi_true", phi_true), ("feature_tensor", F)):
            object.__setattr__(self, name, value)

    def __repr__(self) -> str:
        return (f"LaneChange(n_lanes={self.n_states}, truck_lane={self.truck_lane}, gamma="
                f"{self.gamma})")

    def beta(self, states, actions) -> np.ndarray:
        """(open road ahead, no lane change) of each pair, (n, 2); binary.
        Book: Exercise 18.3 (its two binary features)."""
        return self.feature_tensor[check_pairs(states, actions, self.n_states, self.n_actions)]

    def _one_way(self, action: int) -> np.ndarray:
        pi = np.repeat([[1.0, 0.0, 0.0]], self.n_states, axis=0)
        pi[self.truck_lane] = np.eye(3)[action]
        return pi

    def right_only(self) -> np.ndarray:
        """Leave the truck's lane to the right, else keep the lane: policy table (S, 3).
        Book: Exercise 18.3 (the right-only lane changer)."""
        return self._one_way(2)

    def left_only(self) -> np.ndarray:
        """Leave the truck's lane to the left, else keep the lane: policy table (S, 3).
        Book: Exercise 18.3 (the left-only lane changer)."""
        return self._one_way(1)

    def lane_change_counts(self, pi, depth: int) -> dict[str, float]:
        """Expected discounted numbers of left and right lane changes within ``depth`` steps.
        Book: Exercise 18.3 (where the two policies differ although their mu agree)."""
        x_pi = self.discounted_visitation(pi, depth=depth)[:, None] * np.asarray(pi)
        lanes = np.arange(self.n_states)
        right = lanes < self.n_states - 1
        return {"left": float(x_pi[lanes > 0, 1].sum()), "right": float(x_pi[right, 2].sum())}


#: Names of ``hex_margin_features``' columns.
HEX_MARGIN_FEATURE_NAMES = ("on the +10 tile", "on the +5 tile", "not on the -10 tile",
                            "aims on the map")


def hex_margin_features(world):
    """Binary features beta(s, a) of a ``HexWorld`` for maximum margin IRL: a callable -> (n, 4).
    Columns (``HEX_MARGIN_FEATURE_NAMES``): on the +10 tile; on the +5 tile; NOT on the -10 tile;
    the intended move stays on the map. The last two are complements, also 1 in the terminal
    state, so that the expert pursues every feature and the book's phi >= 0 can still express
    "avoid the -10 tile" and "avoid the walls" (a reward constant over all states changes no
    policy).
    Book: Section 18.4 on the hex world of Appendix F.1 (the book gives no features for it)."""
    if not isinstance(world, HexWorld):
        raise TypeError(f"world must be a HexWorld, got {type(world).__name__}")
    F = np.zeros((world.n_states, world.n_actions, 4))
    F[:, :, 2:] = 1.0
    for hex_, r in world.special.items():
        column = {10.0: (0, 1.0), 5.0: (1, 1.0), -10.0: (2, 0.0)}.get(r)
        if column:
            F[world.state_index(hex_), :, column[0]] = column[1]
    special = np.isin(np.arange(world.n_tiles), world.special_states())  # every action ends there
    F[: world.n_tiles, :, 3] = ~world.off_map | special[:, None]
    _read_only(F)
    return lambda states, actions: F[np.asarray(states), np.asarray(actions)]
