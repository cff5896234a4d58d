"""The tabular discrete conditional policy pi(a | s) = N(s, a) / sum_a N(s, a) over state bins."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from chapter18._validation import (
    check_actions,
    check_array,
    check_nonnegative_float,
    check_positive_int,
)
from chapter18.problems.binning import StateBinning
from chapter18.sampling import sample_categorical

__all__ = ["DiscreteConditionalPolicy"]


def _check_binning(binning) -> StateBinning:
    if not isinstance(binning, StateBinning):
        raise TypeError(f"binning must be a StateBinning, got {type(binning).__name__}")
    return binning


@dataclass(frozen=True)
class DiscreteConditionalPolicy:
    """pi(a | s) = N(s, a) / sum_a N(s, a) over binned states; uniform in bins with no data.
    ``counts`` (n_cells, n_actions), read-only, is theta; ``fit`` gives Eq. 18.1's closed-form
    maximum likelihood estimate (``pseudocount`` > 0: the Dirichlet posterior mean).
    Book: Section 18.1 and Example 18.1 (the discrete conditional model of Section 2.4)."""

    binning: StateBinning
    counts: np.ndarray = field(repr=False)
    pseudocount: float = 0.0

    def __post_init__(self) -> None:
        n_cells = _check_binning(self.binning).n_cells
        counts = check_array("counts", self.counts, shape=(n_cells, None)).copy()
        if counts.shape[1] < 1 or np.any(counts < 0):
            raise ValueError("counts must be non-negative, with at least one action column")
        check_nonnegative_float("pseudocount", self.pseudocount)
        counts.setflags(write=False)
        object.__setattr__(self, "counts", counts)

    @classmethod
    def fit(cls, binning: StateBinning, states, actions, n_actions: int, pseudocount: float = 0.0):
        """Count N(s, a) over the pairs (states (n, d), actions (n,)). Book: Eq. 18.1's MLE."""
        n_actions = check_positive_int("n_actions", n_actions)
        s = check_array("states", states, ndim=2, nonempty=True)
        a = check_actions("actions", actions, n_actions, s.shape[0])
        counts = np.zeros((_check_binning(binning).n_cells, n_actions))
        np.add.at(counts, (binning.index(s), a), 1.0)
        return cls(binning, counts, pseudocount)

    n_actions = property(lambda self: self.counts.shape[1])

    @property
    def table(self) -> np.ndarray:
        """pi(a | cell) for every cell, shape (n_cells, n_actions)."""
        c = self.counts + self.pseudocount
        total = c.sum(axis=1, keepdims=True)
        return np.divide(c, total, out=np.full_like(c, 1.0 / c.shape[1]), where=total > 0)

    covered_cells = property(lambda self: self.counts.sum(axis=1) > 0,
                             doc="Whether each cell holds at least one pair, shape (n_cells,).")
    coverage = property(lambda self: float(self.covered_cells.mean()),
                        doc="The fraction of cells with data.")

    def covered(self, states) -> np.ndarray:
        """Whether each state's cell holds data, (n,). Book: Example 18.1's covered bins."""
        return self.covered_cells[self.binning.index(states)]

    def probabilities(self, states) -> np.ndarray:
        """pi(. | s) of each state's cell, (n, n_actions). Book: Example 18.1's binned policy."""
        return self.table[self.binning.index(states)]

    def sample(self, states, rng) -> np.ndarray:
        """One action per state, a ~ pi(. | s). Book: a ~ pi(. | s) in Algorithms 18.2 and 18.3."""
        return sample_categorical(self.probabilities(states), rng)

    def sampler(self) -> Callable[[np.ndarray, np.random.Generator], np.ndarray]:
        """This policy as ``act(states, rng)``. Book: the policy in Algorithm 18.2's rollouts."""
        return self.sample
