import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from js10_env.arm import ArmSpec, PlantEffects
from js10_env.model import AnalyticModel
from js10_env.plant import Plant


@pytest.fixture(scope="session")
def spec() -> ArmSpec:
    return ArmSpec.js10()


@pytest.fixture(scope="session")
def model(spec: ArmSpec) -> AnalyticModel:
    return AnalyticModel(spec)


@pytest.fixture()
def exact_plant(spec: ArmSpec) -> Plant:
    return Plant(spec, PlantEffects.exact())


def random_states(n: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-2.5, 2.5, 6), rng.uniform(-2.0, 2.0, 6)) for _ in range(n)]
