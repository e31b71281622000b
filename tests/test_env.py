"""The Gymnasium environments: API conformance, determinism, reward terms, bad actions."""

import math
import os

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import js10_env
from js10_env.env import OBS_SIZE, JS10Env
from js10_env.errors import ConfigError

CASES = [
    ("JS10/FreeMotion-v0", {}),
    ("JS10/FreeMotion-v0", {"task_dof": 6}),
    ("JS10/SingularApproach-v0", {}),
    ("JS10/ObstacleCircling-v0", {}),
    ("JS10/Polishing-v0", {}),
    ("JS10/FreeMotion-v1", {}),
    ("JS10/SingularApproach-v1", {}),
    ("JS10/ObstacleCircling-v1", {}),
    ("JS10/Polishing-v1", {}),
    ("JS10/ObstacleCircling-v2", {}),
]


def test_ids_are_registered() -> None:
    tasks = ("FreeMotion", "SingularApproach", "ObstacleCircling", "Polishing")
    assert list(js10_env.ENV_IDS) == [f"JS10/{n}-{v}" for v in ("v0", "v1") for n in tasks] + ["JS10/ObstacleCircling-v2"]
    for env_id in js10_env.ENV_IDS:
        env = gym.make(env_id)
        assert env.spec.max_episode_steps == env.unwrapped.max_steps
        env.close()


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_gymnasium_and_sb3_check_env(env_id: str, kwargs: dict) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, **kwargs)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    assert env.observation_space.shape == (OBS_SIZE,)
    env.close()


def _rollout(env_id: str, seed: int, steps: int, **kwargs: object) -> tuple[list, list, dict]:
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards, info = [obs], [], {}
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    env.close()
    return observations, rewards, info


@pytest.mark.parametrize("env_id", ["JS10/FreeMotion-v0", "JS10/Polishing-v0"])
def test_same_seed_same_episode_to_the_bit(env_id: str) -> None:
    o1, r1, i1 = _rollout(env_id, 7, 400)
    o2, r2, i2 = _rollout(env_id, 7, 400)
    assert all(np.array_equal(a, b) for a, b in zip(o1, o2, strict=True))
    assert r1 == r2
    assert i1["episode_metrics"] == pytest.approx(i2["episode_metrics"], nan_ok=True)
    o3, _, _ = _rollout(env_id, 8, 5)
    assert not np.array_equal(o1[1], o3[1])


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_reward_is_the_sum_of_its_terms_and_metrics_come_at_the_end(env_id: str, kwargs: dict) -> None:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    while True:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        assert reward == pytest.approx(sum(terms), abs=1e-12)
        assert isinstance(info["is_success"], bool)
        if terminated or truncated:
            break
    assert "episode_metrics" in info
    if terminated:
        assert info["termination"]
    env.close()


def test_singular_saturation_reward_follows_the_peak_torque_metric() -> None:
    """The saturation term is negative exactly while a joint sits at its torque limit: the step
    command at the baseline's k_p saturates joint 2 at the start, the held target does not."""
    env = JS10Env(task="SingularApproach")
    env.reset(seed=0)
    stiff = env.action_for(400.0, 1.0)
    _, _, _, _, info = env.step(stiff)
    assert info["reward_saturation"] < 0.0
    assert env.task.peak_torque == pytest.approx(float(env.plant.torque_limit.max()))
    for _ in range(100):
        _, _, _, _, info = env.step(stiff)
    assert info["reward_saturation"] == 0.0
    assert np.all(np.abs(env.last_torque) < env.plant.torque_limit)


def test_nan_action_raises_and_out_of_range_is_clipped() -> None:
    env = JS10Env(task="FreeMotion")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(env.action_space.shape, np.nan))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    env.reset(seed=1)
    clipped, *_ = env.step(np.full(env.action_space.shape, 1.0))
    env.reset(seed=1)
    beyond, *_ = env.step(np.full(env.action_space.shape, 5.0))
    assert np.array_equal(clipped, beyond)


def test_bad_options_raise_naming_the_argument() -> None:
    with pytest.raises(ConfigError, match="task must be one of"):
        JS10Env(task="Juggling")
    with pytest.raises(ConfigError, match="task_dof"):
        JS10Env(task="FreeMotion", task_dof=4)
    with pytest.raises(ConfigError, match="action_mode"):
        JS10Env(action_mode="torque")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="stiffness_range"):
        JS10Env(stiffness_range=(10.0, 1.0))
    with pytest.raises(ConfigError, match="joint_limit_gain"):
        JS10Env(task="ObstacleCircling", joint_limit_gain=-1.0)
    with pytest.raises(ConfigError, match="joint_limit_margin"):
        JS10Env(task="ObstacleCircling", joint_limit_margin=float("nan"))
    with pytest.raises(ConfigError, match="force_setpoint"):
        JS10Env(task="Polishing").task.__class__(force_setpoint=5.0)


def test_instability_ends_the_episode_with_a_reason_and_finite_observation() -> None:
    env = JS10Env(task="FreeMotion")
    obs, _ = env.reset(seed=0)
    env.plant.data.qvel[:] = 1e6  # force a blow-up
    obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert terminated and info["termination"] == "unstable_simulation"
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)


@pytest.mark.parametrize("env_id", list(js10_env.ENV_IDS))
def test_random_actions_give_no_exception_or_nan(env_id: str) -> None:
    steps = int(os.environ.get("JS10_RANDOM_STEPS", "20000"))
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        if terminated or truncated:
            env.reset()
    env.close()


def test_rgb_array_rendering() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = JS10Env(task="Polishing", render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame is not None and frame.shape == (120, 160, 3) and frame.std() > 0


@pytest.mark.parametrize("env_id", list(js10_env.ENV_IDS))
@pytest.mark.parametrize("algo", ["PPO", "SAC"])
def test_short_sb3_training_runs(algo: str, env_id: str) -> None:
    import stable_baselines3 as sb3

    env = gym.make(env_id)
    kwargs = {"n_steps": 64, "batch_size": 32} if algo == "PPO" else {"learning_starts": 50, "batch_size": 32}
    model = getattr(sb3, algo)("MlpPolicy", env, seed=0, device="cpu", **kwargs)
    model.learn(total_timesteps=200)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(action.astype(np.float32))
    env.close()


def test_workpiece_and_obstacle_sit_where_the_task_put_them() -> None:
    """Randomized scene objects are placed after mj_resetData (which would put them back)."""
    env = JS10Env(task="Polishing")
    env.reset(seed=3)
    m, d = env.plant.model, env.plant.data
    top = d.geom_xpos[env.physics.workpiece_geom][2] + m.geom_size[env.physics.workpiece_geom][2]
    assert top == pytest.approx(env.task.surface_z, abs=1e-12)
    assert env.task.surface_z != pytest.approx(0.5)  # randomized away from the nominal height
    env = JS10Env(task="ObstacleCircling")
    env.reset(seed=3)
    assert np.allclose(env.plant.data.geom_xpos[env.physics.obstacle_geom], env.task.obstacle.center, atol=1e-12)


def test_trace_records_every_physics_step() -> None:
    env = JS10Env(task="Polishing", record_trace=True)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(env.action_space.shape))
    trace = env.trace
    assert len(trace["time"]) == 3 * env.frame_skip and trace["torque_Nm"].shape == (60, 6)
    assert np.allclose(np.diff(trace["time"]), env.physics_dt)
    assert len(trace["policy_time"]) == 4  # reset plus three policy steps
    with pytest.raises(RuntimeError, match="record_trace"):
        _ = JS10Env(task="Polishing").trace


def test_osc_kwarg_accepts_a_dict_and_names_unknown_fields() -> None:
    env = JS10Env(task="SingularApproach", osc={"null_space_dissipation": 0.0})
    assert env.controller.config.null_space_dissipation == 0.0
    with pytest.raises(ConfigError, match="unknown fields"):
        JS10Env(osc={"kp_typo": 1.0})


def test_surface_friction_opposes_sliding_with_mu_times_the_normal_force() -> None:
    """The plant's Coulomb friction: |F_t| = mu F_n while sliding, against the motion, and the
    normal force stays steady (no chatter) under the thesis controller."""
    from js10_env.baselines.thesis import ThesisPolicy

    env = JS10Env(task="Polishing", thesis_setting=True, exact_plant=True, record_trace=True)
    env.reset(seed=0)
    action, _ = ThesisPolicy(env, kp=1600.0, kd_approach=60.0).predict(None)
    while env.time < 4.0:
        env.step(action)
    trace = env.trace
    sliding = trace["time"] > 3.0
    normal = trace["normal_force_N"][sliding]
    assert normal.min() > 4.0 and normal.max() < 6.0
    plant = env.plant
    d = plant.data
    tangential = d.xfrc_applied[plant._pad_body, :3]
    twist = env.state.twist[:3]
    assert np.linalg.norm(tangential) == pytest.approx(0.3 * env.normal_force, rel=0.05)
    assert float(tangential.dot(twist)) < 0.0


def test_residual_mode_starts_at_the_thesis_action() -> None:
    """A zero residual is the thesis action itself (to the bit); scales are per dimension."""
    base = {"kp": 2500.0, "kd_approach": 60.0}
    plain = JS10Env(task="Polishing")
    residual = JS10Env(task="Polishing", residual_base=base, residual_scale=0.5)
    o1, _ = plain.reset(seed=4)
    o2, _ = residual.reset(seed=4)
    thesis = plain.action_for(**base)
    for _ in range(5):
        o1, r1, *_ = plain.step(thesis)
        o2, r2, *_ = residual.step(np.zeros(residual.action_space.shape))
    assert np.array_equal(o1, o2) and r1 == r2
    assert np.array_equal(residual.command.offsets, plain.command.offsets)
    with pytest.raises(ConfigError, match="residual_scale"):
        JS10Env(task="FreeMotion", residual_base={"kp": 400.0}, residual_scale=[0.5, 0.5])
    with pytest.raises(ConfigError, match="kp must be within"):
        JS10Env(task="FreeMotion", residual_base={"kp": 1e6})


def test_polishing_threshold_action_maps_to_eq_4_19_eps_threshold() -> None:
    """The eps_th action is log-scaled over approach_threshold_range; action_for inverts it, and
    the eq. 4.19 damping acts only inside it (a short threshold approaches faster)."""
    env = JS10Env(task="Polishing")
    env.reset(seed=0)
    for threshold in (0.005, 0.02, 0.05, 0.2):
        env.step(env.action_for(2500.0, 1.0, 100.0, 0.0, threshold))
        assert env.threshold_now == pytest.approx(threshold, rel=1e-6)
    with pytest.raises(ConfigError, match="approach_threshold"):
        env.action_for(2500.0, 1.0, 100.0, 0.0, 0.5)
    with pytest.raises(ConfigError, match="approach_threshold_range"):
        JS10Env(task="Polishing", approach_threshold_range=(0.2, 0.1))
    times = {}
    for threshold in (0.02, 0.1):
        env.reset(seed=1)
        action = env.action_for(2500.0, 1.0, 100.0, 0.0, threshold)
        while math.isinf(env.task.first_contact):
            env.step(action)
        times[threshold] = env.task.first_contact
    assert times[0.02] < 0.5 * times[0.1]


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_reward_term_names_list_the_terms_in_info(env_id: str, kwargs: dict) -> None:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(env.action_space.sample())
    assert not terminated
    assert {k.removeprefix("reward_") for k in info if k.startswith("reward_")} == set(env.unwrapped.task.reward_term_names())
    env.close()


def test_reward_weights_scale_the_named_terms_and_refuse_unknown_ones() -> None:
    plain, weighted = JS10Env(task="Polishing"), JS10Env(task="Polishing", reward_weights={"impact": 2.5, "approach_time": 0.0})
    action = plain.action_for(2500.0, 1.0, 100.0, 0.0, 0.02)
    plain.reset(seed=3)
    weighted.reset(seed=3)
    saw_impact = False
    for _ in range(80):
        _, r1, _, _, i1 = plain.step(action)
        _, r2, _, _, i2 = weighted.step(action)
        assert i2["reward_impact"] == 2.5 * i1["reward_impact"]
        assert i2["reward_approach_time"] == 0.0
        assert i2["reward_force"] == i1["reward_force"]
        assert r2 == pytest.approx(sum(v for k, v in i2.items() if k.startswith("reward_")), abs=1e-12)
        saw_impact |= i1["reward_impact"] < 0.0
    assert saw_impact  # the fast approach touches within 80 steps
    with pytest.raises(ConfigError, match="reward_weights: unknown term 'impactt'"):
        JS10Env(task="Polishing", reward_weights={"impactt": 1.0})
    with pytest.raises(ConfigError, match="finite"):
        JS10Env(task="FreeMotion", reward_weights={"tracking": math.nan})


def test_polishing_impact_term_covers_the_approach_and_the_impact_window_only() -> None:
    """As the impact metric (the largest force within 200 ms of first contact), the impact
    term is charged before contact and in the impact window, and is zero in the held contact."""
    env = JS10Env(task="Polishing")
    env.reset(seed=2)
    action = env.action_for(2500.0, 1.0, 100.0, 0.0, 0.02)
    task = env.task
    charged_late = []
    while True:
        _, _, terminated, truncated, info = env.step(action)
        if not math.isinf(task.first_contact) and env.time - env.dt >= task.first_contact + task.impact_window:
            charged_late.append(info["reward_impact"])
        if terminated or truncated:
            break
    assert info["episode_metrics"]["impact_peak_N"] > 10.0  # an impact was charged in the window
    assert len(charged_late) > 100 and all(v == 0.0 for v in charged_late)
    assert info["episode_metrics"]["peak_force_N"] >= info["episode_metrics"]["impact_peak_N"]
