"""Data set aggregation, DAgger (Algorithm 18.2, Section 18.2).

DAgger fits a policy to D by behavioral cloning, then repeats: roll the LEARNED policy out, let
the expert label every visited state, append the pairs to D and refit, warm-started. The book
never lets the expert act (mixing value zero); Ross, Gordon and Bagnell's paper acts as the
expert with probability beta_k in iteration k (e.g. ``GeometricMixing(p)``), which ``beta`` offers.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from chapter18._validation import check_positive_int, check_probability
from chapter18.algorithms.interactive import check_interactive_fields, rollout_with_sources
from chapter18.data.demonstrations import Demonstrations, as_demonstrations
from chapter18.data.rollouts import Trajectories
from chapter18.policies.mixture import EXPERT, MixedPolicy
from chapter18.policies.protocols import expert_labels, policy_theta
from chapter18.sampling import as_rng

__all__ = ["DAggerIteration", "DataSetAggregation", "GeometricMixing"]


@dataclass(frozen=True)
class GeometricMixing:
    """beta_k = p^(k-1), the expert's share of iteration k's rollouts (p, p^2, ... from k = 2).
    Book: the caption of Algorithm 18.2 (Ross, Gordon and Bagnell's beta_i = p^(i-1))."""

    p: float  # decay of the expert's share per iteration, in [0, 1)

    def __post_init__(self) -> None:
        object.__setattr__(self, "p", check_probability("p", self.p))
        if self.p >= 1.0:
            raise ValueError(f"p must lie in [0, 1) (1 never lets the learner act), got {self.p!r}")

    def __call__(self, k: int) -> float:
        """beta_k = p^(k-1). Book: the caption of Algorithm 18.2."""
        return self.p ** (check_positive_int("k", k) - 1)


@dataclass(frozen=True, eq=False)
class DAggerIteration:
    """What iteration k did (k = 1: the first fit, no rollouts): the policy of iteration k - 1
    (mixed with the expert with probability ``beta``) drove the ``rollouts``, ``sources`` (m, d)
    says who acted (-1 expert, 0 learner, -2 none), their states were labelled and appended,
    giving ``D``, and ``theta`` was fitted to it. Book: one pass of Algorithm 18.2's loop."""

    k: int  # iteration, 1..k_max
    theta: np.ndarray = field(repr=False)  # the policy after this iteration's BC fit
    D: Demonstrations = field(repr=False)  # the aggregated data set it was fitted to
    rollouts: Trajectories | None = field(default=None, repr=False)  # None at k = 1
    sources: np.ndarray | None = field(default=None, repr=False)  # who acted, (m, d)
    beta: float = 0.0  # probability that the expert acted in the rollouts

    n_D = property(lambda self: len(self.D))  # |D| after this iteration

    @property
    def expert_fraction(self) -> float:  # the share of the actions the expert chose (0: the book)
        taken = np.zeros(0) if self.rollouts is None else self.sources[self.rollouts.active]
        return float(np.mean(taken == EXPERT)) if taken.size else float("nan")


@dataclass(frozen=True)
class DataSetAggregation:
    """DAgger with the book's fields: ``b`` is b(rng, m) -> (m, state_dim) or m start states,
    ``expert(states)`` gives action indices, ``policy.probabilities(theta, states)``,
    ``bc.optimize(D, theta)``; ``beta`` (a probability or a schedule k -> beta_k) is the paper's
    mixing, 0 as in the book. Book: Algorithm 18.2; the m rollouts advance as one batch, labelled
    afterwards. Departure: a rollout stops at the absorbing goal, where the book's loop would push
    d - t more copies of the goal state (weighting BC toward its label); they are left out."""

    problem: object  # problem with unknown reward function
    bc: object  # behavioral cloning struct
    k_max: int  # number of iterations
    m: int  # number of rollouts per iteration
    d: int  # rollout depth
    b: object  # initial state distribution
    expert: Callable  # expert
    policy: object  # parameterized policy
    beta: float | Callable[[int], float] = 0.0  # expert mixing beta_k in rollouts (0: the book)

    def __post_init__(self) -> None:
        check_interactive_fields(self)
        if isinstance(self.beta, numbers.Real) and not isinstance(self.beta, bool):
            object.__setattr__(self, "beta", check_probability("beta", self.beta))
        elif not callable(self.beta):
            raise TypeError("beta must be a probability or a schedule k -> beta_k "
                            f"(e.g. GeometricMixing(0.5)), got {type(self.beta).__name__}")

    def mixing(self, k: int) -> float:
        """beta_k, P(the expert acts) in iteration k's rollouts. Book: Algorithm 18.2's caption."""
        k = check_positive_int("k", k)
        return check_probability(f"beta({k})", self.beta(k)) if callable(self.beta) else self.beta

    def iterates(self, D, theta, rng) -> Iterator[DAggerIteration]:
        """Yield one ``DAggerIteration`` per k = 1..k_max from D (``Demonstrations`` or a (states,
        actions) pair), theta and rng (an int seed or a Generator); nothing passed in is modified.
        Book: Algorithm 18.2 (the explicit ``rng`` replaces Julia's global random state).
        """
        D, theta = self.initial_data(D), policy_theta(self.policy, theta)
        rng, A = as_rng(rng), self.problem.n_actions
        theta = self.bc.optimize(D, theta)  # θ = optimize(bc, D, θ)
        yield DAggerIteration(1, theta, D)
        for k in range(2, self.k_max + 1):  # for k in 2:k_max
            beta_k = self.mixing(k)  # 0 in the book: the expert never acts
            pi = MixedPolicy(self.policy, (theta,), np.ones(1), beta_k, self.expert, A)  # πθ(θ,⋅)
            # for i in 1:m: s = rand(b); for j in 1:d: a = rand(πθ(θ, s)); s = rand(𝒫.T(s, a))
            tau, sources = rollout_with_sources(self.problem, pi, self.b, self.m, self.d, rng)
            states = tau.visited_states()
            D = D.append(states, expert_labels(self.expert, states, A))  # push!(D, (s, πE(s)))
            theta = self.bc.optimize(D, theta)  # θ = optimize(bc, D, θ)
            yield DAggerIteration(k, theta, D, tau, sources, beta_k)

    def optimize(self, D, theta, rng) -> np.ndarray:
        """Return the final theta (``iterates``' last). Book: Algorithm 18.2."""
        for it in self.iterates(D, theta, rng):  # noqa: B007 (the last record is returned)
            pass
        return it.theta

    def initial_data(self, D) -> Demonstrations:
        """D as ``Demonstrations`` of the problem's shape. Book: Algorithm 18.2's initial D."""
        D = as_demonstrations(D, int(self.problem.n_actions), "D")
        if D.state_dim != int(self.problem.state_dim):
            raise ValueError(f"D must hold states of the problem's dimension "
                             f"{self.problem.state_dim}, got {D.state_dim}")
        return D
