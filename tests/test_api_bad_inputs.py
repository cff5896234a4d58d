"""Every public entry of ``chapter18`` refuses bad input with a message that names the argument.

The walk: every name in ``chapter18.__all__`` that is a class or a function, and every public
method defined on those classes (its own ``vars``, not inherited; properties and dataclass
fields excluded), must have at least one registered bad-input case in ``CASES`` below, or sit
in ``NO_INPUT`` (entries that take no argument at all; checked to really take none). A case is
``(argument, callable)``: calling it must raise ValueError or TypeError whose message names
``argument`` as a word. Every case is executed.

Fixtures are built once per module (lazily, on first use) and kept small.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from collections.abc import Callable
from functools import cached_property

import numpy as np
import pytest

import chapter18
from chapter18 import (
    GAIL,
    BehavioralCloning,
    CostSensitiveClassification,
    DataSetAggregation,
    Demonstrations,
    DiscreteBayesianNetwork,
    DiscreteConditionalPolicy,
    DiscreteMDP,
    DiscreteTrajectories,
    Discriminator,
    DrivingWidget,
    DynamicProgrammingRL,
    ForkedTrail,
    GeometricMixing,
    GridWorld,
    GymnasiumAgent,
    GymnasiumProblem,
    HexWorld,
    InverseReinforcementLearning,
    LabellingWidget,
    LaneChange,
    MaximumEntropyIRL,
    MixedPolicy,
    MountainCar,
    MountainCarGrid,
    SMILe,
    SoftmaxPolicy,
    StateActionPairs,
    StateBinning,
    TabularPolicy,
    Trajectories,
    TrajectoryWindows,
    TrustRegionUpdate,
    action_switch_rate,
    as_rng,
    calc_policy_mixture,
    calc_weighting,
    cartpole_expert,
    cartpole_features,
    check_against_gymnasium,
    conjugate_gradient,
    demonstration_arrays,
    elevator_features,
    empirical_feature_expectations,
    enumerate_trajectories,
    feature_table,
    greedy_policy,
    grid_act,
    gymnasium_episodes,
    hex_margin_features,
    load_demonstrations,
    log_softmax,
    mixing_probabilities,
    mountain_car_expert,
    mountain_car_features,
    occupancy_measures,
    rollout,
    rollout_assigned,
    rollout_mixture,
    sample_categorical,
    save_demonstrations,
    save_figure,
    soft_value_iteration,
    softmax,
    surrogate_reward,
)

NAN = float("nan")


def _rng() -> np.random.Generator:
    return np.random.default_rng(0)


def _expert_act(states, rng):
    return mountain_car_expert(states)


class _Fixtures:
    """Small valid objects, each built once, on first use."""

    tmp = None  # set by the module fixture below (a pytest tmp folder)

    # -- the mountain car, policies, data
    @cached_property
    def car(self):
        return MountainCar()

    @cached_property
    def states(self):
        return self.car.uniform_start(_rng(), 6)

    @cached_property
    def actions(self):
        return mountain_car_expert(self.states)

    @cached_property
    def policy(self):
        return SoftmaxPolicy(mountain_car_features, 3, 7)

    @cached_property
    def theta(self):
        return np.zeros((3, 7))

    @cached_property
    def D(self):
        return Demonstrations(self.states, self.actions)

    @cached_property
    def bc(self):
        return BehavioralCloning(0.1, 2, self.policy.grad_log_pi)

    @cached_property
    def csc(self):
        return CostSensitiveClassification(
            0.1, 2, self.policy, np.array([[0, 1, 2], [1, 0, 1], [2, 1, 0]])
        )

    @cached_property
    def binning(self):
        return StateBinning((-1.2, -0.07), (0.6, 0.07), (4, 4))

    @cached_property
    def dcp(self):
        return DiscreteConditionalPolicy.fit(self.binning, self.states, self.actions, 3)

    @cached_property
    def bn(self):
        net = DiscreteBayesianNetwork(("s", "a"), (2, 3), {"a": ("s",)})
        return net.fit(np.array([[0, 1], [1, 2], [0, 0]]))

    @cached_property
    def traj(self):
        return rollout(self.car, _expert_act, self.car.valley_start, 2, 8, _rng())

    # -- DAgger, SMILe, the comparison task
    @cached_property
    def interactive_fields(self):  # the fields DAgger and SMILe share
        return dict(
            problem=self.car,
            bc=self.bc,
            k_max=2,
            m=2,
            d=5,
            b=self.car.valley_start,
            expert=mountain_car_expert,
            policy=self.policy,
        )

    def dagger_with(self, **kw):
        return DataSetAggregation(**{**self.interactive_fields, **kw})

    @cached_property
    def dagger(self):
        return self.dagger_with()

    def smile_with(self, **kw):
        return SMILe(**{**self.interactive_fields, "beta": 0.3, **kw})

    @cached_property
    def smile(self):
        return self.smile_with()

    @cached_property
    def mixed(self):
        return MixedPolicy.smile(self.policy, [self.theta], 0.3, mountain_car_expert)

    @cached_property
    def learned(self):
        return MixedPolicy.learned(self.policy, [1.0], [self.theta])

    # -- discrete MDPs and IRL
    @cached_property
    def T(self):
        return np.random.default_rng(1).dirichlet(np.ones(3), size=(3, 2))

    @cached_property
    def R(self):
        return np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5]])

    @cached_property
    def mdp(self):
        return DiscreteMDP(self.T, self.R, 0.9)

    @cached_property
    def pi(self):
        return np.full((3, 2), 0.5)

    @cached_property
    def pi_timed(self):
        return np.full((4, 3, 2), 0.5)

    @cached_property
    def mdp_beta(self):
        F = np.eye(3)
        return lambda s, a: F[np.asarray(s)]

    @cached_property
    def dprl(self):
        return DynamicProgrammingRL(self.mdp, self.mdp_beta)

    @cached_property
    def tabular(self):
        return TabularPolicy(3, 2)

    @cached_property
    def dtraj(self):
        return self.mdp.sample_trajectories(self.pi, 2, 3, _rng())

    @cached_property
    def hexworld(self):
        return HexWorld.straight_line()

    @cached_property
    def grid(self):
        return GridWorld.random(4, 4, block=2)

    @cached_property
    def trail(self):
        return ForkedTrail(forks=((1, 0), (0, 1)), branch_length=1)

    @cached_property
    def lane(self):
        return LaneChange()

    def irl_with(self, **kw):
        trail = self.trail
        args = dict(
            problem=trail,
            b=None,
            d=trail.trail_length,
            m=2,
            policy=TabularPolicy(trail.n_states, 2),
            beta=trail.beta,
            mu_E=np.array([1.0, 1.0]),
            RL=DynamicProgrammingRL(trail, trail.beta),
            epsilon=1e-6,
            exact=True,
        )
        args.update(kw)
        return InverseReinforcementLearning(**args)

    @cached_property
    def irl(self):
        return self.irl_with()

    @cached_property
    def irl_rollouts(self):
        return self.irl_with(exact=False)

    @cached_property
    def trail_theta(self):
        return TabularPolicy(self.trail.n_states, 2).uniform()

    def maxent_with(self, **kw):
        world = self.hexworld
        F = world.tile_features()
        tab = TabularPolicy(world.n_states, world.n_actions)
        beta = lambda s, a: F[np.asarray(s)]  # noqa: E731
        args = dict(
            problem=world,
            b=None,
            d=4,
            pi=tab,
            P_pi=tab.probability,
            grad_R=lambda phi, s, a: F[np.asarray(s)],
            RL=DynamicProgrammingRL(world, beta, soft=True),
            alpha=0.1,
            k_max=1,
        )
        args.update(kw)
        return MaximumEntropyIRL(**args)

    @cached_property
    def maxent(self):
        return self.maxent_with()

    @cached_property
    def hex_theta(self):
        return TabularPolicy(self.hexworld.n_states, self.hexworld.n_actions).uniform()

    @cached_property
    def hex_D(self):
        return self.hexworld.sample_trajectories(self.hex_theta, 2, 4, _rng())

    @cached_property
    def hex_phi(self):
        return np.zeros(self.hexworld.n_tiles)

    # -- GAIL and the trust region
    @cached_property
    def gail_and_D(self):
        D = rollout(
            self.car, lambda s, r: mountain_car_expert(s), self.car.valley_start, 2, 8, _rng()
        )
        return GAIL(self.car, self.car.valley_start, 8, 2, self.policy, k_max=1, k_phi=1), D

    @cached_property
    def gail(self):
        return self.gail_and_D[0]

    @cached_property
    def gail_D(self):
        return self.gail_and_D[1]

    @cached_property
    def disc(self):
        return Discriminator(3)

    @cached_property
    def phi(self):
        return self.disc.initial_phi()

    @cached_property
    def X(self):
        return np.random.default_rng(2).normal(size=(4, 3))

    @cached_property
    def adv(self):
        return np.linspace(-1.0, 1.0, 6)

    @cached_property
    def tru(self):
        return TrustRegionUpdate()

    # -- Gymnasium
    @cached_property
    def cartpole(self):
        return GymnasiumProblem("CartPole-v1")

    @cached_property
    def cp_states(self):
        return self.cartpole.initial_states(_rng(), 3)

    @cached_property
    def cp_policy(self):
        return SoftmaxPolicy(cartpole_features, 2, 5)

    @cached_property
    def agent(self):
        return GymnasiumAgent(self.cp_policy, np.zeros((2, 5)))

    @cached_property
    def cp_env(self):
        return self.cartpole.make_env()

    # -- Sections 18.7 and 18.8
    @cached_property
    def car_grid(self):
        return MountainCarGrid(n_x=4, n_v=5, n_sub=2)

    @cached_property
    def grid_table(self):
        return np.full((self.car_grid.n_states, 3), 1 / 3)

    # -- files and widgets
    @cached_property
    def csv_file(self):
        return save_demonstrations(self.tmp / "good.csv", self.D)

    @cached_property
    def labelling(self):
        return LabellingWidget(self.states[:3])

    @cached_property
    def driving(self):
        widget = DrivingWidget(max_steps=5)
        widget.press(2)
        return widget


fx = _Fixtures()


@pytest.fixture(scope="module", autouse=True)
def _module_resources(tmp_path_factory):
    fx.tmp = tmp_path_factory.mktemp("bad_inputs")
    yield
    if "cp_env" in fx.__dict__:
        fx.cp_env.close()


# =============================================================================== the registry
# entry -> [(argument named in the message, zero-argument callable that must raise)]
CASES: dict[str, list[tuple[str, Callable]]] = {
    # ------------------------------------------------------------------ the mountain car
    "MountainCar": [
        ("noise_std", lambda: MountainCar(noise_std=-1.0)),
        ("gamma", lambda: MountainCar(gamma=1.5)),
        ("x_min", lambda: MountainCar(x_min=NAN)),
        ("goal", lambda: MountainCar(goal=5.0)),
    ],
    "MountainCar.with_noise": [("noise_std", lambda: fx.car.with_noise(NAN))],
    "MountainCar.in_bounds": [("states", lambda: fx.car.in_bounds([[NAN, 0.0]]))],
    "MountainCar.is_terminal": [("states", lambda: fx.car.is_terminal(np.zeros(2)))],
    "MountainCar.reward": [
        ("states", lambda: fx.car.reward(np.zeros((2, 3)))),
        ("actions", lambda: fx.car.reward(fx.states, np.full(6, 7))),
    ],
    "MountainCar.step": [
        ("actions", lambda: fx.car.step(fx.states, [0, 1])),
        ("states", lambda: fx.car.step([[NAN, 0.0]], [0])),
    ],
    "MountainCar.transition": [
        ("rng", lambda: fx.car.transition(fx.states, fx.actions, 0.5)),
        ("actions", lambda: fx.car.transition(fx.states, fx.actions + 5, _rng())),
    ],
    "MountainCar.valley_start": [
        ("n", lambda: fx.car.valley_start(_rng(), 0)),
        ("rng", lambda: fx.car.valley_start(None, 3)),
    ],
    "MountainCar.uniform_start": [("n", lambda: fx.car.uniform_start(_rng(), 2.5))],
    "MountainCar.height": [("x", lambda: fx.car.height([NAN]))],
    "mountain_car_expert": [
        ("states", lambda: mountain_car_expert(np.zeros(3))),
        ("at_rest", lambda: mountain_car_expert(fx.states, at_rest=3)),
    ],
    "mountain_car_features": [("states", lambda: mountain_car_features([[NAN, 0.0]]))],
    # ------------------------------------------------------------------ policies
    "SoftmaxPolicy": [
        ("features", lambda: SoftmaxPolicy(None, 3, 7)),
        ("n_actions", lambda: SoftmaxPolicy(mountain_car_features, 0, 7)),
        ("n_features", lambda: SoftmaxPolicy(mountain_car_features, 3, 1.5)),
    ],
    "SoftmaxPolicy.check_theta": [("theta", lambda: fx.policy.check_theta(np.zeros((2, 7))))],
    "SoftmaxPolicy.feature_matrix": [("states", lambda: fx.policy.feature_matrix(np.zeros(2)))],
    "SoftmaxPolicy.logits": [("theta", lambda: fx.policy.logits(np.full((3, 7), NAN), fx.states))],
    "SoftmaxPolicy.log_probabilities": [
        ("states", lambda: fx.policy.log_probabilities(fx.theta, [[NAN, 0.0]])),
    ],
    "SoftmaxPolicy.probabilities": [
        ("theta", lambda: fx.policy.probabilities(np.full((3, 7), NAN), fx.states)),
    ],
    "SoftmaxPolicy.sample": [("rng", lambda: fx.policy.sample(fx.theta, fx.states, None))],
    "SoftmaxPolicy.sampler": [("theta", lambda: fx.policy.sampler(np.zeros(3)))],
    "SoftmaxPolicy.log_likelihood": [
        ("actions", lambda: fx.policy.log_likelihood(fx.theta, fx.states, [0, 1])),
    ],
    "SoftmaxPolicy.grad_log_pi": [
        ("actions", lambda: fx.policy.grad_log_pi(fx.theta, np.full(6, 3), fx.states)),
    ],
    "StateBinning": [
        ("n_bins", lambda: StateBinning((0.0, 0.0), (1.0, 1.0), (0, 2))),
        ("low", lambda: StateBinning((NAN, 0.0), (1.0, 1.0), 2)),
    ],
    "StateBinning.edges": [
        ("dim", lambda: fx.binning.edges(5)),
        ("dim", lambda: fx.binning.edges(-1)),
    ],
    "StateBinning.multi_index": [("states", lambda: fx.binning.multi_index(np.zeros((2, 3))))],
    "StateBinning.index": [("states", lambda: fx.binning.index([[NAN, 0.0]]))],
    "DiscreteConditionalPolicy": [
        ("counts", lambda: DiscreteConditionalPolicy(fx.binning, -np.ones((16, 3)))),
        ("binning", lambda: DiscreteConditionalPolicy(None, np.ones((16, 3)))),
        ("pseudocount", lambda: DiscreteConditionalPolicy(fx.binning, np.ones((16, 3)), -1.0)),
    ],
    "DiscreteConditionalPolicy.fit": [
        ("actions", lambda: DiscreteConditionalPolicy.fit(fx.binning, fx.states, np.full(6, 5), 3)),
        ("n_actions", lambda: DiscreteConditionalPolicy.fit(fx.binning, fx.states, fx.actions, 0)),
    ],
    "DiscreteConditionalPolicy.covered": [("states", lambda: fx.dcp.covered(np.zeros((2, 3))))],
    "DiscreteConditionalPolicy.probabilities": [
        ("states", lambda: fx.dcp.probabilities([[NAN, 0.0]]))
    ],
    "DiscreteConditionalPolicy.sample": [("rng", lambda: fx.dcp.sample(fx.states, None))],
    "sample_categorical": [
        ("probs", lambda: sample_categorical([[0.5, 0.6]], _rng())),
        ("rng", lambda: sample_categorical([[0.5, 0.5]], 1.5)),
    ],
    "softmax": [
        ("logits", lambda: softmax(np.array([[NAN, 0.0]]))),
        ("logits", lambda: softmax("ab")),
    ],
    "log_softmax": [
        ("logits", lambda: log_softmax(np.array([[np.inf, 0.0]]))),
        ("logits", lambda: log_softmax(np.zeros((2, 0)))),
    ],
    # ------------------------------------------------------------------ data
    "Demonstrations": [
        ("actions", lambda: Demonstrations(fx.states, np.full(6, 9))),
        ("n_actions", lambda: Demonstrations(fx.states, fx.actions, 0)),
        ("states", lambda: Demonstrations(np.full((6, 2), NAN), fx.actions)),
        ("episode", lambda: Demonstrations(fx.states, fx.actions, 3, np.full(6, 0.5))),
        ("episode", lambda: Demonstrations(fx.states, fx.actions, 3, np.full(6, -1))),
    ],
    "Demonstrations.append": [
        ("states", lambda: fx.D.append(np.zeros((2, 3)), [0, 0])),
        ("episode", lambda: fx.D.append(np.zeros((2, 2)), [0, 0], [0])),
    ],
    "Demonstrations.subset": [
        ("index", lambda: fx.D.subset([100])),
        ("index", lambda: fx.D.subset("a")),
    ],
    "demonstration_arrays": [
        ("D", lambda: demonstration_arrays([1, 2])),
        ("D", lambda: demonstration_arrays((np.zeros((0, 2)), np.zeros(0, dtype=int)))),
    ],
    "Trajectories": [
        (
            "states",
            lambda: Trajectories(
                np.full((1, 3, 2), NAN),
                np.zeros((1, 2), int),
                np.ones((1, 2), bool),
                np.zeros((1, 2)),
            ),
        ),
        (
            "actions",
            lambda: Trajectories(
                np.zeros((1, 3, 2)), np.zeros((1, 3), int), np.ones((1, 2), bool), np.zeros((1, 2))
            ),
        ),
        (
            "rewards",
            lambda: Trajectories(
                np.zeros((1, 3, 2)),
                np.zeros((1, 2), int),
                np.ones((1, 2), bool),
                np.full((1, 2), NAN),
            ),
        ),
        (
            "active",
            lambda: Trajectories(
                np.zeros((1, 3, 2)), np.zeros((1, 2), int), np.ones((1, 2)), np.zeros((1, 2))
            ),
        ),
    ],
    "Trajectories.demonstrations": [("n_actions", lambda: fx.traj.demonstrations(0))],
    "Trajectories.select": [
        ("rows", lambda: fx.traj.select([0, 5])),
        ("rows", lambda: fx.traj.select(np.ones(3, dtype=bool))),
        ("rows", lambda: fx.traj.select("first")),
    ],
    "rollout": [
        ("m", lambda: rollout(fx.car, _expert_act, fx.car.valley_start, 0, 5, _rng())),
        ("act", lambda: rollout(fx.car, None, fx.car.valley_start, 2, 5, _rng())),
        ("rng", lambda: rollout(fx.car, _expert_act, fx.car.valley_start, 2, 5, None)),
        ("b", lambda: rollout(fx.car, _expert_act, np.zeros((3, 3)), 3, 5, _rng())),
        ("problem", lambda: rollout(object(), _expert_act, fx.car.valley_start, 2, 5, _rng())),
    ],
    # ------------------------------------------------------------------ behavioral cloning
    "BehavioralCloning": [
        ("alpha", lambda: BehavioralCloning(0.0, 2, fx.policy.grad_log_pi)),
        ("k_max", lambda: BehavioralCloning(0.1, 0, fx.policy.grad_log_pi)),
        ("grad_log_pi", lambda: BehavioralCloning(0.1, 2, None)),
    ],
    "BehavioralCloning.iterates": [
        ("theta", lambda: next(fx.bc.iterates(fx.D, np.full((3, 7), NAN))))
    ],
    "BehavioralCloning.optimize": [
        ("D", lambda: fx.bc.optimize("abc", fx.theta)),
        ("theta", lambda: fx.bc.optimize(fx.D, np.full((3, 7), NAN))),
    ],
    "CostSensitiveClassification": [
        ("cost", lambda: CostSensitiveClassification(0.1, 2, fx.policy, np.ones((2, 3)))),
        ("policy", lambda: CostSensitiveClassification(0.1, 2, None, np.ones((3, 3)))),
    ],
    "CostSensitiveClassification.costs": [
        ("actions", lambda: fx.csc.costs(fx.states, np.full(6, 5))),
        ("actions", lambda: fx.csc.costs(fx.states, [0, 1])),
        ("states", lambda: fx.csc.costs([[NAN, 0.0]], [0])),
    ],
    "CostSensitiveClassification.expected_cost": [
        ("theta", lambda: fx.csc.expected_cost(fx.D, np.full((3, 7), NAN))),
    ],
    "CostSensitiveClassification.optimize": [("D", lambda: fx.csc.optimize(None, fx.theta))],
    "CostSensitiveClassification.iterates": [
        ("theta", lambda: next(fx.csc.iterates(fx.D, np.full((3, 7), NAN)))),
    ],
    "DiscreteBayesianNetwork": [
        ("names", lambda: DiscreteBayesianNetwork((), (), {})),
        ("cardinalities", lambda: DiscreteBayesianNetwork(("a",), (0,), {})),
        ("parents", lambda: DiscreteBayesianNetwork(("a",), (2,), {"b": ()})),
    ],
    "DiscreteBayesianNetwork.card": [("name", lambda: fx.bn.card("zzz"))],
    "DiscreteBayesianNetwork.n_parameters": [("variables", lambda: fx.bn.n_parameters(["zzz"]))],
    "DiscreteBayesianNetwork.fit": [
        ("data", lambda: fx.bn.fit(np.zeros((3, 5), int))),
        ("pseudocount", lambda: fx.bn.fit(np.zeros((3, 2), int), -1.0)),
    ],
    "DiscreteBayesianNetwork.conditional": [
        ("query", lambda: fx.bn.conditional(["zzz"], {})),
        ("evidence", lambda: fx.bn.conditional(["a"], {"s": 7})),
    ],
    "DiscreteBayesianNetwork.sample": [
        ("n", lambda: fx.bn.sample(_rng(), 0)),
        ("rng", lambda: fx.bn.sample(None, 2)),
    ],
    # ------------------------------------------------------------------ DAgger and SMILe
    "DataSetAggregation": [
        ("k_max", lambda: fx.dagger_with(k_max=0)),
        ("beta", lambda: fx.dagger_with(beta=2.0)),
        ("expert", lambda: fx.dagger_with(expert=None)),
        ("b", lambda: fx.dagger_with(b=np.zeros((3, 3)))),
        ("bc", lambda: fx.dagger_with(bc=None)),
        ("problem", lambda: fx.dagger_with(problem="car")),
    ],
    "DataSetAggregation.mixing": [
        ("k", lambda: fx.dagger_with(beta=GeometricMixing(0.5)).mixing(0)),
        ("k", lambda: fx.dagger.mixing(0)),
    ],
    "DataSetAggregation.initial_data": [
        ("D", lambda: fx.dagger.initial_data((np.zeros((2, 3)), np.zeros(2, dtype=int)))),
        ("D", lambda: fx.dagger.initial_data("abc")),
    ],
    "DataSetAggregation.iterates": [
        ("D", lambda: next(fx.dagger.iterates("abc", fx.theta, _rng()))),
        ("theta", lambda: next(fx.dagger.iterates(fx.D, np.full((3, 7), NAN), _rng()))),
        ("rng", lambda: next(fx.dagger.iterates(fx.D, fx.theta, 3.0))),
    ],
    "DataSetAggregation.optimize": [("rng", lambda: fx.dagger.optimize(fx.D, fx.theta, None))],
    "GeometricMixing": [("p", lambda: GeometricMixing(1.0)), ("p", lambda: GeometricMixing(NAN))],
    "SMILe": [
        ("beta", lambda: fx.smile_with(beta=0.0)),
        ("indexing", lambda: fx.smile_with(indexing="neither")),
        ("m", lambda: fx.smile_with(m=0)),
        ("policy", lambda: fx.smile_with(policy=None)),
    ],
    "SMILe.mixture": [
        ("thetas", lambda: fx.smile.mixture([np.full((3, 7), NAN)])),
    ],
    "SMILe.iterates": [
        ("theta", lambda: next(fx.smile.iterates(np.full((3, 7), NAN), _rng()))),
        ("rng", lambda: next(fx.smile.iterates(fx.theta, None))),
    ],
    "SMILe.optimize": [("rng", lambda: fx.smile.optimize(fx.theta, "rng"))],
    "MixedPolicy": [
        ("weights", lambda: MixedPolicy(fx.policy, (fx.theta,), [0.5])),
        ("expert_probability", lambda: MixedPolicy(fx.policy, (fx.theta,), [1.0], 2.0)),
        ("expert", lambda: MixedPolicy(fx.policy, (fx.theta,), [1.0], 0.5, None)),
        ("thetas", lambda: MixedPolicy(fx.policy, fx.theta, [1.0])),
    ],
    "MixedPolicy.smile": [
        ("beta", lambda: MixedPolicy.smile(fx.policy, [fx.theta], 0.0, mountain_car_expert))
    ],
    "MixedPolicy.learned": [
        ("Ps", lambda: MixedPolicy.learned(fx.policy, [0.3, 0.3], [fx.theta, fx.theta])),
    ],
    "MixedPolicy.act_with_sources": [
        ("rng", lambda: fx.learned.act_with_sources(fx.states, None)),
        ("rng", lambda: fx.mixed.act_with_sources(fx.states, 2.5)),
    ],
    "MixedPolicy.act": [
        ("rng", lambda: fx.learned.act(fx.states, "x")),
        ("states", lambda: fx.mixed.act(np.zeros(2), 0)),
    ],
    "MixedPolicy.probabilities": [("states", lambda: fx.mixed.probabilities([[NAN, 0.0]]))],
    "mixing_probabilities": [
        ("k", lambda: mixing_probabilities(-1, 0.3)),
        ("beta", lambda: mixing_probabilities(2, 1.5)),
        ("indexing", lambda: mixing_probabilities(2, 0.3, "x")),
    ],
    "LabellingWidget": [
        ("states", lambda: LabellingWidget(np.zeros((0, 2)))),
        ("expert", lambda: LabellingWidget(fx.states, expert=3)),
        ("problem", lambda: LabellingWidget(fx.states, problem="car")),
        ("figsize", lambda: LabellingWidget(fx.states, figsize=(-1.0, 3.0))),
        ("dpi", lambda: LabellingWidget(fx.states, dpi=0)),
    ],
    "LabellingWidget.on_done": [("callback", lambda: fx.labelling.on_done(3))],
    "LabellingWidget.label": [("action", lambda: fx.labelling.label(5))],
    "LabellingWidget.demonstrations": [
        ("fallback", lambda: fx.labelling.demonstrations(fallback=3)),
        ("fallback", lambda: fx.labelling.demonstrations(fallback=lambda s: np.full(len(s), 9))),
    ],
    # ------------------------------------------------------------------ discrete MDPs
    "DiscreteMDP": [
        ("T", lambda: DiscreteMDP(np.ones((2, 1, 2)), np.zeros((2, 1)), 0.9)),
        ("R", lambda: DiscreteMDP(fx.T, np.zeros(5), 0.9)),
        ("gamma", lambda: DiscreteMDP(fx.T, fx.R, 1.5)),
        ("b", lambda: DiscreteMDP(fx.T, fx.R, 0.9, [1.0, 1.0, 1.0])),
    ],
    "DiscreteMDP.with_reward": [("R", lambda: fx.mdp.with_reward(np.full((3, 2), NAN)))],
    "DiscreteMDP.lookahead": [
        ("V", lambda: fx.mdp.lookahead(np.zeros(4))),
        ("R", lambda: fx.mdp.lookahead(np.zeros(3), R=np.zeros(2))),
    ],
    "DiscreteMDP.policy_transition": [
        ("pi", lambda: fx.mdp.policy_transition(np.ones((3, 2)))),
        ("pi", lambda: fx.mdp.policy_transition(fx.pi_timed)),
    ],
    "DiscreteMDP.value_iteration": [
        ("horizon", lambda: fx.mdp.value_iteration(horizon=0)),
        ("tol", lambda: fx.mdp.value_iteration(tol=0.0)),
        ("k_max", lambda: fx.mdp.value_iteration(k_max=0)),
        ("R", lambda: fx.mdp.value_iteration(R=np.zeros((2, 2)))),
    ],
    "DiscreteMDP.optimal_policy": [
        ("R", lambda: fx.mdp.optimal_policy(R=np.zeros(4))),
        ("atol", lambda: fx.mdp.optimal_policy(atol=-1.0)),
    ],
    "DiscreteMDP.policy_evaluation": [
        ("pi", lambda: fx.mdp.policy_evaluation(fx.pi_timed)),
        ("horizon", lambda: fx.mdp.policy_evaluation(fx.pi, horizon=0)),
    ],
    "DiscreteMDP.soft_value_iteration": [
        ("horizon", lambda: fx.mdp.soft_value_iteration(horizon=0)),
        ("tol", lambda: fx.mdp.soft_value_iteration(tol=-1.0)),
    ],
    "DiscreteMDP.state_visitations": [
        ("steps", lambda: fx.mdp.state_visitations(fx.pi, -1)),
        ("b", lambda: fx.mdp.state_visitations(fx.pi, 2, b=[1.0, 0.5, 0.0])),
    ],
    "DiscreteMDP.occupancy_measures": [("pi", lambda: fx.mdp.occupancy_measures(fx.pi))],
    "DiscreteMDP.discounted_visitation": [
        ("depth", lambda: fx.mdp.discounted_visitation(fx.pi, depth=0))
    ],
    "DiscreteMDP.feature_expectations": [
        ("F", lambda: fx.mdp.feature_expectations(fx.pi, np.zeros((3, 2)))),
        ("depth", lambda: fx.mdp.feature_expectations(fx.pi_timed, np.zeros((3, 2, 1)), depth=0)),
    ],
    "DiscreteMDP.sample_next_states": [
        ("states", lambda: fx.mdp.sample_next_states([0.5], [0], _rng())),
        ("actions", lambda: fx.mdp.sample_next_states([0], [9], _rng())),
        ("rng", lambda: fx.mdp.sample_next_states([0], [0], None)),
    ],
    "DiscreteMDP.sample_starts": [("m", lambda: fx.mdp.sample_starts(0, _rng()))],
    "DiscreteMDP.sample_trajectories": [
        ("policy", lambda: fx.mdp.sample_trajectories(np.ones((3, 2)), 2, 3, _rng())),
        ("d", lambda: fx.mdp.sample_trajectories(fx.pi, 2, 0, _rng())),
        ("starts", lambda: fx.mdp.sample_trajectories(fx.pi, 2, 3, _rng(), starts=[0, 0, 0])),
    ],
    "soft_value_iteration": [
        ("T", lambda: soft_value_iteration(np.ones((3, 2, 3)), fx.R, 0.9, 3)),
        ("R", lambda: soft_value_iteration(fx.T, np.zeros((2, 3)), 0.9, 3)),
        ("gamma", lambda: soft_value_iteration(fx.T, fx.R, 0.0, 3)),
        ("horizon", lambda: soft_value_iteration(fx.T, fx.R, 0.9, 0)),
    ],
    "occupancy_measures": [
        ("pi", lambda: occupancy_measures(fx.T, fx.pi, np.full(3, 1 / 3), 0.9)),
        ("b", lambda: occupancy_measures(fx.T, fx.pi_timed, np.ones(3), 0.9)),
        ("gamma", lambda: occupancy_measures(fx.T, fx.pi_timed, np.full(3, 1 / 3), NAN)),
    ],
    "DiscreteTrajectories": [
        (
            "states",
            lambda: DiscreteTrajectories(
                np.zeros((2, 3), int), np.zeros((2, 3), int), np.zeros((2, 3))
            ),
        ),
        (
            "rewards",
            lambda: DiscreteTrajectories(
                np.zeros((2, 4), int), np.zeros((2, 3), int), np.full((2, 3), NAN)
            ),
        ),
        (
            "states",
            lambda: DiscreteTrajectories(
                np.full((2, 4), 0.5), np.zeros((2, 3), int), np.zeros((2, 3))
            ),
        ),
        (
            "actions",
            lambda: DiscreteTrajectories(
                np.zeros((2, 4), int), np.full((2, 3), -1), np.zeros((2, 3))
            ),
        ),
    ],
    "DiscreteTrajectories.discounted_returns": [
        ("gamma", lambda: fx.dtraj.discounted_returns(2.0))
    ],
    "DynamicProgrammingRL": [
        ("problem", lambda: DynamicProgrammingRL("mdp", fx.mdp_beta)),
        ("beta", lambda: DynamicProgrammingRL(fx.mdp, None)),
        ("tol", lambda: DynamicProgrammingRL(fx.mdp, fx.mdp_beta, tol=0.0)),
        ("horizon", lambda: DynamicProgrammingRL(fx.mdp, fx.mdp_beta, horizon=0)),
    ],
    "DynamicProgrammingRL.reward": [("phi", lambda: fx.dprl.reward(np.zeros(99)))],
    "TabularPolicy": [
        ("n_states", lambda: TabularPolicy(0, 2)),
        ("n_actions", lambda: TabularPolicy(2, 1.5)),
    ],
    "TabularPolicy.table": [("theta", lambda: fx.tabular.table(np.ones((3, 2))))],
    "TabularPolicy.probability": [
        ("actions", lambda: fx.tabular.probability(fx.pi, [9], [0])),
        ("states", lambda: fx.tabular.probability(fx.pi, [0], [99])),
    ],
    "feature_table": [
        ("beta", lambda: feature_table(None, 3, 2)),
        ("n_states", lambda: feature_table(fx.mdp_beta, -1, 2)),
        ("n_features", lambda: feature_table(fx.mdp_beta, 3, 2, n_features=7)),
    ],
    "greedy_policy": [
        ("Q", lambda: greedy_policy(np.zeros(3))),
        ("atol", lambda: greedy_policy(np.zeros((3, 2)), atol=NAN)),
    ],
    "HexWorld": [
        ("p_intended", lambda: HexWorld(p_intended=2.0)),
        ("hexes", lambda: HexWorld(hexes=())),
        ("special", lambda: HexWorld(special={(99, 99): 1.0})),
        ("gamma", lambda: HexWorld(gamma=0.0)),
    ],
    "HexWorld.straight_line": [("gamma", lambda: HexWorld.straight_line(gamma=2.0))],
    "HexWorld.state_index": [("hex_", lambda: fx.hexworld.state_index((99, 99)))],
    "GridWorld": [
        ("terrain", lambda: GridWorld(np.zeros((2, 2)), [0.0])),
        ("phi_true", lambda: GridWorld(np.zeros((2, 2), int), [NAN])),
        ("p_intended", lambda: GridWorld(np.zeros((2, 2), int), [0.0], p_intended=-0.1)),
    ],
    "GridWorld.random": [
        ("n_rows", lambda: GridWorld.random(0, 3)),
        ("block", lambda: GridWorld.random(4, 4, block=0)),
        ("rng", lambda: GridWorld.random(4, 4, rng="seed")),
    ],
    "GridWorld.beta": [("states", lambda: fx.grid.beta([99], [0]))],
    "ForkedTrail": [
        ("branch_length", lambda: ForkedTrail(branch_length=0)),
        ("forks", lambda: ForkedTrail(forks=())),
        ("phi_true", lambda: ForkedTrail(phi_true=(1.0, 2.0, 3.0))),
    ],
    "ForkedTrail.beta": [("states", lambda: fx.trail.beta([999], [0]))],
    "ForkedTrail.fork_policy": [("choices", lambda: fx.trail.fork_policy([2, 2]))],
    "LaneChange": [
        ("n_lanes", lambda: LaneChange(n_lanes=4)),
        ("phi_true", lambda: LaneChange(phi_true=[NAN, 0])),
    ],
    "LaneChange.beta": [
        ("states", lambda: fx.lane.beta([9], [0])),
        ("actions", lambda: fx.lane.beta([0], [7])),
    ],
    "LaneChange.lane_change_counts": [
        ("depth", lambda: fx.lane.lane_change_counts(fx.lane.right_only(), 0)),
        ("pi", lambda: fx.lane.lane_change_counts(np.ones((3, 3)), 5)),
    ],
    "hex_margin_features": [("world", lambda: hex_margin_features("hex world"))],
    # ------------------------------------------------------------------ IRL
    "InverseReinforcementLearning": [
        ("problem", lambda: fx.irl_with(problem="trail")),
        ("mu_E", lambda: fx.irl_with(mu_E=[NAN, 0.0])),
        ("epsilon", lambda: fx.irl_with(epsilon=-1.0)),
        ("d", lambda: fx.irl_with(d=0)),
        ("beta", lambda: fx.irl_with(mu_E=[1.0, 1.0, 1.0])),
    ],
    "InverseReinforcementLearning.feature_expectations": [
        ("rng", lambda: fx.irl_rollouts.feature_expectations(fx.trail_theta, rng=None)),
        ("theta", lambda: fx.irl.feature_expectations(2 * fx.trail_theta)),
    ],
    "InverseReinforcementLearning.calc_weighting": [
        ("mus", lambda: fx.irl.calc_weighting([[NAN, 0.0]]))
    ],
    "InverseReinforcementLearning.calc_policy_mixture": [
        ("mus", lambda: fx.irl.calc_policy_mixture(np.zeros((2, 3)))),
    ],
    "InverseReinforcementLearning.optimize": [
        ("rng", lambda: fx.irl_rollouts.optimize(fx.trail_theta, None)),
        ("theta", lambda: fx.irl.optimize(np.full_like(fx.trail_theta, NAN))),
    ],
    "InverseReinforcementLearning.iterates": [
        ("rng", lambda: next(fx.irl_rollouts.iterates(fx.trail_theta, 2.5))),
        ("theta", lambda: next(fx.irl.iterates(np.ones((2, 2))))),
    ],
    "calc_weighting": [
        ("mu_E", lambda: calc_weighting([NAN], [[0.0]])),
        ("mus", lambda: calc_weighting([1.0, 0.0], [[1.0, 0.0, 0.0]])),
    ],
    "calc_policy_mixture": [
        ("mu_E", lambda: calc_policy_mixture([], [[0.0]])),
        ("mus", lambda: calc_policy_mixture([1.0, 0.0], [])),
    ],
    "empirical_feature_expectations": [
        ("D", lambda: empirical_feature_expectations("D", fx.mdp_beta, 0.9)),
        ("beta", lambda: empirical_feature_expectations(fx.dtraj, None, 0.9)),
        ("gamma", lambda: empirical_feature_expectations(fx.dtraj, fx.mdp_beta, NAN)),
    ],
    "MaximumEntropyIRL": [
        ("alpha", lambda: fx.maxent_with(alpha=0.0)),
        ("RL", lambda: fx.maxent_with(RL=None)),
        ("b", lambda: fx.maxent_with(b=np.ones(8))),
        ("problem", lambda: fx.maxent_with(problem=None)),
        ("l2", lambda: fx.maxent_with(l2=-1.0)),
        ("finite_horizon", lambda: fx.maxent_with(finite_horizon=True, rescale_visitation=False)),
    ],
    "MaximumEntropyIRL.trajectories": [("D", lambda: fx.maxent.trajectories("D"))],
    "MaximumEntropyIRL.policy_table": [
        ("theta", lambda: fx.maxent.policy_table(np.full((8, 6), NAN)))
    ],
    "MaximumEntropyIRL.reward_gradients": [
        ("phi", lambda: fx.maxent.reward_gradients([0.0, 1.0])),
        ("phi", lambda: fx.maxent.reward_gradients(np.full(7, NAN))),
    ],
    "MaximumEntropyIRL.discounted_state_visitations": [
        ("theta", lambda: fx.maxent.discounted_state_visitations(np.ones((8, 6)))),
    ],
    "MaximumEntropyIRL.expert_terms": [
        ("D", lambda: fx.maxent.expert_terms("D", fx.hex_phi)),
        ("phi", lambda: fx.maxent.expert_terms(fx.hex_D, [0.0, 1.0])),
    ],
    "MaximumEntropyIRL.gradient": [
        ("phi", lambda: fx.maxent.gradient(fx.hex_D, [NAN] * 7, fx.hex_theta)),
        ("D", lambda: fx.maxent.gradient([], fx.hex_phi, fx.hex_theta)),
        ("theta", lambda: fx.maxent.gradient(fx.hex_D, fx.hex_phi, np.ones((8, 6)))),
    ],
    "MaximumEntropyIRL.expert_visitation": [("D", lambda: fx.maxent.expert_visitation([]))],
    "MaximumEntropyIRL.causal_log_likelihood": [
        (
            "D",
            lambda: fx.maxent.causal_log_likelihood(
                (np.zeros((1, 2), int), np.full((1, 2), 9)), fx.hex_theta
            ),
        ),
        ("theta", lambda: fx.maxent.causal_log_likelihood(fx.hex_D, np.ones((8, 6)))),
    ],
    "MaximumEntropyIRL.causal_log_likelihood_gradient": [
        (
            "finite_horizon",
            lambda: fx.maxent.causal_log_likelihood_gradient(fx.hex_D, fx.hex_phi, fx.hex_theta),
        ),
    ],
    "MaximumEntropyIRL.objective": [
        ("phi", lambda: fx.maxent.objective(fx.hex_D, [NAN] * 7, fx.hex_theta))
    ],
    "MaximumEntropyIRL.iterates": [
        ("phi", lambda: next(fx.maxent.iterates(fx.hex_D, [NAN], fx.hex_theta)))
    ],
    "MaximumEntropyIRL.optimize": [
        ("phi", lambda: fx.maxent.optimize(fx.hex_D, "phi", fx.hex_theta))
    ],
    "enumerate_trajectories": [
        ("start", lambda: enumerate_trajectories(fx.trail.dense_T(), 999, 2)),
        ("horizon", lambda: enumerate_trajectories(fx.trail.dense_T(), 0, 0)),
        ("T", lambda: enumerate_trajectories(fx.T, 0, 2)),
    ],
    # ------------------------------------------------------------------ GAIL, trust region
    "GAIL": [
        ("d", lambda: GAIL(fx.car, fx.car.valley_start, 0, 2, fx.policy)),
        ("inputs", lambda: GAIL(fx.car, fx.car.valley_start, 5, 2, fx.policy, inputs="pairs")),
        (
            "discriminator",
            lambda: GAIL(
                fx.car, fx.car.valley_start, 5, 2, fx.policy, discriminator=Discriminator(5)
            ),
        ),
        ("gamma", lambda: GAIL(fx.car, fx.car.valley_start, 5, 2, fx.policy, gamma=2.0)),
        ("problem", lambda: GAIL("car", fx.car.valley_start, 5, 2, fx.policy)),
        ("b", lambda: GAIL(fx.car, "b", 5, 2, fx.policy)),
    ],
    "GAIL.act": [("theta", lambda: fx.gail.act(np.zeros(3)))],
    "GAIL.simulate": [
        ("rng", lambda: fx.gail.simulate(fx.theta, None)),
        ("theta", lambda: fx.gail.simulate(np.full((3, 7), NAN), _rng())),
    ],
    "GAIL.advantages": [
        ("rewards", lambda: fx.gail.advantages(fx.gail_D, np.zeros((1, 1)))),
        ("rewards", lambda: fx.gail.advantages(fx.gail_D, np.full((2, 8), NAN))),
        ("trajectories", lambda: fx.gail.advantages("tau", np.zeros((2, 8)))),
    ],
    "GAIL.optimize": [
        ("rng", lambda: fx.gail.optimize(fx.gail_D, fx.theta, rng=None)),
        ("D", lambda: fx.gail.optimize("D", fx.theta, rng=_rng())),
        ("theta", lambda: fx.gail.optimize(fx.gail_D, np.full((3, 7), NAN), rng=_rng())),
        ("phi", lambda: fx.gail.optimize(fx.gail_D, fx.theta, phi=np.zeros(3), rng=_rng())),
    ],
    "GAIL.iterates": [
        ("rng", lambda: next(fx.gail.iterates(fx.gail_D, fx.theta, rng=0.5))),
        ("D", lambda: next(fx.gail.iterates(fx.gail_D.visited_states(), fx.theta, rng=_rng()))),
        ("theta", lambda: next(fx.gail.iterates(fx.gail_D, np.zeros((3, 6)), rng=_rng()))),
    ],
    "Discriminator": [
        ("n_inputs", lambda: Discriminator(0)),
        ("n_hidden", lambda: Discriminator(3, -1)),
    ],
    "Discriminator.initial_phi": [
        ("rng", lambda: Discriminator(3, 2).initial_phi(None)),
        ("scale", lambda: Discriminator(3, 2).initial_phi(_rng(), scale=0.0)),
    ],
    "Discriminator.check_phi": [("phi", lambda: fx.disc.check_phi(np.zeros(99)))],
    "Discriminator.logits": [
        ("X", lambda: fx.disc.logits(fx.phi, np.full((2, 3), NAN))),
        ("phi", lambda: fx.disc.logits(np.zeros(2), fx.X)),
    ],
    "Discriminator.probability": [("phi", lambda: fx.disc.probability([NAN] * 4, fx.X))],
    "Discriminator.log_probabilities": [
        ("X", lambda: fx.disc.log_probabilities(fx.phi, np.zeros(3)))
    ],
    "Discriminator.objective": [
        ("X_policy", lambda: fx.disc.objective(fx.phi, np.zeros((0, 3)), fx.X))
    ],
    "Discriminator.gradient": [
        ("X_expert", lambda: fx.disc.gradient(fx.phi, fx.X, np.full((2, 3), NAN)))
    ],
    "Discriminator.accuracy": [
        ("X_policy", lambda: fx.disc.accuracy(fx.phi, np.zeros((2, 99)), fx.X)),
        ("X_policy", lambda: fx.disc.accuracy(fx.phi, np.zeros((0, 3)), fx.X)),
    ],
    "Discriminator.train": [
        ("alpha", lambda: fx.disc.train(fx.phi, fx.X, fx.X, 0.0, 2)),
        ("k_max", lambda: fx.disc.train(fx.phi, fx.X, fx.X, 0.1, -1)),
        ("X_expert", lambda: fx.disc.train(fx.phi, fx.X, np.zeros((0, 3)), 0.1, 1)),
    ],
    "StateActionPairs": [
        ("psi", lambda: StateActionPairs(psi=3)),
        ("n_features", lambda: StateActionPairs(n_features=0)),
    ],
    "StateActionPairs.pair_inputs": [
        ("states", lambda: StateActionPairs().pair_inputs(np.zeros(3), [0])),
        ("actions", lambda: StateActionPairs().pair_inputs(fx.states, np.full(6, 9))),
    ],
    "TrajectoryWindows": [
        ("length", lambda: TrajectoryWindows(0)),
        ("psi", lambda: TrajectoryWindows(2, psi=1)),
    ],
    "surrogate_reward": [
        ("discriminator", lambda: surrogate_reward("C", fx.phi, fx.X)),
        ("X", lambda: surrogate_reward(fx.disc, fx.phi, np.zeros((2, 5)))),
    ],
    "action_switch_rate": [("trajectories", lambda: action_switch_rate("tau"))],
    "TrustRegionUpdate": [
        ("epsilon", lambda: TrustRegionUpdate(epsilon=0.0)),
        ("alpha", lambda: TrustRegionUpdate(alpha=1.0)),
        ("damping", lambda: TrustRegionUpdate(damping=-1.0)),
    ],
    "TrustRegionUpdate.natural_gradient": [
        (
            "actions",
            lambda: fx.tru.natural_gradient(fx.policy, fx.theta, fx.states, np.full(6, 9), fx.adv),
        ),
        (
            "lam",
            lambda: fx.tru.natural_gradient(
                fx.policy, fx.theta, fx.states, fx.actions, fx.adv, lam=-1.0
            ),
        ),
    ],
    "TrustRegionUpdate.fisher_matrix": [
        ("states", lambda: fx.tru.fisher_matrix(fx.policy, fx.theta, np.zeros(3))),
        ("policy", lambda: fx.tru.fisher_matrix(None, fx.theta, fx.states)),
    ],
    "TrustRegionUpdate.update": [
        ("policy", lambda: fx.tru.update(None, fx.theta, fx.states, fx.actions, fx.adv)),
        (
            "advantages",
            lambda: fx.tru.update(fx.policy, fx.theta, fx.states, fx.actions, np.full(6, NAN)),
        ),
    ],
    "conjugate_gradient": [
        ("Av", lambda: conjugate_gradient(None, [1.0])),
        ("b", lambda: conjugate_gradient(lambda v: v, [NAN])),
        ("k_max", lambda: conjugate_gradient(lambda v: v, [1.0], k_max=0)),
        ("tol", lambda: conjugate_gradient(lambda v: v, [1.0], tol=-1.0)),
    ],
    # ------------------------------------------------------------------ Exercise 18.5
    "elevator_features": [("floors", lambda: elevator_features([NAN]))],
    # ------------------------------------------------------------------ Gymnasium
    "GymnasiumProblem": [
        ("env", lambda: GymnasiumProblem(3)),
        ("env", lambda: GymnasiumProblem("NoSuchEnvironment-v9")),
    ],
    "GymnasiumProblem.make_env": [("sutton", lambda: fx.cartpole.make_env(sutton=1))],
    "GymnasiumProblem.is_terminal": [("states", lambda: fx.cartpole.is_terminal(np.zeros((2, 3))))],
    "GymnasiumProblem.step": [("actions", lambda: fx.cartpole.step(fx.cp_states, [5, 5, 5]))],
    "GymnasiumProblem.transition": [
        ("rng", lambda: fx.cartpole.transition(fx.cp_states, [0, 1, 0], None))
    ],
    "GymnasiumProblem.reward": [("actions", lambda: fx.cartpole.reward(fx.cp_states, [0]))],
    "GymnasiumProblem.initial_states": [("m", lambda: fx.cartpole.initial_states(_rng(), 0))],
    "GymnasiumProblem.reset_states": [("seeds", lambda: fx.cartpole.reset_states([-1]))],
    "GymnasiumProblem.state_of": [("env", lambda: fx.cartpole.state_of("env"))],
    "GymnasiumAgent": [
        ("policy", lambda: GymnasiumAgent(3)),
        ("rng", lambda: GymnasiumAgent(cartpole_expert, rng=3.0)),
        ("theta", lambda: GymnasiumAgent(fx.cp_policy, np.zeros((3, 5)))),
    ],
    "GymnasiumAgent.probabilities": [
        ("observation", lambda: fx.agent.probabilities(np.zeros((2, 4))))
    ],
    "GymnasiumAgent.act": [("observation", lambda: fx.agent.act([NAN] * 4))],
    "gymnasium_episodes": [
        ("act", lambda: gymnasium_episodes("CartPole-v1", None, [0])),
        ("seeds", lambda: gymnasium_episodes("CartPole-v1", fx.agent, [])),
        ("max_steps", lambda: gymnasium_episodes("CartPole-v1", fx.agent, [0], max_steps=0)),
        ("env", lambda: gymnasium_episodes(3, fx.agent, [0])),
    ],
    "check_against_gymnasium": [
        ("problem", lambda: check_against_gymnasium("CartPole-v1", [0], _rng())),
        ("seeds", lambda: check_against_gymnasium(fx.cartpole, "0", _rng())),
        ("rng", lambda: check_against_gymnasium(fx.cartpole, [0], None)),
    ],
    "cartpole_expert": [("states", lambda: cartpole_expert(np.zeros((2, 2))))],
    "cartpole_features": [("states", lambda: cartpole_features([[NAN] * 4]))],
    # ------------------------------------------------------------------ files and widgets
    "save_demonstrations": [
        ("path", lambda: save_demonstrations(fx.tmp / "d.txt", fx.D)),
        ("D", lambda: save_demonstrations(fx.tmp / "d.csv", "abc")),
        ("state_names", lambda: save_demonstrations(fx.tmp / "d.csv", fx.D, ["x"])),
        ("n_actions", lambda: save_demonstrations(fx.tmp / "d.csv", fx.D, n_actions=0)),
    ],
    "load_demonstrations": [
        ("path", lambda: load_demonstrations(fx.tmp / "d.txt")),
        ("n_actions", lambda: load_demonstrations(fx.csv_file, n_actions=0)),
        ("state_dim", lambda: load_demonstrations(fx.csv_file, state_dim=0)),
        ("state_names", lambda: load_demonstrations(fx.csv_file, state_names=["x", "x"])),
    ],
    "DrivingWidget": [
        ("max_steps", lambda: DrivingWidget(max_steps=0)),
        ("start", lambda: DrivingWidget(start=(5.0, 0.0))),
        ("rng", lambda: DrivingWidget(rng=3.0)),
        ("path", lambda: DrivingWidget(path="")),
        ("problem", lambda: DrivingWidget(problem="car")),
    ],
    "DrivingWidget.press": [("action", lambda: fx.driving.press(5))],
    "DrivingWidget.drive": [("actions", lambda: fx.driving.drive([7]))],
    "DrivingWidget.drive_with": [
        ("policy", lambda: fx.driving.drive_with(3)),
        ("max_steps", lambda: fx.driving.drive_with(mountain_car_expert, 0)),
    ],
    "DrivingWidget.save": [("path", lambda: fx.driving.save(fx.tmp / "drive.txt"))],
}

# Entries that take no argument at all, so there is no bad input to give them (the walk checks
# that each really has no parameter besides self / cls).
NO_INPUT = {
    # zero-argument functions and alternative constructors
    "elevator_policies",
    "book_style",
    "MountainCar.gymnasium",
    # read-only views and conversions of an object already validated at construction
    "SoftmaxPolicy.initial_theta",
    "StateBinning.centers",
    "DiscreteConditionalPolicy.sampler",
    "Trajectories.visited_states",
    "Trajectories.taken_actions",
    "Trajectories.episodes",
    "Demonstrations.trajectories",
    "DiscreteBayesianNetwork.joint",
    "DiscreteMDP.dense_T",
    "DiscreteMDP.to_sparse",
    "DiscreteMDP.to_dense",
    "DiscreteTrajectories.pairs",
    "TabularPolicy.uniform",
    "HexWorld.special_states",
    "HexWorld.centers",
    "HexWorld.tile_features",
    "GridWorld.features",
    "ForkedTrail.all_fork_policies_mu",
    "LaneChange.right_only",
    "LaneChange.left_only",
    "StateActionPairs.absorbing_input",
    # widget buttons and views (state changes without arguments)
    "LabellingWidget.undo",
    "LabellingWidget.agreement",
    "LabellingWidget.render_png",
    "DrivingWidget.demonstrations",
    "DrivingWidget.trace",
    "DrivingWidget.new_run",
    "DrivingWidget.clear",
    "DrivingWidget.hold_redraw",
    "DrivingWidget.figure",
}

CASES.update(
    {
        # ------------------------------------------------------------------ Sections 18.7 and 18.8
        "MountainCarGrid": [
            ("n_x", lambda: MountainCarGrid(n_x=1)),
            ("gamma", lambda: MountainCarGrid(gamma=1.0)),
            ("car", lambda: MountainCarGrid(car="car")),
            ("noise_std", lambda: MountainCarGrid(noise_std=-1.0)),
        ],
        "MountainCarGrid.cells": [("states", lambda: fx.car_grid.cells(np.zeros(2)))],
        "MountainCarGrid.cell_distribution": [
            ("states", lambda: fx.car_grid.cell_distribution(np.zeros((0, 2))))
        ],
        "MountainCarGrid.valley_distribution": [("n", lambda: fx.car_grid.valley_distribution(0))],
        "MountainCarGrid.optimal_policy": [("R", lambda: fx.car_grid.optimal_policy(np.zeros(3)))],
        "MountainCarGrid.expected_steps": [
            ("horizon", lambda: fx.car_grid.expected_steps(fx.grid_table, horizon=0)),
            ("table", lambda: fx.car_grid.expected_steps(np.ones((2, 2)))),
        ],
        "MountainCarGrid.trajectories": [
            ("tau", lambda: fx.car_grid.trajectories("tau")),
            ("fill_action", lambda: fx.car_grid.trajectories(fx.traj, fill_action=5)),
            ("d", lambda: fx.car_grid.trajectories(fx.traj, d=99)),
        ],
        "MountainCarGrid.tile_features": [("n_tiles_x", lambda: fx.car_grid.tile_features(0))],
        "grid_act": [
            ("grid", lambda: grid_act("grid", fx.grid_table)),
            ("table", lambda: grid_act(fx.car_grid, np.ones((2, 2)))),
        ],
        "rollout_assigned": [
            ("acts", lambda: rollout_assigned(fx.car, [], [0], fx.states[:1], 5, _rng())),
            (
                "assignment",
                lambda: rollout_assigned(fx.car, [_expert_act], [3], fx.states[:1], 5, _rng()),
            ),
            (
                "starts",
                lambda: rollout_assigned(fx.car, [_expert_act], [0], [[NAN, 0.0]], 5, _rng()),
            ),
        ],
        "rollout_mixture": [
            (
                "lam",
                lambda: rollout_mixture(
                    fx.car, [_expert_act], [0.5], fx.car.valley_start, 2, 5, _rng()
                ),
            ),
            (
                "m",
                lambda: rollout_mixture(
                    fx.car, [_expert_act], [1.0], fx.car.valley_start, 0, 5, _rng()
                ),
            ),
        ],
    }
)
NO_INPUT |= {"MountainCarGrid.sample_points"}

# The summary's result records (Section 18.7) check their fields too.
CASES.update(
    {
        "as_rng": [
            ("rng", lambda: as_rng(None)),
            ("rng", lambda: as_rng(-1)),
            ("rng", lambda: as_rng(np.random.RandomState(0))),
        ],
        "save_figure": [
            ("fig", lambda: save_figure("fig", "example-18.1", "c")),
            ("label", lambda: save_figure(_a_figure(), "Example 18.1", "c")),
            ("caption", lambda: save_figure(_a_figure(), "example-18.1", " ")),
        ],
    }
)


# The network policy and classifier cloning (issue 13), registered once they are exported.
def _mlp():
    from chapter18.policies.mlp import MLPPolicy

    return MLPPolicy(mountain_car_features, 3, 7, (4,))


def _cloning(**kw):
    from sklearn.linear_model import LogisticRegression

    from chapter18.algorithms.classifier_cloning import ClassifierCloning

    return ClassifierCloning(kw.pop("estimator", LogisticRegression()), **kw)


if "MLPPolicy" in chapter18.__all__:
    _theta47 = np.zeros(47)
    CASES.update(
        {
            "MLPPolicy": [
                ("hidden", lambda: type(_mlp())(mountain_car_features, 3, 7, (0,))),
                ("hidden", lambda: type(_mlp())(mountain_car_features, 3, 7, "4")),
                ("n_features", lambda: type(_mlp())(mountain_car_features, 3, 0)),
            ],
            "MLPPolicy.initial_theta": [("rng", lambda: _mlp().initial_theta(None))],
            "MLPPolicy.check_theta": [("theta", lambda: _mlp().check_theta(np.zeros(3)))],
            "MLPPolicy.weights": [("theta", lambda: _mlp().weights(np.zeros(3)))],
            "MLPPolicy.feature_matrix": [("states", lambda: _mlp().feature_matrix(np.zeros(2)))],
            "MLPPolicy.logits": [("theta", lambda: _mlp().logits(np.full(47, NAN), fx.states))],
            "MLPPolicy.log_probabilities": [
                ("states", lambda: _mlp().log_probabilities(_theta47, [[NAN, 0.0]]))
            ],
            "MLPPolicy.probabilities": [
                ("theta", lambda: _mlp().probabilities(np.zeros((3, 7)), fx.states))
            ],
            "MLPPolicy.sample": [("rng", lambda: _mlp().sample(_theta47, fx.states, None))],
            "MLPPolicy.sampler": [("theta", lambda: _mlp().sampler(np.zeros(2)))],
            "MLPPolicy.log_likelihood": [
                ("actions", lambda: _mlp().log_likelihood(_theta47, fx.states, np.full(6, 3)))
            ],
            "MLPPolicy.grad_log_pi": [
                ("actions", lambda: _mlp().grad_log_pi(_theta47, [0], fx.states))
            ],
        }
    )
if "ClassifierCloning" in chapter18.__all__:
    CASES.update(
        {
            "ClassifierCloning": [
                ("estimator", lambda: _cloning(estimator=object())),
                ("features", lambda: _cloning(features=3)),
                ("n_actions", lambda: _cloning(n_actions=0)),
            ],
            "ClassifierCloning.inputs": [("states", lambda: _cloning().inputs(np.zeros(2)))],
            "ClassifierCloning.check_theta": [
                ("theta", lambda: _cloning().check_theta(np.zeros(3)))
            ],
            "ClassifierCloning.optimize": [
                ("D", lambda: _cloning().optimize([1, 2], _cloning().initial_theta())),
                ("theta", lambda: _cloning().optimize(fx.D, np.zeros(3))),
            ],
            "ClassifierCloning.probabilities": [
                (
                    "states",
                    lambda: _cloning().probabilities(_cloning().initial_theta(), [[NAN, 0.0]]),
                )
            ],
            "ClassifierCloning.sampler": [("theta", lambda: _cloning().sampler(None))],
        }
    )
    NO_INPUT |= {"ClassifierCloning.initial_theta"}


# =============================================================================== the walk
def public_entries() -> dict[str, object]:
    """Every public class and function of chapter18, and the public methods each class defines."""
    out: dict[str, object] = {}
    for name in chapter18.__all__:
        obj = getattr(chapter18, name)
        if inspect.isclass(obj):
            out[name] = obj
            fields = (
                {f.name for f in dataclasses.fields(obj)}
                if dataclasses.is_dataclass(obj)
                else set()
            )
            for attr, value in vars(obj).items():
                if attr.startswith("_") or attr in fields:
                    continue
                if isinstance(value, (staticmethod, classmethod)):
                    value = value.__func__
                if inspect.isfunction(value):
                    out[f"{name}.{attr}"] = value
        elif inspect.isfunction(obj):
            out[name] = obj
    return out


ENTRIES = public_entries()


# Public methods whose docstring has no "Book:" line yet, and why it cannot be added here.
# (tests/test_package.py checks the exports; this checks their methods too.)
def test_every_public_entry_cites_the_book():
    missing = sorted(e for e, obj in ENTRIES.items() if "Book:" not in (inspect.getdoc(obj) or ""))
    assert not missing, f"public entries without a 'Book:' line in their docstring: {missing}"


def _takes_no_input(obj) -> bool:
    params = list(inspect.signature(obj).parameters.values())
    return all(p.name in ("self", "cls") for p in params)


def test_every_public_entry_has_a_bad_input_case():
    missing = sorted(e for e in ENTRIES if e not in CASES and e not in NO_INPUT)
    assert not missing, f"public entries without a registered bad-input case: {missing}"


def test_the_registry_names_only_real_entries():
    unknown = sorted((set(CASES) | NO_INPUT) - set(ENTRIES))
    assert not unknown, f"registered entries that are not public: {unknown}"
    assert not set(CASES) & NO_INPUT, "an entry cannot both have cases and take no input"


@pytest.mark.parametrize("entry", sorted(NO_INPUT))
def test_no_input_entries_really_take_none(entry):
    assert entry in ENTRIES
    assert _takes_no_input(ENTRIES[entry]), f"{entry} takes arguments: give it a bad-input case"


def _a_figure():
    from matplotlib.figure import Figure

    return Figure()


def _all_cases():
    for entry, cases in sorted(CASES.items()):
        for i, (arg, call) in enumerate(cases):
            yield pytest.param(entry, arg, call, id=f"{entry}-{arg}-{i}")


@pytest.mark.filterwarnings("error::RuntimeWarning")  # a silent NaN often announces itself so
@pytest.mark.parametrize(("entry", "arg", "call"), list(_all_cases()))
def test_bad_input_is_refused_with_a_message_naming_it(entry, arg, call):
    with pytest.raises((ValueError, TypeError)) as info:
        call()
    message = str(info.value)
    assert re.search(rf"(?<![A-Za-z0-9_]){re.escape(arg)}(?![A-Za-z0-9_])", message), (
        f"{entry}: the message does not name {arg!r}: {type(info.value).__name__}: {message}"
    )
