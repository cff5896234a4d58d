"""Stochastic mixing iterative learning, SMILe (Algorithm 18.3, Section 18.3).

Each iteration trains a NEW component on a fresh data set and mixes it in. After k components
the book's code acts as the expert with probability (1 - beta)^(k-1) (iteration 2 is still pure
expert), Ross and Bagnell's paper and the book's prose with (1 - beta)^k: ``indexing`` chooses.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from chapter18._validation import check_in_open_interval
from chapter18.algorithms.interactive import check_interactive_fields, rollout_with_sources
from chapter18.data.demonstrations import Demonstrations
from chapter18.data.rollouts import Trajectories
from chapter18.policies.mixture import EXPERT, INDEXINGS, MixedPolicy, mixing_probabilities
from chapter18.policies.protocols import expert_labels, policy_theta
from chapter18.sampling import as_rng

__all__ = ["SMILe", "SMILeIteration"]


@dataclass(frozen=True, eq=False)
class SMILeIteration:
    """Iteration k: the mixture ``pi`` that drove its rollouts, who acted (``sources`` (m, d): -1
    expert, i component i, -2 none), the fresh ``D``, and the components and weights after it.
    Book: one pass of Algorithm 18.3's loop; (Ps, thetas) of the last one is its return value."""

    k: int  # iteration, 1..k_max
    pi: MixedPolicy  # the policy the rollouts followed
    rollouts: Trajectories = field(repr=False)  # the m rollouts of depth d
    sources: np.ndarray = field(repr=False)  # who acted at each step, (m, d)
    D: Demonstrations = field(repr=False)  # the fresh expert-labelled data set
    thetas: tuple = field(repr=False)  # the components so far; the last is trained on D alone
    Ps: np.ndarray = field(repr=False)  # their probabilities, (k,), summing to 1

    @property
    def expert_fraction(self) -> float:  # the fraction of this iteration's actions the expert chose
        taken = self.sources[self.rollouts.active]
        return float(np.mean(taken == EXPERT)) if taken.size else float("nan")

    def learned_policy(self) -> MixedPolicy:
        """The components so far weighted by Ps, no expert. Book: Algorithm 18.3's (Ps, θs)."""
        return MixedPolicy.learned(self.pi.policy, self.Ps, self.thetas, self.pi.n_actions)


@dataclass(frozen=True)
class SMILe:
    """SMILe: one new BC component per iteration, mixed in. The book's fields (as in
    ``DataSetAggregation``) plus ``indexing``: the book's (1 - beta)^(k-1) or the paper's.
    Book: Algorithm 18.3; the mixture draws who acts per state of a batch (the book's closure draws
    at every call); rollouts stop at the goal, as in ``DataSetAggregation``; ``indexing`` is added.
    """

    problem: object  # problem with unknown reward
    bc: object  # behavioral cloning struct
    k_max: int  # number of iterations
    m: int  # number of rollouts per iteration
    d: int  # rollout depth
    b: object  # initial state distribution
    beta: float  # mixing scalar (e.g., d^-3)
    expert: Callable  # expert policy
    policy: object  # parameterized policy
    indexing: str = "book"  # "book": expert weight (1 - beta)^(k-1); "paper": (1 - beta)^k

    def __post_init__(self) -> None:
        check_interactive_fields(self)
        object.__setattr__(self, "beta", check_in_open_interval("beta", self.beta, 0.0, 1.0))
        if self.indexing not in INDEXINGS:
            raise ValueError(f"indexing must be 'book' or 'paper', got {self.indexing!r}")

    def mixture(self, thetas) -> MixedPolicy:
        """The mixture after the components ``thetas`` (none: the expert). Book: Algorithm 18.3."""
        A = self.problem.n_actions
        return MixedPolicy.smile(self.policy, thetas, self.beta, self.expert, self.indexing, A)

    def iterates(self, theta, rng) -> Iterator[SMILeIteration]:
        """Yield one ``SMILeIteration`` per iteration k = 1..k_max; ``theta`` warm-starts the first
        component; ``rng`` is an int seed or a Generator. Nothing passed in is modified.
        Book: Algorithm 18.3 (the explicit ``rng`` replaces Julia's global random state).
        """
        theta, rng = policy_theta(self.policy, theta), as_rng(rng)
        A, thetas = self.problem.n_actions, []
        pi = self.mixture(thetas)  # π = s -> πE(s)
        for k in range(1, self.k_max + 1):  # for k in 1:k_max
            # execute latest π to get new data set D: m rollouts of depth d from s ~ b
            tau, sources = rollout_with_sources(self.problem, pi, self.b, self.m, self.d, rng)
            states = tau.visited_states()
            D = Demonstrations(states, expert_labels(self.expert, states, A), A)  # (s, πE(s))
            theta = self.bc.optimize(D, theta)  # train new policy classifier on D
            thetas.append(theta)  # push!(θs, θ)
            Ps = mixing_probabilities(k, self.beta, self.indexing)[1]  # Pπ ∝ (1-β)^(i-1)
            yield SMILeIteration(k, pi, tau, sources, D, tuple(thetas), Ps)
            pi = self.mixture(thetas)  # π = s -> rand() < (1-β)^(k-1) ? πE(s) : πθ(rand(Pπ))

    def optimize(self, theta, rng) -> tuple[np.ndarray, list[np.ndarray]]:
        """Return (Ps, thetas): the component probabilities and parameters. Book: Algorithm 18.3."""
        for it in self.iterates(theta, rng):  # noqa: B007 (the last record is returned)
            pass
        return it.Ps, list(it.thetas)
