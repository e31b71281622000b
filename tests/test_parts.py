"""The env's parts on their own: each checked against an independent computation, not against the
env that composes them (js10_env.actions, .references, .observation, .trace, .config)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from js10_env.actions import ActionCodec, HeldCommand
from js10_env.config import EnvConfig
from js10_env.control.osc import OperationalSpaceController, OSCConfig
from js10_env.errors import ConfigError, InputError
from js10_env.observation import OBS_LAYOUT, OBS_SIZE, ObservationBuilder
from js10_env.references import LOOKAHEAD, ReferenceTable
from js10_env.tasks import TASKS
from js10_env.trace import TraceRecorder


def _codec(task_name: str, **options: object) -> tuple[ActionCodec, object, OperationalSpaceController]:
    config = EnvConfig(task=task_name, **options)  # type: ignore[arg-type]
    task = TASKS[task_name]()
    controller = OperationalSpaceController(OSCConfig(task_axes=task.task_axes))
    return ActionCodec(config, task, np.full(6, 400.0), controller), task, controller


def test_action_layout_covers_the_box_without_gaps() -> None:
    for name, size in (("FreeMotion", 7), ("Polishing", 15)):
        codec, _, _ = _codec(name)
        spans = sorted(codec.layout.values())
        assert spans[0][0] == 0 and spans[-1][1] == size == codec.space.shape[0]
        assert all(a[1] == b[0] for a, b in zip(spans, spans[1:], strict=False))
    codec, _, _ = _codec("FreeMotion", action_mode="fixed_gains")
    assert codec.layout == {"offsets": (0, 3)} and codec.space.shape == (3,)


def test_decoding_inverts_action_for_in_physical_units() -> None:
    """action_for(kp, zeta, Kd, Kd, eps) decoded gives back those values (log and linear maps written
    out here), and offsets scale to max_position_offset at +-1."""
    codec, task, controller = _codec("Polishing")
    command = HeldCommand()
    codec.reset(command)
    a = codec.action_for(900.0, 0.8, 30.0, 60.0, 0.02).astype(np.float64)
    a[0] = 0.5  # x offset: half of max_position_offset (0.02 m)
    codec.decode(codec.prepare(a), command)
    assert command.offsets[0] == pytest.approx(0.01) and not command.offsets[1:].any()
    assert command.kd_approach == pytest.approx(30.0, rel=1e-6) and command.kd_contact == pytest.approx(60.0, rel=1e-6)
    assert command.threshold == pytest.approx(0.02, rel=1e-6)
    k = len(task.motion_axes)
    lo, hi = math.log(25.0), math.log(2500.0)
    expected_kp = math.exp(lo + (a[k] + 1.0) / 2.0 * (hi - lo))
    assert expected_kp == pytest.approx(900.0, rel=1e-6)
    fz = command.force_target.wrench[2]
    assert fz == pytest.approx(task.force_setpoint)  # no force offset in the thesis action


def test_prepare_clips_refuses_and_adds_the_residual() -> None:
    codec, _, _ = _codec("FreeMotion", residual_base={"kp": 2500.0}, residual_scale=0.5)
    base = codec.action_for(2500.0).astype(np.float64)
    np.testing.assert_array_equal(codec.prepare(np.zeros(7)), base)
    np.testing.assert_array_equal(codec.prepare(np.full(7, 5.0)), np.clip(base + 0.5, -1.0, 1.0))
    with pytest.raises(InputError, match="shape"):
        codec.prepare(np.zeros(3))
    with pytest.raises(InputError, match="finite"):
        codec.prepare(np.full(7, np.nan))


def test_reference_table_is_the_task_reference_at_the_physics_times() -> None:
    task = TASKS["FreeMotion"]()
    task.reset(np.random.default_rng(0))
    table = ReferenceTable(task, frame_skip=20, physics_dt=0.001, max_steps=250)
    table.tabulate()
    for step in (0, 7, 249):
        times, pos, vel6, acc6 = table.physics(step * 20)
        expected_times = step * 20 * 0.001 + 0.001 * np.arange(20)
        np.testing.assert_allclose(times, expected_times, rtol=0, atol=1e-12)
        p, v, a = task.reference_batch(expected_times)
        np.testing.assert_allclose(pos, p, rtol=0, atol=1e-12)
        np.testing.assert_allclose(vel6[:, :3], v, rtol=0, atol=1e-12)
        np.testing.assert_allclose(acc6[:, :3], a, rtol=0, atol=1e-12)
        assert not vel6[:, 3:].any() and not acc6[:, 3:].any()
        np.testing.assert_allclose(table.observed(step * 20, step * 0.02), task.reference_batch(step * 0.02 + LOOKAHEAD)[0], atol=1e-12)
    times, pos, _, _ = table.physics(250 * 20 + 3)  # past the table: computed directly
    np.testing.assert_allclose(pos, task.reference_batch(times)[0], atol=0)


def test_observation_entries_sit_where_the_layout_says() -> None:
    task = TASKS["FreeMotion"]()
    task.reset(np.random.default_rng(1))
    builder = ObservationBuilder(task, OperationalSpaceController(OSCConfig(task_axes=task.task_axes)), polishing=False)

    class State:
        q = np.linspace(-1.0, 1.0, 6)
        qd = np.linspace(0.3, -0.3, 6)
        position = np.array([0.8, 0.1, 0.9])
        rotation = np.eye(3)
        twist = np.arange(6) * 0.01

    refs = np.array([[0.81, 0.1, 0.9], [0.82, 0.11, 0.9], [0.83, 0.12, 0.9]])
    ft = np.array([1.0, -2.0, 3.0, 0.1, 0.2, 0.3])
    obs = builder.build(State, refs, ft, 0.0, 0.05, 1.25)
    assert obs.shape == (OBS_SIZE,) and sum(b - a for a, b in OBS_LAYOUT.values()) == OBS_SIZE

    def part(name: str) -> np.ndarray:
        a, b = OBS_LAYOUT[name]
        return obs[a:b]

    np.testing.assert_allclose(part("q_over_pi"), State.q / math.pi)
    np.testing.assert_allclose(part("position_error_dm"), 10.0 * (State.position - refs[0]))
    np.testing.assert_allclose(part("reference_lookahead_0.1s_0.2s"), refs[1:].ravel())
    np.testing.assert_allclose(part("ft_force_over_10N_ft_torque_Nm"), [0.1, -0.2, 0.3, 0.1, 0.2, 0.3])
    assert part("task_distance")[0] == pytest.approx(0.5) and part("episode_phase")[0] == pytest.approx(1.25 / task.duration)
    np.testing.assert_allclose(part("singularity_cos_q3_sin_q5"), [math.cos(State.q[2]), math.sin(State.q[4])])


def test_trace_recorder_series() -> None:
    rec = TraceRecorder(polishing=True, six_axes=False)

    class State:
        position = np.array([0.0, 0.003, 0.5])
        q = np.zeros(6)

    rec.physics_step(0.001, State, np.array([0.0, 0.0, 0.4]), np.zeros(6), 2.0, -1.5, np.ones(6))
    rec.policy_step(0.02, None, np.eye(6))
    series = rec.arrays()
    assert series["position_error_mm"][0] == pytest.approx(3.0)  # in the surface plane only
    assert series["normal_force_N"][0] == 2.0 and math.isnan(series["clearance_mm"][0]) and series["min_singular_value"][0] == pytest.approx(1.0)
    rec.clear()
    assert rec.arrays() == {}


def test_config_names_the_bad_option() -> None:
    with pytest.raises(ConfigError, match="frame_skip"):
        EnvConfig(frame_skip=0)
    with pytest.raises(ConfigError, match="unknown options"):
        EnvConfig.from_kwargs(task="FreeMotion", frameskip=20)
    assert EnvConfig().osc_config() == OSCConfig()
