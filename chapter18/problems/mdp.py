"""Discrete MDPs: the dynamic programs the book's IRL code (Algorithms 18.5, 18.6) assumes.

T is (S, A, S) with T[s, a, s'] = T(s' | s, a), or a ``scipy.sparse`` (S*A, S) matrix whose row
s*A + a is T(. | s, a) (grids of 10^4 and more states; the same numbers); R is (S, A) or (S,);
policies are tables pi[s, a] = pi(a | s), (S, A), or time-indexed (H, S, A). Dynamic programs are
vectorized over states (loops run over iterations or time steps). ``soft_value_iteration`` and
``occupancy_measures`` follow Ziebart's 2010 thesis (maximum causal entropy; the ``imitation``
library's tabular MCE IRL has the same shapes): time first, T[s, a, s'], occupancy unnormalized.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from chapter18._validation import (
    check_array,
    check_callable,
    check_distribution,
    check_indices,
    check_nonnegative_float,
    check_nonnegative_int,
    check_positive_float,
    check_positive_int,
    check_rng,
)
from chapter18.sampling import sample_from_cdf, sample_rows

__all__ = ["DiscreteMDP", "DiscreteTrajectories", "DynamicProgrammingRL", "TabularPolicy",
           "feature_table", "greedy_policy", "occupancy_measures", "soft_value_iteration"]

#: Rows of T and of a policy must sum to 1 within this tolerance.
ROW_SUM_ATOL = 1e-8


def check_gamma(gamma, name: str = "gamma") -> float:
    g = check_positive_float(name, gamma)
    if g > 1.0:
        raise ValueError(f"{name} must lie in (0, 1], got {gamma!r}")
    return g


def check_transition(T, name: str = "T"):
    """(T2, S, A): T checked (finite, non-negative, rows summing to 1) as (S*A, S) dense or CSR."""
    if sp.issparse(T):
        rows, S = T.shape if T.ndim == 2 else (0, 0)
        if T.ndim != 2 or S < 1 or rows < S or rows % S:
            raise ValueError(f"{name} as a sparse matrix must have shape (S*A, S) (rows a "
                             f"multiple of the columns), got {T.shape}")
        T2 = sp.csr_array(T, dtype=float)
        T2.sum_duplicates()
        values, A = T2.data, rows // S
        sums = np.asarray(T2.sum(axis=1)).ravel()
    else:
        if isinstance(T, (str, bytes)) or T is None:
            raise TypeError(f"{name} must be an array of transition probabilities")
        arr = check_array(name, T)
        if arr.ndim != 3 or arr.shape[0] != arr.shape[2] or min(arr.shape) < 1:
            raise ValueError(f"{name} must have shape (S, A, S) (or be a scipy.sparse matrix of "
                             f"shape (S*A, S)), got {arr.shape}")
        S, A = arr.shape[:2]
        T2 = values = np.ascontiguousarray(arr).reshape(S * A, S)
        sums = T2.sum(axis=1)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name} must contain only finite probabilities (found NaN or inf)")
    if values.size and values.min() < 0:
        raise ValueError(f"{name} must contain non-negative probabilities")
    bad = np.flatnonzero(np.abs(sums - 1.0) > ROW_SUM_ATOL)
    if bad.size:
        s, a = divmod(int(bad[0]), A)
        raise ValueError(f"{name} rows must sum to 1: T(. | s={s}, a={a}) sums to "
                         f"{sums[bad[0]]:.6g}")
    return T2, S, A


def _check_reward(R, S: int, A: int, name: str = "R") -> np.ndarray:
    arr = check_array(name, R)
    if arr.shape == (S,):
        return np.broadcast_to(arr[:, None], (S, A))
    if arr.shape != (S, A):
        raise ValueError(f"{name} must have shape ({S}, {A}) or ({S},), got {arr.shape}")
    return arr


def _check_policy(pi, S: int, A: int, name: str = "pi") -> np.ndarray:
    arr = check_array(name, pi)
    if arr.ndim not in (2, 3) or arr.shape[-2:] != (S, A) or arr.size == 0:
        raise ValueError(f"{name} must have shape ({S}, {A}) or (H, {S}, {A}), got {arr.shape}")
    if arr.min() < 0:
        raise ValueError(f"{name} must contain non-negative probabilities")
    if np.abs(arr.sum(axis=-1) - 1.0).max() > ROW_SUM_ATOL:
        raise ValueError(f"{name} rows pi(. | s) must sum to 1")
    return arr


def check_pairs(states, actions, n_states: int, n_actions: int) -> tuple[np.ndarray, np.ndarray]:
    """Integer state and action indices of the same shape, each in range (for beta(s, a))."""
    s, a = np.asarray(states), np.asarray(actions)
    for name, arr, n in (("states", s, n_states), ("actions", a, n_actions)):
        if not np.issubdtype(arr.dtype, np.integer):  # the same mistake as in check_indices
            raise TypeError(f"{name} must be integer indices, got dtype {arr.dtype}")
        if arr.size and (arr.min() < 0 or arr.max() >= n):
            raise ValueError(f"{name} must be integer indices in {{0, ..., {n - 1}}}")
    if s.shape != a.shape:
        raise ValueError(f"actions must have the shape of states {s.shape}, got {a.shape}")
    return s, a


def _logsumexp_rows(Q: np.ndarray, shift: bool = True) -> np.ndarray:
    # lean log-sum-exp over the last axis (scipy's call overhead dominates a 28-state sweep);
    # the max shift (a slow reduction over a short axis) is skipped where _needs_shift allows
    if not shift:
        return np.log(np.exp(Q).sum(axis=-1))
    m = Q.max(axis=-1)
    return m + np.log(np.exp(Q - m[..., None]).sum(axis=-1))


def _needs_shift(R: np.ndarray, gamma: float, horizon: float, n_actions: int) -> bool:
    """|V_t| <= (max|R| + log A) sum_{k<H} gamma^k and |Q_t| <= max|R| + gamma max|V_{t+1}|:
    below 500, exp(Q) and its sums stay finite and normal, so log-sum-exp needs no shift."""
    horizon_sum = horizon if gamma == 1.0 else (1.0 - gamma**horizon) / (1.0 - gamma)
    return not (float(np.abs(R).max(initial=0.0)) + np.log(n_actions)) * (1.0 + horizon_sum) < 500.0


def _soft_backward(T2, R: np.ndarray, gamma: float, horizon: int, S: int, A: int):
    shift, T2g = _needs_shift(R, gamma, horizon, A), gamma * T2  # T2g: one scaled copy
    Q, V = np.empty((horizon, S, A)), np.empty((horizon, S))
    Q[-1] = R  # no continuation value after the last step
    V[-1] = _logsumexp_rows(Q[-1], shift)
    for t in range(horizon - 2, -1, -1):
        np.add(R, (T2g @ V[t + 1]).reshape(S, A), out=Q[t])
        V[t] = _logsumexp_rows(Q[t], shift)
    return V, Q, np.exp(Q - V[:, :, None])


def forward(T2t, pi: np.ndarray, b: np.ndarray, steps: int, scale: float = 1.0) -> np.ndarray:
    """Rows D_0 = b, D_{t+1} = scale * sum_{s,a} D_t(s) pi_t(a|s) T(.|s,a); (steps+1, S).
    ``T2t``: T2 transposed, (S, S*A), dense or CSR; ``pi``: (S, A) or (>= steps, S, A)."""
    D = np.empty((steps + 1, b.shape[0]))
    D[0] = b
    for t in range(steps):
        x = T2t @ (D[t][:, None] * (pi[t] if pi.ndim == 3 else pi)).reshape(-1)
        D[t + 1] = x if scale == 1.0 else scale * x
    return D


def _transpose(T2):
    return T2.T.tocsr() if sp.issparse(T2) else np.ascontiguousarray(T2.T)


def soft_value_iteration(T, R, gamma, horizon):
    """Finite-horizon soft value iteration in log space: (V, Q, pi), (H, S), (H, S, A), (H, S, A):
    Q_t(s, a) = R(s, a) + gamma sum_s' T(s' | s, a) V_{t+1}(s'), Q_{H-1} = R (no continuation),
    V_t = logsumexp_a Q_t, pi_t(a | s) = exp(Q_t - V_t), the time-indexed maximum causal entropy
    policy. T: (S, A, S) or sparse (S*A, S); R: (S, A) or (S,); conventions: the module's.
    Book: Section 18.5 (the RL step of Algorithm 18.6, finite-horizon causal entropy form)."""
    T2, S, A = check_transition(T)
    R = _check_reward(R, S, A)
    gamma = check_gamma(gamma)
    return _soft_backward(T2, R, gamma, check_positive_int("horizon", horizon), S, A)


def occupancy_measures(T, pi, b, gamma):
    """State occupancy of a time-indexed policy pi (H, S, A): (D, D_cum), D (H+1, S), D_cum (S,):
    D_0 = b, D_{t+1}(s') = sum_{s,a} D_t(s) pi_t(a | s) T(s' | s, a) for t < H (the last row is
    the state after the last action); D_cum = sum_{t=0}^{H} gamma^t D_t, not normalized (it sums
    to H+1 when gamma = 1). Conventions: Ziebart's 2010 thesis, as ``soft_value_iteration``.
    Book: Eq. 18.18 (unnormalized and time-indexed; the book's normalized mean is
    ``MaximumEntropyIRL.discounted_state_visitations``)."""
    T2, S, A = check_transition(T)
    if np.ndim(pi) != 3:
        raise ValueError(f"pi must be time-indexed with shape (H, {S}, {A}), got {np.shape(pi)}")
    pi = _check_policy(pi, S, A)
    b = check_distribution("b", b, S)
    gamma = check_gamma(gamma)
    D = forward(_transpose(T2), pi, b, pi.shape[0])
    return D, (gamma ** np.arange(D.shape[0])) @ D


def greedy_policy(Q, atol: float = 1e-9) -> np.ndarray:
    """The greedy policy of Q (..., S, A), one-hot; ties within ``atol`` go to the lowest action
    index, so mirror-symmetric problems get a reproducible choice (Exercise 18.3 relies on it).
    Book: the greedy policy of Section 7.2 (an RL step for Algorithm 18.5)."""
    Qa = check_array("Q", Q)
    if Qa.ndim < 2 or Qa.shape[-1] < 1:
        raise ValueError(f"Q must have shape (..., S, A), got {Qa.shape}")
    atol = check_nonnegative_float("atol", atol)
    a = np.argmax(Qa >= Qa.max(axis=-1, keepdims=True) - atol, axis=-1)  # first within atol
    return (np.arange(Qa.shape[-1]) == a[..., None]).astype(float)


@dataclass(frozen=True)
class TabularPolicy:
    """A policy whose parameter is its table theta[s, a] = pi(a | s), (S, A); calling it samples
    an action per state (pi(theta, s)), ``probability`` is P_pi(theta, a, s).
    Book: the parameterized policy pi(theta, s) of Algorithms 18.4 to 18.6 (discrete problems)."""

    n_states: int  # |S|
    n_actions: int  # |A|

    def __post_init__(self) -> None:
        check_positive_int("n_states", self.n_states)
        check_positive_int("n_actions", self.n_actions)

    def table(self, theta, name: str = "theta") -> np.ndarray:
        """theta checked as a policy table (S, A).
        Book: the parameter theta of pi(theta, s) (Algorithms 18.4 to 18.6), a table."""
        arr = check_array(name, theta)
        if arr.shape != (self.n_states, self.n_actions):
            raise ValueError(f"{name} must be a policy table of shape ({self.n_states}, "
                             f"{self.n_actions}), got {arr.shape}")
        return _check_policy(arr, self.n_states, self.n_actions, name)

    def uniform(self) -> np.ndarray:
        """The uniformly random policy. Book: a starting theta for Algorithms 18.5 and 18.6."""
        return np.full((self.n_states, self.n_actions), 1.0 / self.n_actions)

    def __call__(self, theta, states, rng: np.random.Generator) -> np.ndarray:
        """a ~ pi(. | s) for each state index, shape (n,)."""
        P = self.table(theta)
        rng = check_rng("rng", rng)
        s = check_indices("states", states, self.n_states, what="state")
        return sample_rows(P[s], rng)

    def probability(self, theta, actions, states) -> np.ndarray:
        """P_pi(theta, a, s) = theta[s, a] for arrays of actions and states, (n,).
        Book: P_pi(theta, a, s) of Algorithm 18.6."""
        P = self.table(theta)
        s = check_indices("states", states, self.n_states, what="state")
        a = check_indices("actions", actions, self.n_actions)
        if a.shape != s.shape:
            raise ValueError("actions must be integer action indices, one per state")
        return P[s, a]


def feature_table(beta: Callable, n_states: int, n_actions: int, n_features: int | None = None,
                  name: str = "beta") -> np.ndarray:
    """beta(s, a) for every pair in one call, (S, A, k); beta maps integer arrays (n,) to (n, k).
    Book: the feature map beta(s, a) of Algorithms 18.4 to 18.6, tabulated."""
    check_callable(name, beta)
    n_states = check_positive_int("n_states", n_states)
    n_actions = check_positive_int("n_actions", n_actions)
    s, a = np.repeat(np.arange(n_states), n_actions), np.tile(np.arange(n_actions), n_states)
    F = check_array(f"{name}(states, actions)", beta(s, a))
    if F.ndim != 2 or F.shape[0] != s.size:
        raise ValueError(f"{name}(states, actions) must return one feature vector per pair, "
                         f"shape ({s.size}, k), got {F.shape}")
    if n_features is not None and F.shape[1] != n_features:
        raise ValueError(f"{name} must return n_features = {n_features} features per pair, "
                         f"got {F.shape[1]}")
    return F.reshape(n_states, n_actions, F.shape[1])


@dataclass(frozen=True)
class DiscreteTrajectories:
    """m trajectories of depth d on a discrete MDP (fixed length: absorbing states repeat):
    ``states`` (m, d+1): s_1 ... s_{d+1}; ``actions`` (m, d); ``rewards`` (m, d): R(s_k, a_k).
    Book: the trajectories tau of Sections 18.4 and 18.5 (the data set D of Algorithm 18.6)."""

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray

    def __post_init__(self) -> None:
        s, a = np.asarray(self.states), np.asarray(self.actions)
        if s.ndim != 2 or a.ndim != 2 or s.shape[0] != a.shape[0] or s.shape[1] != a.shape[1] + 1:
            raise ValueError("states must be (m, d+1) and actions (m, d)")
        for name, arr in (("states", s), ("actions", a)):
            if not np.issubdtype(arr.dtype, np.integer) or (arr.size and arr.min() < 0):
                raise ValueError(f"{name} must hold non-negative integer indices, got {arr.dtype}")
        r = check_array("rewards", self.rewards)
        if r.shape != a.shape:
            raise ValueError("rewards must have the shape of actions, (m, d)")
        for name, arr in (("states", s), ("actions", a), ("rewards", r)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    m = property(lambda self: int(self.actions.shape[0]))
    d = property(lambda self: int(self.actions.shape[1]))

    def __len__(self) -> int:
        return self.m

    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """The (s_k, a_k) pairs, each (m, d). Book: the pairs (s, a) of the trajectories in D."""
        return self.states[:, :-1], self.actions

    def discounted_returns(self, gamma: float) -> np.ndarray:
        """sum_k gamma^(k-1) R(s_k, a_k) per trajectory, (m,). Book: Eq. 18.9's reward."""
        return self.rewards @ (check_gamma(gamma) ** np.arange(self.d))


@dataclass(frozen=True, eq=False)
class DiscreteMDP:
    """A finite MDP (T, R, gamma) with initial state distribution b, and its dynamic programs:
    T is (S, A, S) or scipy.sparse (S*A, S) (row s*A + a); R is (S, A) or (S,); b defaults to
    uniform. Methods that take a reward accept ``R=`` to use another one (the IRL inner loop
    solves the same dynamics under many rewards).
    Book: the MDP of Chapter 7 (Algorithm 7.1's struct), the problem of Algorithms 18.4 to 18.6."""

    T: object = field(repr=False)  # transition model, (S, A, S) dense or (S*A, S) sparse
    R: np.ndarray = field(repr=False)  # reward, (S, A) or (S,)
    gamma: float  # discount factor
    b: np.ndarray | None = field(default=None, repr=False)  # initial distribution (None: uniform)

    def __post_init__(self) -> None:
        T2, S, A = check_transition(self.T)
        R = np.array(_check_reward(self.R, S, A), dtype=float)  # own copy, (S, A)
        gamma = check_gamma(self.gamma)
        b = np.full(S, 1.0 / S) if self.b is None else check_distribution("b", self.b, S).copy()
        T2 = T2 if sp.issparse(T2) else T2.copy()
        for arr in (R, b) + (() if sp.issparse(T2) else (T2,)):
            arr.setflags(write=False)
        for name, value in (("T", T2 if sp.issparse(T2) else T2.reshape(S, A, S)), ("R", R),
                            ("gamma", gamma), ("b", b), ("_T2", T2), ("_S", S), ("_A", A)):
            object.__setattr__(self, name, value)

    n_states = property(lambda self: self._S)
    n_actions = property(lambda self: self._A)
    is_sparse = property(lambda self: sp.issparse(self._T2))
    transition_matrix = property(lambda self: self._T2)  # (S*A, S), dense view or CSR

    @cached_property
    def transition_matrix_t(self):
        """T2 transposed, (S, S*A), dense or CSR: the forward recursion's operator."""
        return _transpose(self._T2)

    @cached_property
    def _T_csr(self):
        return self._T2 if self.is_sparse else sp.csr_array(self._T2)

    def dense_T(self) -> np.ndarray:
        """T as a dense (S, A, S) array (small problems, tests). Book: Chapter 7's T."""
        T2 = self._T2.toarray() if self.is_sparse else self._T2
        return np.asarray(T2).reshape(self._S, self._A, self._S)

    def to_sparse(self) -> DiscreteMDP:
        """The same MDP with T stored sparse (S*A, S). Book: Chapter 7's MDP (sparse: ours)."""
        return DiscreteMDP(sp.csr_array(self._T2), self.R, self.gamma, self.b)

    def to_dense(self) -> DiscreteMDP:
        """The same MDP with a dense (S, A, S) T. Book: Chapter 7's MDP."""
        return DiscreteMDP(self.dense_T(), self.R, self.gamma, self.b)

    def with_reward(self, R) -> DiscreteMDP:
        """The same dynamics (and b) with another reward, (S, A) or (S,).
        Book: the RL steps of Algorithms 18.5 and 18.6 (same dynamics, another reward)."""
        return DiscreteMDP(self.T, R, self.gamma, self.b)

    def _reward(self, R) -> np.ndarray:
        return self.R if R is None else _check_reward(R, self._S, self._A)

    def _initial(self, b) -> np.ndarray:
        return self.b if b is None else check_distribution("b", b, self._S)

    def _policy(self, pi, name: str = "pi") -> np.ndarray:
        return _check_policy(pi, self._S, self._A, name)

    def _stationary(self, pi) -> np.ndarray:
        pi = self._policy(pi)
        if pi.ndim != 2:
            raise ValueError("pi must be a stationary policy table (S, A) here")
        return pi

    def _need_discount(self, what: str) -> None:
        if self.gamma >= 1.0:
            raise ValueError(f"gamma must be < 1 for an infinite-horizon {what}; pass horizon=H")

    def _solve(self, M, x):  # (I - M) y = x, sparse if T is
        if self.is_sparse:
            from scipy.sparse.linalg import spsolve

            return spsolve((sp.identity(self._S, format="csc") - M).tocsc(), x)
        return np.linalg.solve(np.eye(self._S) - M, x)

    # -- backups and dynamic programs
    def lookahead(self, V, R=None) -> np.ndarray:
        """Q(s, a) = R(s, a) + gamma sum_s' T(s' | s, a) V(s') for every pair, (S, A).
        Book: Eq. 7.13's lookahead, vectorized over states and actions."""
        V = check_array("V", V, shape=(self._S,))
        return self._reward(R) + self.gamma * (self._T2 @ V).reshape(self._S, self._A)

    def policy_transition(self, pi):
        """P_pi(s' | s) = sum_a pi(a | s) T(s' | s, a), (S, S): dense, or CSR if T is sparse.
        Book: the transition matrix under a policy, as in Eq. 7.10 (Chapter 7)."""
        pi, S, A = self._stationary(pi), self._S, self._A
        if self.is_sparse:
            W = sp.csr_array((pi.ravel(), (np.repeat(np.arange(S), A), np.arange(S * A))),
                             shape=(S, S * A))
            return (W @ self._T2).tocsr()
        return np.einsum("sa,sat->st", pi, self._T2.reshape(S, A, S))

    def value_iteration(self, R=None, horizon: int | None = None, tol: float = 1e-10,
                        k_max: int = 100_000):
        """Optimal values (V, Q): infinite horizon to ``tol``, or ``horizon`` steps.
        Infinite horizon: V <- max_a Q until max |dV| < tol (V (S,), Q (S, A)); with gamma = 1
        this needs every policy to end in zero-reward absorbing states (ValueError if the sweeps
        do not converge). Finite horizon H: V (H, S) and Q (H, S, A), Q_{H-1} = R.
        Book: Algorithm 7.8 (value iteration), vectorized over states."""
        R, (S, A), g = self._reward(R), (self._S, self._A), self.gamma
        if horizon is not None:
            H = check_positive_int("horizon", horizon)
            Q, V = np.empty((H, S, A)), np.empty((H, S))
            Q[-1], V[-1] = R, R.max(axis=1)
            for t in range(H - 2, -1, -1):
                Q[t] = R + g * (self._T2 @ V[t + 1]).reshape(S, A)
                V[t] = Q[t].max(axis=1)
            return V, Q
        tol, k_max = check_positive_float("tol", tol), check_positive_int("k_max", k_max)
        V, converged = np.zeros(S), False
        for _ in range(k_max):
            V_new = (R + g * (self._T2 @ V).reshape(S, A)).max(axis=1)
            converged, V = np.max(np.abs(V_new - V)) < tol, V_new
            if converged:
                break
        if not converged and g >= 1.0:
            raise ValueError(f"value iteration with gamma = 1 did not converge in k_max = {k_max} "
                             "sweeps; pass horizon=H or use gamma < 1")
        Q = R + g * (self._T2 @ V).reshape(S, A)
        return Q.max(axis=1), Q

    def optimal_policy(self, R=None, atol: float = 1e-9) -> np.ndarray:
        """The greedy policy of the optimal Q, one-hot (S, A) (ties: lowest index).
        Book: Algorithm 7.8 followed by the greedy policy (Eq. 7.11)."""
        return greedy_policy(self.value_iteration(R)[1], atol)

    def policy_evaluation(self, pi, R=None, horizon: int | None = None) -> np.ndarray:
        """U^pi(s) for a stationary pi (S, A): linear solve (gamma < 1), or H backups.
        Book: Algorithm 7.4 / Eq. 7.10 (exact policy evaluation), vectorized."""
        pi = self._stationary(pi)
        r, P = (pi * self._reward(R)).sum(axis=1), self.policy_transition(pi)
        if horizon is not None:
            U = np.zeros(self._S)
            for _ in range(check_positive_int("horizon", horizon)):
                U = r + self.gamma * (P @ U)
            return U
        self._need_discount("policy_evaluation")
        return self._solve(self.gamma * P, r)

    def soft_value_iteration(self, R=None, horizon: int | None = None, tol: float = 1e-10,
                             k_max: int = 100_000):
        """Soft (maximum entropy) value iteration in log space: (V, Q, pi). ``horizon`` given: the
        module function ``soft_value_iteration`` (time-indexed). ``horizon=None``: the fixed point
        V = logsumexp_a (R + gamma T V) (gamma < 1), V (S,), Q (S, A) and the stationary
        soft-optimal policy pi = exp(Q - V) (S, A).
        Book: the RL step of Algorithm 18.6 (Section 18.5 asks for the soft-optimal policy)."""
        R, (S, A), g = self._reward(R), (self._S, self._A), self.gamma
        if horizon is not None:
            return _soft_backward(self._T2, R, g, check_positive_int("horizon", horizon), S, A)
        self._need_discount("soft_value_iteration")
        tol, k_max = check_positive_float("tol", tol), check_positive_int("k_max", k_max)
        shift, T2g = _needs_shift(R, g, np.inf, A), g * self._T2
        V = _logsumexp_rows(R, shift)
        for _ in range(k_max):
            V_new = _logsumexp_rows(R + (T2g @ V).reshape(S, A), shift)
            done, V = np.max(np.abs(V_new - V)) < tol, V_new
            if done:
                break
        Q = R + (T2g @ V).reshape(S, A)
        V = _logsumexp_rows(Q, shift)
        return V, Q, np.exp(Q - V[:, None])

    # -- visitation
    def state_visitations(self, pi, steps: int, b=None) -> np.ndarray:
        """Undiscounted state distributions D_0 = b, ..., D_steps, (steps+1, S); pi (S, A) or
        time-indexed (>= steps, S, A). Book: Eq. 18.18's forward recursion, undiscounted."""
        steps = check_nonnegative_int("steps", steps)
        pi = self._policy(pi)
        if pi.ndim == 3 and pi.shape[0] < steps:
            raise ValueError(f"pi must hold at least {steps} time steps, got {pi.shape[0]}")
        return forward(self.transition_matrix_t, pi, self._initial(b), steps)

    def occupancy_measures(self, pi, b=None):
        """(D, D_cum) of the module function ``occupancy_measures`` on this MDP.
        Book: Eq. 18.18 (unnormalized, time-indexed)."""
        pi = self._policy(pi)
        if pi.ndim != 3:
            raise ValueError("pi must be time-indexed with shape (H, S, A)")
        D = forward(self.transition_matrix_t, pi, self._initial(b), pi.shape[0])
        return D, (self.gamma ** np.arange(D.shape[0])) @ D

    def discounted_visitation(self, pi, b=None, depth: int | None = None) -> np.ndarray:
        """Exact discounted visitation x(s) = sum_k gamma^k P(s_k = s), not normalized, (S,).
        ``depth`` d: the sum over k = 0..d-1 (the states a depth-d rollout acts in); None: the
        infinite sum, solving (I - gamma P_pi^T) x = b (gamma < 1).
        Book: Eq. 18.18 (the dynamic-programming alternative to rollouts in Section 18.5)."""
        pi, b = self._policy(pi), self._initial(b)
        if depth is not None:
            d = check_positive_int("depth", depth)
            if pi.ndim == 3 and pi.shape[0] < d:
                raise ValueError(f"pi must hold at least {d} time steps, got {pi.shape[0]}")
            return (self.gamma ** np.arange(d)) @ forward(self.transition_matrix_t, pi, b, d - 1)
        if pi.ndim != 2:
            raise ValueError("an infinite-horizon visitation needs a stationary pi (S, A)")
        self._need_discount("discounted_visitation")
        return self._solve(self.gamma * self.policy_transition(pi).T, b)

    def feature_expectations(self, pi, F, b=None, depth: int | None = None) -> np.ndarray:
        """Exact mu_pi = E[sum_k gamma^(k-1) beta(s_k, a_k)] by dynamic programming, shape (k,).
        ``F``: beta(s, a) tabulated, (S, A, k) (``feature_table``); ``depth`` d matches a rollout
        of depth d, None the infinite horizon.
        Book: Eqs. 18.2 to 18.5, computed exactly instead of by Algorithm 18.4's rollouts."""
        F = check_array("F", F)
        if F.ndim != 3 or F.shape[:2] != (self._S, self._A):
            raise ValueError(f"F must have shape ({self._S}, {self._A}, k), got {F.shape}")
        pi, b = self._policy(pi), self._initial(b)
        if pi.ndim == 3:
            d = pi.shape[0] if depth is None else check_positive_int("depth", depth)
            D = forward(self.transition_matrix_t, pi, b, d - 1)
            w = (self.gamma ** np.arange(d))[:, None, None] * D[:, :, None] * pi[:d]
            return np.einsum("tsa,sak->k", w, F)
        return np.einsum("s,sa,sak->k", self.discounted_visitation(pi, b, depth), pi, F)

    # -- sampling
    def sample_next_states(self, states, actions, rng: np.random.Generator) -> np.ndarray:
        """s' ~ T(. | s, a) for arrays of states and actions (n,), vectorized.
        Book: s' ~ T(. | s, a), as the rollouts of Algorithm 18.4 sample it."""
        rng = check_rng("rng", rng)
        s = check_indices("states", states, self._S, what="state")
        a = check_indices("actions", actions, self._A)
        if a.shape != s.shape:
            raise ValueError("actions must have one entry per state")
        return self._sample_next(s, a, rng)

    @cached_property
    def _row_cumsum(self) -> np.ndarray:
        return np.cumsum(self._T_csr.data)

    def _sample_next(self, s: np.ndarray, a: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        # Inverse transform inside each CSR row: one search of the running sum over all stored
        # entries for every pair (no loop over states, no dense (n, S) block).
        T, cum = self._T_csr, self._row_cumsum
        rows = s * self._A + a
        start, stop = T.indptr[rows], T.indptr[rows + 1]
        base = np.where(start > 0, cum[np.maximum(start - 1, 0)], 0.0)
        target = base + rng.random(rows.shape[0]) * (cum[stop - 1] - base)
        k = np.clip(np.searchsorted(cum, target, side="right"), start, stop - 1)
        return T.indices[k].astype(np.int64)

    def sample_starts(self, m: int, rng: np.random.Generator, b=None) -> np.ndarray:
        """m start states s ~ b, shape (m,). Book: s ~ b, the start of Algorithm 18.4's rollouts."""
        m = check_positive_int("m", m)
        rng = check_rng("rng", rng)
        b = self._initial(b)
        return sample_from_cdf(np.broadcast_to(np.cumsum(b), (m, b.size)), rng)

    def sample_trajectories(self, policy, m: int, d: int, rng: np.random.Generator, b=None,
                            starts=None) -> DiscreteTrajectories:
        """m trajectories of depth d under ``policy``, advanced together as one batch.
        ``policy``: a table (S, A), a time-indexed table (>= d, S, A), or ``act(states, rng) ->
        actions`` on integer state arrays. Starts: ``starts`` (m,) if given, else s ~ b.
        Book: the rollouts (simulate) of Algorithm 18.4, on a discrete problem."""
        m, d = check_positive_int("m", m), check_positive_int("d", d)
        rng = check_rng("rng", rng)
        if starts is None:
            s = self.sample_starts(m, rng, b)
        else:
            s = check_indices("starts", starts, self._S, what="state")
            if s.shape[0] != m:
                raise ValueError(f"starts must hold m = {m} states, got {s.shape[0]}")
        table = None if callable(policy) else self._policy(policy, "policy")
        if table is not None:
            if table.ndim == 3 and table.shape[0] < d:
                raise ValueError(f"policy must hold at least d = {d} time steps")
            cdf = np.cumsum(table, axis=-1)
        states, actions = np.empty((m, d + 1), dtype=np.int64), np.empty((m, d), dtype=np.int64)
        states[:, 0] = s
        for t in range(d):
            if table is None:
                a = check_indices("policy(states, rng)", policy(s, rng), self._A)
                if a.shape != s.shape:
                    raise ValueError("policy(states, rng) must return one action per state")
            else:
                a = sample_from_cdf((cdf[t] if table.ndim == 3 else cdf)[s], rng)
            actions[:, t] = a
            s = states[:, t + 1] = self._sample_next(s, a, rng)
        return DiscreteTrajectories(states, actions, self.R[states[:, :-1], actions])


@dataclass(frozen=True)
class DynamicProgrammingRL:
    """The RL step for a linear reward R_phi(s, a) = phi . beta(s, a), solved exactly.
    ``RL(phi, policy, theta)`` returns the new policy table: greedy optimal (``soft=False``;
    Algorithm 18.5) or soft-optimal (``soft=True``; Algorithm 18.6), stationary (S, A), or
    time-indexed (H, S, A) with ``horizon=H``. ``policy`` and ``theta`` complete the book's
    ``optimize(RL, π, θ)`` interface (a policy-gradient method would need them).
    Book: the ``RL`` argument of Algorithms 18.5 and 18.6 (their ``copyto!(RL.ϕ, ϕ)`` becomes
    passing phi); the book leaves the method open."""

    problem: DiscreteMDP  # the dynamics (its own reward is ignored)
    beta: Callable  # feature map beta(states, actions) -> (n, k)
    soft: bool = False  # soft value iteration instead of value iteration
    tol: float = 1e-10  # stopping tolerance of the value iteration
    horizon: int | None = None  # H: a time-indexed (H, S, A) policy (None: stationary)

    def __post_init__(self) -> None:
        if not isinstance(self.problem, DiscreteMDP):
            raise TypeError("problem must be a DiscreteMDP")
        check_callable("beta", self.beta)
        check_positive_float("tol", self.tol)
        if self.horizon is not None:
            check_positive_int("horizon", self.horizon)

    @cached_property
    def features(self) -> np.ndarray:
        """beta tabulated, (S, A, k)."""
        return feature_table(self.beta, self.problem.n_states, self.problem.n_actions)

    def reward(self, phi) -> np.ndarray:
        """R_phi(s, a) = phi . beta(s, a), (S, A).
        Book: R_phi(s, a) = phi . beta(s, a) of Algorithms 18.5 and 18.6."""
        return self.features @ check_array("phi", phi, shape=(self.features.shape[2],))

    def __call__(self, phi, policy=None, theta=None) -> np.ndarray:
        R, H = self.reward(phi), self.horizon
        if self.soft:
            return self.problem.soft_value_iteration(R, horizon=H, tol=self.tol)[2]
        return greedy_policy(self.problem.value_iteration(R, horizon=H, tol=self.tol)[1])


def check_problem_and_start(problem, b) -> np.ndarray | None:
    """The IRL structs' problem (a DiscreteMDP) and start b: None (the problem's own) or a
    checked, read-only copy of a distribution over its states."""
    if not isinstance(problem, DiscreteMDP):
        raise TypeError("problem must be a DiscreteMDP")
    if b is None:
        return None
    b = problem._initial(b).copy()
    b.setflags(write=False)
    return b
