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
def mountain_car():
    from chapter18 import MountainCar

    return MountainCar()
