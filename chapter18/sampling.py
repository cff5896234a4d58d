"""Randomness, in one place: the ``rng`` convention and the one categorical sampler.

Every stochastic function of the package takes ``rng``: an int seed or a
``numpy.random.Generator``, turned into a Generator by ``as_rng`` (``np.random.default_rng``, the
ecosystem's SPEC 7), so ``rng=0`` gives exactly what ``np.random.default_rng(0)`` gives. A function
that draws from a Generator it was handed advances that Generator, as numpy's own functions do.

Categorical draws are inverse-transform with one uniform per row: the index is the number of
cumulative probabilities strictly below u (clipped to the last index against rounding). Every
sampler of the package calls ``sample_from_cdf``, directly or through ``sample_rows``.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["as_rng", "sample_categorical", "sample_from_cdf", "sample_rows"]


def as_rng(rng, name: str = "rng") -> np.random.Generator:
    """``rng`` as a Generator: an int seed goes through ``np.random.default_rng``, a Generator is
    returned as it is; anything else (None, a float, a legacy RandomState) is a TypeError naming
    ``name``. Book: the ``rand`` calls of every algorithm of Chapter 18, made reproducible."""
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        if rng < 0:
            raise ValueError(f"{name} must be a non-negative int seed or a "
                             f"numpy.random.Generator, got {rng}")
        return np.random.default_rng(int(rng))
    raise TypeError(f"{name} must be an int seed or a numpy.random.Generator (e.g. "
                    f"numpy.random.default_rng(0)), got {type(rng).__name__}")


def sample_from_cdf(cdf: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One index per row of cumulative probabilities ``cdf`` (n, k), one uniform per row.
    Unchecked: callers pass valid tables. Book: ``rand(Categorical(p))``, vectorized."""
    u = rng.random(cdf.shape[0])
    return np.minimum((cdf < u[:, None]).sum(axis=1), cdf.shape[1] - 1).astype(np.int64)


def sample_rows(P: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One index per row of probabilities ``P`` (n, k); unchecked (see ``sample_categorical``).
    Book: ``rand(Categorical(p))``, vectorized."""
    return sample_from_cdf(np.cumsum(P, axis=1), rng)


def sample_categorical(probs, rng) -> np.ndarray:
    """One index per row of ``probs`` (n, k) whose rows are distributions, checked.
    Book: ``rand(Categorical(p))`` in Algorithms 18.2 and 18.3, vectorized over the rows."""
    try:
        p = np.asarray(probs, dtype=float)
    except (TypeError, ValueError):
        raise TypeError("probs must be an array of numbers, shape (n, k)") from None
    if p.ndim != 2:
        raise ValueError(f"probs must have shape (n, k), got shape {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError("probs must contain only finite numbers (found NaN or inf)")
    rng = as_rng(rng)
    off = np.abs(p.sum(axis=1) - 1.0).max(initial=0.0)
    if p.shape[1] == 0 or p.min(initial=0.0) < 0 or off > 1e-8:
        raise ValueError("probs must have non-negative rows that sum to 1")
    return sample_rows(p, rng)
