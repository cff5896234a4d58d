"""Generative adversarial imitation learning (Section 18.6), with a real trust region step.

A discriminator C_phi(s, a) gives the probability that a pair came from the LEARNED policy, not
from the expert's data set D. GAIL seeks a saddle point of Eq. 18.19, max_phi min_theta
E_pi_theta[log C_phi(s, a)] + E_D[log(1 - C_phi(s, a))]: gradient ascent on phi alternates with
one trust region step (Algorithm 12.5) on theta for the surrogate reward -log C_phi(s, a)
(Exercise 18.6). No true reward, no expert queries. C_phi sees ``StateActionPairs`` (the book's
C_phi(s, a)) or ``TrajectoryWindows`` (the last L pairs, Exercise 18.7).

Episodes end at the car's goal; with a positive reward such as -log C, ending early forfeits
reward. With ``absorbing=True`` the goal is an absorbing state visited until depth d, in D as in
the rollouts, with an input of its own (Kostrikov et al. 2019, "Discriminator-Actor-Critic").
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from chapter18._validation import (
    check_actions,
    check_array,
    check_callable,
    check_nonnegative_float,
    check_nonnegative_int,
    check_positive_float,
    check_positive_int,
    check_rng,
)
from chapter18.algorithms.trust_region import TrustRegionUpdate, categorical_entropy
from chapter18.data.rollouts import Trajectories, rollout
from chapter18.policies.softmax import SoftmaxPolicy, softmax_unchecked
from chapter18.problems.mountain_car import mountain_car_features
from chapter18.sampling import sample_rows

__all__ = ["Discriminator", "GAIL", "GAILIteration", "StateActionPairs", "TrajectoryWindows",
           "action_switch_rate", "expert_inputs", "mountain_car_pair_features", "surrogate_reward"]


def mountain_car_pair_features(states, actions) -> np.ndarray:
    """psi(s, a) = one-hot(a) outer f(s), (n, 21), f = ``mountain_car_features``: a linear C_phi
    can weigh "a = +1 while v > 0" apart from "a = +1 while v < 0", what tells the expert.
    Book: Section 18.6 leaves the discriminator's inputs open; this is the project's choice."""
    F = mountain_car_features(states)
    a = check_actions("actions", actions, 3, F.shape[0])
    out = np.zeros((F.shape[0], 3, F.shape[1]))
    out[np.arange(F.shape[0]), a] = F
    return out.reshape(F.shape[0], -1)


# ------------------------------------------------------------------------------ discriminator
def _softplus(z: np.ndarray) -> np.ndarray:
    return np.logaddexp(0.0, z)


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return np.exp(-_softplus(-z))


@dataclass(frozen=True)
class Discriminator:
    """C_phi(x) = sigmoid(z_phi(x)), the probability that input x came from the learned policy.
    ``n_hidden = 0``: logistic regression, z = w . x + c, phi = (w, c). ``n_hidden = h > 0``: a
    small network, z = w2 . tanh(W1 x + b1) + c, phi = (W1, b1, w2, c) flattened. log C and
    log(1 - C) are -softplus(-z) and -softplus(z): finite for every finite z, never log 0.
    Book: the discriminator C_phi of Section 18.6 (Eq. 18.19); the architecture is our choice."""

    n_inputs: int  # length of the input vector x
    n_hidden: int = 0  # 0: logistic regression; h > 0: one tanh hidden layer of width h

    def __post_init__(self) -> None:
        check_positive_int("n_inputs", self.n_inputs)
        check_nonnegative_int("n_hidden", self.n_hidden)

    @property
    def n_params(self) -> int:
        q, h = self.n_inputs, self.n_hidden
        return q + 1 if h == 0 else h * q + 2 * h + 1

    def initial_phi(self, rng: np.random.Generator | None = None, scale: float = 0.5) -> np.ndarray:
        """Zeros for the logistic model; small random hidden weights (from ``rng``) for a network;
        output weights 0, so C = 1/2 everywhere. Book: Section 18.6 (silent on where phi starts)."""
        if self.n_hidden == 0:
            return np.zeros(self.n_params)
        if rng is None:
            raise ValueError("rng must be given to initialize a network discriminator")
        rng, scale = check_rng("rng", rng), check_positive_float("scale", scale)
        W1 = rng.normal(0.0, scale / np.sqrt(self.n_inputs), size=(self.n_hidden, self.n_inputs))
        return np.concatenate([W1.ravel(), np.zeros(2 * self.n_hidden + 1)])

    def check_phi(self, phi, name: str = "phi") -> np.ndarray:
        """phi checked to shape (n_params,) and finite. Book: the parameters phi of C_phi."""
        return check_array(name, phi, shape=(self.n_params,))

    def _inputs(self, X, name: str = "X", nonempty: bool = False) -> np.ndarray:
        X = check_array(name, X, ndim=2, nonempty=nonempty)
        if X.shape[1] != self.n_inputs:
            raise ValueError(f"{name} must have shape (n, {self.n_inputs}), got {X.shape}")
        return X

    def _checked(self, phi, Xp, Xe):
        phi = self.check_phi(phi)
        return phi, self._inputs(Xp, "X_policy", True), self._inputs(Xe, "X_expert", True)

    def _unpack(self, phi: np.ndarray):
        q, h = self.n_inputs, self.n_hidden
        return (phi[: h * q].reshape(h, q), phi[h * q : h * q + h],
                phi[h * q + h : h * q + 2 * h], phi[-1])

    def _logits(self, phi: np.ndarray, X: np.ndarray) -> np.ndarray:
        if self.n_hidden == 0:
            return X @ phi[:-1] + phi[-1]
        W1, b1, w2, c = self._unpack(phi)
        return np.tanh(X @ W1.T + b1) @ w2 + c

    def logits(self, phi, X) -> np.ndarray:
        """z_phi(x) for each row of X (n, n_inputs), shape (n,). Book: C_phi before its sigmoid."""
        return self._logits(self.check_phi(phi), self._inputs(X))

    def probability(self, phi, X) -> np.ndarray:
        """C_phi(x) = P(from the learned policy | x), (n,). Book: C_phi(s, a) of Section 18.6."""
        return _sigmoid(self.logits(phi, X))

    def log_probabilities(self, phi, X) -> tuple[np.ndarray, np.ndarray]:
        """(log C_phi(x), log(1 - C_phi(x))), each (n,), finite. Book: the logs of Eq. 18.19."""
        z = self.logits(phi, X)
        return -_softplus(-z), -_softplus(z)

    def _vjp(self, phi: np.ndarray, X: np.ndarray, w: np.ndarray) -> np.ndarray:
        """sum_i w_i * d z_phi(x_i) / d phi (back-propagation), shape (n_params,)."""
        if self.n_hidden == 0:
            return np.concatenate([w @ X, [w.sum()]])
        W1, b1, w2, _ = self._unpack(phi)
        H = np.tanh(X @ W1.T + b1)  # (n, h)
        dpre = (w[:, None] * w2[None, :]) * (1.0 - H * H)  # d/d(pre-activation), (n, h)
        return np.concatenate([(dpre.T @ X).ravel(), dpre.sum(axis=0), w @ H, [w.sum()]])

    def objective(self, phi, X_policy, X_expert) -> float:
        """Mean log C over the policy's inputs + mean log(1 - C) over D's.
        Book: Eq. 18.19 (Section 18.6), with sample means for the two expectations."""
        phi, Xp, Xe = self._checked(phi, X_policy, X_expert)
        zp, ze = self._logits(phi, Xp), self._logits(phi, Xe)
        return float(-_softplus(-zp).mean() - _softplus(ze).mean())

    def gradient(self, phi, X_policy, X_expert) -> np.ndarray:
        """The gradient of ``objective`` in phi, (n_params,). Book: the ascent of Eq. 18.19."""
        return self._gradient(*self._checked(phi, X_policy, X_expert))

    def _gradient(self, phi, Xp, Xe) -> np.ndarray:  # dlog C/dz = 1 - C, dlog(1 - C)/dz = -C
        wp = _sigmoid(-self._logits(phi, Xp)) / Xp.shape[0]
        we = -_sigmoid(self._logits(phi, Xe)) / Xe.shape[0]
        return self._vjp(phi, Xp, wp) + self._vjp(phi, Xe, we)

    def accuracy(self, phi, X_policy, X_expert) -> float:
        """The mean of P(C > 1/2 | policy input) and P(C < 1/2 | expert input), C = 1/2 counting
        half: 1 separates perfectly, 1/2 is chance. Book: Section 18.6 (how well C_phi tells)."""
        phi, Xp, Xe = self._checked(phi, X_policy, X_expert)
        zp, ze = self._logits(phi, Xp), self._logits(phi, Xe)
        right_p = (zp > 0).mean() + 0.5 * (zp == 0).mean()
        right_e = (ze < 0).mean() + 0.5 * (ze == 0).mean()
        return float(0.5 * (right_p + right_e))

    def train(self, phi, X_policy, X_expert, alpha: float, k_max: int) -> np.ndarray:
        """phi after k_max steps phi <- phi + alpha * gradient. Book: Section 18.6's ascent."""
        phi, Xp, Xe = self._checked(phi, X_policy, X_expert)
        alpha, k_max = check_positive_float("alpha", alpha), check_nonnegative_int("k_max", k_max)
        phi = phi.copy()
        for _ in range(k_max):
            phi = phi + alpha * self._gradient(phi, Xp, Xe)
        return phi


def surrogate_reward(discriminator: Discriminator, phi, X) -> np.ndarray:
    """R~_phi(x) = -log C_phi(x) = softplus(-z_phi(x)) >= 0, (n,), finite: large where C_phi
    takes x for the expert's, near 0 where it is sure x is the policy's.
    Book: Exercise 18.6's surrogate reward."""
    if not isinstance(discriminator, Discriminator):
        raise TypeError("discriminator must be a Discriminator")
    return _softplus(-discriminator.logits(phi, X))


# ------------------------------------------------------------------------ discriminator inputs
@dataclass(frozen=True)
class StateActionPairs:
    """The discriminator sees one pair at a time: x_t = [psi(s_t, a_t), absorbing_t].
    Book: the C_phi(s, a) of Section 18.6."""

    psi: Callable = mountain_car_pair_features  # psi(states, actions) -> (n, n_features)
    n_features: int = 21  # columns of psi
    absorbing: bool = True  # count post-goal steps as visits of an absorbing state

    def __post_init__(self) -> None:
        check_callable("psi", self.psi)
        check_positive_int("n_features", self.n_features)

    n_inputs = property(lambda self: self.n_features + (1 if self.absorbing else 0))

    def __call__(self, trajectories: Trajectories, n_actions: int = 3):
        """psi of every step, (m, d, n_inputs), and which steps count, (m, d): active steps get
        psi(s, a); with ``absorbing``, steps after the goal get 1 in the absorbing column (only)
        and count."""
        if not isinstance(trajectories, Trajectories):
            raise TypeError("trajectories must be Trajectories (e.g. from chapter18.rollout)")
        S, A, act = trajectories.states, trajectories.actions, trajectories.active
        if A.size == 0 or (act.any() and (A[act].min() < 0 or A[act].max() >= n_actions)):
            raise ValueError("trajectories must hold at least one step, with actions in "
                             f"0..{n_actions - 1} where active")
        q, (m, d) = self.n_features, A.shape
        X = np.zeros((m, d, self.n_inputs))
        if act.any():
            P = np.asarray(self.psi(S[:, :-1][act], A[act]), dtype=float)
            if P.shape != (int(act.sum()), q) or not np.all(np.isfinite(P)):
                raise ValueError("psi(states, actions) must return finite features of shape "
                                 f"({int(act.sum())}, {q}), got {P.shape}")
            X[act, :q] = P
        if not self.absorbing:
            return X, act.copy()
        X[~act, q] = 1.0
        return X, np.ones((m, d), dtype=bool)

    def pair_inputs(self, states, actions) -> np.ndarray:
        """x = [psi(s, a), 0] for any pairs (not at the goal), (n, n_inputs), to map C_phi.
        Book: the pairs (s, a) that C_phi(s, a) scores (Section 18.6)."""
        states = check_array("states", states, ndim=2)
        P = np.asarray(self.psi(states, actions), dtype=float)
        if P.shape != (states.shape[0], self.n_features):
            raise ValueError(f"psi(states, actions) must return shape ({len(states)}, "
                             f"{self.n_features}), got {P.shape}")
        return np.column_stack([P, np.zeros(len(P))]) if self.absorbing else P

    def absorbing_input(self) -> np.ndarray:
        """The input of a step spent at the absorbing goal, (1, n_inputs).
        Book: Section 18.6 (the absorbing goal is this project's, after Kostrikov et al.)."""
        if not self.absorbing:
            raise ValueError("absorbing_input needs inputs with absorbing=True")
        x = np.zeros((1, self.n_inputs))
        x[0, -1] = 1.0
        return x


@dataclass(frozen=True)
class TrajectoryWindows:
    """The discriminator sees the last L pairs, x_t = [x_(t-L+1), ..., x_t] (pair inputs; the
    first pair repeats before the start), so every step has a window and its own reward.
    Book: Exercise 18.7 (windows stand in for whole trajectories and a recurrent network)."""

    length: int = 4  # number of consecutive pairs L in a window
    psi: Callable = mountain_car_pair_features  # psi(states, actions) -> (n, n_features)
    n_features: int = 21  # columns of psi
    absorbing: bool = True  # count post-goal steps as visits of an absorbing state

    def __post_init__(self) -> None:
        check_positive_int("length", self.length)
        _ = self.pairs  # built now: a bad psi or n_features fails at construction

    @cached_property
    def pairs(self) -> StateActionPairs:
        """The pair inputs that a window strings together."""
        return StateActionPairs(self.psi, self.n_features, self.absorbing)

    n_inputs = property(lambda self: self.length * self.pairs.n_inputs)

    def __call__(self, trajectories: Trajectories, n_actions: int = 3):
        """Inputs of every step, (m, d, n_inputs), and which steps count, (m, d)."""
        X, valid = self.pairs(trajectories, n_actions)
        t = np.arange(X.shape[1])
        lags = [np.maximum(t - (self.length - 1 - j), 0) for j in range(self.length)]
        return np.concatenate([X[:, idx] for idx in lags], axis=2), valid


_INPUTS = (StateActionPairs, TrajectoryWindows)


def expert_inputs(inputs, D, n_actions: int = 3, d: int | None = None) -> np.ndarray:
    """The discriminator inputs of the expert's data set D (Trajectories), (n, n_inputs); with
    ``d`` and an absorbing goal, D must have the rollouts' depth d (both count d steps).
    Book: the samples (s, a) ~ D of Eq. 18.19."""
    if not isinstance(inputs, _INPUTS):
        raise TypeError("inputs must be StateActionPairs or TrajectoryWindows")
    if not isinstance(D, Trajectories):
        raise TypeError("D must be the expert's Trajectories (chapter18.rollout): GAIL needs "
                        "whole trajectories to know where the goal (absorbing state) begins")
    if d is not None and inputs.absorbing and D.d != d:
        raise ValueError(f"D must hold expert trajectories of depth d = {d} (the rollouts'), got "
                         f"{D.d}: with an absorbing goal both must count the same steps")
    try:
        X, valid = inputs(D, n_actions)
    except ValueError as exc:
        raise ValueError(f"D: {exc}") from None
    if not valid.any():
        raise ValueError("D must hold at least one expert step")
    return X[valid]


def action_switch_rate(trajectories: Trajectories) -> float:
    """Action changes from one step to the next per 100 steps taken: a smoothness no single pair
    shows, the kind a discriminator over windows can see. Book: Exercise 18.7 (our measure)."""
    if not isinstance(trajectories, Trajectories):
        raise TypeError("trajectories must be Trajectories")
    a, act = trajectories.actions, trajectories.active
    both = act[:, 1:] & act[:, :-1]
    n = int(both.sum())
    return 0.0 if n == 0 else float(100.0 * ((a[:, 1:] != a[:, :-1]) & both).sum() / n)


# ------------------------------------------------------------------------------------- GAIL
@dataclass(frozen=True, eq=False)
class GAILIteration:
    """Iteration k of GAIL: what it sampled, the parameters it produced, how the game stands. The
    properties measure the samples with the problem's own goal and reward, which GAIL never uses.
    Book: Section 18.6 (the book records none)."""

    k: int  # iteration, 1..k_max
    theta_before: np.ndarray = field(repr=False)  # the policy parameters that drew the samples
    theta: np.ndarray = field(repr=False)  # policy parameters after the trust region step
    phi: np.ndarray = field(repr=False)  # discriminator parameters after the ascent on Eq. 18.19
    samples: Trajectories = field(repr=False)  # the m rollouts of pi_theta_before
    accuracy: float  # the discriminator's balanced accuracy after its update
    objective: float  # Eq. 18.19 after that update
    surrogate_return: float  # mean return of -log C over the samples
    kl: float  # of the trust region step
    improvement: float  # of its surrogate
    accepted: bool  # whether the line search accepted a step
    entropy: float  # mean entropy of pi_theta_before at the visited states

    success_rate = property(lambda self: self.samples.success_rate)
    steps = property(lambda self: float(self.samples.steps.mean()))
    true_return = property(lambda self: float(self.samples.returns.mean()))
    switch_rate = property(lambda self: action_switch_rate(self.samples))


def _linear_baseline(returns: np.ndarray, features: np.ndarray, ridge: float = 1e-6):
    """Least-squares fit of the returns-to-go on the baseline features (a state value estimate)."""
    A = features.T @ features + ridge * np.eye(features.shape[1])
    return features @ np.linalg.solve(A, features.T @ returns)


@dataclass(frozen=True)
class GAIL:
    """Generative adversarial imitation learning: imitate D through a discriminator C_phi.
    Each iteration: m rollouts of depth d under pi_theta; k_phi ascent steps (size alpha) on
    Eq. 18.19 for phi; one trust region step on theta for the surrogate reward -log C_phi.
    Book: Section 18.6 (Eq. 18.19, Figure 18.3); the book gives no algorithm. Choices: the order
    of the two steps, the absorbing goal (module docstring), the advantage (``advantages``), and
    the entropy term (lam > 0), taken over pi_theta at the visited states as in Ho and Ermon's
    paper: the policy's own entropy keeps it stochastic (footnote 13 prints it over D)."""

    problem: object  # problem (state_dim, n_actions, step/transition, is_terminal, reward)
    b: object  # initial state distribution b(rng, m) -> states, or an array of m start states
    d: int  # depth of each rollout
    m: int  # number of rollouts per iteration
    policy: object  # parameterized policy pi_theta (probabilities, grad_log_pi)
    inputs: object = field(default_factory=StateActionPairs)  # what C_phi sees (pairs or windows)
    discriminator: Discriminator | None = None  # C_phi; default logistic over the inputs
    trust_region: TrustRegionUpdate = field(  # the policy step
        default_factory=lambda: TrustRegionUpdate(epsilon=0.02))
    alpha: float = 1.0  # discriminator step size
    k_phi: int = 10  # discriminator gradient steps per iteration
    k_max: int = 30  # number of iterations
    gamma: float = 1.0  # discount of the surrogate reward (the mountain car's own is 1)
    lam: float = 0.0  # entropy weight lambda (footnote 13); 0 turns it off
    noisy: bool = True  # sample the stochastic transition (as DAgger and SMILe do)

    def __post_init__(self) -> None:
        needs = ("state_dim", "n_actions", "is_terminal", "reward", "step")
        if not all(hasattr(self.problem, f) for f in needs):
            raise TypeError("problem must have state_dim, n_actions, is_terminal, reward and step "
                            "(like MountainCar)")
        if not (callable(self.b) or isinstance(self.b, np.ndarray)):
            raise TypeError("b must be a callable b(rng, m) -> states or an array of start states")
        check_positive_int("d", self.d)
        check_positive_int("m", self.m)
        methods = (getattr(self.policy, f, None) for f in ("probabilities", "grad_log_pi"))
        if not all(callable(f) for f in methods):
            raise TypeError("policy must have callable probabilities(theta, states) and "
                            "grad_log_pi(theta, a, s)")
        if not isinstance(self.inputs, _INPUTS):
            raise TypeError("inputs must be StateActionPairs or TrajectoryWindows")
        if self.discriminator is None:
            object.__setattr__(self, "discriminator", Discriminator(self.inputs.n_inputs))
        if not isinstance(self.discriminator, Discriminator):
            raise TypeError("discriminator must be a Discriminator")
        if self.discriminator.n_inputs != self.inputs.n_inputs:
            raise ValueError(f"discriminator.n_inputs must equal inputs.n_inputs = "
                             f"{self.inputs.n_inputs}")
        if not isinstance(self.trust_region, TrustRegionUpdate):
            raise TypeError("trust_region must be a TrustRegionUpdate")
        check_positive_float("alpha", self.alpha)
        check_nonnegative_int("k_phi", self.k_phi)
        check_positive_int("k_max", self.k_max)
        if not 0.0 < check_positive_float("gamma", self.gamma) <= 1.0:
            raise ValueError(f"gamma must lie in (0, 1], got {self.gamma!r}")
        check_nonnegative_float("lam", self.lam)

    # ----------------------------------------------------------------------------- pieces
    def act(self, theta) -> Callable[[np.ndarray, np.random.Generator], np.ndarray]:
        """pi_theta as an ``act(states, rng)`` callable for ``rollout``. Book: Section 18.6."""
        theta, policy = np.array(theta, dtype=float), self.policy
        if isinstance(policy, SoftmaxPolicy):  # checked once here, not at every step
            theta = policy.check_theta(theta).copy()
            return lambda s, rng: sample_rows(softmax_unchecked(policy.features(s) @ theta.T), rng)
        return lambda s, rng: sample_rows(np.asarray(policy.probabilities(theta, s)), rng)

    def simulate(self, theta, rng: np.random.Generator) -> Trajectories:
        """m rollouts of depth d under pi_theta (one iteration's samples). Book: Section 18.6."""
        return rollout(self.problem, self.act(theta), self.b, self.m, self.d, rng, noisy=self.noisy)

    def advantages(self, trajectories: Trajectories, rewards) -> np.ndarray:
        """Standardized advantages at the active steps, in ``visited_states()`` order, (n): the
        reward-to-go G_t = sum_k gamma^(k-t) r_k (absorbing steps included) minus a least-squares
        fit of G_t on [f(s_t), t/d, (t/d)^2, 1].
        Book: Algorithm 12.5's reward-to-go, minus a baseline."""
        if not isinstance(trajectories, Trajectories):
            raise TypeError("trajectories must be Trajectories (e.g. from GAIL.simulate)")
        act = trajectories.active
        m, d = act.shape
        rewards = check_array("rewards", rewards, shape=(m, d))
        G = np.zeros((m, d + 1))
        for t in range(d - 1, -1, -1):  # a loop over time steps, vectorized over rollouts
            G[:, t] = rewards[:, t] + self.gamma * G[:, t + 1]
        states = trajectories.visited_states()
        times = np.broadcast_to(np.arange(d) / d, (m, d))[act]
        f = self.policy.feature_matrix(states) if hasattr(self.policy, "feature_matrix") else states
        g = G[:, :d][act]
        adv = g - _linear_baseline(g, np.column_stack([f, times, times**2, np.ones_like(times)]))
        std = adv.std()
        return (adv - adv.mean()) / (std if std > 1e-12 else 1.0)

    # ---------------------------------------------------------------------- the algorithm
    def iterates(self, D, theta, phi=None, rng=None) -> Iterator[GAILIteration]:
        """One record per iteration; D (the expert's ``Trajectories``, converted once), theta and
        phi (default ``discriminator.initial_phi(rng)``) are left unchanged; rng: a seed or a
        Generator. Book: Section 18.6, Eq. 18.19: ascend in phi, then a trust region step in theta.
        """
        rng = check_rng("rng", rng)
        theta = check_array("theta", theta, nonempty=True).copy()
        if hasattr(self.policy, "check_theta"):
            theta = self.policy.check_theta(theta).copy()
        C, n_actions = self.discriminator, self.problem.n_actions
        phi = C.initial_phi(rng) if phi is None else C.check_phi(phi).copy()
        X_expert = expert_inputs(self.inputs, D, n_actions, self.d)  # (s, a) ~ D
        for k in range(1, self.k_max + 1):
            tau = self.simulate(theta, rng)  # m rollouts of pi_theta
            X, counts = self.inputs(tau, n_actions)
            X_policy = X[counts]  # (s, a) ~ pi_theta
            phi = C.train(phi, X_policy, X_expert, self.alpha, self.k_phi)  # ascent on Eq. 18.19
            r = np.zeros(counts.shape)
            r[counts] = surrogate_reward(C, phi, X_policy)  # R~(s, a) = -log C_phi(s, a)
            s, a = tau.visited_states(), tau.taken_actions()
            A = self.advantages(tau, r)  # reward-to-go minus a baseline
            step = self.trust_region.update(self.policy, theta, s, a, A, self.lam)  # TRPO on theta
            H = float(categorical_entropy(self.policy.probabilities(theta, s)).mean())
            yield GAILIteration(k, theta, step.theta, phi, tau, C.accuracy(phi, X_policy, X_expert),
                                C.objective(phi, X_policy, X_expert), float(r.sum(axis=1).mean()),
                                step.kl, step.improvement, step.accepted, H)
            theta = step.theta

    def optimize(self, D, theta, phi=None, rng=None) -> np.ndarray:
        """The policy parameters theta after k_max iterations (the imitating policy is GAIL's
        product; the discriminator's phi of every iteration is in ``iterates``' records).
        Book: Section 18.6 (the theta of Eq. 18.19's saddle point)."""
        for it in self.iterates(D, theta, phi, rng):  # noqa: B007 (the last record is returned)
            pass
        return it.theta
