"""Batched rollouts: m trajectories of depth d advance together as one array.

A *problem* here is anything with ``state_dim``, ``n_actions``, ``is_terminal(states)``,
``reward(states, actions)``, ``step(states, actions)`` (deterministic) and
``transition(states, actions, rng)`` (stochastic), each taking a batch of states (n, state_dim);
``MountainCar`` is one. A *policy* for a rollout is an ``act(states, rng) -> actions`` callable.
An initial state distribution ``b`` is a callable ``b(rng, m) -> states (m, state_dim)``, such as
``MountainCar().valley_start``, or an array of m start states.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from chapter18._validation import (
    check_actions,
    check_array,
    check_positive_int,
    check_rng,
    check_states,
)
from chapter18.data.demonstrations import Demonstrations

__all__ = ["TaggedProblem", "Trajectories", "rollout", "sample_starts"]

Act = Callable[[np.ndarray, np.random.Generator], np.ndarray]


@dataclass(frozen=True)
class Trajectories:
    """m rollouts of depth d, stopped at the goal.
    ``states`` (m, d + 1, state_dim): s_1 ... s_{d+1}; after the goal the state repeats.
    ``actions`` (m, d): the action taken at each step, -1 once the rollout has ended.
    ``active`` (m, d): True where step t was taken from a non-terminal state.
    ``rewards`` (m, d): the reward of each step taken, 0 after the end.
    Book: the trajectories of Algorithms 18.2 to 18.4's rollouts, stored as arrays."""

    states: np.ndarray
    actions: np.ndarray
    active: np.ndarray
    rewards: np.ndarray

    def __post_init__(self) -> None:
        states = check_array("states", self.states, ndim=3)
        m, d = states.shape[0], states.shape[1] - 1
        actions = np.asarray(self.actions)
        if actions.shape != (m, d) or not np.issubdtype(actions.dtype, np.integer):
            raise ValueError(f"actions must be integer action indices of shape (m, d) = ({m}, {d}) "
                             f"for states of shape {states.shape}, got {actions.dtype} of shape "
                             f"{actions.shape}")
        active = np.asarray(self.active)
        if active.shape != (m, d) or active.dtype != bool:
            raise ValueError(f"active must be a boolean array of shape ({m}, {d}), "
                             f"got {active.dtype} of shape {active.shape}")
        rewards = check_array("rewards", self.rewards, shape=(m, d))
        for name, value in (("states", states), ("actions", actions), ("active", active),
                            ("rewards", rewards)):
            object.__setattr__(self, name, value)

    m = property(lambda self: int(self.actions.shape[0]))  # number of rollouts
    d = property(lambda self: int(self.actions.shape[1]))  # depth

    steps = property(lambda self: self.active.sum(axis=1),
                     doc="Steps taken by each rollout (to the goal where it was reached), (m,).")
    reached_goal = property(lambda self: self.steps < self.d,
                            doc="Whether each rollout ended at a terminal state within d steps.")
    success_rate = property(lambda self: float(self.reached_goal.mean()))
    returns = property(lambda self: self.rewards.sum(axis=1), doc="Undiscounted returns, (m,).")

    def visited_states(self) -> np.ndarray:
        """The states where an action was taken, rollout by rollout, (n, state_dim).
        Book: what πE labels."""
        return self.states[:, :-1][self.active]

    def episodes(self) -> np.ndarray:
        """The rollout of each pair of ``visited_states()``, (n,). Book: each pair's tau."""
        return np.nonzero(self.active)[0]

    def demonstrations(self, n_actions: int) -> Demonstrations:
        """The visited pairs as D, episode = rollout index. Book: the trajectories as D."""
        s, a = self.visited_states(), self.taken_actions()
        return Demonstrations(s, a, n_actions, self.episodes())

    def taken_actions(self) -> np.ndarray:
        """The actions taken at ``visited_states()``, (n,). Book: Algorithms 18.2 to 18.4."""
        return self.actions[self.active]

    def select(self, rows) -> Trajectories:
        """The rollouts ``rows`` (an index array, a slice or a mask of length m) as Trajectories.
        Book: a subset of the rollouts tau (to show or to score)."""
        try:
            rows = np.arange(self.m)[rows]
        except (IndexError, TypeError) as exc:
            raise ValueError(f"rows must select among the {self.m} rollouts: {exc}") from None
        return Trajectories(self.states[rows], self.actions[rows], self.active[rows],
                            self.rewards[rows])


def sample_starts(b, rng: np.random.Generator, m: int, state_dim: int,
                  name: str = "b") -> np.ndarray:
    """Start states from ``b``: a callable b(rng, m) or an array of m states; checked.
    Book: s ~ b, the start of every rollout in Algorithms 18.2 to 18.4."""
    m = check_positive_int("m", m)
    given = callable(b)  # a sampler b(rng, m), else the start states themselves
    starts = b(rng, m) if given else b
    try:
        starts = check_states(f"{name}(rng, m)" if given else name, starts, state_dim)
    except (TypeError, ValueError) as exc:
        kind = "produce states of shape" if given else (
            "be a callable b(rng, m) or an array of start states")
        raise ValueError(f"{name} must {kind} (m, {state_dim}): {exc}") from None
    if starts.shape[0] != m:
        raise ValueError(f"{name}(rng, {m}) must return {m} states, got {starts.shape[0]}"
                         if given else f"{name} holds {starts.shape[0]} start states but m = {m}")
    return starts


def rollout(problem, act: Act, b, m: int, d: int, rng, noisy: bool = True) -> Trajectories:
    """Run m rollouts of depth d from s ~ b under ``act``, all as one batch: each step calls
    ``act`` once on the rollouts still running, then advances them by the problem's stochastic
    ``transition`` (``noisy=True``, as the book's DAgger and SMILe sample ``rand(T(s, a))``) or
    deterministic ``step`` (the book's ``simulate``). A rollout stops at a terminal state; the
    book's loops run all d steps, pushing d - t more pairs at the absorbing goal into D after t
    steps. D here has no goal pairs, which changes the weights of Algorithm 18.1's mean over D.
    Book: the inner loops of Algorithms 18.2 to 18.4 (vectorized over the m rollouts)."""
    rng = check_rng("rng", rng)
    m = check_positive_int("m", m)
    d = check_positive_int("d", d)
    if not callable(act):
        raise TypeError("act must be callable act(states, rng) -> actions, got "
                        f"{type(act).__name__}")
    methods = ("is_terminal", "reward", "step", "transition")
    if not (hasattr(problem, "state_dim") and hasattr(problem, "n_actions")) or not all(
            callable(getattr(problem, f, None)) for f in methods):
        raise TypeError("problem must have state_dim, n_actions, is_terminal, reward, step and "
                        f"transition (see chapter18.data.rollouts), got {type(problem).__name__}")
    sdim, n_actions = problem.state_dim, problem.n_actions
    terminal, advance, reward = _kernels(problem, noisy)
    s = sample_starts(b, rng, m, sdim)
    states = np.empty((m, d + 1, sdim))
    actions = np.full((m, d), -1, dtype=np.int64)
    active = np.zeros((m, d), dtype=bool)
    rewards = np.zeros((m, d))
    states[:, 0] = s
    for t in range(d):
        live = ~terminal(s)
        if not live.any():
            states[:, t + 1 :] = s[:, None, :]
            break
        idx = np.flatnonzero(live)
        s_live = s[idx]
        a = check_actions("act(states, rng)", act(s_live, rng), n_actions, idx.size)
        actions[idx, t], active[idx, t], rewards[idx, t] = a, True, reward(s_live, a)
        states[:, t + 1] = s
        states[idx, t + 1] = advance(s_live, a, rng)
        s = states[:, t + 1]
    return Trajectories(states, actions, active, rewards)


def _kernels(problem, noisy: bool):
    """(terminal, advance, reward) for ``rollout``: the problem's unchecked ``_terminal``,
    ``_step``, ``_transition``, ``_reward`` where it has them (the rollout checks starts and
    actions), else its public methods."""
    names = ("_terminal", "_step", "_transition", "_reward")
    if all(callable(getattr(problem, n, None)) for n in names):
        advance = problem._transition if noisy else (lambda s, a, rng: problem._step(s, a))
        return problem._terminal, advance, (lambda s, a: problem._reward(s))
    advance = problem.transition if noisy else (lambda s, a, rng: problem.step(s, a))
    return problem.is_terminal, advance, problem.reward


class TaggedProblem:
    """``problem`` with one more state column, a constant tag (e.g. which policy a row follows),
    so several policies roll out as one batch. Book: Algorithms 18.2 to 18.5's rollouts, batched."""

    def __init__(self, problem) -> None:
        self.problem = problem
        self.state_dim = int(problem.state_dim) + 1
        self.n_actions = int(problem.n_actions)

    def is_terminal(self, states):
        """The inner problem's terminal test, on the untagged columns. Book: as the problem's."""
        return self.problem.is_terminal(states[:, :-1])

    def reward(self, states, actions):
        """The inner problem's reward. Book: as the problem's."""
        return self.problem.reward(states[:, :-1], actions)

    def step(self, states, actions):
        """The inner deterministic step; the tag column is carried over. Book: as the problem's."""
        return np.column_stack([self.problem.step(states[:, :-1], actions), states[:, -1]])

    def transition(self, states, actions, rng):
        """The inner noisy transition; the tag column is carried over. Book: as the problem's."""
        s = self.problem.transition(states[:, :-1], actions, rng)
        return np.column_stack([s, states[:, -1]])
