"""The action space: its layout, its decoding into the OSC's set-point and gains, and the thesis
controller as an action (:meth:`ActionCodec.action_for`).

Action (Box [-1, 1], out-of-range values clipped, NaN/inf refused), with k task motion axes::

    [offsets (k)] [log-stiffness (k)] [damping ratio (1)] [Polishing: force offset, Kd approach, Kd contact, log eps_th]
    [null_space_actions: log k_o, log f(X_o), log joint-limit gain, posture offsets (6), posture gain]

``fixed_gains`` keeps only the offsets (and the null-space dimensions). The decoded values are
held for the next ``frame_skip`` physics steps in a :class:`HeldCommand`. With
``offset_mode="incremental"`` the offset dimensions are rates: the held offsets integrate them
(``EnvConfig.offset_mode``), and a zero offset action holds them.

The null-space dimensions (``null_space_actions``, ObstacleCircling-v1) shape how the redundancy
is used; everything they set is a joint torque that the OSC projects through N^T (eq. 3.42), so
the tool's task-space motion is unaffected to the model's accuracy:

- ``log_obstacle_gain``: k_o of eq. 4.7, ``obstacle_gain * obstacle_gain_factor ** a``;
- ``log_obstacle_influence``: f(X_o) of eq. 4.7, ``obstacle_influence * obstacle_influence_factor ** a``;
- ``log_joint_limit_gain``: the joint-limit potential's gain, ``g * joint_limit_gain_factor ** a``
  with g = ``joint_limit_gain`` (or ``joint_limit_gain_reference`` where that is 0), off at a = -1;
- ``posture_offsets`` (6): the posture target q_pref = q_start + ``max_posture_offset * a`` per
  joint, q_start the episode's start configuration;
- ``posture_gain``: k = ``posture_gain_max * (a + 1) / 2`` of Gamma_p = A(q) k (q_pref - q) (damped
  by the OSC's null-space dissipation -A k_vq qdot), off at a = -1.

At a = 0 the three potentials are the constructor's (``exp(0)`` is exactly 1: the same episodes to
the bit as without the null-space dimensions); :meth:`ActionCodec.action_for` gives that, with
the posture gain off.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import pinocchio as pin

from js10_env import _libm
from js10_env.config import EnvConfig
from js10_env.control.osc import ForceTarget
from js10_env.errors import ConfigError, InputError

_EYE3 = np.eye(3)  # the Polishing force target's task frame (never written)
_PRESS_AXES = (False, False, True)  # its force-controlled axis: z
N_NULL_SPACE = 10
"""Null-space dimensions: log k_o, log f(X_o), log joint-limit gain, 6 posture offsets, posture gain."""
FORCE_SERVO_CONTACT_GAP = 0.0005
"""The force servo's contact test (m): the measured tool position within this of the known
workpiece surface (the controller's kinematics, as eq. 4.19's eps). The F/T reading cannot tell
contact: while the tool accelerates in free space, the inertia below the sensor reads forces of
the set-point's order and more."""


class ForceServoGate:
    """When the force servo acts: once the measured gap has stayed under
    :data:`FORCE_SERVO_CONTACT_GAP` for ``delay`` (a gap above it restarts the wait).

    Args:
        delay: how long (s) the contact test must hold; the env gives the metrics' impact window
            (``PolishingTask.impact_window``), so that the impact's peak is not integrated.
    """

    def __init__(self, delay: float) -> None:
        self.delay = delay
        """How long (s) the contact test must hold before the servo acts."""
        self.since = math.inf
        """The time the gap last fell under the contact gap (inf: not in contact)."""

    def reset(self) -> None:
        self.since = math.inf

    def update(self, gap: float, time: float) -> bool:
        """Whether the servo acts at ``time`` (s), the measured gap being ``gap`` (m)."""
        if not gap < FORCE_SERVO_CONTACT_GAP:
            self.since = math.inf
            return False
        if math.isinf(self.since):
            self.since = time
        return time - self.since >= self.delay - 1e-9


@dataclass
class HeldCommand:
    """What the policy's latest action commands, held over one policy step."""

    offsets: np.ndarray = field(default_factory=lambda: np.zeros(6))
    """Set-point offsets on the six task axes (m, rad)."""
    target_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    """The orientation set-point (the task's rotation turned by the rotational offsets)."""
    force_offset: float = 0.0
    """Force set-point offset (N, Polishing)."""
    force_servo: float = 0.0
    """The force servo's held offset (N, Polishing; ``EnvConfig.force_servo_gain``), added to ``force_offset``."""
    kd_approach: float = 0.0
    """Kd of eq. 4.19's approach damping (1/s)."""
    kd_contact: float = 0.0
    """Kd of eq. 4.18's after-impact damping (1/s)."""
    threshold: float = 0.1
    """eps_threshold of eq. 4.19 (m)."""
    force_target: ForceTarget | None = None
    """The force target of eq. 4.14-4.17 (Polishing)."""
    obstacle_gain: float = 0.0
    """k_o of eq. 4.7 (null-space actions; else the constructor's)."""
    obstacle_influence: float = 0.0
    """f(X_o) of eq. 4.7 (m)."""
    joint_limit_gain: float = 0.0
    """Gain of the null-space joint-limit potential (1/s^2; 0: off)."""
    posture_offsets: np.ndarray = field(default_factory=lambda: np.zeros(6))
    """Posture target minus the episode's start configuration (rad)."""
    posture_gain: float = 0.0
    """Gain k of the posture torque A(q) k (q_pref - q) (1/s^2; 0: off)."""


class ActionCodec:
    """The action layout of one env and its mapping onto the OSC.

    Args:
        config: the env's validated options (ranges, action mode, residual base and scale).
        task: the task (motion axes, force set-point, rotation).
        nominal_kp: the base OSC stiffness on the six axes (kept where no action sets it).
        controller: the OSC whose gains a decoded action sets.
        policy_dt: the policy step (s), for incremental offsets.
    """

    def __init__(self, config: EnvConfig, task: Any, nominal_kp: np.ndarray, controller: Any, policy_dt: float = 0.02) -> None:
        self.task = task
        self.controller = controller
        self.polishing = task.name == "Polishing"
        self.variable = config.action_mode == "variable_impedance"
        self.nominal_kp = nominal_kp
        self.n_offsets = k = len(task.motion_axes)
        self.log_k = (math.log(config.stiffness_range[0]), math.log(config.stiffness_range[1]))
        self.zeta_range = tuple(config.damping_ratio_range)
        self.kd_max = config.kd_max
        self.approach_threshold = config.approach_threshold
        self.log_threshold = (math.log(config.approach_threshold_range[0]), math.log(config.approach_threshold_range[1]))
        self.max_force_offset = config.max_force_offset
        self.motion_axes = np.array(task.motion_axes, dtype=np.intp)
        self.offset_scale = np.array([config.max_position_offset if ax < 3 else config.max_rotation_offset for ax in task.motion_axes])
        self.incremental = config.offset_mode == "incremental"
        """Whether the offset dimensions are the offsets' rates (``EnvConfig.offset_mode``)."""
        self.offset_step = self.offset_scale * (policy_dt / config.offset_ramp_time)
        """Incremental offsets: the change per policy step at action +-1 (m, rad)."""
        self.servo_step = config.offset_servo_gain * policy_dt
        """Incremental offsets: the servo's change per policy step per metre of observed error (K dt)."""
        self.servo_axes = np.array([i for i, ax in enumerate(task.motion_axes) if ax < 3], dtype=np.intp)
        """Indices (into the offset slice) of the position axes the servo moves."""
        self.force_servo_step = config.force_servo_gain * policy_dt
        """The force servo's change per policy step per N of force error (K_f dt; 0: off)."""
        size = 2 * k + 1 + (4 if self.polishing else 0) if self.variable else k
        self.null_space = config.null_space_actions
        """Whether the null-space dimensions are appended (module docstring)."""
        self.null_start = size
        """Index of the first null-space dimension."""
        self.obstacle_gain, self.obstacle_influence = config.obstacle_gain, config.obstacle_influence
        self.joint_limit_gain = config.joint_limit_gain
        self.log_obstacle_gain_factor = math.log(config.obstacle_gain_factor)
        self.log_obstacle_influence_factor = math.log(config.obstacle_influence_factor)
        self.log_joint_limit_factor = math.log(config.joint_limit_gain_factor)
        self.joint_limit_centre = config.joint_limit_gain if config.joint_limit_gain > 0 else config.joint_limit_gain_reference
        self.max_posture_offset, self.posture_gain_max = config.max_posture_offset, config.posture_gain_max
        if self.null_space:
            size += N_NULL_SPACE
        self.space = gym.spaces.Box(-1.0, 1.0, (size,), dtype=np.float32)
        self.layout = self._layout()
        """Action layout: name -> (start, stop)."""
        self.residual_scale, self.residual_action = self._residual(config)

    def _layout(self) -> dict[str, tuple[int, int]]:
        k = self.n_offsets
        layout = {"offsets": (0, k)}
        if self.variable:
            layout |= {"log_stiffness": (k, 2 * k), "damping_ratio": (2 * k, 2 * k + 1)}
            if self.polishing:
                layout |= {"force_offset": (2 * k + 1, 2 * k + 2), "kd_approach": (2 * k + 2, 2 * k + 3)}
                layout |= {"kd_contact": (2 * k + 3, 2 * k + 4), "log_approach_threshold": (2 * k + 4, 2 * k + 5)}
        if self.null_space:
            j = self.null_start
            layout |= {"log_obstacle_gain": (j, j + 1), "log_obstacle_influence": (j + 1, j + 2), "log_joint_limit_gain": (j + 2, j + 3)}
            layout |= {"posture_offsets": (j + 3, j + 9), "posture_gain": (j + 9, j + 10)}
        return layout

    def _residual(self, config: EnvConfig) -> tuple[np.ndarray, np.ndarray | None]:
        scale = np.asarray(config.residual_scale, dtype=float) if _numeric(config.residual_scale) else np.array(np.nan)
        if scale.ndim == 0:
            scale = np.full(self.space.shape, float(scale))
        if scale.shape != self.space.shape or not np.all(np.isfinite(scale)) or np.any(scale < 0) or np.any(scale > 2):
            raise ConfigError(f"residual_scale must be one value or {self.space.shape[0]} values in [0, 2], got {config.residual_scale!r}")
        return scale.copy(), self._residual_base(config.residual_base)

    def _residual_base(self, base: dict[str, Any] | None) -> np.ndarray | None:
        """``action_for(**base)`` as float64, with the keys checked against ``action_for``'s arguments
        and any bad value refused naming ``residual_base``."""
        if base is None:
            return None
        allowed = list(inspect.signature(self.action_for).parameters)
        unknown = [k for k in base if k not in allowed]
        if unknown:
            raise ConfigError(f"residual_base's keys must be action_for's arguments {allowed}, got unknown {unknown}")
        if "kp" not in base:
            raise ConfigError(f"residual_base must give 'kp' (action_for's stiffness, 1/s^2), got {base!r}")
        try:
            return self.action_for(**base).astype(np.float64)
        except ConfigError as exc:
            raise ConfigError(f"residual_base: {exc}") from exc

    def action_for(
        self, kp: float, damping_ratio: float = 1.0, kd_approach: float = 0.0, kd_contact: float = 0.0, approach_threshold: float | None = None,
        *, obstacle_gain: float | None = None, obstacle_influence: float | None = None, joint_limit_gain: float | None = None,
        posture_offsets: Any = None, posture_gain: float = 0.0,
    ) -> np.ndarray:  # fmt: skip
        """The action (of the plain action space, before any residual) for zero offsets,
        stiffness ``kp`` (1/s^2) on every motion axis, damping ratio ``damping_ratio`` and, for
        Polishing, the eq. 4.19 gain ``kd_approach`` with its threshold ``approach_threshold`` (m;
        default the env's) and the after-impact gain ``kd_contact`` (1/s): the thesis controller
        as an action. With the null-space dimensions, the potentials' ``obstacle_gain``,
        ``obstacle_influence`` and ``joint_limit_gain`` (default: the env's options, which the
        action then reproduces exactly), the posture target's ``posture_offsets`` (rad, six, from
        the start configuration; default zero) and ``posture_gain`` (1/s^2; default 0: off).
        Values outside the env's ranges raise."""
        a = np.zeros(self.space.shape, dtype=np.float32)
        if self.null_space:
            self._null_space_action(a, obstacle_gain, obstacle_influence, joint_limit_gain, posture_offsets, posture_gain)
        elif any(v is not None for v in (obstacle_gain, obstacle_influence, joint_limit_gain, posture_offsets)) or posture_gain:
            raise ConfigError("obstacle_gain, obstacle_influence, joint_limit_gain, posture_offsets and posture_gain need null_space_actions=True")
        if not self.variable:
            return a
        lo, hi = self.log_k
        if not (_finite(kp) and math.exp(lo) * (1 - 1e-9) <= kp <= math.exp(hi) * (1 + 1e-9)):
            raise ConfigError(f"kp must be within the env's stiffness_range {math.exp(lo):g}..{math.exp(hi):g}, got {kp!r}")
        zlo, zhi = self.zeta_range
        if not (_finite(damping_ratio) and zlo <= damping_ratio <= zhi):
            raise ConfigError(f"damping_ratio must be within {zlo:g}..{zhi:g}, got {damping_ratio!r}")
        k = self.n_offsets
        a[k : 2 * k] = min(max(2.0 * (math.log(kp) - lo) / (hi - lo) - 1.0, -1.0), 1.0)
        a[2 * k] = 2.0 * (damping_ratio - zlo) / (zhi - zlo) - 1.0
        if self.polishing:
            for name, value in (("kd_approach", kd_approach), ("kd_contact", kd_contact)):
                if not (_finite(value) and 0.0 <= value <= self.kd_max):
                    raise ConfigError(f"{name} must be within 0..{self.kd_max:g} (the env's kd_max), got {value!r}")
            a[2 * k + 2] = 2.0 * kd_approach / self.kd_max - 1.0
            a[2 * k + 3] = 2.0 * kd_contact / self.kd_max - 1.0
            threshold = self.approach_threshold if approach_threshold is None else approach_threshold
            tlo, thi = self.log_threshold
            if not (_finite(threshold) and math.exp(tlo) * (1 - 1e-9) <= threshold <= math.exp(thi) * (1 + 1e-9)):
                raise ConfigError(
                    f"approach_threshold must be within the env's approach_threshold_range {math.exp(tlo):g}..{math.exp(thi):g} m, got {threshold!r}"
                )
            a[2 * k + 4] = 2.0 * (math.log(threshold) - tlo) / (thi - tlo) - 1.0
        return np.clip(a, -1.0, 1.0)

    def _null_space_action(
        self, a: np.ndarray, obstacle_gain: float | None, obstacle_influence: float | None, joint_limit_gain: float | None,
        posture_offsets: Any, posture_gain: float,
    ) -> None:  # fmt: skip
        """Write the null-space dimensions of ``a`` (see :meth:`action_for`)."""
        j = self.null_start

        def log_scaled(name: str, value: float | None, centre: float, log_factor: float) -> float:
            if value is None or value == centre:
                return 0.0
            x = (math.log(value) - math.log(centre)) / log_factor if _finite(value) and value > 0 else math.nan
            if not (math.isfinite(x) and -1.0 - 1e-9 <= x <= 1.0 + 1e-9):
                f = math.exp(log_factor)
                raise ConfigError(f"{name} must be within {centre / f:g}..{centre * f:g}, got {value!r}")
            return min(max(x, -1.0), 1.0)

        a[j] = log_scaled("obstacle_gain", obstacle_gain, self.obstacle_gain, self.log_obstacle_gain_factor)
        a[j + 1] = log_scaled("obstacle_influence", obstacle_influence, self.obstacle_influence, self.log_obstacle_influence_factor)
        jl = self.joint_limit_gain if joint_limit_gain is None else joint_limit_gain
        if isinstance(jl, (int, float)) and not isinstance(jl, bool) and jl == 0:
            a[j + 2] = -1.0
        else:
            a[j + 2] = log_scaled("joint_limit_gain (or 0: off)", jl, self.joint_limit_centre, self.log_joint_limit_factor)
        if posture_offsets is not None:
            off = np.asarray(posture_offsets, dtype=float)
            m = self.max_posture_offset
            if off.shape != (6,) or not np.all(np.isfinite(off)) or np.any(np.abs(off) > m * (1 + 1e-9)):
                raise ConfigError(f"posture_offsets must be six values within +-{m:g} rad (max_posture_offset), got {posture_offsets!r}")
            a[j + 3 : j + 9] = np.clip(off / m, -1.0, 1.0)
        if not (_finite(posture_gain) and 0.0 <= posture_gain <= self.posture_gain_max):
            raise ConfigError(f"posture_gain must be within 0..{self.posture_gain_max:g} (posture_gain_max), got {posture_gain!r}")
        a[j + 9] = 2.0 * posture_gain / self.posture_gain_max - 1.0

    def prepare(self, action: Any) -> np.ndarray:
        """The action as float64, checked (shape, finite), clipped to the box and, with a
        residual base, added to the thesis action."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != self.space.shape:
            raise InputError(f"action must have shape {self.space.shape}, got {a.shape}")
        if not np.isfinite(a).all():
            raise InputError(f"action must be finite, got {a}")
        return self._clip(a)

    def prepare_batch(self, actions: np.ndarray) -> np.ndarray:
        """:meth:`prepare` of every row of ``actions`` (n, action dims), float64 and finite as the
        caller checked (the native vector env's whole batch): the same values row by row."""
        return self._clip(actions)

    def _clip(self, a: np.ndarray) -> np.ndarray:
        a = np.minimum(np.maximum(a, -1.0), 1.0)  # np.clip's values, at a third of its overhead
        if self.residual_action is not None:
            a = np.clip(self.residual_action + self.residual_scale * a, -1.0, 1.0)
        return a

    def reset(self, command: HeldCommand) -> None:
        """The command before the first action of an episode: no offsets, the default Kd off."""
        task = self.task
        command.offsets = np.zeros(6)
        command.target_rotation = task.rotation
        command.force_offset = command.kd_approach = command.kd_contact = command.force_servo = 0.0
        command.threshold = self.approach_threshold
        if self.polishing:
            command.force_target = ForceTarget(_EYE3, _PRESS_AXES, np.array([0.0, 0.0, task.force_setpoint, 0.0, 0.0, 0.0]))
        command.obstacle_gain, command.obstacle_influence = self.obstacle_gain, self.obstacle_influence
        command.joint_limit_gain = self.joint_limit_gain
        command.posture_offsets = np.zeros(6)
        command.posture_gain = 0.0

    def decode(self, a: np.ndarray, command: HeldCommand, position_error: np.ndarray | None = None, force_error: float | None = None) -> None:
        """Decode a prepared action into ``command`` and the controller's gains; with the offset
        servo, ``position_error`` (m, x y z) is the error it acts on; with the force servo,
        ``force_error`` (N, F - F_d; None while it waits for contact) is the error it acts on."""
        task = self.task
        k = self.n_offsets
        axes = self.motion_axes
        if self.incremental:  # the held offsets integrate the rate, within +-max offset
            held = command.offsets[axes] + a[:k] * self.offset_step
            if self.servo_step > 0.0 and position_error is not None:
                servo_axes = self.servo_axes
                held[servo_axes] -= self.servo_step * position_error[axes[servo_axes]]
            command.offsets = np.zeros(6)
            command.offsets[axes] = np.minimum(np.maximum(held, -self.offset_scale), self.offset_scale)
        else:
            command.offsets = np.zeros(6)
            command.offsets[axes] = a[:k] * self.offset_scale
        rotation_offset = command.offsets[3:]
        command.target_rotation = pin.exp3(rotation_offset) @ task.rotation if rotation_offset.any() else task.rotation
        if self.variable:
            lo, hi = self.log_k
            kp = self.nominal_kp.copy()
            kp[axes] = _libm.exp(lo + (a[k : 2 * k] + 1.0) * 0.5 * (hi - lo))
            zlo, zhi = self.zeta_range
            zeta = zlo + (float(a[2 * k]) + 1.0) * 0.5 * (zhi - zlo)
            # within the bounds by construction (a is finite and clipped to [-1, 1]); one ratio for every axis
            self.controller.set_gains(kp, zeta, check=False)
            if self.polishing:
                command.force_offset = float(a[2 * k + 1]) * self.max_force_offset
                command.kd_approach = (float(a[2 * k + 2]) + 1.0) * 0.5 * self.kd_max
                command.kd_contact = (float(a[2 * k + 3]) + 1.0) * 0.5 * self.kd_max
                tlo, thi = self.log_threshold
                command.threshold = math.exp(tlo + (float(a[2 * k + 4]) + 1.0) * 0.5 * (thi - tlo))
        if self.polishing:
            fz = task.force_setpoint + command.force_offset
            if self.force_servo_step > 0.0:
                if force_error is not None:
                    held = command.force_servo - self.force_servo_step * force_error
                    command.force_servo = min(max(held, -self.max_force_offset), self.max_force_offset)
                fz += command.force_servo
            command.force_target = ForceTarget.unchecked(_EYE3, _PRESS_AXES, np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0]))
        if self.null_space:
            j = self.null_start
            # exp(0) is exactly 1: action 0 gives the constructor's gains to the bit
            command.obstacle_gain = self.obstacle_gain * math.exp(float(a[j]) * self.log_obstacle_gain_factor)
            command.obstacle_influence = self.obstacle_influence * math.exp(float(a[j + 1]) * self.log_obstacle_influence_factor)
            a_jl = float(a[j + 2])
            command.joint_limit_gain = 0.0 if a_jl <= -1.0 else self.joint_limit_centre * math.exp(a_jl * self.log_joint_limit_factor)
            command.posture_offsets = a[j + 3 : j + 9] * self.max_posture_offset
            command.posture_gain = (float(a[j + 9]) + 1.0) * 0.5 * self.posture_gain_max


def _finite(value: object) -> bool:
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool) and math.isfinite(value)


def _numeric(value: object) -> bool:
    if isinstance(value, (list, tuple)):
        return all(_finite(v) for v in value)
    return _finite(value)
