"""Plant randomization (the -v1 ids): seeded, inside its documented ranges, applied to the plant
(and only the plant), the OOD plants outside the ranges, and the same episodes on both physics
paths."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401 - registers the ids
from js10_env.arm import PlantEffects
from js10_env.env import JS10Env
from js10_env.errors import ConfigError
from js10_env.randomization import OOD_PLANTS, PlantParameters, PlantRanges, ood_plants
from js10_env.registration import V0_IDS, V1_IDS

NOMINAL = PlantEffects()


def _episode(env_id: str, seed: int, **kwargs: object) -> tuple[dict, np.ndarray, np.ndarray]:
    env = gym.make(env_id, **kwargs).unwrapped
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    observations, rewards = [obs], []
    for _ in range(40):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return info["plant"], np.array(observations), np.array(rewards)


def test_v1_ids_are_registered_for_every_task() -> None:
    assert [i.replace("-v0", "-v1") for i in V0_IDS] == list(V1_IDS)
    for env_id in V1_IDS:
        assert gym.spec(env_id).kwargs["plant_randomization"] is True


def test_same_seed_same_plant_and_episode_to_the_bit_other_seeds_differ() -> None:
    plant_a, obs_a, rew_a = _episode("JS10/Polishing-v1", 5)
    plant_b, obs_b, rew_b = _episode("JS10/Polishing-v1", 5)
    assert plant_a == plant_b
    assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)
    plant_c, obs_c, _ = _episode("JS10/Polishing-v1", 6)
    assert plant_c != plant_a
    assert not np.array_equal(obs_a[1:3], obs_c[1:3])


def test_successive_resets_draw_new_plants_from_one_stream() -> None:
    env = gym.make("JS10/FreeMotion-v1").unwrapped
    _, first = env.reset(seed=1)
    _, second = env.reset()
    assert first["plant"] != second["plant"]
    fresh = gym.make("JS10/FreeMotion-v1").unwrapped
    fresh.reset(seed=1)
    assert fresh.reset()[1]["plant"] == second["plant"]


def test_every_sampled_value_lies_in_its_documented_range() -> None:
    """Bounds written out here from PlantRanges' documented defaults, not read from the class."""
    rng = np.random.default_rng(0)
    ranges = PlantRanges()
    damping = np.array(NOMINAL.joint_damping)
    friction = np.array(NOMINAL.joint_friction)
    draws = [ranges.sample(rng) for _ in range(2000)]
    for p in draws:
        assert np.all(np.array(p.joint_damping) >= 0.5 * damping) and np.all(np.array(p.joint_damping) <= 2.0 * damping)
        assert np.all(np.array(p.joint_friction) >= 0.5 * friction) and np.all(np.array(p.joint_friction) <= 2.0 * friction)
        assert 0.0 <= p.payload_mass <= 0.5
        assert all(abs(v) <= 0.02 for v in p.payload_offset[:2]) and abs(p.payload_offset[2]) <= 0.01
        assert 0.05 <= p.ft_force_noise <= 0.3 and 0.0025 <= p.ft_torque_noise <= 0.015
        assert all(abs(v) <= 0.02 for v in p.ft_bias_drift[:3]) and all(abs(v) <= 0.001 for v in p.ft_bias_drift[3:])
        assert 0.004 <= p.surface_timeconst <= 0.008 and 0.2 <= p.surface_friction <= 0.45
        assert ranges.contains(p)
    # the draws fill their ranges (log-uniform scales: median factor 1, both ends reached)
    scale = np.array([np.array(p.joint_damping) / damping for p in draws])
    assert np.median(scale) == pytest.approx(1.0, abs=0.06)
    assert scale.min() < 0.52 and scale.max() > 1.9
    masses = np.array([p.payload_mass for p in draws])
    assert masses.mean() == pytest.approx(0.25, abs=0.02)


def test_the_sampled_plant_is_the_plant_and_the_model_stays_nominal() -> None:
    env = gym.make("JS10/Polishing-v1").unwrapped
    _, info = env.reset(seed=12)
    p = info["plant"]
    m = env.plant.model
    dofs = m.jnt_dofadr[env.plant.joint_ids]
    assert np.array_equal(m.dof_damping[dofs], p["joint_damping"])
    assert np.array_equal(m.dof_frictionloss[dofs], p["joint_friction"])
    payload = m.body("payload_error").id
    assert m.body_mass[payload] == p["payload_mass"]
    assert np.array_equal(m.body_ipos[payload], p["payload_offset"])
    assert m.geom_solref[m.geom("workpiece").id, 0] == p["surface_timeconst"]
    assert env.plant.surface_friction.mu == p["surface_friction"]
    assert np.array_equal(env.physics.ft_noise, [p["ft_force_noise"]] * 3 + [p["ft_torque_noise"]] * 3)
    # the controller's analytic model is the nominal one whatever the plant
    nominal = JS10Env(task="Polishing")
    assert np.array_equal(env.model.model.inertias[6].inertia, nominal.model.model.inertias[6].inertia)
    assert env.model.model.inertias[6].mass == nominal.model.model.inertias[6].mass


def test_payload_mass_is_felt_by_the_plant() -> None:
    """More payload at the pad: gravity compensation of the nominal model leaves the arm sagging
    more (a larger z drop after 0.2 s of holding)."""
    drops = []
    for mass in (0.0, 1.5):
        env = JS10Env(task="FreeMotion", plant=PlantParameters(joint_damping=(0.0,) * 6, joint_friction=(0.0,) * 6, payload_mass=mass))
        env.reset(seed=0)
        z0 = env.state.position[2]
        for _ in range(10):
            env.step(env.action_for(25.0, 1.0))
        drops.append(z0 - env.state.position[2] + env.task.reference(env.time)[0][2] - env.task.reference(0.0)[0][2])
    assert drops[1] > drops[0] + 1e-3


def test_ft_bias_drift_grows_linearly_after_the_tare() -> None:
    """FreeMotion (the F/T does not act on the control): a drifting bias is the only difference
    between two otherwise exact, noise-free plants, and it reads rate x (time at the step's start)."""
    drift = (0.02, -0.01, 0.015, 0.001, 0.0, -0.0005)
    plain = JS10Env(task="FreeMotion", plant=PlantParameters.exact())
    drifting = JS10Env(task="FreeMotion", plant=PlantParameters(**{**PlantParameters.exact().as_dict(), "ft_bias_drift": drift}))
    plain.reset(seed=3)
    drifting.reset(seed=3)
    action = plain.action_for(2500.0, 1.0)
    for k in range(1, 30):
        plain.step(action)
        drifting.step(action)
        assert np.array_equal(plain.state.q, drifting.state.q)
        expected = np.array(drift) * (k - 1) * plain.dt
        np.testing.assert_allclose(drifting.ft_reading - plain.ft_reading, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("task", ["FreeMotion", "SingularApproach", "ObstacleCircling", "Polishing"])
def test_ood_plants_lie_outside_the_ranges_build_and_run(task: str) -> None:
    ranges = PlantRanges()
    plants = ood_plants(task)
    assert ("soft_surface" in plants) == (task == "Polishing")
    for name, plant in plants.items():
        assert not ranges.contains(plant), name
        env = gym.make(f"JS10/{task}-v1", plant=name).unwrapped
        obs, info = env.reset(seed=0)
        assert info["plant"] == plant.as_dict()
        for _ in range(5):
            obs, *_ = env.step(env.action_for(400.0, 1.0))
        assert np.isfinite(obs).all()


def test_ood_rows_named_in_the_issue_exist() -> None:
    assert {"exact", "high_friction", "heavy_payload", "noisy_ft", "soft_surface", "stiff_surface"} <= set(OOD_PLANTS)
    assert OOD_PLANTS["soft_surface"].surface_timeconst > 0.008 and OOD_PLANTS["stiff_surface"].surface_timeconst < 0.004
    assert min(OOD_PLANTS["high_friction"].joint_friction[i] / NOMINAL.joint_friction[i] for i in range(6)) > 2.0
    assert OOD_PLANTS["heavy_payload"].payload_mass > 0.5 and OOD_PLANTS["noisy_ft"].ft_force_noise > 0.3


@pytest.mark.parametrize("task", ["Polishing", "ObstacleCircling"])
def test_v1_episodes_are_the_same_on_both_physics_paths(task: str) -> None:
    plant_a, obs_a, rew_a = _episode(f"JS10/{task}-v1", 4)
    plant_b, obs_b, rew_b = _episode(f"JS10/{task}-v1", 4, physics_loop="per_step")
    assert plant_a == plant_b
    assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)


def test_plant_options_are_validated() -> None:
    with pytest.raises(ConfigError, match="joint_damping_scale"):
        PlantRanges(joint_damping_scale=(2.0, 0.5))
    with pytest.raises(ConfigError, match="payload_mass"):
        PlantRanges(payload_mass=(0.0, math.nan))
    with pytest.raises(ConfigError, match="log-uniform"):
        PlantRanges(surface_timeconst=(0.002, 0.008), joint_friction_scale=(0.0, 2.0))
    with pytest.raises(ConfigError, match="payload_mass"):
        PlantParameters(payload_mass=-1.0)
    with pytest.raises(ConfigError, match="plant must be"):
        JS10Env(task="Polishing", plant="icy_surface")
    with pytest.raises(ConfigError, match="give one plant"):
        JS10Env(task="Polishing", plant="exact", exact_plant=True)
    with pytest.raises(ConfigError, match="plant_randomization must be True or False"):
        JS10Env(task="Polishing", plant_randomization="yes")
    with pytest.raises(ConfigError, match=r"plant_ranges has unknown fields \['payload'\]"):
        JS10Env(task="Polishing", plant_randomization=True, plant_ranges={"payload": (0, 1)})
    with pytest.raises(ConfigError, match=r"PlantRanges.payload_mass must be \(min, max\)"):
        JS10Env(task="Polishing", plant_randomization=True, plant_ranges={"payload_mass": [1.0, 0.5]})
    with pytest.raises(ConfigError, match="plant_ranges must be"):
        JS10Env(task="Polishing", plant_randomization=True, plant_ranges=[("payload_mass", (0, 1))])


def test_plant_ranges_as_a_dict_are_those_fields_over_the_defaults() -> None:
    """A dict (as YAML and --env-kwargs give it, lists for pairs) is PlantRanges with those fields
    replaced, and draws the same plants as that PlantRanges."""
    from dataclasses import replace

    from js10_env.randomization import PlantRanges

    as_dict = JS10Env(task="FreeMotion", plant_randomization=True, plant_ranges={"joint_friction_scale": [0.1, 2.0]})
    expected = replace(PlantRanges(), joint_friction_scale=(0.1, 2.0))
    assert as_dict.config.plant_ranges == expected
    as_object = JS10Env(task="FreeMotion", plant_randomization=True, plant_ranges=expected)
    assert as_dict.reset(seed=5)[1]["plant"] == as_object.reset(seed=5)[1]["plant"]


def test_plant_randomization_off_and_fixed_plants_give_the_v0_plant() -> None:
    """plant_randomization=False on a v1 id is the nominal plant; plant_effects fixes one plant."""
    _, obs_v0, rew_v0 = _episode("JS10/FreeMotion-v0", 2)
    _, obs_off, rew_off = _episode("JS10/FreeMotion-v1", 2, plant_randomization=False)
    assert np.array_equal(obs_v0, obs_off) and np.array_equal(rew_v0, rew_off)
    env = gym.make("JS10/FreeMotion-v1", plant_effects=PlantEffects.exact()).unwrapped
    _, info = env.reset(seed=0)
    assert info["plant"] == PlantParameters.exact().as_dict()
