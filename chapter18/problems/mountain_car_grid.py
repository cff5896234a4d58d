"""The mountain car as a discrete MDP, so that the IRL methods (Sections 18.4, 18.5) run on it.

``MountainCarGrid``: ``n_x`` x ``n_v`` cells over x in [-1.2, 0.6), v in [-0.07, 0.07] (state
``i * n_v + j``) and an absorbing goal state ``n_x * n_v`` entered on reaching x >= 0.6 (reward 0
there, -1 elsewhere). T by Ulam's method, sparse (S*A, S): each cell's ``n_sub``^2 evenly spaced
points take the car's step per action, T(s' | s, a) = the fraction landing in s' (``noise_std`` >
0: the noise integrated by 3 x 3 Gauss-Hermite quadrature). ``gamma`` = 0.99: with gamma = 1
value iteration need not converge on the grid (cells can trap the car); a constant cost per step
keeps "fewer steps is better". b: the valley start. A grid policy acts in the car by look-up
(``grid_act``); a mixture follows one component per rollout (``rollout_mixture``), as Eq. 18.7.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from chapter18._validation import (
    check_array,
    check_in_open_interval,
    check_nonnegative_float,
    check_positive_int,
    check_rng,
    check_states,
)
from chapter18.data.rollouts import TaggedProblem, Trajectories, rollout, sample_starts
from chapter18.problems.binning import StateBinning
from chapter18.problems.mdp import DiscreteMDP, DiscreteTrajectories
from chapter18.problems.mountain_car import MountainCar
from chapter18.sampling import sample_from_cdf

__all__ = ["MountainCarGrid", "grid_act", "rollout_assigned", "rollout_mixture"]

#: Three-point Gauss-Hermite rule for E[f(z)], z ~ N(0, 1): nodes 0, +-sqrt(3), weights 2/3, 1/6.
HERMITE_NODES = np.array([-np.sqrt(3.0), 0.0, np.sqrt(3.0)])
HERMITE_WEIGHTS = np.array([1.0, 4.0, 1.0]) / 6.0


def _check_table(table, S: int, A: int) -> np.ndarray:
    P = check_array("table", table)
    if P.shape != (S, A) or P.min() < 0 or np.abs(P.sum(axis=1) - 1.0).max() > 1e-8:
        raise ValueError(f"table must be a policy table of shape ({S}, {A}) with non-negative "
                         "rows summing to 1")
    return P


@dataclass(frozen=True, eq=False)
class MountainCarGrid:
    """The car in ``n_x * n_v`` cells plus an absorbing goal state; ``mdp`` is the ``DiscreteMDP``.
    Book: appendix F.4's car, discretized for Algorithms 18.5 and 18.6 (the book runs its IRL
    examples on discrete problems only; the discretization is this project's)."""

    n_x: int = 30  # position bins over [x_min, goal)
    n_v: int = 31  # speed bins over [v_min, v_max] (odd: v = 0 is a cell centre)
    n_sub: int = 4  # sample points per cell along each axis (Ulam's method)
    noise_std: float = 0.0  # std of the Gaussian step noise integrated into T (0: deterministic)
    gamma: float = 0.99  # discount of the discrete problem
    car: MountainCar = field(default_factory=MountainCar)  # the continuous problem
    n_actions = 3

    def __post_init__(self) -> None:
        for name in ("n_x", "n_v", "n_sub"):
            check_positive_int(name, getattr(self, name))
        if self.n_x < 2 or self.n_v < 2:
            raise ValueError(f"n_x and n_v must be at least 2, got {self.n_x} and {self.n_v}")
        check_nonnegative_float("noise_std", self.noise_std)
        check_in_open_interval("gamma", self.gamma, 0.0, 1.0)
        if not isinstance(self.car, MountainCar):
            raise TypeError("car must be a MountainCar")

    n_cells = property(lambda self: self.n_x * self.n_v)
    n_states = property(lambda self: self.n_cells + 1)  # cells plus the goal state
    goal_state = property(lambda self: self.n_cells)
    cell_size = property(lambda self: ((self.car.goal - self.car.x_min) / self.n_x,
                                       (self.car.v_max - self.car.v_min) / self.n_v))
    binning = cached_property(lambda self: StateBinning(  # the cells
        (self.car.x_min, self.car.v_min), (self.car.goal, self.car.v_max), (self.n_x, self.n_v)))
    centers = cached_property(lambda self: self.binning.centers())  # (n_cells, 2), by state index

    def cells(self, states) -> np.ndarray:
        """State indices (n,) of states (n, 2), the goal state at the goal. Book: none."""
        s = check_states("states", states, 2)
        idx = self.binning.index(s) if s.shape[0] else np.zeros(0, dtype=np.int64)
        return np.where(self.car.is_terminal(s), self.goal_state, idx).astype(np.int64)

    def cell_distribution(self, states) -> np.ndarray:
        """The empirical distribution of states over the grid, (S,). Book: a start b."""
        s = check_states("states", states, 2, nonempty=True)
        counts = np.bincount(self.cells(s), minlength=self.n_states)
        return counts / counts.sum()

    def valley_distribution(self, n: int = 1000) -> np.ndarray:
        """x ~ U(-0.6, -0.4), v = 0 from n evenly spaced x, (S,). Book: Examples 18.3, 18.4."""
        x = -0.6 + 0.2 * (np.arange(check_positive_int("n", n)) + 0.5) / n
        return self.cell_distribution(np.column_stack([x, np.zeros(n)]))

    def sample_points(self) -> np.ndarray:
        """The n_sub^2 evenly spaced points of every cell, (n_cells, n_sub^2, 2). Book: none."""
        dx, dv = self.cell_size
        u = (np.arange(self.n_sub) + 0.5) / self.n_sub
        off = np.stack(np.meshgrid(u * dx, u * dv, indexing="ij"), axis=-1).reshape(-1, 2)
        return (self.centers - 0.5 * np.array([dx, dv]))[:, None, :] + off[None, :, :]

    @cached_property
    def transition_matrix(self) -> sp.csr_array:
        """T as a CSR matrix (S*A, S), row s*A + a = T(. | s, a), by Ulam's method.

        Book: the transition model T of the discretized car (the construction is this project's).
        """
        S, A, c = self.n_states, self.n_actions, self.car
        points = self.sample_points().reshape(-1, 2)  # (n_cells * K, 2)
        K = self.n_sub**2
        source = np.repeat(np.arange(self.n_cells), K)
        if self.noise_std > 0:  # 3 x 3 Gauss-Hermite nodes over the noise in x and v
            z = self.noise_std * HERMITE_NODES
            shifts = np.stack(np.meshgrid(z, z, indexing="ij"), axis=-1).reshape(-1, 2)
            weights = np.outer(HERMITE_WEIGHTS, HERMITE_WEIGHTS).ravel()
        else:
            shifts, weights = np.zeros((1, 2)), np.ones(1)
        rows, cols, vals = [], [], []
        for a in range(A):  # each action, vectorized over all points
            after = c.step(points, np.full(len(points), a))
            for shift, w in zip(shifts, weights, strict=True):
                y = np.clip(after + shift, [c.x_min, c.v_min], [c.x_max, c.v_max])
                rows.append(source * A + a)
                cols.append(self.cells(y))
                vals.append(np.full(len(y), w / K))  # each point carries 1/K of its cell
        g = self.goal_state
        rows.append(g * A + np.arange(A))  # the goal absorbs
        cols.append(np.full(A, g))
        vals.append(np.ones(A))
        ij = (np.concatenate(rows), np.concatenate(cols))
        T = sp.coo_array((np.concatenate(vals), ij), shape=(S * A, S))
        return T.tocsr()  # points landing in the same cell add up

    @cached_property
    def reward(self) -> np.ndarray:
        """R(s) = -1 in every cell, 0 at the goal state, (S,). Book: appendix F.4's reward."""
        return np.append(-np.ones(self.n_cells), 0.0)

    @cached_property
    def mdp(self) -> DiscreteMDP:
        """The discrete problem. Book: the problem 𝒫 of Algorithms 18.4 to 18.6, for the car."""
        b = self.valley_distribution()
        return DiscreteMDP(self.transition_matrix, self.reward, self.gamma, b)

    def optimal_policy(self, R=None) -> np.ndarray:
        """The greedy optimal table (S, A) for R (default -1 per step). Book: Algorithm 7.8."""
        return self.mdp.optimal_policy(R)

    def expected_steps(self, table, b=None, horizon: int = 1000) -> float:
        """E[steps to the goal] of a policy table on the GRID from b (default: the valley), horizon
        capped. Book: the forward recursion of Eq. 18.18, undiscounted, read at the goal state."""
        horizon = check_positive_int("horizon", horizon)
        P = _check_table(table, self.n_states, self.n_actions)
        D = self.mdp.state_visitations(P, horizon - 1, b)
        return float((1.0 - D[:, self.goal_state]).sum())

    def trajectories(self, tau: Trajectories, d: int | None = None,
                     fill_action: int = 1) -> DiscreteTrajectories:
        """Rollouts as grid trajectories of their first d steps, the goal state (action
        ``fill_action``) after one ended. Book: the demonstrations D of Algorithms 18.5 and 18.6."""
        if not isinstance(tau, Trajectories):
            raise TypeError("tau must be Trajectories (e.g. from chapter18.rollout)")
        if isinstance(fill_action, bool) or fill_action not in (0, 1, 2):
            raise ValueError(f"fill_action must be an action index in {{0, 1, 2}}, got "
                             f"{fill_action!r}")
        d = tau.d if d is None else check_positive_int("d", d)
        if d > tau.d:
            raise ValueError(f"d must be at most the rollouts' depth {tau.d}, got {d}")
        states = self.cells(tau.states[:, : d + 1].reshape(-1, 2)).reshape(tau.m, d + 1)
        actions = np.where(tau.active[:, :d], tau.actions[:, :d], fill_action).astype(np.int64)
        return DiscreteTrajectories(states, actions, self.reward[states[:, :-1]])

    def tile_features(self, n_tiles_x: int = 6, n_tiles_v: int = 6) -> Callable:
        """Binary features beta(states, actions) -> (n, n_tiles_x * n_tiles_v + 1): which coarse
        tile of the (x, v) box a cell lies in (one-hot), and "at the goal" (the last column).
        Book: binary features beta(s, a) as Section 18.4 asks; the tiling is this project's."""
        tx = check_positive_int("n_tiles_x", n_tiles_x)
        tv = check_positive_int("n_tiles_v", n_tiles_v)
        tiles = StateBinning(self.binning.low, self.binning.high, (tx, tv)).index(self.centers)
        F = np.zeros((self.n_states, tx * tv + 1))
        F[np.arange(self.n_cells), tiles] = 1.0
        F[self.goal_state, -1] = 1.0
        F.setflags(write=False)
        S = self.n_states

        def beta(states, actions):
            s = np.asarray(states)
            if s.size and (not np.issubdtype(s.dtype, np.integer) or s.min() < 0 or s.max() >= S):
                raise ValueError(f"states must be state indices in {{0, ..., {S - 1}}}")
            return F[s]

        beta.n_features = F.shape[1]
        return beta


def grid_act(grid: MountainCarGrid,
             table) -> Callable[[np.ndarray, np.random.Generator], np.ndarray]:
    """A grid policy table (S, A) as an ``act(states, rng)`` for the car: state -> cell -> a sample
    of that row. Book: acting with a policy of the discretized problem (Algorithms 18.5, 18.6)."""
    if not isinstance(grid, MountainCarGrid):
        raise TypeError("grid must be a MountainCarGrid")
    cdf = np.cumsum(_check_table(table, grid.n_states, grid.n_actions), axis=1)
    binning = grid.binning  # never called at the goal
    return lambda states, rng: sample_from_cdf(cdf[binning.index(states)], rng)


def _check_acts(acts) -> list:
    acts = list(acts)
    if not acts or not all(callable(a) for a in acts):
        raise TypeError("acts must be a non-empty sequence of act(states, rng) callables")
    return acts


def rollout_assigned(problem, acts: Sequence[Callable], assignment, starts, d: int,
                     rng: np.random.Generator, noisy: bool = True) -> Trajectories:
    """Rollouts from ``starts`` (m, state_dim), rollout j following ``acts[assignment[j]]``, all
    as ONE batch. Book: the rollouts of Algorithms 18.2 to 18.5, batched over several policies."""
    rng, d, acts = check_rng("rng", rng), check_positive_int("d", d), _check_acts(acts)
    s0 = check_states("starts", starts, int(problem.state_dim), nonempty=True)
    idx = np.asarray(assignment)
    if (idx.shape != (len(s0),) or not np.issubdtype(idx.dtype, np.integer) or idx.min() < 0
            or idx.max() >= len(acts)):
        raise ValueError(f"assignment must hold one policy index in {{0, ..., {len(acts) - 1}}} "
                         "per start state")

    def act(states, rng_):
        tag, s = states[:, -1].astype(np.int64), states[:, :-1]
        out = np.empty(len(s), dtype=np.int64)
        for i in np.unique(tag):  # the few policies, each vectorized over its rows
            out[tag == i] = acts[i](s[tag == i], rng_)
        return out

    tagged = np.column_stack([s0, idx.astype(float)])
    tau = rollout(TaggedProblem(problem), act, tagged, len(s0), d, rng, noisy=noisy)
    return Trajectories(tau.states[:, :, :-1], tau.actions, tau.active, tau.rewards)


def rollout_mixture(problem, acts: Sequence[Callable], lam, b, m: int, d: int,
                    rng: np.random.Generator, noisy: bool = True) -> Trajectories:
    """m rollouts of a mixture, each following act_i throughout, i drawn with probability lam_i
    (after the starts). Book: Eq. 18.7's mixture ("with probability lambda_i, we follow policy
    pi_i"), per episode as in Abbeel and Ng."""
    rng, m, acts = check_rng("rng", rng), check_positive_int("m", m), _check_acts(acts)
    lam = check_array("lam", lam, shape=(len(acts),))
    if lam.min() < 0 or abs(lam.sum() - 1.0) > 1e-8:
        raise ValueError("lam must be mixture weights: non-negative, summing to 1, one per policy")
    starts = sample_starts(b, rng, m, int(problem.state_dim))
    assignment = sample_from_cdf(np.broadcast_to(np.cumsum(lam), (m, len(acts))), rng)
    return rollout_assigned(problem, acts, assignment, starts, d, rng, noisy)
