"""Maximum margin inverse reinforcement learning (Algorithms 18.4 and 18.5; Abbeel and Ng, 2004).

With a reward linear in binary features, R_phi(s, a) = phi . beta(s, a), a policy's expected
return is phi . mu_pi (Eqs. 18.2 to 18.5). Each iteration finds the weights under which the
expert beats every policy found so far by the largest margin t (Eq. 18.6), stops when
t <= epsilon, and otherwise adds the optimal policy for that reward; a mixture of the policies is
then fitted to the expert's mu_E (Eq. 18.7). Both programs are solved with cvxpy's Clarabel
solver (the book uses JuMP with Ipopt); cvxpy is imported on first use.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from chapter18._validation import (
    check_array,
    check_callable,
    check_nonnegative_float,
    check_positive_int,
    check_rng,
)
from chapter18.problems.mdp import (
    DiscreteMDP,
    DiscreteTrajectories,
    check_gamma,
    check_problem_and_start,
    feature_table,
)

__all__ = ["InverseReinforcementLearning", "MarginIterate", "calc_policy_mixture",
           "calc_weighting", "empirical_feature_expectations"]

#: Clarabel's tolerances, tighter than its defaults (1e-8), so that a mixture whose optimum is a
#: single policy comes back as exactly that policy and margins are exact to about 1e-10.
CLARABEL_OPTIONS = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11,
                    "tol_ktratio": 1e-9}


def _check_mus(mu_E, mus) -> tuple[np.ndarray, np.ndarray]:  # mu_E (k,), mus as (n, k)
    mu_E = check_array("mu_E", mu_E, ndim=1, nonempty=True)
    k = mu_E.size
    try:
        M = np.array(mus, dtype=float, ndmin=2)
    except (TypeError, ValueError):
        raise ValueError(f"mus must hold vectors of the length of mu_E (k = {k})") from None
    if M.size == 0:
        raise ValueError("mus must hold at least one feature expectation vector")
    if M.ndim != 2 or M.shape[1] != k:
        raise ValueError(f"mus must hold vectors of the length of mu_E (k = {k}), got {M.shape}")
    if not np.isfinite(M).all():
        raise ValueError("mus must contain only finite numbers (found NaN or inf)")
    return mu_E, M


def _solve(program, what: str) -> None:
    """Clarabel at tight tolerances, its defaults if that is not optimal; an inaccurate optimum
    is accepted (its warning silenced here only), anything else is an error."""
    import cvxpy as cp

    for options in (CLARABEL_OPTIONS, {}):
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", "Solution may be inaccurate", UserWarning)
            program.solve(solver=cp.CLARABEL, **options)
        if program.status == cp.OPTIMAL:
            return
    if program.status != cp.OPTIMAL_INACCURATE:
        raise RuntimeError(f"{what}: Clarabel returned status {program.status!r}")


def calc_weighting(mu_E, mus, nonnegative: bool = True) -> tuple[float, np.ndarray]:
    """The largest margin t and its weights phi (Eq. 18.6), a second-order cone program.
    Maximize t subject to phi . mu_E >= phi . mu_i + t for every row mu_i of ``mus`` and
    ||phi||_2 <= 1; ``nonnegative`` adds the book's code's phi >= 0 (False: the text's Eq. 18.6).
    (0, 0) is always feasible, so t >= 0; when nothing separates mu_E (t = 0 within rounding)
    the answer is (0.0, zeros(k)). The returned t is the margin the returned phi achieves.
    Book: Algorithm 18.5, ``calc_weighting`` (Clarabel instead of Ipopt)."""
    import cvxpy as cp

    mu_E, M = _check_mus(mu_E, mus)
    G = mu_E - M  # row i: mu_E - mu_i
    t, phi = cp.Variable(), cp.Variable(mu_E.size, nonneg=bool(nonnegative))
    program = cp.Problem(cp.Maximize(t), [G @ phi >= t, cp.SOC(cp.Constant(1.0), phi)])
    _solve(program, "calc_weighting")
    if float(t.value) <= 1e-7 * max(1.0, float(np.abs(G).max())):
        return 0.0, np.zeros(mu_E.size)
    phi = np.maximum(phi.value, 0.0) if nonnegative else np.asarray(phi.value, dtype=float)
    phi = phi / max(1.0, np.linalg.norm(phi))  # interior-point rounding can overshoot the ball
    return float(min(t.value, (G @ phi).min())), phi


def calc_policy_mixture(mu_E, mus) -> np.ndarray:
    """Mixture weights lambda minimizing ||mu_E - sum_i lambda_i mu_i||_2 on the simplex (Eq. 18.7).
    The norm itself is minimized (the book squares it: same minimizer), which the cone solver
    gets to about 1e-12 even when the optimum is 0; weights below 1e-9 become 0 and the rest is
    renormalized. Where several mixtures are optimal the solver's is returned.
    Book: Algorithm 18.5, ``calc_policy_mixture`` (Clarabel instead of Ipopt)."""
    import cvxpy as cp

    mu_E, M = _check_mus(mu_E, mus)
    lam = cp.Variable(M.shape[0], nonneg=True)
    program = cp.Problem(cp.Minimize(cp.norm(mu_E - M.T @ lam, 2)), [cp.sum(lam) == 1])
    _solve(program, "calc_policy_mixture")
    w = np.where(lam.value > 1e-9, lam.value, 0.0)
    return w / w.sum()


def empirical_feature_expectations(D, beta: Callable, gamma: float) -> np.ndarray:
    """mu = mean over the trajectories of D of sum_k gamma^(k-1) beta(s_k, a_k), shape (k,).
    Book: Algorithm 18.4's ``feature_expectations`` applied to expert demonstrations (mu_E)."""
    if not isinstance(D, DiscreteTrajectories):
        raise TypeError(f"D must be DiscreteTrajectories, got {type(D).__name__}")
    check_callable("beta", beta)
    s, a = D.pairs()
    F = check_array("beta(states, actions)", beta(s.ravel(), a.ravel()), ndim=2)
    if F.shape[0] != s.size:
        raise ValueError(f"beta(states, actions) must return shape ({s.size}, k), got {F.shape}")
    return check_gamma(gamma) ** np.arange(D.d) @ F.reshape(D.m, D.d, -1).sum(axis=0) / D.m


@dataclass(frozen=True)
class MarginIterate:
    """One iteration of Algorithm 18.5: policy k and the margin Eq. 18.6 finds after adding it.
    ``theta`` and ``mu`` are the k-th policy (the starting one, then the RL step's answers) and
    its feature expectations; ``t`` and ``phi`` solve Eq. 18.6 against policies 1..k. The last
    record of a run has t <= epsilon (the book's stop) unless a cap or a repeat stopped it.
    Book: one pass of the loop of Algorithm 18.5."""

    t: float  # margin
    phi: np.ndarray  # weights of R_phi(s, a) = phi . beta(s, a)
    theta: object  # policy parameters
    mu: np.ndarray  # its feature expectations


@dataclass(frozen=True)
class InverseReinforcementLearning:
    """Maximum margin IRL on a discrete problem: match the expert's feature expectations mu_E.
    ``policy(theta, states, rng) -> actions`` is the parameterized policy (e.g. ``TabularPolicy``),
    ``beta(states, actions) -> (n, k)`` the binary features, ``RL(phi, policy, theta) -> theta``
    the RL step for the reward phi . beta (e.g. ``DynamicProgrammingRL``). Feature expectations
    come from m rollouts of depth d as in the book, or exactly over the same depth by dynamic
    programming (``exact=True``; needs ``policy.table``).
    Book: Algorithms 18.4 and 18.5. Departures: ``k_max`` caps the book's ``while true``; with exact
    feature expectations the loop also stops when RL returns a policy whose mu is already known
    (the book's loop would repeat it forever); ``nonnegative`` keeps the code's phi >= 0 (False:
    the text's Eq. 18.6); RL gets phi as an argument instead of ``copyto!(RL.ϕ, ϕ)``."""

    problem: DiscreteMDP  # problem
    b: np.ndarray | None  # initial state distribution (None: the problem's b)
    d: int  # depth
    m: int  # number of samples
    policy: Callable  # parameterized policy
    beta: Callable  # binary feature mapping
    mu_E: np.ndarray  # expert feature expectations
    RL: Callable  # reinforcement learning method
    epsilon: float  # tolerance
    k_max: int = 50  # cap on the number of iterations (the book has none)
    exact: bool = False  # feature expectations by dynamic programming instead of rollouts
    nonnegative: bool = True  # phi >= 0 as in the book's code

    def __post_init__(self) -> None:
        object.__setattr__(self, "b", check_problem_and_start(self.problem, self.b))
        for name in ("d", "m", "k_max"):
            check_positive_int(name, getattr(self, name))
        for name in ("policy", "beta", "RL"):
            check_callable(name, getattr(self, name))
        check_nonnegative_float("epsilon", self.epsilon)
        mu_E = check_array("mu_E", self.mu_E, ndim=1, nonempty=True).copy()
        F = feature_table(self.beta, self.problem.n_states, self.problem.n_actions)
        if F.shape[2] != mu_E.size:
            raise ValueError(f"mu_E must have one entry per feature of beta ({F.shape[2]}), got "
                             f"{mu_E.size}")
        for value in (mu_E, F):
            value.setflags(write=False)
        object.__setattr__(self, "mu_E", mu_E)
        object.__setattr__(self, "features", F)  # beta tabulated over all (s, a), (S, A, k)
        if self.exact and not callable(getattr(self.policy, "table", None)):
            raise TypeError("exact=True needs a policy with a table(theta) method (TabularPolicy)")

    def feature_expectations(self, theta, rng=None) -> np.ndarray:
        """mu of the policy theta: the mean over m rollouts of depth d of
        sum_k gamma^(k-1) beta(s_k, a_k), or (``exact``) its expectation by the forward recursion.
        Book: Algorithm 18.4, ``feature_expectations`` (the exact variant is this project's)."""
        P = self.problem
        if self.exact:
            return P.feature_expectations(self.policy.table(theta), self.features, self.b, self.d)
        policy = self.policy
        tau = P.sample_trajectories(lambda s, g: policy(theta, s, g), self.m, self.d, rng, self.b)
        s, a = tau.pairs()
        return P.gamma ** np.arange(self.d) @ self.features[s, a].sum(axis=0) / self.m

    def calc_weighting(self, mus) -> tuple[float, np.ndarray]:
        """Eq. 18.6 against this struct's mu_E. Book: Algorithm 18.5, ``calc_weighting``."""
        return calc_weighting(self.mu_E, mus, self.nonnegative)

    def calc_policy_mixture(self, mus) -> np.ndarray:
        """Eq. 18.7 against this struct's mu_E. Book: Algorithm 18.5, ``calc_policy_mixture``."""
        return calc_policy_mixture(self.mu_E, mus)

    def iterates(self, theta, rng=None) -> Iterator[MarginIterate]:
        """Algorithm 18.5's loop from the policy theta, one ``MarginIterate`` per policy found.

        ``rng`` (an int seed or a Generator) is needed unless ``exact``; theta is not modified.
        Book: Algorithm 18.5, ``optimize`` (its loop, rotated to yield after each calc_weighting).
        """
        rng = None if self.exact else check_rng("rng", rng)
        mus = []
        for _ in range(self.k_max):  # while true (capped)
            mu = self.feature_expectations(theta, rng)  # push!(μs, feature_expectations(M, π_θ))
            if self.exact and any(np.allclose(mu, known, rtol=1e-12, atol=1e-12) for known in mus):
                return  # RL returned a known policy: every later iteration would repeat it
            mus.append(mu)
            t, phi = self.calc_weighting(mus)  # t, ϕ = calc_weighting(M, μs)
            yield MarginIterate(t, phi, theta, mu)
            if t <= self.epsilon:  # if t ≤ ϵ break
                return
            theta = self.RL(phi, self.policy, theta)  # copyto!(RL.ϕ, ϕ); θ = optimize(RL, π, θ)

    def optimize(self, theta, rng=None) -> tuple[np.ndarray, list]:
        """The mixture weights lambda (Eq. 18.7) and the policies thetas the loop found.

        Book: Algorithm 18.5, ``optimize`` (returns λ, θs).
        """
        iterates = list(self.iterates(theta, rng))
        lam = self.calc_policy_mixture([it.mu for it in iterates])  # λ = calc_policy_mixture(M, μs)
        return lam, [it.theta for it in iterates]
