"""Stochastic mixing iterative learning, SMILe (Algorithm 18.3, Section 18.3).

SMILe starts from the expert, pi^(1) = pi_E. Iteration k rolls out the current mixed policy, asks
the expert to label every visited state, trains a NEW component on that fresh data set alone
(behavioral cloning warm-started from the previous component) and mixes it in. The mixture acts as
the expert with a probability that decays with k and otherwise as one of the components, older
components weighing more.

Indexing. After k components the book's code acts as the expert with probability (1 - beta)^(k-1)
and picks component i with probability proportional to (1 - beta)^(i-1). Ross and Bagnell's paper
(and the book's prose) use (1 - beta)^k for the expert, one iteration ahead: with the book's code
the rollouts of iteration 2 are still pure expert. ``indexing="book"`` (the default) or
``"paper"`` chooses; the component weights are the same in both, proportional to (1 - beta)^(i-1)
(the paper's beta (1 - beta)^(i-1), divided by the probability 1 - (1 - beta)^k of not acting as
the expert).

Vectorized: the mixture draws its choice (expert or component i) independently for every state of
a batch, as the book's closure draws it at every call; a batch of m rollouts advances together.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from chapter18._imitation import (
    check_bc,
    check_expert,
    check_parameterized_policy,
    check_problem,
    expert_labels,
    policy_probabilities,
    positive_int,
    rollout_with_sources,
    sample_rows,
)
from chapter18._validation import (
    check_array,
    check_distribution,
    check_in_open_interval,
    check_nonnegative_int,
    check_positive_int,
    check_probability,
    check_rng,
)
from chapter18.demonstrations import Demonstrations
from chapter18.rollouts import Trajectories, sample_starts

__all__ = [
    "INDEXINGS",
    "MixedPolicy",
    "SMILe",
    "SMILeIteration",
    "SMILeResult",
    "mixing_probabilities",
    "rollout_expert_probabilities",
]

#: The two conventions for the expert's probability after k components.
INDEXINGS = ("book", "paper")

#: ``sources`` value of an action chosen by the expert (components are 0, 1, ...).
EXPERT = -1
#: ``sources`` value where no action was taken (the rollout had ended).
NO_ACTION = -2


def _check_indexing(indexing) -> str:
    if indexing not in INDEXINGS:
        raise ValueError(f"indexing must be 'book' or 'paper', got {indexing!r}")
    return indexing


def mixing_probabilities(k: int, beta: float, indexing: str = "book") -> tuple[float, np.ndarray]:
    """The mixture after k components: (probability of acting as the expert, component weights).

    Book indexing: the expert acts with probability (1 - beta)^(k-1); paper indexing:
    (1 - beta)^k. Otherwise component i = 1..k is picked with probability proportional to
    (1 - beta)^(i-1); the weights (k,) sum to 1. With k = 0 there are no components and the
    mixture is the expert itself, probability 1.
    Book: Algorithm 18.3 (the ``Categorical`` and ``rand() < (1-β)^(k-1)`` lines); ``"paper"`` is
    Ross and Bagnell's (1 - beta)^k, which the book's prose also states.
    """
    k = check_nonnegative_int("k", k)
    beta = check_in_open_interval("beta", beta, 0.0, 1.0)
    _check_indexing(indexing)
    if k == 0:
        return 1.0, np.zeros(0)
    exponent = k - 1 if indexing == "book" else k
    weights = (1.0 - beta) ** np.arange(k)
    return float((1.0 - beta) ** exponent), weights / weights.sum()


def rollout_expert_probabilities(k_max: int, beta: float, indexing: str = "book") -> np.ndarray:
    """The probability that the expert acts in the rollouts of iterations 1..k_max, (k_max,).

    Iteration k rolls out the mixture of the k - 1 components trained so far: 1 at k = 1 (pure
    expert), then (1 - beta)^(k-2) with the book's indexing (so 1 again at k = 2) or
    (1 - beta)^(k-1) with the paper's.
    Book: Algorithm 18.3 (the policy pi used by each iteration's rollouts).
    """
    k_max = check_positive_int("k_max", k_max)
    return np.array([mixing_probabilities(k - 1, beta, indexing)[0] for k in range(1, k_max + 1)])


@dataclass(frozen=True, eq=False)
class MixedPolicy:
    """A stochastic mixture of the expert and k parameterized components, acting per state.

    For each state independently: with probability ``expert_probability`` the expert acts;
    otherwise component i is drawn with probability ``weights[i]`` and its action is sampled from
    pi_theta_i(. | s). ``probabilities(states)`` is the mixture's action distribution,
    p_E 1[a = expert(s)] + (1 - p_E) sum_i w_i pi_theta_i(a | s). Call it as ``act(states, rng)``
    (the object itself is such a callable, ready for ``chapter18.rollouts.rollout``).
    Build it with ``MixedPolicy.smile`` (the mixture of Algorithm 18.3 after k components) or
    ``MixedPolicy.learned`` (the returned Ps and thetas, no expert).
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
        thetas = []
        for i, theta in enumerate(self.thetas):
            arr = check_array(f"thetas[{i}]", theta, nonempty=True).copy()
            arr.setflags(write=False)
            thetas.append(arr)
        object.__setattr__(self, "thetas", tuple(thetas))
        p_e = check_probability("expert_probability", self.expert_probability)
        object.__setattr__(self, "expert_probability", p_e)
        if thetas:
            w = check_distribution("weights", self.weights, size=len(thetas)).copy()
        else:
            w = np.zeros(0)
            if p_e != 1.0:
                raise ValueError(
                    "expert_probability must be 1 when there are no components (thetas is empty)"
                )
        w.setflags(write=False)
        object.__setattr__(self, "weights", w)
        if p_e > 0.0:
            if self.expert is None:
                raise ValueError("expert must be given when expert_probability > 0")
            check_expert(self.expert)
        n_actions = self.n_actions if self.n_actions is not None else getattr(self.policy, "n_actions", None)
        if n_actions is None:
            raise ValueError("n_actions must be given (the policy has no n_actions attribute)")
        object.__setattr__(self, "n_actions", positive_int("n_actions", n_actions))

    # ----------------------------------------------------------------------------- builders
    @classmethod
    def smile(
        cls,
        policy,
        thetas: Sequence,
        beta: float,
        expert: Callable,
        indexing: str = "book",
        n_actions: int | None = None,
    ) -> "MixedPolicy":
        """SMILe's mixture after k = len(thetas) components (see ``mixing_probabilities``).

        Book: Algorithm 18.3 (``Pπ`` and ``π`` at the end of iteration k); ``indexing="paper"``
        for Ross and Bagnell's (1 - beta)^k.
        """
        p_e, w = mixing_probabilities(len(thetas), beta, indexing)
        return cls(policy, tuple(thetas), w, p_e, expert, n_actions)

    @classmethod
    def learned(cls, policy, Ps, thetas: Sequence, n_actions: int | None = None) -> "MixedPolicy":
        """The learned policy SMILe returns: component i with probability Ps[i], no expert.

        Book: Algorithm 18.3's return value (Ps, θs), as a policy one can roll out.
        """
        thetas = tuple(thetas)
        Ps = check_distribution("Ps", Ps, size=len(thetas))
        return cls(policy, tuple(thetas), Ps, 0.0, None, n_actions)

    @property
    def k(self) -> int:
        """The number of components."""
        return len(self.thetas)

    # ------------------------------------------------------------------------------- acting
    def _states(self, states) -> np.ndarray:
        try:
            s = np.asarray(states, dtype=float)
        except (TypeError, ValueError):
            raise TypeError("states must be an array of numbers, shape (n, state_dim)") from None
        if s.ndim != 2:
            raise ValueError(f"states must have shape (n, state_dim), got shape {s.shape}")
        if not np.isfinite(s).all():
            raise ValueError("states must contain only finite numbers (found NaN or inf)")
        return s

    def choose_sources(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Who acts in each of n states: -1 for the expert, i for component i, (n,).

        Book: Algorithm 18.3's ``rand() < (1-β)^(k-1)`` and ``rand(Pπ)``, one draw per state.
        """
        n = check_nonnegative_int("n", n)
        check_rng("rng", rng)
        p_e, k = self.expert_probability, self.k
        if p_e == 1.0:
            return np.full(n, EXPERT, dtype=np.int64)
        from_expert = rng.random(n) < p_e if p_e > 0.0 else np.zeros(n, dtype=bool)
        if k == 1:
            component = np.zeros(n, dtype=np.int64)
        else:  # one categorical draw per state over the k components
            cdf = np.cumsum(self.weights)
            component = np.minimum(np.searchsorted(cdf, rng.random(n), side="right"), k - 1)
        return np.where(from_expert, EXPERT, component)

    def act_with_sources(self, states, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Actions (n,) and who chose them, (n,): -1 for the expert, i for component i.

        Book: Algorithm 18.3's closure ``π``: ``rand() < p`` picks the expert, else
        ``rand(Categorical(πθ(θs[rand(Pπ)], s)))``; here one draw per state of the batch.
        """
        s = self._states(states)
        check_rng("rng", rng)
        if self.k == 1 and self.expert_probability == 0.0:  # one learned policy: no mixing draw
            P = policy_probabilities(self.policy, self.thetas[0], s, self.n_actions)
            return sample_rows(P, rng), np.zeros(s.shape[0], dtype=np.int64)
        sources = self.choose_sources(s.shape[0], rng)
        actions = np.empty(s.shape[0], dtype=np.int64)
        by_expert = sources == EXPERT
        if by_expert.any():
            actions[by_expert] = expert_labels(self.expert, s[by_expert], self.n_actions)
        for i in range(self.k):  # a loop over the few components, each vectorized over states
            rows = sources == i
            if rows.any():
                P = policy_probabilities(self.policy, self.thetas[i], s[rows], self.n_actions)
                actions[rows] = sample_rows(P, rng)
        return actions, sources

    def act(self, states, rng: np.random.Generator) -> np.ndarray:
        """One action per state, (n,), drawn from the mixture. Book: Algorithm 18.3's ``π(s)``."""
        return self.act_with_sources(states, rng)[0]

    __call__ = act

    def probabilities(self, states) -> np.ndarray:
        """The mixture's action distribution for each state, (n, n_actions), rows summing to 1.

        Book: Algorithm 18.3's mixture written as one distribution (for plots and agreement).
        """
        s = self._states(states)
        P = np.zeros((s.shape[0], self.n_actions))
        p_e = self.expert_probability
        if p_e > 0.0 and s.shape[0]:
            a = expert_labels(self.expert, s, self.n_actions)
            P[np.arange(s.shape[0]), a] += p_e
        for w, theta in zip(self.weights, self.thetas):
            P += (1.0 - p_e) * w * policy_probabilities(self.policy, theta, s, self.n_actions)
        return P


@dataclass(frozen=True, eq=False)
class SMILeIteration:
    """What iteration k of SMILe did: its rollouts, the fresh data set, the new component.

    ``mixture`` is the policy that drove this iteration's rollouts (pure expert at k = 1);
    ``sources`` (m, d) says who acted at each step (-1 expert, i component i, -2 no action).
    Book: one pass of Algorithm 18.3's loop.
    """

    k: int  # iteration, 1..k_max
    mixture: MixedPolicy  # the policy the rollouts followed
    rollouts: Trajectories  # the m rollouts of depth d
    sources: np.ndarray = field(repr=False)  # who acted at each step, (m, d)
    D: Demonstrations = field(repr=False)  # the fresh expert-labelled data set
    theta: np.ndarray = field(repr=False)  # the new component, trained on D alone

    @property
    def n_labels(self) -> int:
        """Expert labels asked for in this iteration (the size of the fresh D)."""
        return len(self.D)

    @property
    def expert_probability(self) -> float:
        """The probability that the expert acted in this iteration's rollouts."""
        return self.mixture.expert_probability

    @property
    def expert_fraction(self) -> float:
        """The fraction of this iteration's actions that the expert actually chose."""
        taken = self.sources[self.rollouts.active]
        return float(np.mean(taken == EXPERT)) if taken.size else float("nan")


@dataclass(frozen=True, eq=False)
class SMILeResult:
    """SMILe's return value (Ps, thetas) with the per-iteration history.

    Book: Algorithm 18.3's return value, plus what a notebook needs to plot each iteration.
    """

    Ps: np.ndarray  # component probabilities, (k_max,), summing to 1
    thetas: tuple  # component parameters theta_1 ... theta_k_max
    history: tuple  # SMILeIteration for k = 1..k_max
    policy: object = field(repr=False)  # the parameterized policy the thetas belong to
    n_actions: int = 0  # number of actions of the problem

    def learned_policy(self) -> MixedPolicy:
        """The learned mixture (component i with probability Ps[i], no expert) as a policy.

        Book: Algorithm 18.3's return value (Ps, θs) as a policy.
        """
        return MixedPolicy.learned(self.policy, self.Ps, self.thetas, self.n_actions)

    def policy_after(self, k: int) -> MixedPolicy:
        """The learned mixture of the first k components (Ps renormalized over them), no expert.

        Book: Algorithm 18.3 stopped after k iterations (its Ps over k components).
        """
        k = check_positive_int("k", k)
        if k > len(self.thetas):
            raise ValueError(f"k must be at most {len(self.thetas)} (the number of components)")
        w = self.Ps[:k] / self.Ps[:k].sum()
        return MixedPolicy.learned(self.policy, w, self.thetas[:k], self.n_actions)

    @property
    def labels_used(self) -> np.ndarray:
        """Cumulative expert labels after each iteration, (k_max,). Book: Algorithm 18.3."""
        return np.cumsum([it.n_labels for it in self.history])


@dataclass(frozen=True)
class SMILe:
    """Stochastic mixing iterative learning: one new BC component per iteration, mixed in.

    Fields as the book's struct. ``b`` is a callable b(rng, m) -> (m, state_dim) start states
    (e.g. ``MountainCar().valley_start``) or an array of m start states; ``expert(states)``
    returns action indices; ``policy`` has ``probabilities(theta, states)`` (e.g.
    ``SoftmaxPolicy``); ``bc`` has ``optimize(D, theta)`` (e.g. ``BehavioralCloning``). The
    problem is used only through the interface of ``chapter18.rollouts`` (any number of actions,
    any state dimension). ``indexing`` chooses the book's (1 - beta)^(k-1) or the paper's
    (1 - beta)^k for the expert's probability (see the module docstring).
    Book: Algorithm 18.3 (Section 18.3); ``indexing`` and the per-state vectorization are this
    project's additions, the default reproduces the book's code.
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
        state_dim, _ = check_problem(self.problem)
        check_bc(self.bc)
        for name in ("k_max", "m", "d"):
            object.__setattr__(self, name, positive_int(name, getattr(self, name)))
        if not callable(self.b):  # an array of starts can be checked now; a sampler when used
            sample_starts(self.b, None, self.m, state_dim)
        object.__setattr__(self, "beta", check_in_open_interval("beta", self.beta, 0.0, 1.0))
        check_expert(self.expert)
        check_parameterized_policy(self.policy)
        _check_indexing(self.indexing)

    @property
    def n_actions(self) -> int:
        return int(self.problem.n_actions)

    def mixture(self, thetas: Sequence) -> MixedPolicy:
        """The mixed policy after the components ``thetas`` (pure expert when there are none).

        Book: Algorithm 18.3 (``π`` after each iteration).
        """
        return MixedPolicy.smile(self.policy, thetas, self.beta, self.expert, self.indexing, self.n_actions)

    def run(self, theta, rng: np.random.Generator) -> SMILeResult:
        """Algorithm 18.3 with its history; ``theta`` warm-starts the first component.

        Returns ``SMILeResult`` (Ps, thetas, history). Nothing passed in is modified.
        Book: Algorithm 18.3.
        """
        check_rng("rng", rng)
        problem, bc, A = self.problem, self.bc, self.n_actions
        theta = check_array("theta", theta, nonempty=True).copy()
        thetas: list[np.ndarray] = []
        pi = self.mixture(thetas)  # π = s -> πE(s)
        history = []
        for k in range(1, self.k_max + 1):
            # execute the latest π to get a new data set D, labelled by the expert
            tau, sources = rollout_with_sources(problem, pi.act_with_sources, self.b, self.m, self.d, rng)
            states = tau.visited_states()
            if states.shape[0] == 0:
                raise ValueError(
                    "b produced only terminal start states, so the rollouts visited no state to label"
                )
            D = Demonstrations(states, expert_labels(self.expert, states, A), A)
            # train a new policy classifier on the fresh D alone
            theta = np.array(bc.optimize(D, theta), dtype=float)
            thetas.append(theta)
            history.append(SMILeIteration(k, pi, tau, sources, D, theta))
            # compute a new policy mixture
            pi = self.mixture(thetas)
        Ps = mixing_probabilities(self.k_max, self.beta, self.indexing)[1]
        return SMILeResult(Ps, tuple(thetas), tuple(history), self.policy, A)

    def optimize(self, theta, rng: np.random.Generator) -> tuple[np.ndarray, list[np.ndarray]]:
        """Return (Ps, thetas): the component probabilities and parameters, as the book.

        ``rng`` is the explicit source of randomness (rollouts and mixing) the book leaves global.
        Book: Algorithm 18.3.
        """
        result = self.run(theta, rng)
        return result.Ps, list(result.thetas)
