"""Maximum entropy inverse reinforcement learning (Algorithm 18.6; Ziebart et al., 2008).

P_phi(tau) = exp(R_phi(tau)) / Z(phi) (Eqs. 18.8 to 18.10) is fitted by gradient ascent on
f(phi) = sum_{tau in D} R_phi(tau) - |D| log Z(phi) (Eq. 18.13); the gradient (Eq. 18.16) is a
sum over states of a discounted visitation times the policy (Eq. 18.17; visitation: Eq. 18.18).

``MaximumEntropyIRL`` is Algorithm 18.6 with two RL steps. Stationary (the book's): the
infinite-horizon soft-optimal policy; the update is a feature-matching direction (zero at the
feature match), not a likelihood's exact gradient. ``finite_horizon=True``: soft value iteration
of depth d (time-indexed); the update is exactly the gradient of ``objective`` (Eq. 18.13 with
log Z = E_{s~b} V_1(s)), stochastic dynamics too. That objective is the causal log likelihood for
deterministic dynamics with b D's start distribution; else ``causal_log_likelihood_gradient``
adds the difference (mean zero over the dynamics). Each trajectory counts over its own length.
``enumerate_trajectories`` lists every trajectory of a tiny deterministic MDP, to check
Eqs. 18.8 to 18.16 by brute force (the Section 18.5 notebook, the tests).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from chapter18._validation import (
    check_array,
    check_callable,
    check_nonnegative_float,
    check_positive_float,
    check_positive_int,
)
from chapter18.problems.mdp import (
    DiscreteMDP,
    DiscreteTrajectories,
    check_problem_and_start,
    check_transition,
    forward,
)

__all__ = ["MaxEntIteration", "MaximumEntropyIRL", "PaddedTrajectories", "enumerate_trajectories"]


@dataclass(frozen=True)
class PaddedTrajectories:
    """D as the algorithm uses it: states and actions (m, L) padded, ``lengths`` (m,); step t of
    trajectory i is real when t < lengths[i]. Book: the data set D of Algorithm 18.6."""

    states: np.ndarray
    actions: np.ndarray
    lengths: np.ndarray

    mask = property(lambda self: np.arange(self.states.shape[1]) < self.lengths[:, None])


def _padded(D, S: int, A: int, d_max: int | None) -> PaddedTrajectories:
    if isinstance(D, PaddedTrajectories):
        return D
    if isinstance(D, DiscreteTrajectories):
        D = D.pairs()
    if isinstance(D, tuple) and len(D) == 2 and np.ndim(D[1]) == 2:
        s, a = np.asarray(D[0]), np.asarray(D[1])
        if s.ndim == 2 and s.shape[1] == a.shape[1] + 1:
            s = s[:, :-1]
        if s.shape != a.shape:
            raise ValueError("D must hold states and actions of equal shape (m, d)")
        lengths = np.full(a.shape[0], a.shape[1])
    elif isinstance(D, (str, bytes, np.ndarray)) or not hasattr(D, "__len__"):
        raise TypeError("D must be DiscreteTrajectories, a (states, actions) pair of (m, d) "
                        "arrays, or a list of trajectories of (s, a) pairs")
    else:
        trajs = [np.asarray(tau).reshape(-1, 2) for tau in D]
        lengths = np.array([t.shape[0] for t in trajs], dtype=np.int64)
        s = np.zeros((len(trajs), lengths.max(initial=0)), dtype=np.asarray(trajs[0]).dtype
                     if trajs else np.int64)
        a = s.copy()
        for i, t in enumerate(trajs):  # one copy per trajectory; the math is vectorized
            s[i, : t.shape[0]], a[i, : t.shape[0]] = t[:, 0], t[:, 1]
    if s.shape[0] == 0 or lengths.min() < 1:
        raise ValueError("D must hold at least one trajectory, each with at least one step")
    if not (np.issubdtype(s.dtype, np.integer) and np.issubdtype(a.dtype, np.integer)):
        raise ValueError("D must hold integer state and action indices")
    mask = np.arange(s.shape[1]) < lengths[:, None]
    if s[mask].min() < 0 or s[mask].max() >= S:
        raise ValueError(f"D's states must lie in {{0, ..., {S - 1}}}")
    if a[mask].min() < 0 or a[mask].max() >= A:
        raise ValueError(f"D's actions must lie in {{0, ..., {A - 1}}}")
    if d_max is not None and lengths.max() > d_max:
        raise ValueError(f"D's trajectories must be at most d = {d_max} steps long "
                         f"(finite_horizon=True), got {lengths.max()}")
    return PaddedTrajectories(s.astype(np.int64), a.astype(np.int64), lengths.astype(np.int64))


@dataclass(frozen=True)
class MaxEntIteration:
    """One pass of Algorithm 18.6's loop: ``theta`` is the RL step's policy for ``phi_used``,
    ``visitation`` its book b, ``gradient`` the update, ``phi`` the weights after it;
    ``visitation_gap`` is the L1 distance between D's and theta's normalized visitations.
    Book: one pass of the loop in Algorithm 18.6."""

    phi_used: np.ndarray
    theta: object
    visitation: np.ndarray
    gradient: np.ndarray
    phi: np.ndarray
    causal_log_likelihood: float
    visitation_gap: float


@dataclass(frozen=True)
class MaximumEntropyIRL:
    """Maximum entropy IRL by gradient ascent on the likelihood of the demonstrations. ``pi``,
    ``P_pi``: e.g. a ``TabularPolicy`` and its ``probability``; ``grad_R(phi, states, actions)`` ->
    (n, k); ``RL(phi, pi, theta)``: e.g. ``DynamicProgrammingRL(problem, beta, soft=True)``, with
    ``horizon=d`` for ``finite_horizon=True`` (theta is then time-indexed and P_pi is called on each
    theta[t]). Book: Algorithm 18.6, vectorized (P_pi and grad_R called once on all pairs).
    Departures: each trajectory's model term runs over its own length; ``rescale_visitation``
    (default) multiplies the book's normalized b back by its mass (Eq. 18.17 with Eq. 18.18's b;
    False: the book's code, whose update does not vanish at the feature match); ``l2`` > 0 adds a
    Gaussian prior, f(phi) - l2/2 ||phi||^2 (0: the book's)."""

    problem: DiscreteMDP  # problem
    b: np.ndarray | None  # initial state distribution (None: the problem's b)
    d: int  # depth
    pi: Callable  # parameterized policy pi(theta, s, rng)
    P_pi: Callable  # parameterized policy likelihood P_pi(theta, a, s)
    grad_R: Callable  # reward function gradient grad_R(phi, s, a) -> (n, k)
    RL: Callable  # reinforcement learning method RL(phi, pi, theta) -> theta
    alpha: float  # step size
    k_max: int  # number of iterations
    rescale_visitation: bool = True  # restore b's mass in Eq. 18.17 (False: the book's code)
    finite_horizon: bool = False  # time-indexed soft policy of depth d (the exact gradient)
    l2: float = 0.0  # Gaussian prior on phi (0: none, the book's)

    def __post_init__(self) -> None:
        object.__setattr__(self, "b", check_problem_and_start(self.problem, self.b))
        check_positive_int("d", self.d)
        for name in ("pi", "P_pi", "grad_R", "RL"):
            check_callable(name, getattr(self, name))
        check_positive_float("alpha", self.alpha)
        check_positive_int("k_max", self.k_max)
        check_nonnegative_float("l2", self.l2)
        if self.finite_horizon and not self.rescale_visitation:
            raise ValueError("rescale_visitation=False (the book's code) is stationary only: "
                             "finite_horizon=True needs rescale_visitation=True")
        S, A = self.problem.n_states, self.problem.n_actions
        object.__setattr__(self, "_s_all", np.repeat(np.arange(S), A))
        object.__setattr__(self, "_a_all", np.tile(np.arange(A), S))

    initial_distribution = property(lambda self: self.problem.b if self.b is None else self.b)

    def trajectories(self, D) -> PaddedTrajectories:
        """D checked and padded (pass the result on to skip re-checking): ``DiscreteTrajectories``,
        a pair (states (m, L) or (m, L+1), actions (m, L)), or a list of trajectories of (s, a)
        pairs of any lengths. Book: the D of Algorithm 18.6."""
        S, A = self.problem.n_states, self.problem.n_actions
        return _padded(D, S, A, self.d if self.finite_horizon else None)

    def policy_table(self, theta) -> np.ndarray:
        """P_pi(theta, a, s) for every pair, checked: (S, A), or (d, S, A) if finite_horizon.
        Book: Algorithm 18.6's P_pi(theta, a, s), for every pair at once."""
        S, A = self.problem.n_states, self.problem.n_actions
        if self.finite_horizon and (not hasattr(theta, "__len__") or len(theta) != self.d):
            raise ValueError(f"theta must be time-indexed, d = {self.d} steps (finite_horizon)")
        thetas = [theta[t] for t in range(self.d)] if self.finite_horizon else [theta]
        P = np.stack([check_array("P_pi(theta, actions, states)",
                                  self.P_pi(th, self._a_all, self._s_all)) for th in thetas])
        if P.shape[1:] != (S * A,):
            raise ValueError(f"P_pi must return one probability per (s, a) pair, shape "
                             f"({S * A},), got {P.shape[1:]}")
        P = P.reshape(-1, S, A)
        if P.min() < 0 or np.abs(P.sum(axis=2) - 1.0).max() > 1e-8:
            raise ValueError("P_pi(theta, ., s) must be a probability distribution for every state")
        return P if self.finite_horizon else P[0]

    def reward_gradients(self, phi) -> np.ndarray:
        """grad_R(phi, s, a) for every pair in one call, shape (S, A, k).
        Book: Algorithm 18.6's grad_R(phi, s, a), for every pair at once."""
        phi = check_array("phi", phi, ndim=1, nonempty=True)
        S, A = self.problem.n_states, self.problem.n_actions
        G = check_array("grad_R(phi, states, actions)", self.grad_R(phi, self._s_all, self._a_all))
        if G.shape != (S * A, phi.size):
            raise ValueError(f"grad_R must return one gradient of phi's length per pair, shape "
                             f"({S * A}, {phi.size}), got {G.shape}")
        return G.reshape(S, A, -1)

    def discounted_state_visitations(self, theta) -> np.ndarray:
        """The book's b: b_1 = b, b_{k+1}(s') = gamma sum_{s,a} b_k(s) P_pi(a|s) T(s'|s, a) for k <
        d, then the mean over the d steps normalized to sum 1, shape (S,). The printed Eq. 18.18
        swaps s and s'; this is the recursion the book's code computes. Book: Algorithm 18.6,
        ``discounted_state_visitations`` (Eq. 18.18), vectorized."""
        P = self.policy_table(theta)
        g = self.problem.gamma
        mean = forward(self.problem.transition_matrix_t, P, self.initial_distribution,
                       self.d - 1, scale=g).mean(axis=0)
        return mean / mean.sum()

    def _expected_sum(self, P: np.ndarray, X: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """sum_i E[sum_{t<L_i} gamma^t X_t(s_t, a_t)] under P from b; X has P's shape + (...)."""
        T2t, b, g = self.problem.transition_matrix_t, self.initial_distribution, self.problem.gamma
        Ls, ns = np.unique(lengths, return_counts=True)
        if P.ndim == 2:  # one forward pass; trajectory i counts its first L_i steps
            rows = forward(T2t, P, b, int(Ls[-1]) - 1, scale=g)
            per_step = rows @ np.einsum("sa,sa...->s...", P, X).reshape(P.shape[0], -1)
            per_step = per_step.reshape((-1,) + X.shape[2:])
            return np.tensordot((lengths[:, None] > np.arange(Ls[-1])).sum(axis=0), per_step, 1)
        total = 0.0
        for L, n in zip(Ls, ns, strict=True):  # over distinct lengths: horizon L = the last L steps
            PL, XL = P[self.d - L:], X[self.d - L:]
            rows = forward(T2t, PL, b, int(L) - 1, scale=g)
            total = total + n * np.einsum("ts,tsa,tsa...->...", rows, PL, XL)
        return total

    def expert_terms(self, D, phi) -> np.ndarray:
        """sum over tau in D of sum_k gamma^(k-1) grad_R(phi, s_k, a_k), shape (k,).
        Book: the first term of Eq. 18.17 (Algorithm 18.6)."""
        phi = check_array("phi", phi, ndim=1, nonempty=True)
        D = self.trajectories(D)
        mask = D.mask
        G = check_array("grad_R(phi, states, actions)",
                        self.grad_R(phi, D.states[mask], D.actions[mask]))
        if G.shape != (int(mask.sum()), phi.size):
            raise ValueError(f"grad_R must return one gradient of phi's length per pair, got "
                             f"{G.shape}")
        return (self.problem.gamma ** np.nonzero(mask)[1]) @ G

    def gradient(self, D, phi, theta) -> np.ndarray:
        """The update of Algorithm 18.6 at phi for the policy theta, shape (k,): sum_{tau in D} grad
        R_phi(tau) minus, for each tau, the expectation of its discounted grad_R over its own length
        under theta from b (Eq. 18.17 with Eq. 18.18's b), minus l2 phi.
        ``rescale_visitation=False``: the book's code, |D| sum_s b(s) sum_a P_pi grad_R with the
        normalized b. Book: Eq. 18.17 / Algorithm 18.6."""
        D = self.trajectories(D)
        phi = check_array("phi", phi, ndim=1, nonempty=True)
        P, G = self.policy_table(theta), self.reward_gradients(phi)
        if self.rescale_visitation:
            model = self._expected_sum(P, np.broadcast_to(G, P.shape + G.shape[2:]), D.lengths)
        else:
            b = self.discounted_state_visitations(theta)
            model = D.lengths.size * np.einsum("s,sa,sak->k", b, P, G)
        return self.expert_terms(D, phi) - model - self.l2 * phi

    def objective(self, D, phi, theta) -> float:
        """Eq. 18.13 for a linear reward with log Z as the start's soft value, minus the prior:
        sum_{tau in D} R_phi(tau) - sum_tau E_{s~b} V_1(s) - l2/2 ||phi||^2, with V_1 the
        expected discounted R_phi - log pi over tau's length (the soft value when theta is
        soft-optimal for phi). With ``finite_horizon=True`` ``gradient`` is its exact gradient.
        Book: Eq. 18.13 in its causal (dynamic programming) form."""
        D = self.trajectories(D)
        phi = check_array("phi", phi, ndim=1, nonempty=True)
        P = self.policy_table(theta)
        R = self.reward_gradients(phi) @ phi
        with np.errstate(divide="ignore"):
            X = np.where(P > 0, R - np.log(P), 0.0)
        return float(self.expert_terms(D, phi) @ phi - self._expected_sum(P, X, D.lengths)
                     - 0.5 * self.l2 * phi @ phi)

    def causal_log_likelihood(self, D, theta) -> float:
        """sum over tau in D of sum_k gamma^(k-1) log P_pi(a_k | s_k): D's causal log likelihood.
        With finite_horizon, a trajectory of length L is scored by the last L steps of the
        time-indexed policy. It equals ``objective`` for deterministic dynamics when b is D's
        start distribution, per trajectory length (gamma = 1: the plain sum of log probabilities).
        Book: Eq. 18.11 in its causal form (maximum causal entropy, Ziebart's 2010 thesis)."""
        D = self.trajectories(D)
        P = self.policy_table(theta)
        m, t = np.nonzero(D.mask)
        idx = (D.states[m, t], D.actions[m, t])
        if self.finite_horizon:
            idx = (self.d - D.lengths[m] + t,) + idx
        with np.errstate(divide="ignore"):
            return float(self.problem.gamma**t @ np.log(P[idx]))

    def causal_log_likelihood_gradient(self, D, phi, theta) -> np.ndarray:
        """The exact gradient of ``causal_log_likelihood`` at phi (theta soft-optimal for phi):
        ``expert_terms`` minus sum_tau U_1(s_1) plus the dynamics term sum_tau sum_k gamma^k
        (E_{s'~T(.|s_k,a_k)} U_{k+1}(s') - U_{k+1}(s_{k+1})), with U_k(s) the expected discounted
        grad_R to go. It is ``gradient`` (l2 = 0) when b is D's start distribution (per length)
        and the dynamics are deterministic; the dynamics term has mean zero over stochastic
        dynamics. Needs ``finite_horizon=True``.
        Book: Eq. 18.17 in its causal form (Section 18.5); the dynamics term is not in the book."""
        if not self.finite_horizon:
            raise ValueError("causal_log_likelihood_gradient needs finite_horizon=True")
        D = self.trajectories(D)
        phi = check_array("phi", phi, ndim=1, nonempty=True)
        P, G = self.policy_table(theta), self.reward_gradients(phi)
        (S, A, K), T2, g = G.shape, self.problem.transition_matrix, self.problem.gamma
        U = np.zeros((self.d + 1, S, K))  # U_d = 0: nothing after the last step
        for t in range(self.d - 1, -1, -1):
            U[t] = np.einsum("sa,sak->sk", P[t], G + g * (T2 @ U[t + 1]).reshape(S, A, K))
        TU = (T2 @ U.transpose(1, 0, 2).reshape(S, -1)).reshape(S * A, self.d + 1, K)
        m, t = np.nonzero(D.mask[:, :-1] & D.mask[:, 1:])  # the steps with a next state
        tt = self.d - D.lengths[m] + t + 1
        row = D.states[m, t] * A + D.actions[m, t]
        dynamics = g ** (t + 1.0) @ (TU[row, tt] - U[tt, D.states[m, t + 1]])
        starts = U[self.d - D.lengths, D.states[:, 0]].sum(axis=0)
        return self.expert_terms(D, phi) - starts + dynamics

    def expert_visitation(self, D) -> np.ndarray:
        """The demonstrations' normalized discounted visitation (compare with b), (S,).
        Book: Section 18.5 (the demonstrations' side of Eq. 18.18, for comparison)."""
        D = self.trajectories(D)
        m, t = np.nonzero(D.mask)
        x = np.bincount(D.states[m, t], weights=self.problem.gamma**t,
                        minlength=self.problem.n_states)
        return x / x.sum()

    def iterates(self, D, phi, theta) -> Iterator[MaxEntIteration]:
        """Yield each of the k_max iterations (phi and theta are not modified).
        Book: Algorithm 18.6, one iteration at a time."""
        D = self.trajectories(D)
        phi = check_array("phi", phi, ndim=1, nonempty=True).copy()
        b_E = self.expert_visitation(D)
        for _ in range(self.k_max):
            theta = self.RL(phi, self.pi, theta)  # copyto!(RL.ϕ, ϕ); θ = optimize(RL, π, θ)
            b = self.discounted_state_visitations(theta)  # b = discounted_state_visitations(M, θ)
            grad_f = self.gradient(D, phi, theta)  # ∇f = Σ_τ ∇Rτ(τ) - nD Σ_s b(s) Σ_a Pπ ∇R
            new_phi = phi + self.alpha * grad_f  # ϕ += α*∇f
            log_lik, gap = self.causal_log_likelihood(D, theta), float(np.abs(b - b_E).sum())
            yield MaxEntIteration(phi, theta, b, grad_f, new_phi, log_lik, gap)
            phi = new_phi

    def optimize(self, D, phi, theta):
        """Run k_max iterations; return (phi, theta) as the book does (theta: the last RL step's).
        Book: Algorithm 18.6, ``optimize``."""
        *_, last = self.iterates(D, phi, theta)
        return last.phi, last.theta


def enumerate_trajectories(T, start: int, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """Every trajectory of ``horizon`` steps of a deterministic MDP from state ``start``: states
    (N, horizon + 1) and actions (N, horizon), N = A^horizon, one row per action sequence in
    lexicographic order. Book: Eq. 18.10's sum over all trajectories (Section 18.5, footnote 10)."""
    T2, S, A = check_transition(T)
    horizon = check_positive_int("horizon", horizon)
    dense = T2.toarray() if hasattr(T2, "toarray") else np.asarray(T2)
    if not np.all((dense == 0) | (dense == 1)):
        raise ValueError("T must be deterministic (each T(. | s, a) a single 1)")
    if not (isinstance(start, (int, np.integer)) and 0 <= start < S):
        raise ValueError(f"start must be a state index in {{0, ..., {S - 1}}}")
    if A**horizon > 2_000_000:
        raise ValueError(f"A^horizon = {A**horizon} trajectories is too many to enumerate")
    nxt = dense.argmax(axis=1).reshape(S, A)
    actions = np.array(list(itertools.product(range(A), repeat=horizon)), dtype=np.int64)
    states = np.empty((actions.shape[0], horizon + 1), dtype=np.int64)
    states[:, 0] = start
    for t in range(horizon):
        states[:, t + 1] = nxt[states[:, t], actions[:, t]]
    return states, actions

