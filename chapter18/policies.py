"""Stochastic policies: a softmax linear in features, and the tabular discrete conditional.

Conventions: states are float arrays (n, state_dim), actions integer indices (n,), and a policy's
probabilities have shape (n, n_actions) with rows summing to 1. Sampling takes an explicit
``numpy.random.Generator``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from chapter18._validation import (
    check_actions,
    check_array,
    check_callable,
    check_nonnegative_float,
    check_nonnegative_int,
    check_positive_int,
    check_rng,
)

__all__ = [
    "DiscreteConditionalPolicy",
    "SoftmaxPolicy",
    "StateBinning",
    "log_softmax",
    "sample_categorical",
    "softmax",
]


def _check_logits(logits) -> np.ndarray:
    z = check_array("logits", logits)
    if z.ndim == 0 or z.shape[-1] == 0:
        raise ValueError(f"logits must hold at least one entry on the last axis, got shape {z.shape}")
    return z


# Unchecked kernels, for logits the package computed itself from checked inputs (these run at
# every step of every rollout); the public functions below check their argument first.
def _log_softmax(logits: np.ndarray) -> np.ndarray:
    z = logits - logits.max(axis=-1, keepdims=True)
    return z - np.log(np.exp(z).sum(axis=-1, keepdims=True))


def _softmax(logits: np.ndarray) -> np.ndarray:
    z = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


def log_softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise log-softmax by log-sum-exp (finite for logits as large as 1e300).

    Book: the softmax policy of Exercise 18.1, in log space.
    """
    return _log_softmax(_check_logits(logits))


def softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax, computed stably. Book: the softmax policy of Exercise 18.1."""
    return _softmax(_check_logits(logits))


def sample_categorical(probs, rng: np.random.Generator) -> np.ndarray:
    """One index per row of ``probs`` (n, k), by inverse transform with one uniform per row.

    Book: ``rand(Categorical(p))`` in Algorithms 18.2 and 18.3, vectorized over the rows.
    """
    p = check_array("probs", probs, ndim=2)
    check_rng("rng", rng)
    if p.shape[1] == 0 or p.min(initial=0.0) < 0 or np.abs(p.sum(axis=1) - 1.0).max(initial=0.0) > 1e-8:
        raise ValueError("probs must have non-negative rows that sum to 1")
    u = rng.random(p.shape[0])
    cdf = np.cumsum(p, axis=1)
    return np.minimum((cdf < u[:, None]).sum(axis=1), p.shape[1] - 1).astype(np.int64)


@dataclass(frozen=True)
class SoftmaxPolicy:
    """pi_theta(a | s) proportional to exp(theta_a . f(s)), theta of shape (n_actions, n_features).

    ``features`` maps states (n, state_dim) to features (n, n_features). Probabilities use
    log-sum-exp, so large logits neither overflow nor produce NaN.
    Book: Section 18.1 (a differentiable policy for Algorithm 18.1) and Exercise 18.1.
    """

    features: Callable[[np.ndarray], np.ndarray]  # f(s): (n, state_dim) -> (n, n_features)
    n_actions: int
    n_features: int

    def __post_init__(self) -> None:
        check_callable("features", self.features)
        check_positive_int("n_actions", self.n_actions)
        check_positive_int("n_features", self.n_features)

    @property
    def theta_shape(self) -> tuple[int, int]:
        return (self.n_actions, self.n_features)

    def initial_theta(self) -> np.ndarray:
        """All-zero parameters: the uniform policy. Book: Example 18.3 (the first policy)."""
        return np.zeros(self.theta_shape)

    def check_theta(self, theta, name: str = "theta") -> np.ndarray:
        """theta checked to shape (n_actions, n_features) and finite.

        Book: the parameters theta of Exercise 18.1's softmax policy.
        """
        return check_array(name, theta, shape=self.theta_shape)

    def feature_matrix(self, states) -> np.ndarray:
        """f(s) for each state, validated to shape (n, n_features) and finite.

        Book: the features f(s) of Example 18.3.
        """
        if isinstance(states, (str, bytes)) or states is None:
            raise TypeError("states must be an array of states")
        arr = check_array("states", states)
        if arr.ndim != 2:
            raise ValueError(f"states must have shape (n, state_dim), got shape {arr.shape}")
        F = check_array("features(states)", self.features(arr))
        if F.shape != (arr.shape[0], self.n_features):
            raise ValueError(
                f"features(states) must have shape ({arr.shape[0]}, {self.n_features}), got {F.shape}"
            )
        return F

    def logits(self, theta, states) -> np.ndarray:
        """theta_a . f(s) for every state and action, shape (n, n_actions).

        Book: Exercise 18.1's softmax policy before normalization.
        """
        return self.feature_matrix(states) @ self.check_theta(theta).T

    def log_probabilities(self, theta, states) -> np.ndarray:
        """log pi_theta(a | s), shape (n, n_actions).

        Book: the terms of Eq. 18.1's log likelihood.
        """
        return _log_softmax(self.logits(theta, states))

    def probabilities(self, theta, states) -> np.ndarray:
        """pi_theta(. | s), shape (n, n_actions), rows summing to 1.

        Book: Exercise 18.1's softmax policy.
        """
        return _softmax(self.logits(theta, states))

    def sample(self, theta, states, rng: np.random.Generator) -> np.ndarray:
        """One action index per state, a ~ pi_theta(. | s).

        Book: a ~ pi_theta(. | s), as Algorithms 18.2 and 18.3 draw it.
        """
        return sample_categorical(self.probabilities(theta, states), rng)

    def sampler(self, theta) -> Callable[[np.ndarray, np.random.Generator], np.ndarray]:
        """The policy with theta fixed, as an ``act(states, rng)`` callable for rollouts.

        Book: pi_theta as the rollouts of Algorithms 18.2 and 18.3 use it.
        """
        theta = self.check_theta(theta).copy()
        return lambda states, rng: self.sample(theta, states, rng)

    def log_likelihood(self, theta, states, actions) -> float:
        """Sum over the pairs of log pi_theta(a | s): the log of Eq. 18.1's product.

        Book: Eq. 18.1, in log form.
        """
        logp = self.log_probabilities(theta, states)
        a = check_actions("actions", actions, self.n_actions, logp.shape[0])
        return float(logp[np.arange(a.shape[0]), a].sum())

    def grad_log_pi(self, theta, actions, states) -> np.ndarray:
        """Per-pair gradients of log pi_theta(a | s) w.r.t. theta, shape (n, n_actions, n_features).

        d/d theta_b log pi(a | s) = (1[a = b] - pi(b | s)) f(s). Argument order (theta, a, s) as
        the book's ``∇logπ(θ, a, s)``, vectorized over pairs.
        Book: the gradient that Algorithm 18.1 takes.
        """
        F = self.feature_matrix(states)
        a = check_actions("actions", actions, self.n_actions, F.shape[0])
        residual = -_softmax(F @ self.check_theta(theta).T)
        residual[np.arange(a.shape[0]), a] += 1.0
        return residual[:, :, None] * F[:, None, :]


@dataclass(frozen=True)
class StateBinning:
    """A regular grid over a box of continuous states; states outside fall into the edge bins.

    Book: Example 18.1 (10 bins each for position and speed).
    """

    low: tuple[float, ...]
    high: tuple[float, ...]
    n_bins: tuple[int, ...]

    def __post_init__(self) -> None:
        low = tuple(float(v) for v in check_array("low", self.low, ndim=1, nonempty=True))
        high = tuple(float(v) for v in check_array("high", self.high, ndim=1, nonempty=True))
        if isinstance(self.n_bins, (int, np.integer)):
            object.__setattr__(self, "n_bins", (int(self.n_bins),) * len(low))
        bins = tuple(check_positive_int("n_bins", int(b) if isinstance(b, np.integer) else b) for b in self.n_bins)
        if not (len(low) == len(high) == len(bins)):
            raise ValueError("low, high and n_bins must have one entry per state dimension")
        if any(lo >= hi for lo, hi in zip(low, high)):
            raise ValueError("low must be below high in every dimension")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "n_bins", bins)

    @property
    def n_cells(self) -> int:
        return int(np.prod(self.n_bins))

    @property
    def state_dim(self) -> int:
        return len(self.n_bins)

    def edges(self, dim: int) -> np.ndarray:
        """The n_bins[dim] + 1 bin edges along dimension ``dim``.

        Book: Example 18.1 (the bins of position and speed).
        """
        dim = check_nonnegative_int("dim", dim)
        if dim >= self.state_dim:
            raise ValueError(f"dim must be a state dimension in 0..{self.state_dim - 1}, got {dim}")
        return np.linspace(self.low[dim], self.high[dim], self.n_bins[dim] + 1)

    def multi_index(self, states) -> np.ndarray:
        """Per-dimension bin indices, shape (n, state_dim).

        Book: Example 18.1 (the bins of position and speed).
        """
        s = check_array("states", states, ndim=2)
        if s.shape[1] != self.state_dim:
            raise ValueError(f"states must have shape (n, {self.state_dim}), got shape {s.shape}")
        low, high, bins = np.array(self.low), np.array(self.high), np.array(self.n_bins)
        idx = np.floor((s - low) / (high - low) * bins).astype(np.int64)
        return np.clip(idx, 0, bins - 1)

    def index(self, states) -> np.ndarray:
        """Flat cell index of each state (row-major over dimensions), shape (n,).

        Book: Example 18.1 (the discrete state of the tabular policy).
        """
        return np.ravel_multi_index(self.multi_index(states).T, self.n_bins)

    def centers(self) -> np.ndarray:
        """The centre of every cell, in flat-index order, shape (n_cells, state_dim).

        Book: Example 18.1 (the bins of position and speed).
        """
        mids = [0.5 * (e[1:] + e[:-1]) for e in (self.edges(d) for d in range(self.state_dim))]
        grids = np.meshgrid(*mids, indexing="ij")
        return np.stack([g.ravel() for g in grids], axis=1)


@dataclass(frozen=True)
class DiscreteConditionalPolicy:
    """pi(a | s) = N(s, a) / sum_a N(s, a) over binned states; uniform in bins with no data.

    ``counts`` (n_cells, n_actions) is the parameter theta of the book's discrete conditional
    model; ``fit`` computes it in closed form, the maximum likelihood estimate of Eq. 18.1.
    ``pseudocount`` > 0 gives the Bayesian (Dirichlet) estimate instead.
    Book: Section 18.1 and Example 18.1 (the discrete conditional model of Section 2.4).
    """

    binning: StateBinning
    counts: np.ndarray = field(repr=False)
    pseudocount: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.binning, StateBinning):
            raise TypeError("binning must be a StateBinning")
        counts = check_array("counts", self.counts, ndim=2)
        if counts.shape[0] != self.binning.n_cells or counts.shape[1] < 1:
            raise ValueError(
                f"counts must have shape ({self.binning.n_cells}, n_actions), got {counts.shape}"
            )
        if np.any(counts < 0):
            raise ValueError("counts must be non-negative")
        check_nonnegative_float("pseudocount", self.pseudocount)
        counts = counts.copy()
        counts.setflags(write=False)
        object.__setattr__(self, "counts", counts)

    @classmethod
    def fit(cls, binning: StateBinning, states, actions, n_actions: int, pseudocount: float = 0.0):
        """Count N(s, a) over the demonstrations (states (n, d), action indices (n,)).

        Book: Eq. 18.1's maximum likelihood estimate for the discrete model (Example 18.1).
        """
        n_actions = check_positive_int("n_actions", n_actions)
        if not isinstance(binning, StateBinning):
            raise TypeError("binning must be a StateBinning")
        s = check_array("states", states, ndim=2, nonempty=True)
        a = check_actions("actions", actions, n_actions, s.shape[0])
        counts = np.zeros((binning.n_cells, n_actions))
        np.add.at(counts, (binning.index(s), a), 1.0)
        return cls(binning, counts, pseudocount)

    @property
    def n_actions(self) -> int:
        return self.counts.shape[1]

    @property
    def table(self) -> np.ndarray:
        """pi(a | cell) for every cell, shape (n_cells, n_actions)."""
        c = self.counts + self.pseudocount
        total = c.sum(axis=1, keepdims=True)
        uniform = np.full_like(c, 1.0 / c.shape[1])
        return np.divide(c, total, out=uniform, where=total > 0)

    @property
    def covered_cells(self) -> np.ndarray:
        """Whether each cell holds at least one demonstration, shape (n_cells,)."""
        return self.counts.sum(axis=1) > 0

    @property
    def coverage(self) -> float:
        """The fraction of cells with data."""
        return float(self.covered_cells.mean())

    def covered(self, states) -> np.ndarray:
        """Whether each state falls in a cell with data, shape (n,).

        Book: Example 18.1 (the bins the demonstrations reach).
        """
        return self.covered_cells[self.binning.index(states)]

    def probabilities(self, states) -> np.ndarray:
        """pi(. | s) of each state's cell, shape (n, n_actions).

        Book: Example 18.1's binned policy pi(a | s).
        """
        return self.table[self.binning.index(states)]

    def sample(self, states, rng: np.random.Generator) -> np.ndarray:
        """One action per state, a ~ pi(. | s).

        Book: a ~ pi(. | s), as Algorithms 18.2 and 18.3 draw it.
        """
        return sample_categorical(self.probabilities(states), rng)

    def sampler(self) -> Callable[[np.ndarray, np.random.Generator], np.ndarray]:
        """This policy as an ``act(states, rng)`` callable for rollouts.

        Book: the policy as the rollouts of Algorithms 18.2 and 18.3 use it.
        """
        return self.sample
