"""chapter18: a notebook-first companion to Chapter 18, "Imitation Learning", of
*Algorithms for Decision Making* (Kochenderfer, Wheeler and Wray, MIT Press 2022).

Each algorithm is a frozen dataclass with the book's name and fields and an ``optimize`` method,
as in the book's Julia: ``BehavioralCloning(alpha, k_max, grad_log_pi).optimize(D, theta)``.
Greek letters are spelled out (alpha, beta, theta, phi, gamma, epsilon, mu_E); the book's
calligraphic P is ``problem``, pi_E is ``expert``, pi_theta is ``policy``.

Data conventions, used by every module:

- Continuous states are float arrays of shape (n, state_dim); actions are integer indices (n,).
  The mountain car's actions 0, 1, 2 are the book's accelerations -1, 0, +1.
- Demonstrations for BC, DAgger and SMILe are (states, actions) pairs of arrays (or
  ``Demonstrations``); for IRL, lists of trajectories.
- Discrete MDPs: T of shape (S, A, S) (or scipy.sparse (S*A, S)), R of shape (S, A) or (S,),
  initial distribution b of shape (S,).
- A policy's probabilities have shape (n, A); a rollout's policy is ``act(states, rng)``; an
  initial state distribution is ``b(rng, m) -> states``.
- Randomness comes only from an explicit ``numpy.random.Generator`` argument named ``rng``.
- Bad input raises ValueError or TypeError naming the argument; nothing is mutated in place.

Importing the package changes no global state (no style, no seeding) and imports only numpy:
names are loaded from their modules on first use, so ``import chapter18`` stays fast and
cvxpy is imported only by the programs that need it.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

# name -> module that defines it (loaded on first access, PEP 562).
_EXPORTS: dict[str, str] = {
    # --- foundation: problems, policies, data, behavioral cloning (Section 18.1)
    "MountainCar": "mountain_car",
    "mountain_car_expert": "mountain_car",
    "mountain_car_features": "mountain_car",
    "MOUNTAIN_CAR_FEATURE_NAMES": "mountain_car",
    "ACCELERATIONS": "mountain_car",
    "SoftmaxPolicy": "policies",
    "DiscreteConditionalPolicy": "policies",
    "StateBinning": "policies",
    "sample_categorical": "policies",
    "softmax": "policies",
    "log_softmax": "policies",
    "Demonstrations": "demonstrations",
    "demonstration_arrays": "demonstrations",
    "Trajectories": "rollouts",
    "rollout": "rollouts",
    "BehavioralCloning": "behavioral_cloning",
    "CostSensitiveClassification": "behavioral_cloning",
    "mountain_car_cost": "behavioral_cloning",
    "DiscreteBayesianNetwork": "bayesian_network",
    "book_style": "style",
    "COLORS": "style",
    # --- Sections 18.2 and 18.3: DAgger and SMILe
    "DataSetAggregation": "dagger",
    "GeometricMixing": "dagger",
    "SMILe": "smile",
    "MixedPolicy": "smile",
    "mixing_probabilities": "smile",
    "ImitationTask": "imitation_comparison",
    "compare_imitation": "imitation_comparison",
    "LabellingWidget": "labelling_widget",
    # --- Sections 18.4 and 18.5: discrete MDPs, hex world, max-margin and max-entropy IRL
    "DiscreteMDP": "mdp",
    "soft_value_iteration": "mdp",
    "occupancy_measures": "mdp",
    "DiscreteTrajectories": "mdp",
    "DynamicProgrammingRL": "mdp",
    "TabularPolicy": "mdp",
    "feature_table": "mdp",
    "greedy_policy": "mdp",
    "HexWorld": "hex_world",
    "GridWorld": "grid_world",
    "ForkedTrail": "irl_problems",
    "LaneChange": "irl_problems",
    "hex_margin_features": "irl_problems",
    "InverseReinforcementLearning": "max_margin_irl",
    "MaxMarginResult": "max_margin_irl",
    "calc_weighting": "max_margin_irl",
    "calc_policy_mixture": "max_margin_irl",
    "empirical_feature_expectations": "max_margin_irl",
    "MaximumEntropyIRL": "max_entropy_irl",
    "enumerate_trajectories": "max_entropy_irl",
    # --- Section 18.6: GAIL
    "GAIL": "gail",
    "Discriminator": "gail",
    "StateActionPairs": "gail",
    "TrajectoryWindows": "gail",
    "surrogate_reward": "gail",
    "action_switch_rate": "gail",
    "mountain_car_gail": "gail",
    "run_mountain_car_gail": "gail",
    "TrustRegionUpdate": "trust_region",
    "conjugate_gradient": "trust_region",
    # Exercise 18.5, the elevator (maximum entropy with cvxpy)
    "elevator_policies": "elevator",
    "elevator_features": "elevator",
    "elevator_max_entropy": "elevator",
    "max_entropy_distribution": "elevator",
    "most_entropic": "elevator",
    # --- Sections 18.7 and 18.8: summary and exercises
    "MountainCarGrid": "mountain_car_mdp",
    "DiscretizationReport": "mountain_car_mdp",
    "discretization_report": "mountain_car_mdp",
    "grid_act": "mountain_car_mdp",
    "rollout_assigned": "mountain_car_mdp",
    "rollout_mixture": "mountain_car_mdp",
    "SummarySetting": "summary",
    "Summary": "summary",
    "MethodRun": "summary",
    "run_summary": "summary",
    # --- the real world: Gymnasium, demonstration files
    "GymnasiumProblem": "gymnasium_adapter",
    "GymnasiumAgent": "gymnasium_adapter",
    "gymnasium_episodes": "gymnasium_adapter",
    "check_against_gymnasium": "gymnasium_adapter",
    "cartpole_expert": "gymnasium_adapter",
    "cartpole_features": "gymnasium_adapter",
    "CARTPOLE_FEATURE_NAMES": "gymnasium_adapter",
    "save_demonstrations": "demonstration_files",
    "load_demonstrations": "demonstration_files",
    "DrivingWidget": "driving_widget",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'chapter18' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"chapter18.{module}"), name)
    globals()[name] = value  # cache: later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
