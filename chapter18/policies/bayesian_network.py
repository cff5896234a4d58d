"""A small discrete Bayesian network: Figure 18.1's factored policy, learned from counts.

Inference sums the joint table, so this suits networks of up to a few million joint assignments.
"""

from __future__ import annotations

import string
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from chapter18._validation import (
    check_array,
    check_nonnegative_float,
    check_positive_int,
    check_rng,
)
from chapter18.sampling import sample_rows

__all__ = ["DiscreteBayesianNetwork"]


@dataclass(frozen=True)
class DiscreteBayesianNetwork:
    """Variables ``names`` (parents first) with ``cardinalities`` and ``parents``; ``cpts`` once
    fitted, each (card of each parent ..., card of name), summing to 1 over its last axis.
    Book: Figure 18.1 (Section 18.1), with the learning of chapter 4 and inference of chapter 3."""

    names: tuple[str, ...]
    cardinalities: tuple[int, ...]
    parents: Mapping[str, tuple[str, ...]]
    cpts: Mapping[str, np.ndarray] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        names = tuple(self.names)
        if not names or len(set(names)) != len(names) or not all(isinstance(n, str) for n in names):
            raise ValueError("names must be distinct variable names")
        cards = tuple(check_positive_int("cardinalities", c) for c in self.cardinalities)
        if len(cards) != len(names):
            raise ValueError("cardinalities must have one entry per variable name")
        if set(self.parents) - set(names):
            raise ValueError(f"parents names unknown variables: {set(self.parents) - set(names)}")
        parents = {n: tuple(self.parents.get(n, ())) for n in names}
        for i, n in enumerate(names):
            if not set(parents[n]) <= set(names[:i]):
                raise ValueError(f"parents of {n!r} must come earlier in names (topological order)")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "cardinalities", cards)
        object.__setattr__(self, "parents", parents)
        if self.cpts is not None:
            cpts = {}
            for n in names:
                want = tuple(self.card(p) for p in parents[n]) + (self.card(n),)
                t = check_array(f"cpts[{n!r}]", self.cpts[n], shape=want)
                if np.any(t < 0) or not np.allclose(t.sum(axis=-1), 1.0):
                    raise ValueError(f"cpts[{n!r}] must be non-negative, rows summing to 1")
                cpts[n] = t
            object.__setattr__(self, "cpts", cpts)

    def card(self, name: str) -> int:
        """The number of values of the variable ``name``. Book: Figure 18.1 (a variable)."""
        if name not in self.names:
            raise ValueError(f"name must be one of the variables {self.names}, got {name!r}")
        return self.cardinalities[self.names.index(name)]

    def n_parameters(self, variables: Sequence[str] | None = None) -> int:
        """Free parameters of the factors of ``variables`` (default: all), each P(x | parents)
        having (card(x) - 1) * prod(card(parents)). Book: Figure 18.1 (chapter 4's count)."""
        variables = self.names if variables is None else tuple(variables)
        if not set(variables) <= set(self.names):
            raise ValueError(f"variables must be names of the network's variables, got {variables}")
        return int(sum((self.card(n) - 1) * np.prod([self.card(p) for p in self.parents[n]])
                       for n in variables))

    def fit(self, data, pseudocount: float = 0.0) -> DiscreteBayesianNetwork:
        """A network whose CPTs are the normalized counts of ``data`` (n, n_vars) of value indices;
        unseen parent values get the uniform distribution, or with pseudocount > 0 the Dirichlet
        posterior mean. Book: chapter 4's maximum likelihood counts."""
        x = np.asarray(data)
        if x.ndim != 2 or x.shape[1] != len(self.names) or x.shape[0] == 0:
            raise ValueError(f"data must have shape (n, {len(self.names)}), n >= 1")
        if not np.issubdtype(x.dtype, np.integer):
            raise TypeError("data must hold integer values (the index of each variable's value)")
        if np.any(x < 0) or np.any(x >= np.array(self.cardinalities)):
            raise ValueError("data has a value outside its variable's range")
        alpha = check_nonnegative_float("pseudocount", pseudocount)
        cpts = {}
        for n in self.names:
            cols = [self.names.index(p) for p in self.parents[n]] + [self.names.index(n)]
            counts = np.full(tuple(self.cardinalities[c] for c in cols), alpha)
            np.add.at(counts, tuple(x[:, c] for c in cols), 1.0)
            total = counts.sum(axis=-1, keepdims=True)
            uniform = np.full(counts.shape, 1.0 / counts.shape[-1])
            cpts[n] = np.divide(counts, total, out=uniform, where=total > 0)
        return DiscreteBayesianNetwork(self.names, self.cardinalities, self.parents, cpts)

    def joint(self) -> np.ndarray:
        """The joint table, one axis per variable (the product of the CPTs). Book: chapter 3."""
        if self.cpts is None:
            raise ValueError("this network has no parameters yet: call fit(data) first")
        if len(self.names) > len(string.ascii_letters):
            raise ValueError("too many variables for the joint table")
        sym = dict(zip(self.names, string.ascii_letters, strict=False))
        specs = ["".join(sym[p] for p in self.parents[n]) + sym[n] for n in self.names]
        return np.einsum(",".join(specs) + "->" + "".join(sym.values()), *self.cpts.values())

    def conditional(self, query: Sequence[str], evidence: Mapping[str, int]) -> np.ndarray:
        """P(query | evidence) by enumeration, one axis per query variable. Book: chapter 3."""
        query = tuple(query)
        if not set(query) <= set(self.names):
            raise ValueError(f"query names an unknown variable: {query}")
        for e, v in evidence.items():
            if e not in self.names or e in query:
                raise ValueError(f"evidence must name variables that are not queried, got {e!r}")
            if type(v) is bool or not isinstance(v, int | np.integer) or not 0 <= v < self.card(e):
                raise ValueError(f"evidence value of {e!r} must be in 0..{self.card(e) - 1}: {v!r}")
        table = self.joint()[tuple(evidence.get(n, slice(None)) for n in self.names)]
        kept = [n for n in self.names if n not in evidence]
        table = table.sum(axis=tuple(i for i, n in enumerate(kept) if n not in query))
        kept = [n for n in kept if n in query]
        table = np.moveaxis(table, [kept.index(q) for q in query], range(len(query)))
        if table.sum() <= 0:
            raise ValueError("the evidence has probability zero under this network")
        return table / table.sum()

    def sample(self, rng, n: int) -> np.ndarray:
        """n joint samples (n, n_vars), ancestrally. Book: chapter 3's ancestral sampling."""
        if self.cpts is None:
            raise ValueError("this network has no parameters yet: call fit(data) first")
        rng, n = check_rng("rng", rng), check_positive_int("n", n)
        x = np.zeros((n, len(self.names)), dtype=np.int64)
        for i, name in enumerate(self.names):
            pa = tuple(x[:, self.names.index(p)] for p in self.parents[name])
            cpt = self.cpts[name]
            x[:, i] = sample_rows(cpt[pa] if pa else np.broadcast_to(cpt, (n, cpt.size)), rng)
        return x
