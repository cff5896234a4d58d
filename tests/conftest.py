"""Shared fixtures. Every test that draws random numbers takes ``rng`` (seeded, per test)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # the tests never open a window

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20221)


@pytest.fixture
def car_example():
    """Example 18.3's setup that the DAgger and SMILe tests share: the mountain car, the softmax
    policy over its seven features, valley starts and the BC step that each iteration runs."""
    from types import SimpleNamespace

    import chapter18 as c18

    problem = c18.MountainCar()
    policy = c18.SoftmaxPolicy(c18.mountain_car_features, 3, 7)
    return SimpleNamespace(problem=problem, policy=policy, b=problem.valley_start,
                           bc=c18.BehavioralCloning(0.1, 10, policy.grad_log_pi),
                           initial_theta=policy.initial_theta)


@pytest.fixture
def mountain_car():
    from chapter18 import MountainCar

    return MountainCar()
