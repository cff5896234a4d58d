"""Behavioral cloning (Algorithm 18.1) and cost-sensitive classification (Exercise 18.2)."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from chapter18._validation import (
    check_actions,
    check_array,
    check_callable,
    check_positive_float,
    check_positive_int,
)
from chapter18.data.demonstrations import demonstration_arrays

__all__ = ["BCIteration", "BehavioralCloning", "CostSensitiveClassification", "mean_gradient"]


@dataclass(frozen=True, eq=False)
class BCIteration:
    """Iteration k: theta after its step, the norm of its mean gradient. Book: Algorithm 18.1."""

    k: int  # iteration, 1..k_max
    theta: np.ndarray = field(repr=False)  # parameters after this step
    gradient_norm: float  # Frobenius norm of the mean gradient of this step


def mean_gradient(grad_log_pi: Callable, theta, a, s) -> np.ndarray:
    """Mean over the pairs of grad_log_pi(theta, a, s), which must have shape (n, *theta.shape).

    Book: the mean of Algorithm 18.1 (one vectorized call instead of a generator over D).
    """
    g = np.asarray(grad_log_pi(theta, a, s), dtype=float)
    if g.shape != (a.shape[0], *theta.shape):
        raise ValueError(f"grad_log_pi must return per-pair gradients of shape "
                         f"{(a.shape[0], *theta.shape)}, got {g.shape}")
    return g.mean(axis=0)


@dataclass(frozen=True)
class BehavioralCloning:
    """Gradient ascent on the log likelihood of the expert's actions (Eq. 18.1).

    ``grad_log_pi(theta, a, s)`` gives per-pair gradients, e.g. ``SoftmaxPolicy.grad_log_pi``.
    Book: Algorithm 18.1.
    """

    alpha: float  # step size
    k_max: int  # number of iterations
    grad_log_pi: Callable  # log likelihood gradient, grad_log_pi(theta, a, s)

    def __post_init__(self) -> None:
        check_positive_float("alpha", self.alpha)
        check_positive_int("k_max", self.k_max)
        check_callable("grad_log_pi", self.grad_log_pi)

    def iterates(self, D, theta) -> Iterator[BCIteration]:
        """One record per iteration; D (pairs or ``Demonstrations``) read once. Book: Alg. 18.1."""
        s, a = demonstration_arrays(D)  # D = [(s, a), ...] as two arrays
        theta = check_array("theta", theta, nonempty=True).copy()
        for k in range(1, self.k_max + 1):  # for k in 1:k_max
            grad = mean_gradient(self.grad_log_pi, theta, a, s)  # ∇ = mean of ∇logπ(θ, a, s) over D
            theta = theta + self.alpha * grad  # θ += α*∇
            yield BCIteration(k, theta, float(np.linalg.norm(grad)))

    def optimize(self, D, theta) -> np.ndarray:
        """theta after k_max steps; D and theta are left unchanged. Book: Algorithm 18.1."""
        return deque(self.iterates(D, theta), maxlen=1)[0].theta


@dataclass(frozen=True)
class CostSensitiveClassification:
    """Gradient descent on J(theta) = mean over D of sum_b C(s, a, b) pi_theta(b | s).

    ``cost``: a square matrix C[a_true, a_pred] or a callable cost(states, actions) -> (n, A).
    Book: Exercise 18.2's solution (an unnumbered classifier of the book's code).
    """

    alpha: float  # step size
    k_max: int  # number of iterations
    policy: object  # a policy with probabilities(theta, s) and grad_log_pi(theta, a, s)
    cost: object  # C[a_true, a_pred] or cost(states, actions) -> (n, A)

    def __post_init__(self) -> None:
        check_positive_float("alpha", self.alpha)
        check_positive_int("k_max", self.k_max)
        for attr in ("probabilities", "grad_log_pi"):
            if not callable(getattr(self.policy, attr, None)):
                raise TypeError(f"policy must have a callable {attr}(theta, ...) method")
        if not callable(self.cost) and len(set(check_array("cost", self.cost, ndim=2).shape)) > 1:
            raise ValueError(f"cost must be a square matrix C[a_true, a_pred], got {self.cost}")

    def costs(self, states, actions) -> np.ndarray:
        """C(s, a_true, .) for each pair, shape (n, A). Book: Exercise 18.2's C(s, a, a_pred)."""
        states = check_array("states", states, ndim=2)
        if not callable(self.cost):
            C = np.asarray(self.cost, dtype=float)
            return C[check_actions("actions", actions, C.shape[0], states.shape[0])]
        actions = check_actions("actions", actions, np.iinfo(np.int64).max, states.shape[0])
        C = self.cost(states, actions)
        return check_array("cost(states, actions)", C, shape=(len(actions), None))

    def expected_cost(self, D, theta) -> float:
        """J(theta), the mean expected cost of the predictions on D. Book: Exercise 18.2."""
        s, a = demonstration_arrays(D)
        return float((self.costs(s, a) * self.policy.probabilities(theta, s)).sum(axis=1).mean())

    def iterates(self, D, theta) -> Iterator[BCIteration]:
        """One record per descent step on J; D is read once. Book: Exercise 18.2's minimization.

        The gradient of J: the mean over D of sum_b pi(b | s) C(s, a, b) grad log pi(b | s).
        """
        s, a = demonstration_arrays(D)
        theta = check_array("theta", theta, nonempty=True).copy()
        C = self.costs(s, a)  # C(s, a, b) for every pair and prediction b, (n, A)
        n, A = C.shape
        for k in range(1, self.k_max + 1):
            W = self.policy.probabilities(theta, s) * C  # π(b | s) C(s, a, b)
            grad = sum(np.tensordot(W[:, b], self.policy.grad_log_pi(theta, np.full(n, b), s), 1)
                       for b in range(A)) / n
            theta = theta - self.alpha * grad  # descend: J is a cost
            yield BCIteration(k, theta, float(np.linalg.norm(grad)))

    def optimize(self, D, theta) -> np.ndarray:
        """theta after k_max steps on J; D and theta are left unchanged. Book: Exercise 18.2."""
        return deque(self.iterates(D, theta), maxlen=1)[0].theta
