"""The benchmark's definitions, pinned on synthetic traces: every task metric and every reward term.

The traces are made up here (not produced by the env) and fed through the tasks' real recording
path, ``Task.record(env, batch)`` with a :class:`~js10_env.tasks.PhysicsBatch` per policy step
(20 physics steps at 1 kHz, as the env's default ``frame_skip``) and ``Task.metrics(env)``; ``env``
is a stand-in carrying only the attributes a task reads. Every expectation is a hand calculation
from the trace's construction (counts and values of its segments), never a re-run of the task's
masks, so that a changed window, threshold, sign or definition in js10_env/tasks.py fails here.

Samples that would sit exactly on a window boundary (contact + 10 ms, contact + 200 ms, the
path start) are left out of the traces (a batch's times need not be uniform): at 1 kHz their
side of the boundary is a matter of float rounding, not of the definition.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401  (registers the ids)
from js10_env.errors import ConfigError
from js10_env.tasks import (
    FreeMotionTask,
    ObstacleCirclingTask,
    PhysicsBatch,
    PolishingTask,
    SingularApproachTask,
    Task,
)

DT = 1e-3
"""The physics step (s)."""
CHUNK = 20
"""Physics steps per policy step (the env's default frame_skip)."""


def times(n: int) -> np.ndarray:
    """End times of physics steps 1..n (the env's PhysicsBatch.time)."""
    return np.arange(1, n + 1) * DT


def feed(task: Task, env: object, time: np.ndarray, chunk: int = CHUNK, after_batch=None, **fields: np.ndarray) -> None:
    """Record a whole trace through ``task.record``, ``chunk`` samples per PhysicsBatch; fields not
    given are zeros (False for obstacle_contact); ``after_batch(k)`` runs after the k-th batch."""
    n = len(time)
    full = {name: np.zeros(n) for name in ("position_error", "orientation_error", "effort", "peak_torque", "torque_demand", "speed", "normal_force")}
    full["obstacle_contact"] = np.zeros(n, dtype=bool)
    for name, values in fields.items():
        assert name in full, name
        assert len(values) == n, name
        full[name] = np.asarray(values, dtype=full[name].dtype)
    for k, start in enumerate(range(0, n, chunk)):
        sl = slice(start, start + chunk)
        task.record(env, PhysicsBatch(time=time[sl].copy(), **{name: v[sl].copy() for name, v in full.items()}))
        if after_batch is not None:
            after_batch(k)


def fresh(task: Task) -> Task:
    task.reset_metrics()
    return task


# ---------------------------------------------------------------------------------------------
# FreeMotion (and the base Task): tracking RMSE / worst error, torque effort, orientation RMSE


def sinusoid_error(n: int, offset: float, amplitude: float, period: int) -> np.ndarray:
    """offset + amplitude sin(2 pi k / period), k = 0..n-1 (n a multiple of period): over whole
    periods mean(e^2) = offset^2 + amplitude^2 / 2 and max(e) = offset + amplitude (k = period/4)."""
    assert n % period == 0 and period % 4 == 0
    return offset + amplitude * np.sin(2 * math.pi * np.arange(n) / period)


@pytest.mark.parametrize("chunk", [CHUNK, 7])
def test_free_motion_position_rmse_and_worst_error(chunk: int) -> None:
    task = fresh(FreeMotionTask())
    n = 5000
    e = sinusoid_error(n, offset=0.003, amplitude=0.002, period=100)
    feed(task, None, times(n), chunk=chunk, position_error=e)
    m = task.metrics(None)
    # sqrt(3^2 + 2^2 / 2) mm over the whole episode, whatever the batch size
    assert m["position_rmse_mm"] == pytest.approx(math.sqrt(9.0 + 2.0), rel=1e-9)
    assert m["position_max_error_mm"] == pytest.approx(5.0, rel=1e-12)


def test_free_motion_torque_effort_is_the_mean_over_physics_steps() -> None:
    task = fresh(FreeMotionTask())
    n = 1000
    effort = np.where(np.arange(n) < 250, 2.0, 0.4)  # 250 steps at 2, 750 at 0.4
    feed(task, None, times(n), effort=effort)
    assert task.metrics(None)["torque_effort"] == pytest.approx((250 * 2.0 + 750 * 0.4) / 1000, rel=1e-12)


def test_free_motion_6dof_orientation_rmse_deg() -> None:
    task = fresh(FreeMotionTask(task_dof=6))
    n = 2000
    ori = np.where(np.arange(n) % 2 == 0, 0.01, 0.03)  # rad, half and half
    feed(task, None, times(n), orientation_error=ori)
    m = task.metrics(None)
    assert m["orientation_rmse_deg"] == pytest.approx(math.degrees(math.sqrt((0.01**2 + 0.03**2) / 2)), rel=1e-12)
    assert "orientation_rmse_deg" not in fresh(FreeMotionTask(task_dof=3)).metrics(None)


@pytest.mark.parametrize(("error", "success"), [(0.0049, True), (0.0051, False)])
def test_free_motion_success_is_rmse_below_5_mm(error: float, success: bool) -> None:
    task = fresh(FreeMotionTask())
    feed(task, None, times(200), position_error=np.full(200, error))
    assert task.is_success(None) is success


def test_free_motion_reward_terms() -> None:
    task = fresh(FreeMotionTask())
    assert task.reward_term_names() == ("tracking", "effort")
    terms = task.reward_terms(None, 0.004, 0.3, 2.0)
    assert terms == pytest.approx({"tracking": -0.4 * 0.1, "effort": -2e-3}, rel=1e-12, abs=0)
    # tracking saturates at 10 cm of error (-1 per policy step); the effort term does not
    assert task.reward_terms(None, 0.5, 0.0, 300.0) == pytest.approx({"tracking": -1.0, "effort": -0.3}, rel=1e-12)


def test_free_motion_6dof_orientation_reward_term() -> None:
    task = fresh(FreeMotionTask(task_dof=6))
    assert task.reward_term_names() == ("tracking", "effort", "orientation")
    terms = task.reward_terms(None, 0.004, 0.01, 2.0)
    assert terms["orientation"] == pytest.approx(-0.5 * 0.05, rel=1e-12)
    assert task.reward_terms(None, 0.0, 1.0, 0.0)["orientation"] == pytest.approx(-10 * 0.05, rel=1e-12)  # saturates at 0.2 rad


# ---------------------------------------------------------------------------------------------
# The batch's torque effort and peak torque (PhysicsBatch.effort / .peak_torque / .torque_demand
# as the env computes them from the applied torques)


def test_batch_effort_peak_torque_and_position_error_definitions() -> None:
    from js10_env.control.kernels import policy_step_records

    limit = np.array([100.0, 200.0, 50.0, 10.0, 10.0, 5.0])
    torques = np.zeros((4, 6))
    torques[0] = [50.0, -100.0, 0.0, 0.0, 0.0, 0.0]  # (0.5)^2 + (-0.5)^2 = 0.5, peak 100
    torques[1] = [0.0, 0.0, 0.0, 0.0, 0.0, -5.0]  # 1, peak 5
    torques[2] = [-10.0, 20.0, 5.0, 1.0, -1.0, 0.5]  # 0.01 + 0.01 + 0.01 + 0.01 + 0.01 + 0.01, peak 20
    positions = np.zeros((4, 3))
    reference = np.zeros((4, 3))
    positions[0] = [0.003, 0.004, 0.012]  # 3-4-12: |.| = 13 mm, in plane 5 mm
    error, effort, peak = policy_step_records(positions, reference, torques, limit, False, 3)
    assert len(error) == len(effort) == len(peak) == 3  # the first `done` rows only
    np.testing.assert_allclose(effort, [0.5, 1.0, 0.06], rtol=1e-12)
    np.testing.assert_allclose(peak, [100.0, 5.0, 20.0], rtol=0)
    assert error[0] == pytest.approx(0.013, rel=1e-12)
    error_plane, _, _ = policy_step_records(positions, reference, torques, limit, True, 3)
    assert error_plane[0] == pytest.approx(0.005, rel=1e-12)  # Polishing: the surface plane only


def test_torque_demand_is_before_the_actuator_limits() -> None:
    from js10_env.control.kernels import apply_and_record

    limit = np.array([100.0, 200.0, 50.0, 10.0, 10.0, 5.0])
    torque = np.array([150.0, -100.0, 0.0, 0.0, 0.0, 2.0])
    ctrl = np.zeros(6)
    torques, demands, positions, speeds, ori = np.zeros((2, 6)), np.zeros(2), np.zeros((2, 3)), np.zeros(2), np.zeros(2)
    twist = np.array([0.3, 0.0, 0.4, 9.0, 9.0, 9.0])
    error = np.array([9.0, 9.0, 9.0, 0.0, 0.06, 0.08])
    apply_and_record(torque, limit, ctrl, 1, torques, demands, np.array([1.0, 2.0, 3.0]), positions, twist, speeds, error, ori)
    assert demands[1] == pytest.approx(1.5, rel=1e-12)  # max |tau| / tau_max, unclipped
    np.testing.assert_array_equal(torques[1], [100.0, -100.0, 0.0, 0.0, 0.0, 2.0])  # applied: clipped
    np.testing.assert_array_equal(ctrl, torques[1])
    assert speeds[1] == pytest.approx(0.5, rel=1e-12)  # linear speed only
    assert ori[1] == pytest.approx(0.1, rel=1e-12)  # rotation-vector error norm only
    np.testing.assert_array_equal(positions[1], [1.0, 2.0, 3.0])


# ---------------------------------------------------------------------------------------------
# SingularApproach: settling time (to 5 mm), residual speed, final error, peak torque,
# minimum singular value, wrist drift, saturation


def singular_env(qpos: np.ndarray | None = None, q_start: np.ndarray | None = None, jacobian: np.ndarray | None = None, twist=None) -> SimpleNamespace:
    return SimpleNamespace(
        plant=SimpleNamespace(data=SimpleNamespace(qpos=np.zeros(6) if qpos is None else qpos)),
        q_start=np.zeros(6) if q_start is None else q_start,
        state=SimpleNamespace(jacobian=np.eye(6) if jacobian is None else jacobian, twist=np.zeros(6) if twist is None else twist, position=np.zeros(3)),
    )


def settling_trace() -> tuple[np.ndarray, np.ndarray]:
    """3 s at 1 kHz: the error falls (> 5 mm), passes inside 5 mm for 100 steps, overshoots out
    again, the last violation is 5.1 mm at step index 449, 5.0 mm (inside: <=) at 450, 1 mm after."""
    n = 3000
    e = np.empty(n)
    speed = np.empty(n)
    e[:300] = np.linspace(0.1, 0.006, 300)
    speed[:300] = 0.5
    e[300:400] = 0.003  # inside the tolerance, passing through
    speed[300:400] = 0.2
    e[400:449] = 0.008
    speed[400:449] = 0.3
    e[449] = 0.0051  # the last violation
    speed[449] = 0.3
    e[450] = 0.005  # on the tolerance: settled
    e[451:] = 0.001
    speed[450:] = 0.01
    return e, speed


def test_singular_settling_time_is_the_first_step_after_the_last_violation_of_5_mm() -> None:
    task = fresh(SingularApproachTask())
    assert task.settle_tolerance == 0.005
    e, speed = settling_trace()
    feed(task, singular_env(), times(len(e)), position_error=e, speed=speed)
    m = task.metrics(singular_env())
    assert m["settled"] == 1.0
    assert m["settling_time_s"] == pytest.approx(0.451, abs=1e-12)  # end time of step index 450
    assert m["final_error_mm"] == pytest.approx(1.0, rel=1e-12)
    assert task.is_success(singular_env()) is True


def test_singular_residual_speed_is_the_rms_speed_over_every_step_within_5_mm() -> None:
    """Every physics step with error <= 5 mm counts, also the pass-through before the final settle
    (the 100 steps at 0.2 m/s), not only the steps after the settling time."""
    task = fresh(SingularApproachTask())
    e, speed = settling_trace()
    feed(task, singular_env(), times(len(e)), position_error=e, speed=speed)
    inside = 100 + (3000 - 450)  # steps 300..399 and 450..2999
    expected = 1e3 * math.sqrt((100 * 0.2**2 + 2550 * 0.01**2) / inside)
    assert task.metrics(singular_env())["residual_speed_mm_s"] == pytest.approx(expected, rel=1e-12)


def test_singular_settling_after_a_violation_at_the_end_of_a_batch() -> None:
    task = fresh(SingularApproachTask())
    n = 1000
    e = np.full(n, 0.001)
    e[:460] = 0.02  # the last violation is the last step (index 459) of the 23rd batch
    feed(task, singular_env(), times(n), position_error=e)
    assert task.metrics(singular_env())["settling_time_s"] == pytest.approx(0.461, abs=1e-12)  # the next batch's first step


def test_singular_settled_from_the_start() -> None:
    task = fresh(SingularApproachTask())
    feed(task, singular_env(), times(500), position_error=np.full(500, 0.004))
    assert task.metrics(singular_env())["settling_time_s"] == pytest.approx(0.001, abs=1e-15)


def test_singular_not_settled_when_the_last_step_violates() -> None:
    task = fresh(SingularApproachTask())
    n = 3000
    e = np.full(n, 0.001)
    e[-1] = 0.0051  # out of tolerance at the very end: not settled
    feed(task, singular_env(), times(n), position_error=e, speed=np.full(n, 0.002))
    m = task.metrics(singular_env())
    assert m["settled"] == 0.0
    assert m["settling_time_s"] == 3.0  # the task's duration
    assert task.duration == 3.0
    assert m["final_error_mm"] == pytest.approx(5.1, rel=1e-12)
    assert m["residual_speed_mm_s"] == pytest.approx(2.0, rel=1e-12)
    assert task.is_success(singular_env()) is False


def test_singular_residual_speed_is_nan_if_never_within_5_mm() -> None:
    task = fresh(SingularApproachTask())
    feed(task, singular_env(), times(200), position_error=np.full(200, 0.05), speed=np.full(200, 1.0))
    assert math.isnan(task.metrics(singular_env())["residual_speed_mm_s"])


def test_singular_peak_torque_min_singular_value_and_wrist_drift() -> None:
    task = fresh(SingularApproachTask())
    n = 200
    peak = np.full(n, 50.0)
    peak[137] = 321.5
    jacobians = []
    for a, b, c in ((3.0, 2.0, 0.5), (1.0, 0.2, 4.0), (0.9, 0.8, 0.7)):
        j = np.zeros((6, 6))
        j[0, 0], j[1, 1], j[2, 2] = a, b, c
        j[3:, 3:] = 1e-6 * np.eye(3)  # the angular rows do not count: position rows only
        jacobians.append(j)
    env = singular_env()

    def update(k: int) -> None:
        env.state.jacobian = jacobians[k % 3]
        task.policy_update(env)

    feed(task, env, times(n), after_batch=update, peak_torque=peak, position_error=np.full(n, 0.001))
    q_start = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    qpos = q_start + np.array([0.5, -0.5, 0.5, 0.01, -0.05, 0.02])  # the wrist: joints 4-6 only
    m = task.metrics(singular_env(qpos=qpos, q_start=q_start))
    assert m["peak_torque_Nm"] == 321.5
    assert m["min_singular_value"] == pytest.approx(0.2, rel=1e-12)
    assert m["wrist_drift_deg"] == pytest.approx(math.degrees(0.05), rel=1e-9)


def test_singular_reward_terms() -> None:
    task = fresh(SingularApproachTask())
    assert task.reward_term_names() == ("tracking", "settled_motion", "saturation", "effort")
    # torque demands 0.5, 1.0, 1.4, 0.9 of the limits: log1p(max(d - 0.9, 0) / 0.1) = 0, ln 2, ln 6, 0
    demand = np.array([0.5, 1.0, 1.4, 0.9] * 5)
    feed(task, singular_env(), times(20), torque_demand=demand, position_error=np.full(20, 0.01))
    overload = (math.log(2.0) + math.log(6.0)) / 4
    env = singular_env(twist=np.array([0.012, 0.0, 0.016, 5.0, 5.0, 5.0]))  # |v| = 0.02 m/s; the angular part ignored
    terms = task.reward_terms(env, 0.01, 0.0, 3.0)
    assert terms == pytest.approx({"tracking": -0.2 * 0.1, "settled_motion": -0.4 * 0.05, "saturation": -2.0 * overload, "effort": -3e-3}, rel=1e-12)
    # settled motion counts within 2 cm of the target only; both terms saturate at 10 x their scale
    far = task.reward_terms(env, 0.021, 0.0, 0.0)
    assert far["settled_motion"] == 0.0
    assert far["tracking"] == pytest.approx(-0.42 * 0.1, rel=1e-12)
    fast = task.reward_terms(singular_env(twist=np.array([0.0, 3.0, 0.0, 0.0, 0.0, 0.0])), 1.0, 0.0, 0.0)
    assert fast["settled_motion"] == 0.0  # not near
    assert fast["tracking"] == pytest.approx(-1.0, rel=1e-12)
    near_fast = task.reward_terms(singular_env(twist=np.array([0.0, 3.0, 0.0, 0.0, 0.0, 0.0])), 0.019, 0.0, 0.0)
    assert near_fast["settled_motion"] == pytest.approx(-0.5, rel=1e-12)
    # the saturation term is the last policy step's overload only
    feed(task, singular_env(), times(20) + 1.0, torque_demand=np.full(20, 0.95), position_error=np.full(20, 0.01))
    assert task.reward_terms(singular_env(), 0.01, 0.0, 0.0)["saturation"] == pytest.approx(-2.0 * math.log1p(0.5), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# ObstacleCircling: minimum clearance, collision count (a new contact counts once)


def test_obstacle_collision_count_counts_each_new_contact_once() -> None:
    task = fresh(ObstacleCirclingTask())
    n = 400
    touching = np.zeros(n, dtype=bool)
    contacts = [
        (0, 3),  # touching from the episode's first step: 1
        (10, 15),  # 2
        (38, 46),  # across the batch boundary at 40: still one contact, 3
        (60, 61),  # a single step, 4
        (79, 81),  # the last step of a batch and the first of the next, 5
        (100, 160),  # three batches long, 6
        (161, 162),  # a new contact after one step apart, 7
        (399, 400),  # the episode's last step, 8
    ]
    for a, b in contacts:
        touching[a:b] = True
    feed(task, None, times(n), obstacle_contact=touching, position_error=np.full(n, 0.001))
    assert task.metrics(None)["collision_count"] == 8.0
    assert task.is_success(None) is False


def test_obstacle_min_clearance_is_the_smallest_clearance_at_the_policy_steps() -> None:
    task = fresh(ObstacleCirclingTask())
    env = SimpleNamespace(last_clearance=math.inf)
    clearances = [0.2, 0.05, 0.031, 0.08, 0.12]

    def update(k: int) -> None:
        env.last_clearance = clearances[k]
        task.policy_update(env)

    assert task.metrics(env)["min_clearance_mm"] == math.inf  # before any policy step
    feed(task, env, times(100), after_batch=update, position_error=np.full(100, 0.004))
    m = task.metrics(env)
    assert m["min_clearance_mm"] == pytest.approx(31.0, rel=1e-12)
    assert m["collision_count"] == 0.0
    assert m["position_rmse_mm"] == pytest.approx(4.0, rel=1e-12)


@pytest.mark.parametrize(("error", "success"), [(0.0099, True), (0.0101, False)])
def test_obstacle_success_is_no_collision_and_rmse_below_10_mm(error: float, success: bool) -> None:
    task = fresh(ObstacleCirclingTask())
    feed(task, None, times(100), position_error=np.full(100, error))
    assert task.is_success(None) is success


def test_obstacle_reward_terms() -> None:
    task = fresh(ObstacleCirclingTask())
    assert task.reward_term_names() == ("tracking", "effort", "clearance")
    near = task.reward_terms(SimpleNamespace(last_clearance=0.029), 0.002, 0.0, 1.0)
    assert near == pytest.approx({"tracking": -0.02, "effort": -1e-3, "clearance": -1.0}, rel=1e-12)
    assert task.reward_terms(SimpleNamespace(last_clearance=0.031), 0.002, 0.0, 1.0)["clearance"] == 0.0
    assert task.reward_terms(SimpleNamespace(last_clearance=-0.01), 0.0, 0.0, 0.0)["clearance"] == -1.0  # penetrating


def test_obstacle_clearance_margin_pays_the_growth_of_the_worst_shortfall() -> None:
    """``clearance_reward_distance`` d: each step's clearance_margin is minus the growth of
    max(0, d - running minimum) / d, so a step that sets no new minimum below d pays 0 and an episode's
    terms sum to -max(0, d - min_clearance) / d (closed forms on a synthetic clearance trace); the env
    weights it by ``reward_weights`` and sums it into the reward; without the option there is no term."""
    task = fresh(ObstacleCirclingTask(clearance_reward_distance=0.12))
    assert task.reward_term_names() == ("tracking", "effort", "clearance", "clearance_margin")
    env = SimpleNamespace(last_clearance=math.inf)
    trace = [0.2, 0.108, 0.115, 0.09, 0.09, 0.1, 0.06, 0.3]
    want = [0.0, -0.012 / 0.12, 0.0, -0.018 / 0.12, 0.0, 0.0, -0.03 / 0.12, 0.0]
    got = []
    for c in trace:
        env.last_clearance = c
        task.policy_update(env)
        got.append(task.reward_terms(env, 0.0, 0.0, 0.0)["clearance_margin"])
    assert got == pytest.approx(want, rel=1e-9, abs=1e-15)
    assert sum(got) == pytest.approx(-(0.12 - 0.06) / 0.12, rel=1e-12)
    task.reset_metrics()
    env.last_clearance = 0.11
    task.policy_update(env)
    assert task.reward_terms(env, 0.0, 0.0, 0.0)["clearance_margin"] == pytest.approx(-0.01 / 0.12, rel=1e-12)  # a new episode pays afresh


def test_env_weights_the_clearance_margin_term_and_sums_it_into_the_reward() -> None:
    env = gym.make("JS10/ObstacleCircling-v1", clearance_reward_distance=0.2, reward_weights={"clearance_margin": 5.0}).unwrapped
    env.reset(seed=3)
    total = 0.0
    for _ in range(50):
        _, reward, _, _, info = env.step(np.zeros(env.action_space.shape))
        assert reward == pytest.approx(sum(v for k, v in info.items() if k.startswith("reward_")), rel=1e-12)
        total += info["reward_clearance_margin"]
    low = env.task.min_clearance
    assert low < 0.2
    assert total == pytest.approx(-5.0 * (0.2 - low) / 0.2, rel=1e-9)
    plain = gym.make("JS10/ObstacleCircling-v1").unwrapped
    plain.reset(seed=3)
    assert "reward_clearance_margin" not in plain.step(np.zeros(plain.action_space.shape))[4]
    for bad in (0.03, 1.5, -0.1, float("nan"), "0.1", True):
        with pytest.raises(ConfigError, match="clearance_reward_distance"):
            gym.make("JS10/ObstacleCircling-v1", clearance_reward_distance=bad)
        with pytest.raises(ConfigError, match="clearance_reward_distance"):
            ObstacleCirclingTask(clearance_reward_distance=bad)
    with pytest.raises(ConfigError, match="ObstacleCircling only"):
        gym.make("JS10/FreeMotion-v1", clearance_reward_distance=0.1)


# ---------------------------------------------------------------------------------------------
# Polishing: time to contact, impact peak (200 ms window), rebound peak (10-200 ms), force RMSE
# and contact-lost fraction (after the window), path RMSE, peak force, orientation, effort


def polishing_trace(n: int, contact: int, before: float, after: float, values: dict[int, float]) -> tuple[np.ndarray, np.ndarray]:
    """Times and normal force of n steps at 1 kHz with first contact at step index ``contact``:
    ``before`` until then, ``after`` from then on, ``values[offset]`` at contact + offset ms (the
    contact step itself at offset 0); the steps at +10 ms and +200 ms are left out."""
    t = times(n)
    fn = np.where(np.arange(n) < contact, before, after)
    for offset, value in values.items():
        fn[contact + offset] = value
    keep = np.ones(n, dtype=bool)
    keep[[contact + 10, contact + 200]] = False
    return t[keep], fn[keep]


def test_polishing_time_to_contact_is_the_first_force_above_0_5_N() -> None:
    task = fresh(PolishingTask())
    n = 3000
    t = times(n)
    fn = np.zeros(n)
    fn[500] = 0.3
    fn[700] = 0.5  # on the threshold: not a contact (strictly above)
    fn[1233] = 0.501  # the first contact, t = 1.234 s, inside a batch
    fn[1234:] = 5.0
    feed(task, None, t, normal_force=fn)
    assert task.contact_force_threshold == 0.5
    assert task.metrics(None)["time_to_contact_s"] == pytest.approx(1.234, abs=1e-12)


def test_polishing_impact_peak_is_the_largest_force_in_the_first_200_ms_of_contact() -> None:
    task = fresh(PolishingTask())
    t, fn = polishing_trace(3000, contact=1233, before=0.0, after=5.0, values={0: 2.0, 199: 80.0, 201: 90.0})
    feed(task, None, t, normal_force=fn)
    m = task.metrics(None)
    assert m["impact_peak_N"] == 80.0  # 199 ms after contact: in; 201 ms: out
    assert m["rebound_peak_N"] == 80.0  # the rebound window ends with the impact window
    assert m["peak_force_N"] == 90.0  # the whole episode
    assert m["time_to_contact_s"] == pytest.approx(1.234, abs=1e-12)


def test_polishing_rebound_peak_is_the_largest_force_10_to_200_ms_after_contact() -> None:
    task = fresh(PolishingTask())
    values = {0: 20.0, 3: 100.0, 9: 50.0, 11: 45.0, 150: 30.0, 201: 60.0}
    t, fn = polishing_trace(3000, contact=999, before=0.0, after=5.0, values=values)
    feed(task, None, t, normal_force=fn)
    m = task.metrics(None)
    assert m["impact_peak_N"] == 100.0  # 3 ms after contact
    assert m["rebound_peak_N"] == 45.0  # 9 ms: before the rebound window; 11 ms: in it
    assert m["peak_force_N"] == 100.0


def test_polishing_force_rmse_and_contact_lost_fraction_after_the_impact_window() -> None:
    task = fresh(PolishingTask())
    assert task.force_setpoint == -5.0
    values = {3: 50.0, 201: 40.0}
    values.update({k: 0.0 for k in range(50, 60)})  # no force in the impact window: not counted
    values.update({k: 0.0 for k in range(500, 510)})  # 10 steps without force: contact lost
    values.update({k: 0.3 for k in range(600, 605)})  # 5 steps with a little force: not lost
    values.update({k: 6.0 for k in range(1000, 1100)})  # 100 steps 1 N above the set-point
    n, contact = 3000, 999
    t, fn = polishing_trace(n, contact=contact, before=0.0, after=5.0, values=values)
    feed(task, None, t, normal_force=fn)
    m = task.metrics(None)
    held = n - contact - 201  # offsets 201..2000 ms, all after the 200 ms window
    assert held == 1800
    expected = math.sqrt((35.0**2 + 10 * 5.0**2 + 5 * 4.7**2 + 100 * 1.0**2) / held)
    assert m["force_rmse_N"] == pytest.approx(expected, rel=1e-12)
    assert m["contact_lost_fraction"] == pytest.approx(10 / held, rel=1e-12)
    assert task.is_success(None) is False


@pytest.mark.parametrize(("setpoint", "force", "success"), [(-5.0, 5.49, True), (-5.0, 5.51, False), (-8.0, 7.6, True), (-8.0, 5.0, False)])
def test_polishing_success_is_force_rmse_below_0_5_N(setpoint: float, force: float, success: bool) -> None:
    task = fresh(PolishingTask(force_setpoint=setpoint))
    t, fn = polishing_trace(1500, contact=499, before=0.0, after=force, values={})
    feed(task, None, t, normal_force=fn)
    assert task.metrics(None)["force_rmse_N"] == pytest.approx(abs(force - abs(setpoint)), rel=1e-9)
    assert task.is_success(None) is success


@pytest.mark.parametrize("contact", [999, 2000])
def test_polishing_path_rmse_counts_steps_in_contact_from_the_path_start(contact: int) -> None:
    """The path error counts from t0 = 1.5 s, and only once in contact (first contact at 1.0 s,
    before t0, or at 2.001 s, after it)."""
    task = fresh(PolishingTask())
    assert task.path.t0 == 1.5
    n = 4000
    t = times(n)
    fn = np.where(np.arange(n) >= contact, 5.0, 0.0)
    e = np.full(n, 0.1)  # not counted: before contact or before t0
    counted = np.arange(n) >= max(contact, 1500)  # from t = 1.501 s or from the contact
    e[counted] = np.where(np.arange(n)[counted] % 2 == 0, 0.001, 0.003)
    keep = np.arange(n) != 1499  # t = 1.5 s on the boundary: left out
    feed(task, None, t[keep], normal_force=fn[keep], position_error=e[keep])
    m = task.metrics(None)
    assert m["path_rmse_mm"] == pytest.approx(math.sqrt((1.0 + 9.0) / 2), rel=1e-12)
    assert m["time_to_contact_s"] == pytest.approx((contact + 1) * DT, abs=1e-12)
    assert "position_rmse_mm" not in m


def test_polishing_orientation_rmse_and_torque_effort_cover_the_whole_episode() -> None:
    task = fresh(PolishingTask())
    n = 2000
    t = times(n)
    fn = np.where(np.arange(n) >= 1000, 5.0, 0.0)
    ori = np.where(np.arange(n) < 1000, 0.02, 0.01)  # before and after contact alike
    effort = np.where(np.arange(n) < 500, 1.0, 0.2)
    feed(task, None, t, normal_force=fn, orientation_error=ori, effort=effort)
    m = task.metrics(None)
    assert m["orientation_rmse_deg"] == pytest.approx(math.degrees(math.sqrt((0.02**2 + 0.01**2) / 2)), rel=1e-12)
    assert m["torque_effort"] == pytest.approx((500 * 1.0 + 1500 * 0.2) / 2000, rel=1e-12)


def test_polishing_metrics_without_contact() -> None:
    task = fresh(PolishingTask())
    n = 1000
    fn = np.where(np.arange(n) % 3 == 0, 0.4, 0.0)  # below the contact threshold throughout
    feed(task, None, times(n), normal_force=fn, orientation_error=np.full(n, 0.01), effort=np.full(n, 0.5))
    m = task.metrics(None)
    for name in ("impact_peak_N", "rebound_peak_N", "force_rmse_N", "path_rmse_mm", "time_to_contact_s", "contact_lost_fraction"):
        assert math.isnan(m[name]), name
    assert m["peak_force_N"] == 0.4
    assert m["orientation_rmse_deg"] == pytest.approx(math.degrees(0.01), rel=1e-12)
    assert m["torque_effort"] == pytest.approx(0.5, rel=1e-12)
    assert task.is_success(None) is False


def polishing_env(time: float, gap: float, force_mean: float = 0.0, force_peak: float = 0.0, dt: float = 0.02, surface: float = 0.5) -> SimpleNamespace:
    return SimpleNamespace(
        time=time, dt=dt, step_force_mean=force_mean, step_force_peak=force_peak, state=SimpleNamespace(position=np.array([0.85, 0.0, surface + gap]))
    )


def test_polishing_reward_terms_before_contact() -> None:
    task = fresh(PolishingTask())
    task.reset(np.random.default_rng(0))
    task.reset_metrics()
    assert task.reward_term_names() == ("path", "orientation", "force", "impact", "approach_time", "approach_progress", "effort")
    s = task.surface_z
    terms = task.reward_terms(polishing_env(0.5, 0.25, force_mean=2.0, force_peak=12.0, surface=s), 0.004, 0.01, 2.0)
    assert terms == pytest.approx(
        {
            "path": 0.0,  # the path starts at t0 = 1.5 s
            "orientation": -0.5 * 0.05,
            "force": 0.0,  # not in contact yet
            "impact": -(12.0 - 5.0) / 5.0,  # the approach is in the impact phase
            "approach_time": -0.1,
            "approach_progress": 10.0 * (0.3 - 0.25),  # from the start gap 0.3 m
            "effort": -2e-3,
        },
        rel=1e-12,
        abs=1e-15,
    )
    # the potential's difference per step; a negative gap (penetration) counts as 0
    assert task.reward_terms(polishing_env(0.52, 0.2, surface=s), 0.0, 0.0, 0.0)["approach_progress"] == pytest.approx(0.5, rel=1e-12)
    assert task.reward_terms(polishing_env(0.54, -0.01, surface=s), 0.0, 0.0, 0.0)["approach_progress"] == pytest.approx(2.0, rel=1e-12)
    assert task.reward_terms(polishing_env(0.56, 0.01, surface=s), 0.0, 0.0, 0.0)["approach_progress"] == pytest.approx(-0.1, rel=1e-12)
    # the impact term charges the peak above the set-point only
    assert task.reward_terms(polishing_env(0.58, 0.01, force_peak=4.0, surface=s), 0.0, 0.0, 0.0)["impact"] == 0.0


def test_polishing_reward_terms_in_contact() -> None:
    task = fresh(PolishingTask(thesis_setting=True))
    task.reset(np.random.default_rng(0))
    task.reset_metrics()
    t = times(1000)
    fn = np.where(np.arange(1000) >= 999, 5.0, 0.0)  # first contact at t = 1.0 s
    feed(task, None, t, normal_force=fn)
    assert task.first_contact == pytest.approx(1.0, abs=1e-12)
    in_window = task.reward_terms(polishing_env(1.21, 0.0, force_mean=7.0, force_peak=30.0), 0.004, 0.0, 0.0)  # step began at 1.19 s
    assert in_window["impact"] == pytest.approx(-25.0 / 5.0, rel=1e-12)
    assert in_window["force"] == pytest.approx(-(2.0 / 5.0) * 0.25, rel=1e-12)
    assert in_window["approach_time"] == 0.0
    assert in_window["path"] == 0.0  # before t0
    after_window = task.reward_terms(polishing_env(1.23, 0.0, force_mean=3.0, force_peak=30.0), 0.004, 0.0, 0.0)  # began at 1.21 s
    assert after_window["impact"] == 0.0
    assert after_window["force"] == pytest.approx(-(2.0 / 5.0) * 0.25, rel=1e-12)  # |3 - 5|: both sides
    on_path = task.reward_terms(polishing_env(1.5, 0.0, force_mean=5.0), 0.004, 0.0, 0.0)
    assert on_path["path"] == pytest.approx(-0.4 * 0.1, rel=1e-12)
    assert on_path["force"] == 0.0
    # saturation: path at 10 cm, force at 20 N off, impact at 2000 N above the set-point
    assert task.reward_terms(polishing_env(2.0, 0.0, force_mean=100.0), 1.0, 1.0, 0.0) == pytest.approx(
        {"path": -1.0, "orientation": -0.5, "force": -1.0, "impact": 0.0, "approach_time": 0.0, "approach_progress": 0.0, "effort": 0.0},
        rel=1e-12,
        abs=1e-15,
    )
    task.first_contact = 1.99
    assert task.reward_terms(polishing_env(2.0, 0.0, force_peak=1e5), 0.0, 0.0, 0.0)["impact"] == pytest.approx(-2000.0 / 5.0, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# The env: reward_weights multiply the terms in info, and the reward is their sum


def test_reward_weights_multiply_the_terms_and_the_reward_is_their_sum() -> None:
    from js10_env.env import JS10Env

    weights = {"tracking": 2.5, "effort": 0.5}
    plain = JS10Env(task="FreeMotion")
    weighted = JS10Env(task="FreeMotion", reward_weights=weights)
    plain.reset(seed=3)
    weighted.reset(seed=3)
    action = plain.action_for(400.0)
    for _ in range(3):
        _, r_plain, *_, info_plain = plain.step(action)
        _, r_weighted, *_, info_weighted = weighted.step(action)
        names = [k for k in info_plain if k.startswith("reward_")]
        assert sorted(names) == ["reward_effort", "reward_tracking"]
        assert r_plain == pytest.approx(sum(info_plain[k] for k in names), rel=1e-12, abs=1e-15)
        assert r_weighted == pytest.approx(sum(info_weighted[k] for k in names), rel=1e-12, abs=1e-15)
        for k in names:
            assert info_plain[k] < 0.0
            assert info_weighted[k] == pytest.approx(weights[k.removeprefix("reward_")] * info_plain[k], rel=1e-12)
    plain.close()
    weighted.close()
