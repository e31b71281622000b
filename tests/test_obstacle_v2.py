"""ObstacleCircling-v2: -v1 with the tool starting at -60..-30 deg on the circle (registration, the
draw, and the property the version exists for: the closest approach to the sphere is the sweep, not
the start; docs/obstacle.md has the measurements)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401 - registers the ids
from js10_env.baselines.thesis import get_variant
from js10_env.errors import ConfigError
from js10_env.registration import ENV_IDS, V2_IDS
from js10_env.tasks import CIRCLING_V1, CIRCLING_V2, CirclingSetting

V1, V2 = "JS10/ObstacleCircling-v1", "JS10/ObstacleCircling-v2"


def test_v2_is_v1_with_the_v2_setting_and_only_obstacle_circling_has_it() -> None:
    assert V2_IDS == (V2,) and ENV_IDS[-1] == V2
    v1_kwargs, v2_kwargs = gym.spec(V1).kwargs, gym.spec(V2).kwargs
    assert v2_kwargs == {**v1_kwargs, "circling_setting": "v2"}
    assert gym.spec(V2).max_episode_steps == gym.spec(V1).max_episode_steps == 250
    for task in ("FreeMotion", "SingularApproach", "Polishing"):
        assert f"JS10/{task}-v2" not in gym.registry
    v1, v2 = gym.make(V1), gym.make(V2)
    assert v1.action_space == v2.action_space and v1.observation_space == v2.observation_space
    assert v2.unwrapped.task.setting is CIRCLING_V2
    assert CirclingSetting(**{**CIRCLING_V1.__dict__, "start_angle": (-60.0, -30.0)}) == CIRCLING_V2


def test_the_v2_start_is_drawn_on_the_circle_within_its_range_after_v1_s_draws() -> None:
    """The start position's angle about the circle's centre (atan2, independent of the drawn
    value) lies in -60..-30 deg and varies with the seed; the circle and the obstacle are v1's draws
    for the same seed, since the angle is drawn last."""
    v1, v2 = gym.make(V1).unwrapped, gym.make(V2).unwrapped
    angles = []
    for seed in range(20):
        v1.reset(seed=seed)
        v2.reset(seed=seed)
        c1, c2 = v1.task.circle, v2.task.circle
        np.testing.assert_array_equal(c2.center, c1.center)
        assert (c2.radius, c2.period, v2.task.obstacle) == (c1.radius, c1.period, v1.task.obstacle)
        rel = v2.task.start_position() - c2.center
        assert abs(math.hypot(rel[0], rel[1]) - c2.radius) < 1e-12 and rel[2] == 0.0
        angles.append(math.degrees(math.atan2(rel[1], rel[0])))
        np.testing.assert_allclose(v2.task.start_position(), v2.state.position, atol=1e-6)  # the arm starts there
        assert c1.start_angle == 0.0
    assert all(-60.0 <= a <= -30.0 for a in angles) and np.ptp(angles) > 15.0


def test_start_angle_is_validated_naming_it() -> None:
    for bad in ((-30.0, -60.0), (0.0, 400.0), (0.0,), "x", (0.0, math.nan)):
        with pytest.raises(ConfigError, match="start_angle"):
            CirclingSetting(start_angle=bad)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="circling_setting"):
        gym.make(V1, circling_setting="v3")


@pytest.mark.parametrize("name", ["obstacle-servo", "obstacle-on-thesis-literal"])
def test_on_v2_the_closest_approach_is_the_sweep_not_the_start(name: str) -> None:
    """What -v2 is for: under the servo tier and the obstacle law as printed, every one of 5
    randomized episodes comes closer to the sphere than at reset, after its first second, while
    finishing within 5 mm of the circle (on -v1 9 in 10 never come closer than at reset)."""
    variant = get_variant(name)
    env = gym.make(V2, **variant.env_kwargs)
    policy = variant.make_policy(env.unwrapped)
    for seed in range(1_000_000, 1_000_005):
        obs, _ = env.reset(seed=seed)
        at_reset = env.unwrapped.last_clearance
        clearances = []
        while True:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            clearances.append(env.unwrapped.last_clearance)
            if terminated or truncated:
                break
        assert not terminated and info["episode_metrics"]["position_max_error_mm"] < 5.0
        closest = int(np.argmin(clearances))
        assert min(clearances) < at_reset - 0.02 and (closest + 1) * env.unwrapped.dt > 1.0
        assert info["episode_metrics"]["min_clearance_mm"] == pytest.approx(1e3 * min(clearances), abs=1e-9)
