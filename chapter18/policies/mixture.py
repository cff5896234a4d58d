"""A stochastic mixture of the expert and learned policies (``MixedPolicy``: the policy SMILe
rolls out, and DAgger's expert mixing), and SMILe's mixing weights after k components with the
book's (1 - beta)^(k-1) indexing or the paper's (1 - beta)^k (``mixing_probabilities``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from chapter18._validation import (
    check_array,
    check_distribution,
    check_in_open_interval,
    check_nonnegative_int,
    check_positive_int,
    check_probability,
)
from chapter18.policies.protocols import (
    check_expert,
    check_parameterized_policy,
    expert_labels,
    policy_probabilities,
    policy_theta,
)
from chapter18.sampling import as_rng, sample_from_cdf, sample_rows

__all__ = ["EXPERT", "INDEXINGS", "MixedPolicy", "mixing_probabilities",
           "rollout_expert_probabilities"]

INDEXINGS = ("book", "paper")  # the conventions for the expert's probability after k components
EXPERT = -1  # ``sources`` value of an action the expert chose (components are 0, 1, ...)


def _frozen(a):  # a read-only copy of an array theta; others (a fitted classifier) as they are
    if not isinstance(a, np.ndarray):
        return a
    a = a.copy()
    a.setflags(write=False)
    return a


def mixing_probabilities(k: int, beta: float, indexing: str = "book") -> tuple[float, np.ndarray]:
    """After k components: (P(the expert acts), component weights (k,)). The expert acts with
    probability (1 - beta)^(k-1) (book) or (1 - beta)^k (paper), else component i = 1..k with
    probability proportional to (1 - beta)^(i-1); k = 0 is the expert itself.
    Book: Algorithm 18.3 (``Categorical``, ``rand() < (1-β)^(k-1)``); "paper": Ross and Bagnell's.
    """
    k = check_nonnegative_int("k", k)
    beta = check_in_open_interval("beta", beta, 0.0, 1.0)
    if indexing not in INDEXINGS:
        raise ValueError(f"indexing must be 'book' or 'paper', got {indexing!r}")
    if k == 0:
        return 1.0, np.zeros(0)
    weights = (1.0 - beta) ** np.arange(k)
    p_e = (1.0 - beta) ** (k - 1 if indexing == "book" else k)
    return float(p_e), weights / weights.sum()


def rollout_expert_probabilities(k_max: int, beta: float, indexing: str = "book") -> np.ndarray:
    """P(the expert acts) in the rollouts of iterations 1..k_max, which follow the mixture of the
    k - 1 components so far: 1, then (1 - beta)^(k-2) (book: 1 again at k = 2) or (1 - beta)^(k-1).
    Book: Algorithm 18.3 (the policy pi used by each iteration's rollouts)."""
    k_max = check_positive_int("k_max", k_max)
    return np.array([mixing_probabilities(k - 1, beta, indexing)[0] for k in range(1, k_max + 1)])


@dataclass(frozen=True, eq=False)
class MixedPolicy:
    """The expert and k parameterized components, mixed per state: with probability
    ``expert_probability`` the expert acts, else component i (probability ``weights[i]``) samples
    from pi_theta_i(. | s). The object is an ``act(states, rng)`` callable for ``rollout``; build
    it with ``MixedPolicy.smile`` (Algorithm 18.3's mixture) or ``MixedPolicy.learned`` (no expert).
    Book: Algorithm 18.3 (the closure ``π = s -> ...``), vectorized: one draw per state of a batch.
    """

    policy: object  # parameterized policy, probabilities(theta, states) -> (n, n_actions)
    thetas: tuple  # component parameters theta_1 ... theta_k
    weights: np.ndarray = field(repr=False)  # P(component i | the expert does not act), (k,)
    expert_probability: float = 0.0  # probability that the expert acts, per state
    expert: Callable | None = None  # expert(states) -> actions; needed if expert_probability > 0
    n_actions: int | None = None  # number of actions (default: policy.n_actions)

    def __post_init__(self) -> None:
        check_parameterized_policy(self.policy)
        if isinstance(self.thetas, np.ndarray) or not isinstance(self.thetas, Sequence):
            raise TypeError("thetas must be a sequence (list or tuple) of component parameters")
        thetas = tuple(_frozen(policy_theta(self.policy, t, f"thetas[{i}]"))
                       for i, t in enumerate(self.thetas))
        p_e = check_probability("expert_probability", self.expert_probability)
        if not thetas and p_e != 1.0:
            raise ValueError("expert_probability must be 1 when there are no components")
        w = check_distribution("weights", self.weights, size=len(thetas)) if thetas else np.zeros(0)
        if p_e > 0.0 and self.expert is None:
            raise ValueError("expert must be given when expert_probability > 0")
        if p_e > 0.0:
            check_expert(self.expert)
        A = getattr(self.policy, "n_actions", None) if self.n_actions is None else self.n_actions
        if A is None:
            raise ValueError("n_actions must be given (the policy has no n_actions attribute)")
        A = check_positive_int("n_actions", A)
        for name, value in (("thetas", thetas), ("expert_probability", p_e),
                            ("weights", _frozen(w)), ("n_actions", A)):
            object.__setattr__(self, name, value)

    @classmethod
    def smile(cls, policy, thetas: Sequence, beta: float, expert: Callable, indexing: str = "book",
              n_actions: int | None = None) -> MixedPolicy:
        """SMILe's mixture after k = len(thetas) components. Book: Algorithm 18.3 (Pπ and π)."""
        p_e, w = mixing_probabilities(len(thetas), beta, indexing)
        return cls(policy, tuple(thetas), w, p_e, expert, n_actions)

    @classmethod
    def learned(cls, policy, Ps, thetas: Sequence, n_actions: int | None = None) -> MixedPolicy:
        """Component i with probability Ps[i], no expert. Book: Algorithm 18.3's (Ps, θs)."""
        Ps = check_distribution("Ps", Ps, size=len(thetas))
        return cls(policy, tuple(thetas), Ps, 0.0, None, n_actions)

    k = property(lambda self: len(self.thetas), doc="The number of components.")

    def act_with_sources(self, states, rng) -> tuple[np.ndarray, np.ndarray]:
        """Actions (n,) and who chose them (n,: -1 the expert, i component i) for ``states``
        (n, state_dim) as ``rollout`` passes them (not re-checked).
        Book: Algorithm 18.3's closure ``π``: ``rand() < (1-β)^(k-1)``, ``rand(Pπ)`` per state."""
        s, rng, A = np.asarray(states, float), as_rng(rng), self.n_actions
        n, p_e = s.shape[0], self.expert_probability
        if self.k == 1 and p_e == 0.0:  # one learned policy: no mixing draw
            P = policy_probabilities(self.policy, self.thetas[0], s, A)
            return sample_rows(P, rng), np.zeros(n, np.int64)
        sources = np.full(n, EXPERT, dtype=np.int64)
        if p_e < 1.0:
            from_expert = rng.random(n) < p_e if p_e > 0.0 else np.zeros(n, dtype=bool)
            cdf = np.broadcast_to(np.cumsum(self.weights), (n, self.k))  # one draw per state
            component = np.zeros(n, dtype=np.int64) if self.k == 1 else sample_from_cdf(cdf, rng)
            sources = np.where(from_expert, EXPERT, component)
        actions = np.empty(n, dtype=np.int64)
        for i in range(-1, self.k):  # the expert, then each component, each vectorized over states
            rows = sources == i
            if rows.any() and i == EXPERT:
                actions[rows] = expert_labels(self.expert, s[rows], A)
            elif rows.any():
                P = policy_probabilities(self.policy, self.thetas[i], s[rows], A)
                actions[rows] = sample_rows(P, rng)
        return actions, sources

    def act(self, states, rng) -> np.ndarray:
        """One action per state, (n,), drawn from the mixture. Book: Algorithm 18.3's ``π(s)``."""
        return self.act_with_sources(check_array("states", states, ndim=2), rng)[0]

    __call__ = act

    def probabilities(self, states) -> np.ndarray:
        """p_E 1[a = expert(s)] + (1 - p_E) sum_i w_i pi_theta_i(a | s), (n, n_actions).
        Book: Algorithm 18.3's mixture written as one distribution (for plots and agreement)."""
        s, A = check_array("states", states, ndim=2), self.n_actions
        P, p_e = np.zeros((s.shape[0], A)), self.expert_probability
        if p_e > 0.0 and s.shape[0]:
            P[np.arange(s.shape[0]), expert_labels(self.expert, s, A)] += p_e
        for w, theta in zip(self.weights, self.thetas, strict=True):
            P += (1.0 - p_e) * w * policy_probabilities(self.policy, theta, s, A)
        return P
