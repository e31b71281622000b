"""The integral servo on Polishing's force set-point (``EnvConfig.force_servo_gain``).

Expectations are built outside the code under test: the gate's opening time from a synthetic
gap sequence, the held offset from the closed form of a clipped running sum of the F/T errors
recorded step by step, and the force target from the set-point plus the two offsets.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401 - registers the ids
from js10_env.actions import FORCE_SERVO_CONTACT_GAP, ForceServoGate
from js10_env.baselines import BASELINES, ThesisPolicy
from js10_env.errors import ConfigError
from js10_env.evaluation import evaluate_split
from js10_env.tasks import PolishingTask

BASELINE = BASELINES["polishing-eq4.19"]
FORCE_SERVO_DELAY = PolishingTask.impact_window
"""The gate's wait in the env: the metrics' impact window."""


def test_the_gate_opens_after_the_delay_in_contact_and_restarts_on_lift_off() -> None:
    """Steps of 0.02 s: the gap falls under the contact gap at t = 0.10 s, so the gate opens at
    0.10 + the delay; a lift-off closes it and restarts the wait."""
    gate = ForceServoGate(FORCE_SERVO_DELAY)
    dt, touch = 0.02, 5
    gaps = [0.01] * touch + [FORCE_SERVO_CONTACT_GAP / 2] * 20 + [2 * FORCE_SERVO_CONTACT_GAP] + [0.0] * 15
    lift = touch + 20
    opened = [gate.update(g, k * dt) for k, g in enumerate(gaps)]
    open_at = touch + round(FORCE_SERVO_DELAY / dt)
    assert opened[:open_at] == [False] * open_at
    assert all(opened[open_at:lift])
    assert not opened[lift]
    assert opened[lift + 1 :] == [False] * round(FORCE_SERVO_DELAY / dt) + [True] * (len(gaps) - lift - 1 - round(FORCE_SERVO_DELAY / dt))
    gate.reset()
    assert math.isinf(gate.since) and not gate.update(0.0, 10.0)


def _baseline_env(gain: float, **kwargs: object) -> gym.Env:
    return gym.make("JS10/Polishing-v1", **{**BASELINE.env_kwargs, "force_servo_gain": gain, **kwargs})


def test_the_held_offset_is_the_clipped_running_sum_of_the_ft_errors() -> None:
    """Each step the gate is open: held = clip(held - K dt (F_z - F_d), +-max_force_offset), F_z the
    F/T reading before the step; the force target is F_d + force offset + held; 0 at reset."""
    gain = 20.0
    env = _baseline_env(gain, plant="nominal")
    u = env.unwrapped
    obs, _ = env.reset(seed=7)
    action = np.zeros(env.action_space.shape, dtype=np.float32)  # the residual base: the baseline's action
    held, opened = 0.0, 0
    gate = ForceServoGate(FORCE_SERVO_DELAY)  # a second gate on the same measured gaps: when the env's servo must act
    for _ in range(env.unwrapped.max_steps):
        ft_z = float(u.physics.ft_reading[2])
        if gate.update(u.task.task_distance(u), u.time):
            opened += 1
            held = min(max(held - gain * u.dt * (ft_z - u.task.force_setpoint), -u.config.max_force_offset), u.config.max_force_offset)
        obs, _, terminated, truncated, _ = env.step(action)
        assert u.command.force_servo == pytest.approx(held, abs=1e-12)
        assert u.command.force_target.wrench[2] == pytest.approx(u.task.force_setpoint + u.command.force_offset + held, abs=1e-12)
        if terminated or truncated:
            break
    assert opened > 100 and held != 0.0  # it acted for most of the contact
    env.reset(seed=7)
    assert u.command.force_servo == 0.0


def test_until_the_gate_opens_the_episode_is_the_one_without_the_servo() -> None:
    with_servo, without = _baseline_env(20.0, plant="nominal"), _baseline_env(0.0, plant="nominal")
    obs_s, _ = with_servo.reset(seed=2)
    obs_n, _ = without.reset(seed=2)
    action = np.zeros(with_servo.action_space.shape, dtype=np.float32)
    steps = 0
    while with_servo.unwrapped.command.force_servo == 0.0:
        assert np.array_equal(obs_s, obs_n)
        obs_s, *_ = with_servo.step(action)
        obs_n, *_ = without.step(action)
        steps += 1
    task = with_servo.unwrapped.task
    assert steps * with_servo.unwrapped.dt >= task.first_contact + FORCE_SERVO_DELAY - 1e-9  # not before contact + the delay
    assert not np.array_equal(with_servo.step(action)[0], without.step(action)[0])


def test_the_servo_removes_the_baselines_force_error_on_the_exact_plant() -> None:
    """The eq. 4.19 baseline holds 5 N on the exact plant at about 0.12 N RMS; the servo at 20 1/s
    must take at least half of that away without touching the approach (impact, contact time)."""
    runs = {}
    for gain in (0.0, 20.0):
        (record,) = evaluate_split("JS10/Polishing-v1", "baseline:polishing-eq4.19", "ood", "exact", episodes=2, env_kwargs={"force_servo_gain": gain})
        runs[gain] = record.metrics
    assert runs[20.0]["force_rmse_N"]["mean"] < 0.5 * runs[0.0]["force_rmse_N"]["mean"]
    for metric in ("impact_peak_N", "time_to_contact_s"):
        assert runs[20.0][metric]["mean"] == runs[0.0][metric]["mean"]


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"force_servo_gain": -1.0}, "force_servo_gain"),
        ({"force_servo_gain": 101.0}, "force_servo_gain"),
        ({"force_servo_gain": float("nan")}, "force_servo_gain"),
        ({"force_servo_gain": "20"}, "force_servo_gain"),
    ],
)
def test_bad_gains_are_refused(kwargs: dict[str, object], needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        gym.make("JS10/Polishing-v1", **kwargs)


def test_the_servo_needs_the_force_task() -> None:
    with pytest.raises(ConfigError, match="force_servo_gain > 0 .* needs task 'Polishing'"):
        gym.make("JS10/FreeMotion-v1", force_servo_gain=10.0)
    gym.make("JS10/FreeMotion-v1", force_servo_gain=0.0).close()  # off is fine anywhere


def _integral_at_first_contact(contact_threshold: float) -> tuple[float, float]:
    """The tuned eq. 4.19 baseline on Polishing-v1's ``noisy_ft`` plant: (the OSC force
    integrator's z value at the first policy step that touched the workpiece, that step's time)."""
    var = BASELINES["polishing-eq4.19"]
    env = gym.make("JS10/Polishing-v1", **var.env_kwargs, plant="noisy_ft", osc={"contact_threshold": contact_threshold})
    policy = ThesisPolicy(env, **var.gains)
    obs, _ = env.reset(seed=1_000_000)
    u = env.unwrapped
    while True:
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if u.step_force_peak > 0.0 or terminated or truncated:
            return float(u.physics.controller.force_integral[2]), float(u.time)


def test_ft_noise_opens_the_integrators_contact_gate_in_free_flight() -> None:
    """docs/known-gaps.md: on noisy_ft (1 N rms) the 1 N contact gate opens on noise, and the force
    integrator reaches its anti-windup limit toward the downward set-point before the tool touches;
    with the gate above the noise it has not run, and the tool touches much later."""
    limit = BASELINES["polishing-eq4.19"].env_kwargs.get("osc", {}).get("force_integral_limit", 5.0)
    fooled, t_fooled = _integral_at_first_contact(1.0)
    clean, t_clean = _integral_at_first_contact(5.0)
    assert fooled == pytest.approx(-limit, abs=1e-9), fooled
    assert abs(clean) < 0.5 and t_clean > t_fooled + 0.5, (clean, t_clean, t_fooled)
