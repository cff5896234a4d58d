"""Batched mountain car steps against Gymnasium's one-step-at-a-time loop (issue: >= 100x)."""

from __future__ import annotations

import numpy as np

from chapter18 import MountainCar
from tests.benchmarks.harness import Result, best_time

N_BATCH = 10_000  # states advanced per batched call
N_GYM = 2_000  # steps of the Gymnasium loop (its rate does not depend on the count)


def run() -> list[Result]:
    import gymnasium

    rng = np.random.default_rng(0)
    mc = MountainCar()
    states = mc.uniform_start(rng, N_BATCH)
    actions = rng.integers(0, 3, N_BATCH)
    batched = best_time(lambda: mc.transition(states, actions, rng), repeat=7, number=10)
    deterministic = best_time(lambda: mc.step(states, actions), repeat=7, number=10)

    env = gymnasium.make("MountainCar-v0").unwrapped  # no TimeLimit: a pure per-step loop
    env.reset(seed=0)
    gym_actions = rng.integers(0, 3, N_GYM).tolist()

    def gym_loop():
        for a in gym_actions:
            _, _, terminated, _, _ = env.step(a)
            if terminated:
                env.reset()

    gym = best_time(gym_loop, repeat=3)
    gym_rate = N_GYM / gym
    rows = []
    for name, seconds in (("noisy transition", batched), ("deterministic step", deterministic)):
        rate = N_BATCH / seconds
        rows.append(Result(
            f"mountain car {name}, batch of {N_BATCH:,}", rate, unit="steps/s",
            baseline_name="Gymnasium MountainCar-v0 step loop", baseline_value=gym_rate,
            higher_is_better=True, target=">= 100x Gymnasium", met=rate / gym_rate >= 100,
        ))
    return rows
