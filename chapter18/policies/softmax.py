"""The softmax policy linear in features (Example 18.3, Exercise 18.1), and a stable softmax."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from chapter18._validation import check_actions, check_array, check_callable, check_positive_int
from chapter18.sampling import sample_categorical

__all__ = ["SoftmaxPolicy", "log_softmax", "log_softmax_unchecked", "softmax", "softmax_unchecked"]


def _check_logits(logits) -> np.ndarray:
    z = check_array("logits", logits)
    if z.ndim == 0 or z.shape[-1] == 0:
        raise ValueError(f"logits must hold at least one entry on the last axis, got {z.shape}")
    return z


# The unchecked kernels are for logits the package computed itself from checked inputs.
def log_softmax_unchecked(logits: np.ndarray) -> np.ndarray:
    """``log_softmax`` without the checks. Book: Exercise 18.1's softmax, in log space."""
    z = logits - logits.max(axis=-1, keepdims=True)
    return z - np.log(np.exp(z).sum(axis=-1, keepdims=True))


def softmax_unchecked(logits: np.ndarray) -> np.ndarray:
    """``softmax`` without the checks. Book: Exercise 18.1's softmax."""
    z = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


def log_softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise log-softmax by log-sum-exp, finite for logits up to 1e300. Book: Exercise 18.1."""
    return log_softmax_unchecked(_check_logits(logits))


def softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax, computed stably. Book: the softmax policy of Exercise 18.1."""
    return softmax_unchecked(_check_logits(logits))


@dataclass(frozen=True)
class SoftmaxPolicy:
    """pi_theta(a | s) proportional to exp(theta_a . f(s)), theta (n_actions, n_features).
    Book: Section 18.1 (a differentiable policy for Algorithm 18.1) and Exercise 18.1."""

    features: Callable[[np.ndarray], np.ndarray]  # f(s): (n, state_dim) -> (n, n_features)
    n_actions: int
    n_features: int

    def __post_init__(self) -> None:
        check_callable("features", self.features)
        check_positive_int("n_actions", self.n_actions)
        check_positive_int("n_features", self.n_features)

    theta_shape = property(lambda self: (self.n_actions, self.n_features))

    def initial_theta(self) -> np.ndarray:
        """All-zero parameters: the uniform policy. Book: Example 18.3 (the first policy)."""
        return np.zeros(self.theta_shape)

    def check_theta(self, theta, name: str = "theta") -> np.ndarray:
        """theta checked to shape (n_actions, n_features) and finite. Book: Exercise 18.1."""
        return check_array(name, theta, shape=self.theta_shape)

    def feature_matrix(self, states) -> np.ndarray:
        """f(s) per state (n, state_dim), checked to (n, n_features). Book: Example 18.3."""
        s = check_array("states", states, ndim=2)
        return check_array("features(states)", self.features(s), shape=(len(s), self.n_features))

    def logits(self, theta, states) -> np.ndarray:
        """theta_a . f(s), shape (n, n_actions). Book: Exercise 18.1 (before normalizing)."""
        return self.feature_matrix(states) @ self.check_theta(theta).T

    def log_probabilities(self, theta, states) -> np.ndarray:
        """log pi_theta(a | s), shape (n, n_actions). Book: the terms of Eq. 18.1."""
        return log_softmax_unchecked(self.logits(theta, states))

    def probabilities(self, theta, states) -> np.ndarray:
        """pi_theta(. | s), shape (n, n_actions). Book: Exercise 18.1's softmax policy."""
        return softmax_unchecked(self.logits(theta, states))

    def sample(self, theta, states, rng) -> np.ndarray:
        """One action per state, a ~ pi_theta(. | s). Book: as Algorithms 18.2 and 18.3 draw it."""
        return sample_categorical(self.probabilities(theta, states), rng)

    def sampler(self, theta) -> Callable[[np.ndarray, np.random.Generator], np.ndarray]:
        """``act(states, rng)`` with a copy of theta, for rollouts. Book: pi_theta in Alg. 18.2."""
        theta = self.check_theta(theta).copy()
        return lambda states, rng: self.sample(theta, states, rng)

    def log_likelihood(self, theta, states, actions) -> float:
        """Sum over the pairs of log pi_theta(a | s). Book: Eq. 18.1, in log form."""
        logp = self.log_probabilities(theta, states)
        a = check_actions("actions", actions, self.n_actions, logp.shape[0])
        return float(logp[np.arange(a.shape[0]), a].sum())

    def grad_log_pi(self, theta, actions, states) -> np.ndarray:
        """Per pair, d log pi(a | s) / d theta_b = (1[a = b] - pi(b | s)) f(s): (n, A, n_features).
        Arguments (theta, a, s) as the book's ``∇logπ(θ, a, s)``. Book: Algorithm 18.1's gradient.
        """
        F = self.feature_matrix(states)
        a = check_actions("actions", actions, self.n_actions, F.shape[0])
        residual = -softmax_unchecked(F @ self.check_theta(theta).T)
        residual[np.arange(a.shape[0]), a] += 1.0
        return residual[:, :, None] * F[:, None, :]
