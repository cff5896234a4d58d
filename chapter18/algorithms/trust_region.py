"""Trust region policy optimization (Section 12.4 of the book), general over a discrete policy.

One update on samples (s_i, a_i) from pi_theta with advantages A_i: the gradient g of the
surrogate L(theta') = mean_i [pi_theta'(a_i | s_i) / pi_theta(a_i | s_i)] A_i (+ lam * mean
entropy); the natural direction x = F^-1 g by conjugate gradient on Fisher-vector products, F the
expected Fisher mean_s sum_a pi(a | s) g_sa g_sa' (the mean KL's Hessian at theta); the full step
sqrt(2 epsilon / g.x) x, where the KL's quadratic model equals epsilon; then a backtracking line
search accepting the first step with exact mean KL <= epsilon and a better surrogate (else theta
stays). The policy needs ``probabilities(theta, states) -> (n, A)`` and
``grad_log_pi(theta, actions, states) -> (n, *theta.shape)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from chapter18._validation import (
    check_array,
    check_in_open_interval,
    check_nonnegative_float,
    check_positive_float,
    check_positive_int,
)
from chapter18.policies.softmax import SoftmaxPolicy, log_softmax_unchecked, softmax_unchecked

__all__ = ["TrustRegionStep", "TrustRegionUpdate", "categorical_entropy", "categorical_kl",
           "conjugate_gradient"]

_TINY = 1e-300  # floor for probabilities before a log: log never returns -inf


def categorical_kl(p, q) -> np.ndarray:
    """Row-wise KL(p || q) of two (n, A) probability tables, (n,); 0 log 0 = 0, q >= 1e-300.
    Book: the KL divergence of Algorithm 12.5's constraint (Section 12.4), for discrete actions."""
    p, q = check_array("p", p, ndim=2), check_array("q", q, ndim=2)
    if p.shape != q.shape:
        raise ValueError(f"p and q must have the same shape, got {p.shape} and {q.shape}")
    logp, logq = np.log(np.maximum(p, _TINY)), np.log(np.maximum(q, _TINY))
    return np.where(p > 0, p * (logp - logq), 0.0).sum(axis=1)


def _entropy(p: np.ndarray) -> np.ndarray:
    return -np.where(p > 0, p * np.log(np.maximum(p, _TINY)), 0.0).sum(axis=1)


def categorical_entropy(p) -> np.ndarray:
    """Row-wise entropy -sum_a p_a log p_a of an (n, A) probability table, (n,).
    Book: the entropy of pi_theta(. | s) per state (footnote 13's term takes it over pi_theta)."""
    return _entropy(check_array("p", p, ndim=2))


def conjugate_gradient(Av: Callable[[np.ndarray], np.ndarray], b, k_max: int = 10,
                       tol: float = 1e-10) -> np.ndarray:
    """Solve A x = b approximately for a symmetric positive (semi)definite A known only by A v,
    from x = 0, for ``k_max`` iterations or until the residual is below ``tol`` times |b|.
    Book: the F^-1 u of Algorithm 12.4, by CG on Fisher-vector products as TRPO's paper."""
    if not callable(Av):
        raise TypeError(f"Av must be callable Av(v) -> A v, got {type(Av).__name__}")
    b, k_max = check_array("b", b, ndim=1, nonempty=True), check_positive_int("k_max", k_max)
    tol = check_nonnegative_float("tol", tol)
    x, r = np.zeros_like(b), b.copy()
    p, rr = r.copy(), float(r @ r)
    stop = (tol * np.sqrt(float(b @ b))) ** 2
    for _ in range(k_max):
        if rr <= stop:
            break
        Ap = np.asarray(Av(p), dtype=float)
        if Ap.shape != b.shape:
            raise ValueError(f"Av must return a vector of shape {b.shape}, got {Ap.shape}")
        pAp = float(p @ Ap)
        if not pAp > 0:  # direction of zero curvature: nothing more to gain
            break
        step = rr / pAp
        x, r = x + step * p, r - step * Ap
        rr_new = float(r @ r)
        p, rr = r + (rr_new / rr) * p, rr_new
    return x


@dataclass(frozen=True)
class TrustRegionStep:
    """What one trust region update did (theta unchanged and step_fraction 0 if nothing passed).
    Book: the result of Algorithm 12.5's ``update`` (the book returns theta alone)."""

    theta: np.ndarray  # the new parameters
    accepted: bool  # whether a step passed the line search
    step_fraction: float  # alpha^j of the accepted step
    kl: float  # mean KL(pi_old || pi_new) at the samples
    surrogate_before: float  # L at the old theta
    surrogate_after: float  # L at the new theta
    gradient: np.ndarray  # g, flattened
    natural_gradient: np.ndarray  # x = F^-1 g, flattened
    backtracks: int  # how many times the step was shrunk

    improvement = property(lambda self: self.surrogate_after - self.surrogate_before,
                           doc="L(theta_new) - L(theta_old): > 0 when a step was accepted, else 0.")


class _Batch:
    """pi_theta, the scores g_sa = grad log pi(a | s) of every action (n, A, p) and log pi of the
    taken actions at the old theta, computed once. For a ``SoftmaxPolicy`` f(s) is computed once
    and reused by every line search candidate (the policy's own arithmetic: the same numbers)."""

    def __init__(self, policy, theta: np.ndarray, states: np.ndarray, actions: np.ndarray):
        self.policy, self.theta, self.states, self.actions = policy, theta, states, actions
        self.F, n = None, states.shape[0]
        if isinstance(policy, SoftmaxPolicy):
            self.F = policy.feature_matrix(states)
            P = softmax_unchecked(self.F @ policy.check_theta(theta).T)
        else:
            P = np.asarray(policy.probabilities(theta, states), dtype=float)
        if P.ndim != 2 or P.shape[0] != n:
            raise ValueError("policy.probabilities(theta, states) must return shape "
                             f"({n}, n_actions), got {P.shape}")
        self.P, (self.n, self.A) = P, P.shape
        if actions.max() >= self.A:
            raise ValueError(f"actions must be indices below {self.A} (the policy's actions)")
        if self.F is not None:  # g_ab = (1[a = b] - pi(b | s)) f(s), SoftmaxPolicy.grad_log_pi
            G = (np.eye(self.A)[None, :, :, None] - P[:, None, :, None]) * self.F[:, None, None, :]
            G = G.reshape(n, self.A, -1)
        else:
            G = np.empty((n, self.A, theta.size))
            for a in range(self.A):  # a loop over the few actions, each vectorized over states
                g = np.asarray(policy.grad_log_pi(theta, np.full(n, a), states), dtype=float)
                if g.shape != (n, *theta.shape):
                    raise ValueError("policy.grad_log_pi must return shape "
                                     f"{(n, *theta.shape)}, got {g.shape}")
                G[:, a] = g.reshape(n, -1)
        self.G, self.G2, self.P2 = G, G.reshape(n * self.A, theta.size), P.reshape(-1)
        self.logp_taken = np.log(np.maximum(P[np.arange(n), actions], _TINY))

    def log_probabilities(self, theta: np.ndarray) -> np.ndarray:
        if self.F is not None:
            return log_softmax_unchecked(self.F @ theta.T)
        if callable(getattr(self.policy, "log_probabilities", None)):
            return np.asarray(self.policy.log_probabilities(theta, self.states), dtype=float)
        P = np.asarray(self.policy.probabilities(theta, self.states), dtype=float)
        return np.log(np.maximum(P, _TINY))

    def surrogate(self, theta: np.ndarray, adv: np.ndarray, lam: float) -> tuple[float, np.ndarray]:
        logp = self.log_probabilities(theta)
        ratio = np.exp(logp[np.arange(self.n), self.actions] - self.logp_taken)
        P = np.exp(logp)
        bonus = lam * float(_entropy(P).mean()) if lam > 0 else 0.0
        return float(np.mean(ratio * adv)) + bonus, P

    def gradient(self, adv: np.ndarray, lam: float) -> np.ndarray:
        # d/dtheta' of ratio * A at theta' = theta is A * grad log pi(a | s).
        g = np.einsum("n,np->p", adv, self.G[np.arange(self.n), self.actions]) / self.n
        if lam > 0:  # grad H(s) = -sum_a pi_a log(pi_a) g_sa (since sum_a pi_a g_sa = 0)
            w = -self.P * np.log(np.maximum(self.P, _TINY))
            g = g + lam * np.einsum("na,nap->p", w, self.G) / self.n
        return g

    def fisher_vector_product(self, v: np.ndarray) -> np.ndarray:
        """F v with F = mean_s sum_a pi(a | s) g_sa g_sa' (never formed)."""
        return ((self.P2 * (self.G2 @ v)) @ self.G2) / self.n


@dataclass(frozen=True)
class TrustRegionUpdate:
    """One trust region policy optimization step on a batch of samples from pi_theta.
    ``update(policy, theta, states, actions, advantages)`` maximizes the importance-sampled
    surrogate mean_i [pi_theta'(a_i | s_i) / pi_theta(a_i | s_i)] A_i (+ lam * mean entropy)
    subject to mean_s KL(pi_theta(. | s) || pi_theta'(. | s)) <= epsilon.
    Book: Algorithm 12.5 (Section 12.4). Departures: samples and advantages come in as arrays
    (the caller rolls out, so the same step serves any reward); the natural direction is found by
    conjugate gradient on Fisher-vector products of the expected Fisher (TRPO's paper) instead
    of an explicit F; the line search stops after ``k_max`` shrinks and then keeps theta (the
    book's loop has no cap); the KL is the plain mean over the samples (the book discounts it)."""

    epsilon: float = 0.01  # divergence bound
    alpha: float = 0.5  # line search reduction factor (e.g., 0.5)
    k_max: int = 10  # maximum number of line search shrinks
    cg_iterations: int = 10  # conjugate gradient iterations for F^-1 g
    damping: float = 1e-4  # F + damping * I: keeps the solve well posed where F is singular

    def __post_init__(self) -> None:
        check_positive_float("epsilon", self.epsilon)
        check_in_open_interval("alpha", self.alpha, 0.0, 1.0)
        check_positive_int("k_max", self.k_max)
        check_positive_int("cg_iterations", self.cg_iterations)
        check_nonnegative_float("damping", self.damping)

    @staticmethod
    def _batch(policy, theta, states, actions, advantages, lam):
        if not all(callable(getattr(policy, f, None)) for f in ("probabilities", "grad_log_pi")):
            raise TypeError("policy must have callable probabilities(theta, states) and "
                            "grad_log_pi(theta, a, s)")
        theta = check_array("theta", theta, nonempty=True)
        states = check_array("states", states, nonempty=True)
        if states.ndim != 2:
            raise ValueError(f"states must have shape (n, state_dim), got shape {states.shape}")
        n, a = states.shape[0], np.asarray(actions)
        if a.ndim != 1 or a.shape[0] != n or not np.issubdtype(a.dtype, np.integer) or a.min() < 0:
            raise ValueError(f"actions must be non-negative integer action indices of shape "
                             f"({n},), got {a.dtype} array of shape {a.shape}")
        adv = check_array("advantages", advantages)
        if adv.shape != (n,):
            raise ValueError(f"advantages must have shape ({n},) (one per sample), got "
                             f"{adv.shape}")
        lam = check_nonnegative_float("lam", lam)
        return _Batch(policy, theta, states, a.astype(np.int64)), adv, lam

    def natural_gradient(self, policy, theta, states, actions, advantages, lam: float = 0.0):
        """(g, x): the surrogate's gradient at theta and x = (F + damping I)^-1 g by CG, flattened.
        Book: the natural gradient of Algorithm 12.4 (Section 12.3), as Algorithm 12.5 uses it."""
        batch, adv, lam = self._batch(policy, theta, states, actions, advantages, lam)
        g = batch.gradient(adv, lam)
        return g, self._solve(batch, g)

    def _solve(self, batch: _Batch, g: np.ndarray) -> np.ndarray:
        return conjugate_gradient(lambda v: batch.fisher_vector_product(v) + self.damping * v,
                                  g, self.cg_iterations)

    def fisher_matrix(self, policy, theta, states) -> np.ndarray:
        """The explicit expected Fisher matrix F at theta over ``states``, (p, p) (for checks).
        Book: the Fisher information matrix of Section 12.3, expected over the policy's actions."""
        states = check_array("states", states, ndim=2, nonempty=True)
        n = len(states)
        a = np.zeros(n, dtype=np.int64)
        batch, _, _ = self._batch(policy, theta, states, a, np.zeros(n), 0.0)
        return np.einsum("na,nap,naq->pq", batch.P, batch.G, batch.G) / batch.n

    def update(self, policy, theta, states, actions, advantages,
               lam: float = 0.0) -> TrustRegionStep:
        """One trust region step from theta on the samples; nothing passed in is changed.
        ``states`` (n, state_dim) and ``actions`` (n,) were sampled from pi_theta; ``advantages``
        (n,) scores each sample; ``lam`` >= 0 weighs the mean entropy of pi_theta at the samples.
        Book: Algorithm 12.5 (Section 12.4), ``update(M::TrustRegionUpdate, theta)``."""
        batch, adv, lam = self._batch(policy, theta, states, actions, advantages, lam)
        theta = batch.theta
        g = batch.gradient(adv, lam)  # the surrogate's gradient at theta
        x = self._solve(batch, g)  # the natural direction F^-1 g
        before, _ = batch.surrogate(theta, adv, lam)
        gx = float(g @ x)
        if not (np.isfinite(gx) and gx > 0):  # zero gradient: nothing to improve
            return TrustRegionStep(theta.copy(), False, 0.0, 0.0, before, before, g, x, 0)
        delta = np.sqrt(2.0 * self.epsilon / gx) * x  # the step to the edge of the KL model
        fraction = 1.0
        for j in range(self.k_max + 1):  # backtracking line search
            candidate = theta + (fraction * delta).reshape(theta.shape)
            after, P_new = batch.surrogate(candidate, adv, lam)
            kl = float(categorical_kl(batch.P, P_new).mean())
            if kl <= self.epsilon and after > before:
                return TrustRegionStep(candidate, True, fraction, kl, before, after, g, x, j)
            fraction *= self.alpha
        return TrustRegionStep(theta.copy(), False, 0.0, 0.0, before, before, g, x, self.k_max)
