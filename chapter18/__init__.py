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
- Randomness comes only from an argument named ``rng``: an int seed or a
  ``numpy.random.Generator`` (``np.random.default_rng``, SPEC 7; see ``chapter18.sampling``).
- Bad input raises ValueError or TypeError naming the argument; nothing is mutated in place.

Layers, bottom to top (a module imports only from its own layer or lower ones; a test checks it):
``_validation`` and ``sampling``; ``data/``; ``problems/``; ``policies/``; ``algorithms/``;
``plotting/``; ``widgets/``. Every public name below is imported explicitly. Importing the package
changes no global state (no style, no seeding); cvxpy, Gymnasium and ipywidgets are imported only
by the functions that need them.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

# Bottom to top, in the layers of the package (tests/test_layers.py).
from chapter18.sampling import as_rng, sample_categorical
from chapter18.data.demonstrations import demonstration_arrays, Demonstrations
from chapter18.data.rollouts import rollout, Trajectories
from chapter18.data.files import load_demonstrations, save_demonstrations
from chapter18.problems.binning import StateBinning
from chapter18.problems.mountain_car import (
    ACCELERATIONS, mountain_car_expert, MOUNTAIN_CAR_FEATURE_NAMES, mountain_car_features,
    MountainCar,
)
from chapter18.problems.mdp import (
    DiscreteMDP, DiscreteTrajectories, DynamicProgrammingRL, feature_table, greedy_policy,
    occupancy_measures, soft_value_iteration, TabularPolicy,
)
from chapter18.problems.hex_world import HexWorld
from chapter18.problems.grid_world import GridWorld
from chapter18.problems.irl_problems import ForkedTrail, hex_margin_features, LaneChange
from chapter18.problems.mountain_car_grid import (
    grid_act, MountainCarGrid, rollout_assigned,
    rollout_mixture,
)
from chapter18.problems.elevator import elevator_features, elevator_policies
from chapter18.problems.gymnasium_adapter import (
    cartpole_expert, CARTPOLE_FEATURE_NAMES, cartpole_features, check_against_gymnasium,
    gymnasium_episodes, GymnasiumAgent, GymnasiumProblem,
)
from chapter18.policies.softmax import log_softmax, softmax, SoftmaxPolicy
from chapter18.policies.tabular import DiscreteConditionalPolicy
from chapter18.policies.mlp import MLPPolicy
from chapter18.policies.bayesian_network import DiscreteBayesianNetwork
from chapter18.policies.mixture import MixedPolicy, mixing_probabilities
from chapter18.algorithms.behavioral_cloning import BehavioralCloning, CostSensitiveClassification
from chapter18.algorithms.classifier_cloning import ClassifierCloning
from chapter18.algorithms.dagger import DataSetAggregation, GeometricMixing
from chapter18.algorithms.smile import SMILe
from chapter18.algorithms.max_margin_irl import (
    calc_policy_mixture, calc_weighting, empirical_feature_expectations,
    InverseReinforcementLearning,
)
from chapter18.algorithms.max_entropy_irl import enumerate_trajectories, MaximumEntropyIRL
from chapter18.algorithms.trust_region import conjugate_gradient, TrustRegionUpdate
from chapter18.algorithms.gail import (
    action_switch_rate, Discriminator, GAIL, StateActionPairs, surrogate_reward,
    TrajectoryWindows,
)
from chapter18.plotting.style import book_style, COLORS
from chapter18.plotting.save import save_figure
from chapter18.widgets.labelling import LabellingWidget
from chapter18.widgets.driving import DrivingWidget

try:
    __version__ = version("chapter18")  # one version: pyproject.toml's
except PackageNotFoundError:  # a checkout that was never installed
    __version__ = "0+unknown"

__all__ = [
    "ACCELERATIONS", "BehavioralCloning", "CARTPOLE_FEATURE_NAMES", "COLORS",
    "ClassifierCloning", "CostSensitiveClassification", "DataSetAggregation", "Demonstrations",
    "DiscreteBayesianNetwork", "DiscreteConditionalPolicy", "DiscreteMDP",
    "DiscreteTrajectories", "Discriminator", "DrivingWidget",
    "DynamicProgrammingRL", "ForkedTrail", "GAIL", "GeometricMixing", "GridWorld",
    "GymnasiumAgent", "GymnasiumProblem", "HexWorld", "InverseReinforcementLearning",
    "LabellingWidget", "LaneChange", "MLPPolicy", "MOUNTAIN_CAR_FEATURE_NAMES",
    "MaximumEntropyIRL", "MixedPolicy", "MountainCar", "MountainCarGrid", "SMILe",
    "SoftmaxPolicy", "StateActionPairs", "StateBinning", "TabularPolicy", "Trajectories",
    "TrajectoryWindows", "TrustRegionUpdate", "action_switch_rate", "as_rng", "book_style",
    "calc_policy_mixture", "calc_weighting", "cartpole_expert", "cartpole_features",
    "check_against_gymnasium", "conjugate_gradient", "demonstration_arrays",
    "elevator_features", "elevator_policies",
    "empirical_feature_expectations", "enumerate_trajectories", "feature_table",
    "greedy_policy", "grid_act", "gymnasium_episodes", "hex_margin_features",
    "load_demonstrations", "log_softmax", "mixing_probabilities", "mountain_car_expert",
    "mountain_car_features", "occupancy_measures", "rollout", "rollout_assigned", "rollout_mixture",
    "sample_categorical", "save_demonstrations", "save_figure", "soft_value_iteration",
    "softmax", "surrogate_reward",
]
