"""A regular grid over a box of continuous states (the bins of Example 18.1 and of the car grid)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chapter18._validation import check_array, check_nonnegative_int, check_positive_int

__all__ = ["StateBinning"]


@dataclass(frozen=True)
class StateBinning:
    """A regular grid over a box of continuous states; states outside fall into the edge bins.
    Book: Example 18.1 (10 bins each for position and speed)."""

    low: tuple[float, ...]
    high: tuple[float, ...]
    n_bins: tuple[int, ...]

    def __post_init__(self) -> None:
        low = tuple(float(v) for v in check_array("low", self.low, ndim=1, nonempty=True))
        high = tuple(float(v) for v in check_array("high", self.high, ndim=1, nonempty=True))
        if isinstance(self.n_bins, (int, np.integer)):
            object.__setattr__(self, "n_bins", (int(self.n_bins),) * len(low))
        bins = tuple(check_positive_int("n_bins", int(b) if isinstance(b, np.integer) else b)
                     for b in self.n_bins)
        if not (len(low) == len(high) == len(bins)):
            raise ValueError("low, high and n_bins must have one entry per state dimension")
        if any(lo >= hi for lo, hi in zip(low, high, strict=True)):
            raise ValueError("low must be below high in every dimension")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "n_bins", bins)

    n_cells = property(lambda self: int(np.prod(self.n_bins)))

    state_dim = property(lambda self: len(self.n_bins))

    def edges(self, dim: int) -> np.ndarray:
        """The n_bins[dim] + 1 bin edges along dimension ``dim``.
        Book: Example 18.1 (the bins of position and speed)."""
        dim = check_nonnegative_int("dim", dim)
        if dim >= self.state_dim:
            raise ValueError(f"dim must be a state dimension in 0..{self.state_dim - 1}, got {dim}")
        return np.linspace(self.low[dim], self.high[dim], self.n_bins[dim] + 1)

    def multi_index(self, states) -> np.ndarray:
        """Per-dimension bin indices, shape (n, state_dim).
        Book: Example 18.1 (the bins of position and speed)."""
        s = check_array("states", states, ndim=2)
        if s.shape[1] != self.state_dim:
            raise ValueError(f"states must have shape (n, {self.state_dim}), got shape {s.shape}")
        low, high, bins = np.array(self.low), np.array(self.high), np.array(self.n_bins)
        idx = np.floor((s - low) / (high - low) * bins).astype(np.int64)
        return np.clip(idx, 0, bins - 1)

    def index(self, states) -> np.ndarray:
        """Flat cell index of each state (row-major over dimensions), shape (n,).
        Book: Example 18.1 (the discrete state of the tabular policy)."""
        return np.ravel_multi_index(self.multi_index(states).T, self.n_bins)

    def centers(self) -> np.ndarray:
        """The centre of every cell, in flat-index order, shape (n_cells, state_dim).
        Book: Example 18.1 (the bins of position and speed)."""
        mids = [0.5 * (e[1:] + e[:-1]) for e in (self.edges(d) for d in range(self.state_dim))]
        grids = np.meshgrid(*mids, indexing="ij")
        return np.stack([g.ravel() for g in grids], axis=1)
