"""What the algorithms ask of an expert, ``expert(states) -> action indices``, and of a
parameterized policy, ``probabilities(theta, states) -> (n, n_actions)``. The ``check_*``
functions run once, where an algorithm or a mixture is built; ``expert_labels`` and
``policy_probabilities`` check each ANSWER (cheaply: they run at every step of a rollout).
"""

from __future__ import annotations

import numpy as np

from chapter18._validation import check_actions, check_array

__all__ = ["check_expert", "check_parameterized_policy", "expert_labels", "policy_probabilities",
           "policy_theta"]


def check_expert(expert) -> None:
    """expert must be callable. Book: the expert policy pi_E of Algorithms 18.2 and 18.3."""
    if not callable(expert):
        raise TypeError("expert must be callable, expert(states) -> action indices, "
                        f"got {type(expert).__name__}")


def check_parameterized_policy(policy) -> None:
    """policy must offer probabilities(theta, states). Book: pi_theta of Algorithms 18.1 to 18.3."""
    if not callable(getattr(policy, "probabilities", None)):
        raise TypeError("policy must have a probabilities(theta, states) -> (n, n_actions) method "
                        f"(e.g. SoftmaxPolicy), got {type(policy).__name__}")


def policy_theta(policy, theta, name: str = "theta"):
    """theta checked by ``policy.check_theta`` where the policy has one (a classifier's theta is a
    fitted estimator), else as a non-empty finite float array. Book: theta of pi_theta."""
    check = getattr(policy, "check_theta", None)
    return check(theta, name) if callable(check) else check_array(name, theta, nonempty=True)


def expert_labels(expert, states: np.ndarray, n_actions: int) -> np.ndarray:
    """pi_E(s) for each state, (n,); a bad answer names the expert. Book: Algorithms 18.2, 18.3."""
    if states.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    try:
        return check_actions("expert(states)", expert(states), n_actions, states.shape[0])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"expert must return one action index in {{0, ..., {n_actions - 1}}} "
                         f"per state: {exc}") from None


def policy_probabilities(policy, theta, states: np.ndarray, n_actions: int) -> np.ndarray:
    """pi_theta(. | s) per state, (n, n_actions), checked: shape, rows non-negative summing to 1.
    Book: pi_theta(theta, s) in Algorithms 18.2 and 18.3."""
    P = np.asarray(policy.probabilities(theta, states), dtype=float)
    if P.shape != (states.shape[0], n_actions):
        raise ValueError("policy.probabilities(theta, states) must have shape "
                         f"({states.shape[0]}, {n_actions}) (one row per state, one column per "
                         f"action of the problem), got {P.shape}")
    if P.size and not (np.all(P >= 0.0) and np.abs(P.sum(axis=1) - 1.0).max() <= 1e-8):
        raise ValueError("policy.probabilities(theta, states) must return non-negative rows "
                         "that sum to 1")
    return P
