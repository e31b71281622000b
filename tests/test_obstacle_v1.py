"""ObstacleCircling-v1: the null-space actions (layout, the thesis controller as an action, the
same episodes on both physics paths, the tool's motion unaffected, each dimension moving the
posture its way) and the feasible randomized setting (the best scripted variant finishes a fixed
sample of 50 randomized episodes; docs/obstacle.md has the 1000-seed measurement)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import js10_env  # noqa: F401 - registers the ids
from js10_env.actions import N_NULL_SPACE
from js10_env.baselines.thesis import get_variant
from js10_env.control import kernels
from js10_env.control.osc import MotionTarget
from js10_env.env import JS10Env
from js10_env.errors import ConfigError
from js10_env.registration import V1_IDS
from js10_env.tasks import CIRCLING_V1, CirclingSetting

V1 = "JS10/ObstacleCircling-v1"
TRAINED = {"obstacle_gain": 1e-2, "joint_limit_gain": 200.0}  # the PPO entry's (and obstacle-on-joint-limits') potentials
LIMITS = np.array([250.0, 400.0, 200.0, 60.0, 60.0, 40.0])


def _env(**kwargs: Any) -> JS10Env:
    return gym.make(V1, **kwargs).unwrapped


def _run(env: JS10Env, seed: int, action: np.ndarray, steps: int) -> dict[str, Any]:
    env.reset(seed=seed)
    reason = ""
    for _ in range(steps):
        _, _, terminated, _, info = env.step(action)
        if terminated:
            reason = info["termination"]
            break
    out = {k: np.array(v, copy=True) for k, v in env.trace.items()} if env.record_trace else {}
    return {**out, "termination": reason}


# ---------------------------------------------------------------- registration and layout
def test_only_obstacle_circling_v1_has_the_null_space_actions_and_the_v1_setting() -> None:
    for env_id in V1_IDS:
        kwargs = gym.spec(env_id).kwargs
        circling = env_id == V1
        assert kwargs.get("null_space_actions", False) is circling and (kwargs.get("circling_setting") == "v1") is circling
    assert "null_space_actions" not in gym.spec("JS10/ObstacleCircling-v0").kwargs
    env = _env()
    assert env.task.setting is CIRCLING_V1 and env.action_space.shape == (7 + N_NULL_SPACE,)
    assert env.actions.layout == {
        "offsets": (0, 3), "log_stiffness": (3, 6), "damping_ratio": (6, 7), "log_obstacle_gain": (7, 8),
        "log_obstacle_influence": (8, 9), "log_joint_limit_gain": (9, 10), "posture_offsets": (10, 16), "posture_gain": (16, 17),
    }  # fmt: skip
    assert gym.make("JS10/ObstacleCircling-v0").action_space.shape == (7,)
    fixed = _env(action_mode="fixed_gains")
    assert fixed.action_space.shape == (3 + N_NULL_SPACE,) and fixed.actions.layout["posture_gain"] == (12, 13)


def test_decoding_maps_each_dimension_onto_its_documented_range() -> None:
    env = _env(**TRAINED)
    layout, command = env.actions.layout, env.command
    env.reset(seed=0)

    def decoded(**dims: float) -> Any:
        a = env.action_for(2500.0).astype(np.float64)
        for name, value in dims.items():
            a[slice(*layout[name])] = value
        env.actions.decode(env.actions.prepare(a), command)
        return command

    c = decoded()  # the thesis action: the constructor's potentials to the bit, no posture bias
    assert (c.obstacle_gain, c.obstacle_influence, c.joint_limit_gain, c.posture_gain) == (1e-2, 0.15, 200.0, 0.0)
    assert not c.posture_offsets.any()
    c = decoded(log_obstacle_gain=1.0, log_obstacle_influence=-1.0, log_joint_limit_gain=1.0, posture_offsets=-1.0, posture_gain=1.0)
    assert c.obstacle_gain == pytest.approx(0.1) and c.obstacle_influence == pytest.approx(0.075) and c.joint_limit_gain == pytest.approx(2000.0)
    assert np.allclose(c.posture_offsets, -0.5) and c.posture_gain == 25.0
    c = decoded(log_obstacle_gain=-1.0, log_obstacle_influence=1.0, log_joint_limit_gain=-1.0, posture_gain=0.0)
    assert c.obstacle_gain == pytest.approx(1e-3) and c.obstacle_influence == pytest.approx(0.3) and c.joint_limit_gain == 0.0
    assert c.posture_gain == 12.5
    assert decoded(log_joint_limit_gain=-0.999).joint_limit_gain == pytest.approx(200.0 * 10**-0.999)  # a floor of g / 10 before off


def test_action_for_is_the_thesis_controller_and_inverts_the_decoding() -> None:
    plain = _env()  # joint-limit gain 0 in the constructor: that dimension is "off" (-1)
    a = plain.action_for(2500.0)
    np.testing.assert_array_equal(a[7:], [0, 0, -1, 0, 0, 0, 0, 0, 0, -1])
    np.testing.assert_array_equal(a[:7], gym.make("JS10/ObstacleCircling-v0").unwrapped.action_for(2500.0))
    env = _env(**TRAINED)
    assert env.action_for(2500.0)[9] == 0.0  # the constructor's 200 at the centre
    a = env.actions.action_for(2500.0, obstacle_gain=3e-2, obstacle_influence=0.2, joint_limit_gain=50.0, posture_offsets=[0.1] * 6, posture_gain=5.0)
    env.reset(seed=0)
    env.actions.decode(env.actions.prepare(a), env.command)
    c = env.command
    assert c.obstacle_gain == pytest.approx(3e-2, rel=1e-6) and c.obstacle_influence == pytest.approx(0.2, rel=1e-6)
    assert c.joint_limit_gain == pytest.approx(50.0, rel=1e-6) and c.posture_gain == pytest.approx(5.0, rel=1e-6)
    assert np.allclose(c.posture_offsets, 0.1, atol=1e-7)
    for bad in ({"obstacle_gain": 1.0}, {"obstacle_influence": 0.01}, {"joint_limit_gain": -1.0}, {"posture_gain": 30.0}, {"posture_offsets": [0.6] * 6}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            env.actions.action_for(2500.0, **bad)
    with pytest.raises(ConfigError, match="null_space_actions"):
        gym.make("JS10/ObstacleCircling-v0").unwrapped.actions.action_for(2500.0, posture_gain=1.0)


def test_options_are_validated_naming_the_argument() -> None:
    for kwargs, name in (
        ({"task": "FreeMotion", "null_space_actions": True}, "null_space_actions"),
        ({"task": "ObstacleCircling", "null_space_actions": 1}, "null_space_actions"),
        ({"task": "ObstacleCircling", "obstacle_gain_factor": 1.0}, "obstacle_gain_factor"),
        ({"task": "ObstacleCircling", "obstacle_influence_factor": 20.0}, "obstacle_influence_factor"),
        ({"task": "ObstacleCircling", "null_space_actions": True, "obstacle_influence": 1.5}, "obstacle_influence_factor"),
        ({"task": "ObstacleCircling", "joint_limit_gain_factor": float("nan")}, "joint_limit_gain_factor"),
        ({"task": "ObstacleCircling", "joint_limit_gain_reference": 0.0}, "joint_limit_gain_reference"),
        ({"task": "ObstacleCircling", "max_posture_offset": 4.0}, "max_posture_offset"),
        ({"task": "ObstacleCircling", "posture_gain_max": -1.0}, "posture_gain_max"),
        ({"task": "ObstacleCircling", "circling_setting": "v3"}, "circling_setting"),
        ({"task": "Polishing", "circling_setting": "v1"}, "circling_setting"),
    ):
        with pytest.raises(ConfigError, match=name):
            JS10Env(**kwargs)
    JS10Env(task="ObstacleCircling", obstacle_influence=1.5)  # v0's range: the product is checked only with the null-space actions
    for kwargs, name in (
        ({"obstacle_low": (0.0, 0.2, -0.3), "obstacle_high": (0.0, 0.1, -0.3)}, "obstacle_low"),
        ({"circle_radius_scale": (1.1, 0.9)}, "circle_radius_scale"),
        ({"circle_center": (0.02, 0.02)}, "circle_center"),
        ({"circle_period_scale": (0.1, 1.0)}, "circle_period_scale"),
    ):
        with pytest.raises(ConfigError, match=name):
            CirclingSetting(**kwargs)  # type: ignore[arg-type]


def test_the_v1_setting_draws_within_its_ranges_and_the_v0_draw_is_kept_for_v0() -> None:
    env = _env()
    low, high = np.array(CIRCLING_V1.obstacle_low), np.array(CIRCLING_V1.obstacle_high)
    for seed in range(30):
        env.reset(seed=seed)
        circle, obstacle = env.task.circle, env.task.obstacle
        assert np.all(np.abs(circle.center - [0.85, 0.0, 0.9]) <= 0.02) and 0.19 <= circle.radius <= 0.21 and 3.6 <= circle.period <= 4.4
        rel = np.array(obstacle.center) - circle.center
        assert np.all(rel >= low - 1e-12) and np.all(rel <= high + 1e-12) and obstacle.radius == 0.08
    v0, as_v0 = gym.make("JS10/ObstacleCircling-v0").unwrapped, _env(circling_setting="v0")
    v0.reset(seed=4)
    as_v0.reset(seed=4)
    assert as_v0.task.setting is None and as_v0.task.obstacle == v0.task.obstacle
    np.testing.assert_array_equal(as_v0.task.circle.center, v0.task.circle.center)


# ---------------------------------------------------------------- same episodes
@pytest.mark.parametrize("variant", ["obstacle-on", "obstacle-on-joint-limits", "obstacle-off"])
def test_thesis_action_gives_the_episode_without_the_null_space_dimensions_to_the_bit(variant: str) -> None:
    v = get_variant(variant)
    episodes = []
    for null_space in (True, False):
        env = _env(null_space_actions=null_space, **v.env_kwargs)
        action = v.make_policy(env).action
        obs, _ = env.reset(seed=7)
        rows = [obs]
        for _ in range(60):
            obs, reward, terminated, _, _ = env.step(action)
            rows.append(np.append(obs, reward))
            if terminated:
                break
        episodes.append((np.concatenate(rows), env.plant.data.qpos.copy()))
    np.testing.assert_array_equal(episodes[0][0], episodes[1][0])
    np.testing.assert_array_equal(episodes[0][1], episodes[1][1])


@pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="the compiled loop needs numba")
@pytest.mark.parametrize("kwargs", [{}, TRAINED, {"obstacle_avoidance": False, "terminate_on_collision": False}])
def test_random_null_space_actions_give_the_same_episode_on_both_physics_paths(kwargs: dict[str, Any]) -> None:
    runs = []
    for loop in ("compiled", "per_step"):
        env = _env(physics_loop=loop, **kwargs)
        assert env.physics_loop == loop
        rng = np.random.default_rng(3)
        obs, _ = env.reset(seed=3)
        rows = [obs]
        for _ in range(80):
            obs, reward, terminated, _, info = env.step(rng.uniform(-1.0, 1.0, env.action_space.shape))
            rows.append(np.append(obs, reward))
            if terminated:
                rows.append(np.array([hash(info["termination"])], dtype=float))
                break
        d = env.plant.data
        runs.append((np.concatenate(rows), d.qpos.copy(), d.qvel.copy(), env.physics_step_count))
    for a, b in zip(runs[0], runs[1], strict=True):
        np.testing.assert_array_equal(a, b)
    assert runs[0][3] > 400  # long enough to mean something (at least 20 policy steps)


# ---------------------------------------------------------------- the tool's motion is unaffected
def test_null_space_torques_leave_the_commanded_task_acceleration_on_an_exact_plant() -> None:
    """At states of an episode, the env's own null-space torque for a far-from-thesis setting goes
    into the OSC, and MuJoCo's acceleration of the exact plant under that torque is the commanded
    task acceleration (as tests/test_osc.py's decoupling test, with the env's parts)."""
    env = _env(exact_plant=True, physics_loop="per_step", **TRAINED)
    far = {"obstacle_gain": 3e-2, "obstacle_influence": 0.3, "joint_limit_gain": 2000.0, "posture_gain": 25.0}
    far["posture_offsets"] = [0.4, -0.4, 0.4, -0.4, 0.4, 0.4]
    a = env.actions.action_for(2500.0, **far)
    env.reset(seed=2)
    physics, plant = env.physics, env.plant
    checked = 0
    for step in range(40):
        env.step(a)
        if step % 8:
            continue
        d = plant.data
        state = env.model.update(d.qpos.copy(), d.qvel.copy())
        null_torque = physics._null_torque(state, True, None)
        assert null_torque is not None and np.abs(null_torque).max() > 1.0  # the potentials and the posture act
        target = MotionTarget(state.position + [0.01, -0.005, 0.004], np.eye(3), np.array([0.1, 0.0, -0.05, 0, 0, 0]), np.zeros(6))
        out = env.controller.compute(state, target, null_torque=null_torque, dt=env.physics_dt)
        torque, f_star = out.torque.copy(), out.f_star.copy()
        without = env.controller.compute(state, target, dt=env.physics_dt)
        np.testing.assert_allclose(f_star, without.f_star)
        assert np.max(np.abs(torque - without.torque)) > 1.0  # a different torque ...
        ctrl = d.ctrl.copy()
        d.ctrl[:] = 0.0
        d.qfrc_applied[:] = torque  # unclipped: the check is of the law, not of the motors
        mujoco.mj_forward(plant.model, d)
        acc = state.jacobian[:3] @ d.qacc + state.jdot_qdot[:3]
        assert np.max(np.abs(acc - f_star)) < 1e-6  # ... the same, commanded, task acceleration
        d.ctrl[:], d.qfrc_applied[:] = ctrl, 0.0
        mujoco.mj_forward(plant.model, d)
        checked += 1
    assert checked == 5


def test_null_space_actions_move_the_joints_but_not_the_tool_on_an_exact_plant() -> None:
    """Closed loop: episodes that differ only in the null-space dimensions give the same tool
    trajectory, to the model's accuracy, while the joint trajectories differ by tens of degrees."""
    env = _env(exact_plant=True, record_trace=True, **TRAINED)
    base = _run(env, 3, env.action_for(2500.0), 150)
    settings = (
        {"posture_gain": 25.0, "posture_offsets": [0.5, -0.5, 0.5, -0.5, 0.5, 0.5]},
        {"posture_gain": 25.0, "posture_offsets": [-0.5, 0.5, -0.5, 0.5, -0.5, -0.5], "joint_limit_gain": 2000.0},
        {"obstacle_gain": 3e-2, "obstacle_influence": 0.25},
        {"obstacle_gain": 1e-3, "obstacle_influence": 0.075, "joint_limit_gain": 0.0},
    )
    for dims in settings:
        other = _run(env, 3, env.actions.action_for(2500.0, **dims), 150)
        assert not other["termination"] and len(other["position"]) == len(base["position"]) == 3000
        assert np.max(np.abs(other["torque_Nm"]) / LIMITS) < 0.95  # no actuator saturates (the decoupling's premise)
        tool = np.max(np.linalg.norm(other["position"] - base["position"], axis=1))
        joints = np.degrees(np.max(np.abs(other["q"] - base["q"])))
        assert tool < 1e-4 and joints > 10.0, (dims, tool, joints)


# ---------------------------------------------------------------- each dimension's direction
def test_a_posture_offset_moves_its_joint_that_way() -> None:
    env = _env(exact_plant=True, record_trace=True, **TRAINED)
    hold = _run(env, 11, env.actions.action_for(2500.0, posture_gain=25.0), 50)["q"]
    for j in range(6):
        offsets = np.zeros(6)
        offsets[j] = 0.3
        up = _run(env, 11, env.actions.action_for(2500.0, posture_gain=25.0, posture_offsets=offsets), 50)["q"]
        down = _run(env, 11, env.actions.action_for(2500.0, posture_gain=25.0, posture_offsets=-offsets), 50)["q"]
        assert np.degrees((up[:, j] - hold[:, j]).mean()) > 0.3 and np.degrees((down[:, j] - hold[:, j]).mean()) < -0.3, j


def test_a_posture_gain_holds_the_start_posture() -> None:
    env = _env(exact_plant=True, record_trace=True, **TRAINED)
    free = _run(env, 11, env.action_for(2500.0), 100)["q"]
    held = _run(env, 11, env.actions.action_for(2500.0, posture_gain=25.0), 100)["q"]
    start = env.q_start
    assert np.abs(held - start).max(axis=0).sum() < np.abs(free - start).max(axis=0).sum()


def test_a_stronger_or_wider_obstacle_potential_keeps_more_clearance() -> None:
    env = _env(record_trace=True, **TRAINED)

    def clearance(**dims: float) -> float:  # the mean over the episode (its minimum is often the start's)
        return float(np.mean(_run(env, 11, env.actions.action_for(2500.0, **dims), 100)["clearance_mm"]))

    weak, nominal, strong = clearance(obstacle_gain=1e-3), clearance(), clearance(obstacle_gain=5e-2)
    assert weak + 5.0 < nominal < strong - 5.0
    assert clearance(obstacle_influence=0.075) + 5.0 < clearance(obstacle_influence=0.3)


def test_the_joint_limit_gain_keeps_the_joints_off_their_limits() -> None:
    """The thesis potential alone (obstacle-on) runs joint 4 into its limit on this v0-setting
    seed; the joint-limit dimension switched on keeps it off."""
    env = _env(record_trace=True, circling_setting="v0")
    lower, upper = env.physics.q_lower, env.physics.q_upper

    def gap(run: dict[str, Any]) -> float:
        return float(np.degrees(np.min(np.minimum(run["q"] - lower, upper - run["q"]))))

    off = _run(env, JOINT_LIMIT_SEED, env.action_for(2500.0), 250)
    centre = _run(env, JOINT_LIMIT_SEED, env.actions.action_for(2500.0, joint_limit_gain=200.0), 250)
    strong = _run(env, JOINT_LIMIT_SEED, env.actions.action_for(2500.0, joint_limit_gain=2000.0), 250)
    assert off["termination"] == "joint_limit" and not centre["termination"] and not strong["termination"]
    assert gap(off) < 0.5 and gap(off) + 5.0 < gap(centre) < gap(strong) - 1.0


JOINT_LIMIT_SEED = 3_000_061
"""A seed on which obstacle-on ends at joint 3's limit in the v0 setting
(benchmarks/obstacle_feasibility.py --env-kwargs circling_setting=v0)."""


# ---------------------------------------------------------------- feasibility
FEASIBILITY_SEEDS = range(1_000_000, 1_000_050)
"""The evaluation seeds' first 50 (js10_env.evaluation.DEFAULT_SEED)."""


@pytest.mark.parametrize("name", ["obstacle-on-thesis-literal", "obstacle-on-thesis-psps", "obstacle-on-joint-limits"])
def test_the_best_scripted_variant_finishes_every_one_of_50_randomized_v1_episodes(name: str) -> None:
    """The best thesis variant (the obstacle law as printed), the thesis's PSPs with their own
    inertia and the best beyond the thesis (the joint-limit potential) finish each of 50 randomized
    v1 episodes within 5 mm of the circle."""
    variant = get_variant(name)
    env = _env(**variant.env_kwargs)
    action = variant.make_policy(env).action
    failed = []
    for seed in FEASIBILITY_SEEDS:
        env.reset(seed=seed)
        while True:
            _, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        worst = info["episode_metrics"]["position_max_error_mm"]
        if terminated or worst > 5.0:
            failed.append((seed, info.get("termination", ""), worst))
    assert not failed
