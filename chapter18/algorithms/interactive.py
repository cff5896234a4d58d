"""What DAgger and SMILe (Sections 18.2, 18.3) share: the checks of their fields and the rollout
that records who acted. They see the problem only through the interface of
``chapter18.data.rollouts``, so the same code runs on the mountain car and on CartPole.
"""

from __future__ import annotations

import numbers

import numpy as np

from chapter18._validation import check_positive_int
from chapter18.data.rollouts import rollout, sample_starts
from chapter18.policies.protocols import check_expert, check_parameterized_policy

__all__ = ["check_interactive_fields", "check_problem", "rollout_with_sources"]


def check_problem(problem) -> tuple[int, int]:
    """The problem's (state_dim, n_actions), checked. Book: 𝒫 of Algorithms 18.2 and 18.3."""
    dims = [getattr(problem, a, None) for a in ("state_dim", "n_actions")]
    methods = ("is_terminal", "reward", "step", "transition")
    if not all(callable(getattr(problem, f, None)) for f in methods) or not all(
            isinstance(n, numbers.Integral) and not isinstance(n, bool) and n >= 1 for n in dims):
        raise TypeError("problem must have the interface of chapter18.data.rollouts (positive "
                        "integers state_dim, n_actions; is_terminal, reward, step, transition), "
                        f"got {type(problem).__name__}")
    return int(dims[0]), int(dims[1])


def check_interactive_fields(alg) -> None:
    """Check the shared fields once, at construction (k_max, m, d become ints).
    Book: the structs of Algorithms 18.2 and 18.3."""
    state_dim, _ = check_problem(alg.problem)
    if not callable(getattr(alg.bc, "optimize", None)):
        raise TypeError("bc must have an optimize(D, theta) method (e.g. BehavioralCloning), "
                        f"got {type(alg.bc).__name__}")
    for name in ("k_max", "m", "d"):
        object.__setattr__(alg, name, check_positive_int(name, getattr(alg, name)))
    if not callable(alg.b):  # an array of starts can be checked now; a sampler when used
        sample_starts(alg.b, None, alg.m, state_dim)
    check_expert(alg.expert)
    check_parameterized_policy(alg.policy)


def rollout_with_sources(problem, pi, b, m: int, d: int, rng: np.random.Generator):
    """m noisy rollouts of depth d under the ``MixedPolicy`` pi: the ``Trajectories`` and who acted,
    (m, d) (-1 expert, i component i, -2 no action). Book: the rollouts of Algorithms 18.2, 18.3."""
    calls: list[np.ndarray] = []

    def act(states, rng_):
        actions, sources = pi.act_with_sources(states, rng_)
        calls.append(sources)
        return actions

    tau = rollout(problem, act, b, m, d, rng, noisy=True)
    sources = np.full((tau.m, tau.d), -2, dtype=np.int64)
    for t, src in enumerate(calls):  # rollout calls act once per step, on the live rows in order
        sources[tau.active[:, t], t] = src
    return tau, sources
