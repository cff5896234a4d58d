"""How well learned policies imitate: rollouts of many from common starts (``Trajectories``),
steps to the goal and agreement with the expert. Used by the 18.2, 18.3 and 18.7 notebooks.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from chapter18._validation import check_array, check_positive_int
from chapter18.algorithms.interactive import check_problem
from chapter18.data.rollouts import TaggedProblem, Trajectories, rollout, sample_starts
from chapter18.policies.mixture import MixedPolicy
from chapter18.policies.softmax import SoftmaxPolicy, softmax_unchecked
from chapter18.sampling import as_rng, sample_rows

__all__ = ["expert_agreement", "rollout_mixtures", "steps_to_goal"]


def steps_to_goal(tau: Trajectories) -> float:
    """Mean steps of the rollouts that reached the goal (NaN if none). Book: Examples 18.3, 18.4."""
    if not isinstance(tau, Trajectories):
        raise TypeError(f"tau must be Trajectories (from rollout), got {type(tau).__name__}")
    return float(tau.steps[tau.reached_goal].mean()) if tau.reached_goal.any() else float("nan")


def expert_agreement(probabilities, labels) -> float:
    """Mean of pi(a_E(s) | s) over states, from the policy's ``probabilities`` (n, A) there and
    the expert's ``labels`` (n,). Book: Example 18.3's "the agent learns to mimic the expert"."""
    P = check_array("probabilities", probabilities, ndim=2, nonempty=True)
    a = np.asarray(labels)
    if a.shape != (P.shape[0],) or not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"labels must be {P.shape[0]} integer action indices, one per row")
    if a.min() < 0 or a.max() >= P.shape[1]:
        raise ValueError(f"labels must be action indices in {{0, ..., {P.shape[1] - 1}}}")
    return float(P[np.arange(P.shape[0]), a].mean())


def rollout_mixtures(problem, mixtures: Sequence[MixedPolicy], b, m: int, d: int,
                     rng) -> list[Trajectories]:
    """m noisy rollouts of depth d for each learned policy (``MixedPolicy.learned``, one policy
    object for all), advanced as ONE batch from the same m starts drawn from b (common random
    numbers: differences between policies are not differences between starts); a
    ``SoftmaxPolicy``'s logits come from one product. Book: the rollouts of Algorithms 18.2, 18.3.
    """
    check_problem(problem)
    rng, m, d = as_rng(rng), check_positive_int("m", m), check_positive_int("d", d)
    mixtures = list(mixtures)
    if not mixtures:
        raise ValueError("mixtures must hold at least one policy")
    for i, mix in enumerate(mixtures):
        if not isinstance(mix, MixedPolicy) or mix.expert_probability != 0.0:
            raise TypeError(f"mixtures[{i}] must be a MixedPolicy without the expert "
                            "(MixedPolicy.learned)")
        if mix.policy is not mixtures[0].policy:
            raise ValueError("mixtures must all use the same parameterized policy object")
    policy, K = mixtures[0].policy, len(mixtures)
    thetas = [theta for mix in mixtures for theta in mix.thetas]
    sizes = np.array([mix.k for mix in mixtures])
    offsets = np.cumsum(sizes) - sizes
    cdf = np.ones((K, sizes.max()))
    for i, mix in enumerate(mixtures):
        cdf[i, : mix.k] = np.cumsum(mix.weights)
    Theta = np.stack(thetas) if isinstance(policy, SoftmaxPolicy) else None

    def act(states, rng_):
        tag, s = states[:, -1].astype(np.int64), states[:, :-1]
        u = rng_.random(s.shape[0])
        component = np.minimum((cdf[tag] < u[:, None]).sum(axis=1), sizes[tag] - 1)
        index = offsets[tag] + component  # each row's theta
        if Theta is not None:
            logits = np.einsum("nf,naf->na", policy.feature_matrix(s), Theta[index])
            return sample_rows(softmax_unchecked(logits), rng_)
        actions = np.empty(s.shape[0], dtype=np.int64)
        for j in np.unique(index):
            rows = index == j
            P = np.asarray(policy.probabilities(thetas[j], s[rows]), dtype=float)
            actions[rows] = sample_rows(P, rng_)
        return actions

    starts = sample_starts(b, rng, m, int(problem.state_dim))
    tagged = np.column_stack([np.tile(starts, (K, 1)), np.repeat(np.arange(K), m)])
    tau = rollout(TaggedProblem(problem), act, tagged, K * m, d, rng)
    rows = [slice(i * m, (i + 1) * m) for i in range(K)]
    return [Trajectories(tau.states[r, :, :-1], tau.actions[r], tau.active[r], tau.rewards[r])
            for r in rows]
