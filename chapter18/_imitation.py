"""Checks shared by the interactive imitation learners (DAgger and SMILe, Sections 18.2 and 18.3).

DAgger and SMILe see the problem only through the interface of ``chapter18.rollouts`` (state_dim,
n_actions, is_terminal, reward, step, transition), the expert only as ``expert(states) -> action
indices`` and the parameterized policy only as ``policy.probabilities(theta, states) -> (n, A)``,
so the same code runs on the mountain car (3 actions, 2-d states) and on a Gymnasium adapter
(CartPole: 2 actions, 4-d states). These helpers turn a broken piece into a message that names it.
"""

from __future__ import annotations

import numpy as np

from chapter18._validation import check_actions, check_positive_int
from chapter18.rollouts import rollout

__all__ = [
    "check_bc",
    "check_expert",
    "check_parameterized_policy",
    "check_problem",
    "expert_labels",
    "policy_probabilities",
    "positive_int",
    "rollout_with_sources",
    "sample_rows",
]

_PROBLEM_METHODS = ("is_terminal", "reward", "step", "transition")


def positive_int(name: str, value) -> int:
    """``value`` as an int >= 1; anything else (2.5, "3", True, 0) is a ValueError naming it."""
    try:
        return check_positive_int(name, value)
    except TypeError as exc:
        raise ValueError(str(exc)) from None


def check_problem(problem) -> tuple[int, int]:
    """The problem's (state_dim, n_actions), after checking it has the rollout interface."""
    for attr in _PROBLEM_METHODS:
        if not callable(getattr(problem, attr, None)):
            raise TypeError(
                f"problem must have a callable {attr}(...) (the interface of chapter18.rollouts: "
                f"state_dim, n_actions, is_terminal, reward, step, transition); "
                f"got {type(problem).__name__}"
            )
    dims = []
    for attr in ("state_dim", "n_actions"):
        value = getattr(problem, attr, None)
        try:
            dims.append(check_positive_int(f"problem.{attr}", value))
        except (TypeError, ValueError) as exc:
            raise TypeError(f"problem must have a positive integer {attr}: {exc}") from None
    return dims[0], dims[1]


def check_bc(bc) -> None:
    """bc must offer ``optimize(D, theta) -> theta`` (``BehavioralCloning`` does)."""
    if not callable(getattr(bc, "optimize", None)):
        raise TypeError(
            f"bc must have an optimize(D, theta) method (e.g. BehavioralCloning), "
            f"got {type(bc).__name__}"
        )


def check_expert(expert) -> None:
    if not callable(expert):
        raise TypeError(
            f"expert must be callable, expert(states) -> action indices, got {type(expert).__name__}"
        )


def check_parameterized_policy(policy) -> None:
    if not callable(getattr(policy, "probabilities", None)):
        raise TypeError(
            "policy must have a probabilities(theta, states) -> (n, n_actions) method "
            f"(e.g. SoftmaxPolicy), got {type(policy).__name__}"
        )


def expert_labels(expert, states: np.ndarray, n_actions: int) -> np.ndarray:
    """The expert's action index for each state, (n,), checked: a bad answer names the expert."""
    if states.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    try:
        return check_actions("expert(states)", expert(states), n_actions, states.shape[0])
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"expert must return one action index in {{0, ..., {n_actions - 1}}} per state: {exc}"
        ) from None


def policy_probabilities(policy, theta, states: np.ndarray, n_actions: int) -> np.ndarray:
    """pi_theta(. | s) for each state, (n, n_actions), checked to be a distribution per row.

    The checks are cheap on purpose (called at every step of every rollout): shape, no NaN,
    non-negative, rows summing to 1 within 1e-8.
    """
    P = np.asarray(policy.probabilities(theta, states), dtype=float)
    if P.shape != (states.shape[0], n_actions):
        raise ValueError(
            f"policy.probabilities(theta, states) must have shape ({states.shape[0]}, {n_actions}) "
            f"(one row per state, one column per action of the problem), got {P.shape}"
        )
    if P.size and not (np.all(P >= 0.0) and np.abs(P.sum(axis=1) - 1.0).max() <= 1e-8):
        raise ValueError(
            "policy.probabilities(theta, states) must return non-negative rows that sum to 1"
        )
    return P


def sample_rows(P: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One index per row of checked probabilities P (n, k), one uniform per row.

    The same inverse-transform draw as ``chapter18.policies.sample_categorical``, without its
    re-validation (P comes from ``policy_probabilities``).
    """
    u = rng.random(P.shape[0])
    idx = (np.cumsum(P, axis=1) < u[:, None]).sum(axis=1)
    return np.minimum(idx, P.shape[1] - 1).astype(np.int64)


def rollout_with_sources(problem, act_with_sources, b, m: int, d: int, rng: np.random.Generator):
    """``chapter18.rollouts.rollout`` under a policy that also says who chose each action.

    ``act_with_sources(states, rng)`` returns (actions, sources) with sources -1 where the expert
    acted and i where component i did. Returns the ``Trajectories`` and a (m, d) int array of
    sources aligned with them (-2 where no action was taken). The rollout calls the policy once
    per step on the rollouts still running, in row order, which is what the alignment uses.
    """
    calls: list[np.ndarray] = []

    def act(states, rng_):
        actions, sources = act_with_sources(states, rng_)
        calls.append(sources)
        return actions

    tau = rollout(problem, act, b, m, d, rng, noisy=True)
    sources = np.full((tau.m, tau.d), -2, dtype=np.int64)
    for t, src in enumerate(calls):
        sources[tau.active[:, t], t] = src
    return tau, sources
