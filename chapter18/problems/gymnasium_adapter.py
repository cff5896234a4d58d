"""Gymnasium environments as chapter18 problems, and chapter18 policies as Gymnasium agents.

``GymnasiumProblem("CartPole-v1")`` has the problem interface of ``chapter18.data.rollouts`` on
batches of states (n, state_dim), ``initial_states(rng, m)`` as b, so ``BehavioralCloning``,
``DataSetAggregation`` and ``SMILe`` run on it unchanged.

Batching. A Gymnasium environment steps one state at a time and cannot in general start anywhere,
but DAgger and SMILe step m states at once from wherever the learner drove them. For
``CartPoleEnv`` (CartPole-v0/v1) and ``MountainCarEnv`` (MountainCar-v0), in any configuration,
the adapter holds a numpy copy of the environment's ``step``, operation for operation, constants
read from the environment (the tests compare it step by step with Gymnasium and
``CartPoleVectorEnv``; so does ``check_against_gymnasium``). The state is
``env.unwrapped.state`` in float64, which these environments observe (as float32). Others
(Acrobot, whose observation is not its state, among them) are refused with a message.

Termination and truncation. *terminated* (CartPole: the pole past 12 degrees or the cart off
[-2.4, 2.4]; MountainCar: x >= 0.5 with v >= 0) is ``is_terminal``; a terminal state is absorbing
(``step`` keeps it, ``reward`` gives 0) and the step into it earns Gymnasium's reward, so a
rollout's return is the episode's. *truncated* (the ``TimeLimit``) is the rollout depth d; the
dynamics are deterministic after the reset (``transition`` is ``step``), so a rollout of depth
``max_episode_steps`` with the same start and actions takes the episode's steps;
``Trajectories.reached_goal`` means terminated (for CartPole a failure). Gymnasium is optional
(``pip install 'chapter18[gymnasium]'``).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from chapter18._validation import (
    check_actions,
    check_array,
    check_callable,
    check_positive_int,
    check_rng,
    check_states,
)
from chapter18.sampling import sample_rows

__all__ = [
    "CARTPOLE_EXPERT_GAINS", "CARTPOLE_FEATURE_NAMES", "Episodes", "GymnasiumAgent",
    "GymnasiumProblem", "ModelCheck", "SUPPORTED_ENVIRONMENTS", "cartpole_expert",
    "cartpole_features", "check_against_gymnasium", "gymnasium_episodes",
]

#: Environment ids with a vectorized model (others of the same classes work too).
SUPPORTED_ENVIRONMENTS = ("CartPole-v0", "CartPole-v1", "MountainCar-v0")


def _gymnasium():
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - gymnasium is in the tested stack
        raise ImportError("the adapter needs: pip install 'chapter18[gymnasium]'") from None
    return gymnasium


# ------------------------------------------------------------------------------------- models
# Each model copies one environment's step on arrays (n,), in the same order of floating-point
# operations, so a batch moves exactly as n copies of the environment. ``step_reward``: the reward
# of every step from a non-terminal state, or None where it depends on where the step lands.


@dataclass(frozen=True)
class _CartPoleModel:
    gravity: float
    masspole: float
    total_mass: float
    length: float  # half the pole's length
    polemass_length: float
    force_mag: float
    tau: float
    x_threshold: float
    theta_threshold: float  # theta_threshold_radians
    euler: bool  # kinematics_integrator == "euler" (else semi-implicit Euler)
    sutton_barto_reward: bool

    state_names = ("cart_position", "cart_velocity", "pole_angle", "pole_angular_velocity")
    action_names = ("push left", "push right")
    n_actions, state_dim = 2, 4

    @classmethod
    def from_env(cls, env) -> _CartPoleModel:
        names = list(cls.__dataclass_fields__)[:8] + ["theta_threshold_radians"]
        floats = (float(getattr(env, f)) for f in names)
        sutton = bool(getattr(env, "_sutton_barto_reward", False))
        return cls(*floats, env.kinematics_integrator == "euler", sutton)

    step_reward = property(lambda self: None if self.sutton_barto_reward else 1.0)

    def terminal(self, s):  # |x| > t is x < -t or x > t, exactly
        return (np.abs(s[:, 0]) > self.x_threshold) | (np.abs(s[:, 2]) > self.theta_threshold)

    def next(self, s, a):
        x, x_dot, theta, theta_dot = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
        force = np.array([-self.force_mag, self.force_mag])[a]  # force_mag if a == 1, else minus
        costheta, sintheta = np.cos(theta), np.sin(theta)
        temp = (force + self.polemass_length * np.square(theta_dot) * sintheta) / self.total_mass
        thetaacc = (self.gravity * sintheta - costheta * temp) / (
            self.length * (4.0 / 3.0 - self.masspole * np.square(costheta) / self.total_mass)
        )
        xacc = temp - self.polemass_length * thetaacc * costheta / self.total_mass
        out, tau = np.empty_like(s), self.tau
        if self.euler:  # x + tau * x_dot etc., for the four columns at once (the same numbers)
            out[:, 0], out[:, 1], out[:, 2], out[:, 3] = x_dot, xacc, theta_dot, thetaacc
            out *= tau
            out += s
        else:  # semi-implicit: the new speeds move the positions
            out[:, 1], out[:, 3] = x_dot + tau * xacc, theta_dot + tau * thetaacc
            out[:, 0], out[:, 2] = x + tau * out[:, 1], theta + tau * out[:, 3]
        return out

    def landing_reward(self, s_next):  # sutton_barto_reward: -1 for the step that falls, else 0
        return np.where(self.terminal(s_next), -1.0, 0.0)

    def reset(self, rng, m):
        return rng.uniform(-0.05, 0.05, size=(m, 4))


@dataclass(frozen=True)
class _MountainCarModel:
    min_position: float
    max_position: float
    max_speed: float
    goal_position: float
    goal_velocity: float
    force: float
    gravity: float

    state_names = ("x", "v")
    action_names = ("accelerate left", "coast", "accelerate right")
    n_actions, state_dim = 3, 2
    step_reward = -1.0

    @classmethod
    def from_env(cls, env) -> _MountainCarModel:
        return cls(*(float(getattr(env, f)) for f in cls.__dataclass_fields__))

    def terminal(self, s):
        return (s[:, 0] >= self.goal_position) & (s[:, 1] >= self.goal_velocity)

    def next(self, s, a):
        position, velocity = s[:, 0], s[:, 1]
        velocity = velocity + ((a - 1) * self.force + np.cos(3 * position) * (-self.gravity))
        velocity = np.clip(velocity, -self.max_speed, self.max_speed)
        position = np.clip(position + velocity, self.min_position, self.max_position)
        velocity = np.where((position == self.min_position) & (velocity < 0), 0.0, velocity)
        return np.stack([position, velocity], axis=1)

    def reset(self, rng, m):
        return np.stack([rng.uniform(-0.6, -0.4, size=m), np.zeros(m)], axis=1)


def _model_for(unwrapped):
    from gymnasium.envs.classic_control import CartPoleEnv, MountainCarEnv

    for env_class, model in ((CartPoleEnv, _CartPoleModel), (MountainCarEnv, _MountainCarModel)):
        if isinstance(unwrapped, env_class):
            return model.from_env(unwrapped)
    return None


# ------------------------------------------------------------------------------------ problem
@dataclass(frozen=True, eq=False)
class GymnasiumProblem:
    """A Gymnasium environment (Box observations, Discrete actions) as a batched problem.
    ``env``: an id such as ``"CartPole-v1"`` or an environment from ``gymnasium.make`` (its spec's
    keyword arguments and time limit kept, its constants read from ``env.unwrapped``). Set from
    it: ``env_id``, ``env_kwargs``, ``max_episode_steps`` (None without a time limit),
    ``state_dim`` (= ``observation_dim``), ``n_actions``, ``state_names``, ``action_names``;
    ``gamma`` is 1. Termination and truncation: the module docstring.
    Book: the problem P of Algorithms 18.2 and 18.3 (vectorized copies of Gymnasium's dynamics)."""

    env: object  # a Gymnasium environment id ("CartPole-v1") or an environment from gymnasium.make
    env_id: str = field(init=False)
    env_kwargs: dict = field(init=False, repr=False)
    max_episode_steps: int | None = field(init=False)
    _model: object = field(init=False, repr=False)
    _env_type: type = field(init=False, repr=False)

    gamma = 1.0  # Gymnasium's returns are undiscounted sums

    def __post_init__(self) -> None:
        gym = _gymnasium()
        if not isinstance(self.env, str | gym.Env):
            raise TypeError("env must be a Gymnasium environment id such as 'CartPole-v1' or an "
                            f"environment from gymnasium.make, got {type(self.env).__name__}")
        env = _make(gym, self.env) if isinstance(self.env, str) else self.env
        try:
            name, spec = (env.spec.id if env.spec else env), env.spec
            if not isinstance(env.observation_space, gym.spaces.Box):
                raise ValueError(f"env must have Box observations, {name} has "
                                 f"{type(env.observation_space).__name__}")
            if not isinstance(env.action_space, gym.spaces.Discrete) or env.action_space.start != 0:
                raise ValueError(f"env must have Discrete actions 0, ..., n - 1, {name} has "
                                 f"{env.action_space}")
            model = _model_for(env.unwrapped)
            if model is None:
                raise ValueError(f"env: {type(env.unwrapped).__name__} has no vectorized model in "
                                 "chapter18 (batched steps from any state need one); supported: "
                                 f"{', '.join(SUPPORTED_ENVIRONMENTS)} and others of their classes")
            for key, value in (("env_id", spec.id if spec else type(env.unwrapped).__name__),
                               ("env_kwargs", dict(spec.kwargs) if spec else {}),
                               ("max_episode_steps", spec.max_episode_steps if spec else None),
                               ("_model", model), ("_env_type", type(env.unwrapped))):
                object.__setattr__(self, key, value)
        finally:
            if env is not self.env:
                env.close()

    state_dim = property(lambda self: self._model.state_dim)
    observation_dim = state_dim  # the supported environments observe their state
    n_actions = property(lambda self: self._model.n_actions)
    state_names = property(lambda self: self._model.state_names, doc="Names of the state's parts.")
    action_names = property(lambda self: self._model.action_names)

    def make_env(self, **kwargs):
        """A fresh Gymnasium environment of this id, keyword arguments, time limit. Book: none."""
        gym = _gymnasium()
        if self.env_id not in gym.registry:
            raise ValueError(f"env: {self.env_id} is not a registered Gymnasium id, so no fresh "
                             "copy can be made; pass the environment (e.g. to gymnasium_episodes)")
        options = {"max_episode_steps": self.max_episode_steps, **self.env_kwargs, **kwargs}
        return gym.make(self.env_id, **options)

    # ------------------------------------------------------------------------------- dynamics
    # The unchecked kernels ``_terminal``, ``_step``, ``_transition``, ``_reward`` are what the
    # public methods run after their checks; ``chapter18.data.rollouts.rollout`` checks its starts
    # and every action itself and calls them directly. ``_reward(s)`` is None where the reward
    # depends on where the step lands (then the rollout uses the public methods).
    def _terminal(self, s):
        return self._model.terminal(s)

    def _step(self, s, a):
        done, nxt = self._model.terminal(s), self._model.next(s, a)
        if done.any():  # terminal states are absorbing
            nxt[done] = s[done]
        return nxt

    def _transition(self, s, a, rng):
        return self._step(s, a)

    @property
    def _reward(self):
        r = self._model.step_reward
        return None if r is None else (lambda s: np.where(self._model.terminal(s), 0.0, r))

    def _checked(self, states, actions=None):
        s = check_states("states", states, self.state_dim)
        if actions is None:
            return s
        return s, check_actions("actions", actions, self.n_actions, s.shape[0])

    def is_terminal(self, states) -> np.ndarray:
        """Whether each state is terminal (Gymnasium's ``terminated``), shape (n,).
        Book: the terminal states of the problem P (absorbing, as in Section 18.2's rollouts)."""
        return self._model.terminal(self._checked(states))

    def step(self, states, actions) -> np.ndarray:
        """The next states (n, state_dim), as ``env.step`` computes them; terminal states stay.
        Book: the deterministic step of the problem P (a copy of Gymnasium's ``step``)."""
        return self._step(*self._checked(states, actions))

    def transition(self, states, actions, rng: np.random.Generator) -> np.ndarray:
        """Sample next states (n, state_dim): ``step`` (the dynamics are deterministic).
        Book: the sampled transition rand(T(s, a)) of Algorithms 18.2 and 18.3."""
        s, a = self._checked(states, actions)
        return self._transition(s, a, check_rng("rng", rng))

    def reward(self, states, actions) -> np.ndarray:
        """Gymnasium's reward for each action in each state, shape (n,); 0 at terminal states
        (the step is computed too where the reward depends on where it lands: CartPole's
        ``sutton_barto_reward``, -1 on falling). Book: the reward R(s, a) of the problem P."""
        s, a = self._checked(states, actions)
        r = self._model.step_reward
        r = self._model.landing_reward(self._model.next(s, a)) if r is None else r
        return np.where(self._model.terminal(s), 0.0, r)

    def initial_states(self, rng: np.random.Generator, m: int) -> np.ndarray:
        """m start states from the environment's reset distribution (CartPole: each component
        U(-0.05, 0.05); MountainCar: x ~ U(-0.6, -0.4), v = 0), drawn with ``rng``: not
        ``env.reset()``'s numbers (``reset_states`` gives those).
        Book: the initial state distribution b of Algorithms 18.2 and 18.3."""
        return self._model.reset(check_rng("rng", rng), check_positive_int("m", m))

    def reset_states(self, seeds: Sequence[int]) -> np.ndarray:
        """The exact start of ``env.reset(seed=seed)`` for each seed, (len(seeds), state_dim).
        Book: not in the book (a bridge to Gymnasium's seeding, one reset per seed)."""
        seeds = _check_seeds(seeds)
        env, rows = self.make_env(), []
        try:
            for seed in seeds:
                env.reset(seed=seed)
                rows.append(self.state_of(env))
        finally:
            env.close()
        return np.array(rows, dtype=np.float64).reshape(len(seeds), self.state_dim)

    def state_of(self, env) -> np.ndarray:
        """The current state of a Gymnasium environment of this kind, shape (state_dim,).
        Book: not in the book (reads ``env.unwrapped.state``)."""
        if not isinstance(env, _gymnasium().Env):
            raise TypeError(f"env must be a Gymnasium environment, got {type(env).__name__}")
        if not isinstance(env.unwrapped, self._env_type):
            raise ValueError(f"env must be a {self._env_type.__name__} like this problem's, "
                             f"got {type(env.unwrapped).__name__}")
        return np.array(env.unwrapped.state, dtype=np.float64)


def _make(gym, env_id: str):
    try:
        return gym.make(env_id)
    except gym.error.Error as exc:
        raise ValueError(f"env: Gymnasium cannot make {env_id!r} ({exc})") from None


def _check_seeds(seeds) -> list[int]:
    if isinstance(seeds, str | bytes) or not isinstance(seeds, Sequence | range | np.ndarray):
        raise TypeError("seeds must be a sequence of non-negative integers, "
                        f"got {type(seeds).__name__}")
    bad = [s for s in seeds if isinstance(s, bool | np.bool_) or not isinstance(s, numbers.Integral)
           or s < 0]
    if bad:
        raise ValueError(f"seeds must hold non-negative integers, found {bad[0]!r}")
    if len(seeds) == 0:
        raise ValueError("seeds must not be empty")
    return [int(s) for s in seeds]


# ---------------------------------------------------------------------- CartPole: expert, features

#: Gains of ``cartpole_expert``: push right when u = k . (theta, theta_dot, x, x_dot) > 0.
CARTPOLE_EXPERT_GAINS = (1.0, 0.5, 0.1, 0.3)
#: Names of the columns of ``cartpole_features``.
CARTPOLE_FEATURE_NAMES = ("1", "x / 2.4", "x_dot", "theta / 0.21", "theta_dot")
_CARTPOLE_SCALE = np.array([2.4, 1.0, 12 * 2 * math.pi / 360, 1.0])


def cartpole_expert(states) -> np.ndarray:
    """A hand-written CartPole controller, (n, 4) -> (n,): action 1 (push right) when
    u = theta + 0.5 theta_dot + 0.1 x + 0.3 x_dot > 0, else 0: a PD controller on the pole's angle
    plus a weak PD term that keeps the cart near the centre. It balances CartPole-v1 for all 500
    steps in every episode the tests run (seeds 20-27, 100-119) and in the 50 of ``make bench``.
    Book: the expert pi_E of Algorithms 18.2 and 18.3 (for CartPole; the book's is the car's)."""
    s = check_states("states", states, 4)
    k_theta, k_omega, k_x, k_v = CARTPOLE_EXPERT_GAINS
    u = k_theta * s[:, 2] + k_omega * s[:, 3] + k_x * s[:, 0] + k_v * s[:, 1]
    return (u > 0).astype(np.int64)


def cartpole_features(states) -> np.ndarray:
    """Softmax features on CartPole: [1, x/2.4, x_dot, theta/0.21, theta_dot], (n, 5): each
    component over a typical size (half the track, the failure angle 12 degrees = 0.21 rad, 1 for
    speeds). The expert is linear in them: ``SoftmaxPolicy(cartpole_features, 2, 5)`` holds it.
    Book: the features f(s) of a softmax policy (Section 18.1), here for CartPole."""
    s = check_states("states", states, 4)
    return np.concatenate([np.ones((s.shape[0], 1)), s / _CARTPOLE_SCALE], axis=1)


# --------------------------------------------------------------------------------- agents, episodes
@dataclass(frozen=True, eq=False)
class GymnasiumAgent:
    """A chapter18 policy as an ``act(observation) -> action`` callable for a Gymnasium env:
    ``probabilities(theta, states)`` with ``theta`` (``SoftmaxPolicy``), or with ``theta`` None
    ``probabilities(states)`` (SMILe's mixture) or a function ``states -> actions``
    (``cartpole_expert``). With probabilities it samples a ~ pi(. | s) with ``rng``, or acts
    greedily when ``rng`` is None.
    Book: the learned policy pi_theta of Algorithms 18.1 to 18.3, acting in Gymnasium."""

    policy: object  # a policy with probabilities(theta, s) or probabilities(s), or s -> actions
    theta: object = None  # the policy's parameters (None: the policy needs none)
    rng: np.random.Generator | None = None  # None: act greedily

    def __post_init__(self) -> None:
        has_p = callable(getattr(self.policy, "probabilities", None))
        if self.theta is not None:
            if not has_p:
                raise TypeError("policy must have a probabilities(theta, states) method when "
                                "theta is given")
            check = getattr(self.policy, "check_theta", None)
            theta = check(self.theta) if callable(check) else check_array("theta", self.theta)
            theta = np.array(theta, dtype=float)
            theta.setflags(write=False)
            object.__setattr__(self, "theta", theta)
        elif not (has_p or callable(self.policy)):
            raise TypeError("policy must have probabilities(theta, states) (with theta), "
                            "probabilities(states), or be a function states -> actions; "
                            f"got {type(self.policy).__name__}")
        if self.rng is not None:
            check_rng("rng", self.rng)

    def probabilities(self, observation) -> np.ndarray | None:
        """The action distribution at one observation, (n_actions,); None for a function.
        Book: pi(a | s) of Algorithms 18.1 to 18.3, at one observation."""
        state = check_array("observation", observation, ndim=1, nonempty=True)[None, :]
        if self.theta is not None:
            p = self.policy.probabilities(self.theta, state)
        elif callable(getattr(self.policy, "probabilities", None)):
            p = self.policy.probabilities(state)
        else:
            return None
        return check_array("policy probabilities", p, ndim=2)[0]

    def act(self, observation) -> int:
        """The action (a Python int, as Gymnasium's Discrete space wants) for one observation.
        Book: the learned policy of Algorithms 18.1 to 18.3, acting in Gymnasium."""
        p = self.probabilities(observation)
        if p is None:
            a = np.asarray(self.policy(np.asarray(observation, dtype=float)[None, :]))
            if a.shape != (1,) or not np.issubdtype(a.dtype, np.integer):
                raise ValueError("policy(states) must return one integer action per state, "
                                 f"got {a.dtype} shape {a.shape}")
            return int(a[0])
        return int(np.argmax(p)) if self.rng is None else int(sample_rows(p[None, :], self.rng)[0])

    __call__ = act


@dataclass(frozen=True)
class Episodes:
    """Gymnasium episodes: ``returns``, ``lengths``, ``terminated``, ``truncated``, (n,) each.
    Book: none (Gymnasium's bookkeeping)."""

    returns: np.ndarray
    lengths: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    seeds: tuple[int, ...]

    mean_return = property(lambda self: float(self.returns.mean()))


def gymnasium_episodes(env, act: Callable, seeds: Sequence[int], max_steps=None) -> Episodes:
    """One Gymnasium episode per seed (``env.reset(seed=seed)``) under ``act(observation)``; env:
    an id, an environment from ``gymnasium.make`` or a ``GymnasiumProblem``. An episode ends when
    ``terminated`` or ``truncated``; ``max_steps`` stops it earlier (counted as truncated) and is
    required without a time limit. Returns: sums of Gymnasium's rewards. Book: none."""
    gym = _gymnasium()
    check_callable("act", act)
    seeds = _check_seeds(seeds)
    max_steps = None if max_steps is None else check_positive_int("max_steps", max_steps)
    if not isinstance(env, GymnasiumProblem | str | gym.Env):
        raise TypeError("env must be a Gymnasium id, environment or GymnasiumProblem, "
                        f"got {type(env).__name__}")
    made = env.make_env() if isinstance(env, GymnasiumProblem) else (
        _make(gym, env) if isinstance(env, str) else env)
    rows = []
    try:
        if max_steps is None and (made.spec is None or made.spec.max_episode_steps is None):
            raise ValueError("max_steps must be given for an environment without a time limit")
        for seed in seeds:
            obs, _ = made.reset(seed=seed)
            total, t, term, trunc = 0.0, 0, False, False
            while not (term or trunc):
                obs, r, term, trunc, _ = made.step(act(obs))
                total, t = total + float(r), t + 1
                trunc = trunc or (max_steps is not None and t >= max_steps)
            rows.append((total, t, bool(term), bool(trunc and not term)))
    finally:
        if made is not env:
            made.close()
    returns, lengths, terminated, truncated = (np.array(c) for c in zip(*rows, strict=True))
    return Episodes(returns, lengths.astype(np.int64), terminated, truncated, tuple(seeds))


@dataclass(frozen=True)
class ModelCheck:
    """How a ``GymnasiumProblem`` agreed with Gymnasium over ``steps`` steps: the largest absolute
    next-state difference, and the steps where the reward or ``terminated`` differed. Book: none."""

    steps: int
    max_state_error: float
    reward_mismatches: int
    termination_mismatches: int

    agrees = property(lambda self: self.max_state_error <= 1e-9 and self.reward_mismatches == 0
                      and self.termination_mismatches == 0)


def check_against_gymnasium(problem, seeds: Sequence[int], rng, act=None) -> ModelCheck:
    """Step a Gymnasium episode per seed (to termination or the time limit), comparing each step's
    next state, reward and ``terminated`` with the problem's from the env's exact state and the
    same action (``act(states, rng)``, uniform by default). Book: none (the copy's check)."""
    if not isinstance(problem, GymnasiumProblem):
        raise TypeError(f"problem must be a GymnasiumProblem, got {type(problem).__name__}")
    seeds, rng = _check_seeds(seeds), check_rng("rng", rng)
    act = check_callable("act", act or (lambda s, g: g.integers(problem.n_actions, size=len(s))))
    env = problem.make_env()
    steps, max_err, r_bad, t_bad = 0, 0.0, 0, 0
    try:
        for seed in seeds:
            env.reset(seed=seed)
            term = trunc = False
            while not (term or trunc):
                s = problem.state_of(env)[None, :]
                a = check_actions("act(states, rng)", act(s, rng), problem.n_actions, 1)
                predicted, predicted_r = problem.step(s, a)[0], problem.reward(s, a)[0]
                _, r, term, trunc, _ = env.step(int(a[0]))
                max_err = max(max_err, float(np.max(np.abs(predicted - problem.state_of(env)))))
                r_bad += int(predicted_r != r)
                t_bad += int(bool(problem.is_terminal(predicted[None, :])[0]) != term)
                steps += 1
    finally:
        env.close()
    return ModelCheck(steps, max_err, r_bad, t_bad)
