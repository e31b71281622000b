"""Incremental set-point offsets (``EnvConfig.offset_mode``), the held-offset observation extra
and the observation's reference time (``EnvConfig.observation_reference_time``).

Expectations are built outside the code under test: the held offset from the closed form of a
clipped running sum, the observed error from the per-physics-step trace (the recorder's own copy
of the state and the reference each control step used) and the reference's motion over one
physics step from the task's analytic velocity.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401 - registers the ids
from js10_env.errors import ConfigError
from js10_env.observation import OBS_LAYOUT

ERR = slice(*OBS_LAYOUT["position_error_dm"])


def _offset_action(env: gym.Env, x: float) -> np.ndarray:
    a = np.zeros(env.action_space.shape, dtype=np.float32)
    a[0] = x
    return a


def test_incremental_offsets_follow_the_clipped_running_sum() -> None:
    """held_k = clip(held_(k-1) + a_k * max_offset * dt / ramp, +-max_offset), 0 at reset; the
    extra shows it in mm; a zero action holds it."""
    ramp, max_offset, dt = 0.1, 0.02, 0.02
    env = gym.make("JS10/FreeMotion-v1", offset_mode="incremental", offset_ramp_time=ramp, observation_extras=("set_point_offset_mm",))
    u = env.unwrapped
    lo, hi = u.observation_layout["set_point_offset_mm"]
    obs, _ = env.reset(seed=3)
    assert np.array_equal(obs[lo:hi], np.zeros(3)) and np.array_equal(u.command.offsets, np.zeros(6))
    expected = 0.0
    for x in [0.25, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, -1.0, -0.5]:
        obs, *_ = env.step(_offset_action(env, x))
        expected = min(max(expected + x * max_offset * dt / ramp, -max_offset), max_offset)
        assert u.command.offsets[0] == pytest.approx(expected, abs=1e-15)
        assert np.all(u.command.offsets[1:] == 0.0)
        assert obs[lo] == pytest.approx(min(1e3 * expected, 10.0), abs=1e-12)  # the extra clips at +-10 mm
    assert expected == pytest.approx(max_offset - 1.5 * max_offset * dt / ramp)  # it saturated at +max, then came back
    obs, _ = env.reset(seed=3)
    assert np.array_equal(u.command.offsets, np.zeros(6)) and np.array_equal(obs[lo:hi], np.zeros(3))


def test_incremental_offsets_give_the_absolute_episode_of_their_running_sum() -> None:
    """An incremental episode whose running sum of offset actions equals an absolute episode's
    offsets moves the arm the same way (to rounding: the sums run in another order)."""
    absolute = gym.make("JS10/FreeMotion-v1", plant="exact")
    incremental = gym.make("JS10/FreeMotion-v1", plant="exact", offset_mode="incremental", offset_ramp_time=0.02)  # dt / ramp = 1
    obs_a, _ = absolute.reset(seed=5)
    obs_i, _ = incremental.reset(seed=5)
    rng = np.random.default_rng(0)
    level = np.zeros(3)
    for _ in range(15):
        target = rng.uniform(-0.5, 0.5, 3)
        a_abs = np.zeros(7)
        a_abs[:3] = target
        a_inc = a_abs.copy()
        a_inc[:3] = target - level
        level = target
        obs_a, r_a, *_ = absolute.step(a_abs)
        obs_i, r_i, *_ = incremental.step(a_inc)
        np.testing.assert_allclose(obs_i, obs_a, rtol=0, atol=1e-10)
        assert r_i == pytest.approx(r_a, abs=1e-10)


def test_zero_offset_actions_in_incremental_mode_are_the_thesis_controller_to_the_bit() -> None:
    """With a residual base, action 0 holds a zero offset: the same episode as the absolute mode."""
    kwargs = {"residual_base": {"kp": 2500.0}, "residual_scale": 0.5}
    plain = gym.make("JS10/FreeMotion-v1", **kwargs)
    inc = gym.make("JS10/FreeMotion-v1", offset_mode="incremental", **kwargs)
    a, _ = plain.reset(seed=8)
    b, _ = inc.reset(seed=8)
    assert np.array_equal(a, b)
    zero = np.zeros(plain.action_space.shape, dtype=np.float32)
    for _ in range(25):
        a, ra, *_ = plain.step(zero)
        b, rb, *_ = inc.step(zero)
        assert np.array_equal(a, b) and ra == rb


def test_set_point_offset_extra_in_absolute_mode_is_the_action_times_the_range() -> None:
    env = gym.make("JS10/FreeMotion-v1", observation_extras=("set_point_offset_mm",))
    lo, _ = env.unwrapped.observation_layout["set_point_offset_mm"]
    env.reset(seed=1)
    obs, *_ = env.step(_offset_action(env, -0.2))
    assert obs[lo] == pytest.approx(float(np.float32(-0.2)) * 0.02 * 1e3, abs=1e-12)  # the action is float32


@pytest.mark.parametrize("env_id", ["JS10/FreeMotion-v1", "JS10/ObstacleCircling-v1"])
def test_measurement_time_reference_gives_the_scored_error(env_id: str) -> None:
    """``measurement``: the observed position error is the last control step's state minus that
    step's reference (the trace's); ``step_end``: it is that plus the reference's motion over one
    physics step, v(t - dt/2) dt to second order; the reset observation is the same."""
    envs = {mode: gym.make(env_id, plant="exact", record_trace=True, observation_reference_time=mode) for mode in ("step_end", "measurement")}
    first = {mode: env.reset(seed=2)[0] for mode, env in envs.items()}
    assert np.array_equal(first["step_end"], first["measurement"])
    zero = np.zeros(envs["step_end"].action_space.shape, dtype=np.float32)
    dt = envs["step_end"].unwrapped.physics_dt
    for _ in range(12):
        obs = {mode: env.step(zero)[0] for mode, env in envs.items()}
        trace = envs["measurement"].unwrapped.trace
        scored = np.asarray(trace["position"][-1]) - np.asarray(trace["reference"][-1])
        np.testing.assert_allclose(obs["measurement"][ERR] / 10.0, scored, rtol=0, atol=1e-12)
        u = envs["step_end"].unwrapped
        _, velocity, _ = u.task.reference_batch(np.array([u.physics.time - dt / 2]))
        shift = obs["measurement"][ERR] / 10.0 - obs["step_end"][ERR] / 10.0  # ref(t) - ref(t - dt)
        np.testing.assert_allclose(shift, velocity[0] * dt, rtol=0, atol=1e-3 * np.linalg.norm(velocity[0]) * dt + 1e-10)
    assert np.linalg.norm(velocity[0]) * dt > 5e-5  # the circle moves: the shift is not vacuous


def test_offset_servo_moves_the_held_offset_against_the_observed_error() -> None:
    """offset_servo_gain K: with zero actions, held_k = held_(k-1) - K dt e_(k-1), e the observed
    error (the previous observation's, in dm), and the episode is the thesis controller's until
    the first step's error moves the offset."""
    gain, dt = 30.0, 0.02
    kwargs = {"offset_mode": "incremental", "observation_reference_time": "measurement", "observation_extras": ("set_point_offset_mm",)}
    env = gym.make("JS10/FreeMotion-v1", offset_servo_gain=gain, residual_base={"kp": 2500.0}, **kwargs)
    lo, hi = env.unwrapped.observation_layout["set_point_offset_mm"]
    obs, _ = env.reset(seed=4)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    held = np.zeros(3)
    moved = 0.0
    for _ in range(30):
        error_m = obs[ERR] / 10.0
        held = held - gain * dt * error_m
        obs, *_ = env.step(zero)
        np.testing.assert_allclose(env.unwrapped.command.offsets[:3], held, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(obs[lo:hi] / 1e3, held, rtol=1e-12, atol=1e-15)  # within the extra's +-10 mm here
        moved = max(moved, float(np.abs(held).max()))
    assert moved > 1e-5  # the nominal plant's error moved it by more than 10 um


def test_offset_servo_cancels_a_steady_error_that_the_thesis_controller_keeps() -> None:
    """On the nominal plant (friction, damping, payload the model lacks) the servo's integral
    action leaves a smaller error than the thesis action over the second half of the episode."""
    common = {"plant": "nominal", "residual_base": {"kp": 2500.0}, "offset_mode": "incremental", "record_trace": True}
    common["observation_reference_time"] = "measurement"
    rms = {}
    for gain in (0.0, 30.0):
        env = gym.make("JS10/FreeMotion-v1", offset_servo_gain=gain, **common)
        env.reset(seed=6)
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        for _ in range(250):
            *_, terminated, truncated, _ = env.step(zero)
            if terminated or truncated:
                break
        error = np.asarray(env.unwrapped.trace["position_error_mm"])
        rms[gain] = float(np.sqrt(np.mean(error[len(error) // 2 :] ** 2)))
    assert rms[30.0] < 0.25 * rms[0.0]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"offset_mode": "relative"}, "offset_mode"),
        ({"offset_ramp_time": 0.0}, "offset_ramp_time"),
        ({"offset_ramp_time": 100.0}, "offset_ramp_time"),
        ({"observation_reference_time": "now"}, "observation_reference_time"),
        ({"offset_servo_gain": -1.0}, "offset_servo_gain"),
        ({"offset_servo_gain": 500.0}, "offset_servo_gain"),
        ({"offset_servo_gain": 30.0, "offset_mode": "incremental"}, "observation_reference_time='measurement'"),
        ({"offset_servo_gain": 30.0, "observation_reference_time": "measurement"}, "offset_mode='incremental'"),
    ],
)
def test_bad_offset_and_reference_time_options_are_refused(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        gym.make("JS10/FreeMotion-v1", **kwargs)
