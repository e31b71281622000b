"""The action space: its layout, its decoding into the OSC's set-point and gains, and the thesis
controller as an action (:meth:`ActionCodec.action_for`).

Action (Box [-1, 1], out-of-range values clipped, NaN/inf refused), with k task motion axes::

    [offsets (k)] [log-stiffness (k)] [damping ratio (1)] [Polishing: force offset, Kd approach, Kd contact, log eps_th]

``fixed_gains`` keeps only the offsets. The decoded values are held for the next ``frame_skip``
physics steps in a :class:`HeldCommand`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import pinocchio as pin

from js10_env.config import EnvConfig
from js10_env.control.osc import ForceTarget
from js10_env.errors import ConfigError, InputError

_EYE3 = np.eye(3)  # the Polishing force target's task frame (never written)


@dataclass
class HeldCommand:
    """What the policy's latest action commands, held over one policy step."""

    offsets: np.ndarray = field(default_factory=lambda: np.zeros(6))
    """Set-point offsets on the six task axes (m, rad)."""
    target_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    """The orientation set-point (the task's rotation turned by the rotational offsets)."""
    force_offset: float = 0.0
    """Force set-point offset (N, Polishing)."""
    kd_approach: float = 0.0
    """Kd of eq. 4.19's approach damping (1/s)."""
    kd_contact: float = 0.0
    """Kd of eq. 4.18's after-impact damping (1/s)."""
    threshold: float = 0.1
    """eps_threshold of eq. 4.19 (m)."""
    force_target: ForceTarget | None = None
    """The force target of eq. 4.14-4.17 (Polishing)."""


class ActionCodec:
    """The action layout of one env and its mapping onto the OSC.

    Args:
        config: the env's validated options (ranges, action mode, residual base and scale).
        task: the task (motion axes, force set-point, rotation).
        nominal_kp: the base OSC stiffness on the six axes (kept where no action sets it).
        controller: the OSC whose gains a decoded action sets.
    """

    def __init__(self, config: EnvConfig, task: Any, nominal_kp: np.ndarray, controller: Any) -> None:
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
        size = 2 * k + 1 + (4 if self.polishing else 0) if self.variable else k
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
        return layout

    def _residual(self, config: EnvConfig) -> tuple[np.ndarray, np.ndarray | None]:
        scale = np.asarray(config.residual_scale, dtype=float) if _numeric(config.residual_scale) else np.array(np.nan)
        if scale.ndim == 0:
            scale = np.full(self.space.shape, float(scale))
        if scale.shape != self.space.shape or not np.all(np.isfinite(scale)) or np.any(scale < 0) or np.any(scale > 2):
            raise ConfigError(f"residual_scale must be one value or {self.space.shape[0]} values in [0, 2], got {config.residual_scale!r}")
        base = config.residual_base
        return scale.copy(), (self.action_for(**base).astype(np.float64) if base is not None else None)

    def action_for(
        self, kp: float, damping_ratio: float = 1.0, kd_approach: float = 0.0, kd_contact: float = 0.0, approach_threshold: float | None = None
    ) -> np.ndarray:
        """The action (of the plain action space, before any residual) for zero offsets,
        stiffness ``kp`` (1/s^2) on every motion axis, damping ratio ``damping_ratio`` and, for
        Polishing, the eq. 4.19 gain ``kd_approach`` with its threshold ``approach_threshold`` (m;
        default the env's) and the after-impact gain ``kd_contact`` (1/s): the thesis controller
        as an action. Values outside the env's ranges raise."""
        a = np.zeros(self.space.shape, dtype=np.float32)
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

    def prepare(self, action: Any) -> np.ndarray:
        """The action as float64, checked (shape, finite), clipped to the box and, with a
        residual base, added to the thesis action."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != self.space.shape:
            raise InputError(f"action must have shape {self.space.shape}, got {a.shape}")
        if not np.isfinite(a).all():
            raise InputError(f"action must be finite, got {a}")
        a = np.minimum(np.maximum(a, -1.0), 1.0)  # np.clip's values, at a third of its overhead
        if self.residual_action is not None:
            a = np.clip(self.residual_action + self.residual_scale * a, -1.0, 1.0)
        return a

    def reset(self, command: HeldCommand) -> None:
        """The command before the first action of an episode: no offsets, the default Kd off."""
        task = self.task
        command.offsets = np.zeros(6)
        command.target_rotation = task.rotation
        command.force_offset = command.kd_approach = command.kd_contact = 0.0
        command.threshold = self.approach_threshold
        if self.polishing:
            command.force_target = ForceTarget(np.eye(3), (False, False, True), np.array([0.0, 0.0, task.force_setpoint, 0.0, 0.0, 0.0]))

    def decode(self, a: np.ndarray, command: HeldCommand) -> None:
        """Decode a prepared action into ``command`` and the controller's gains."""
        task = self.task
        k = self.n_offsets
        axes = self.motion_axes
        command.offsets = np.zeros(6)
        command.offsets[axes] = a[:k] * self.offset_scale
        rotation_offset = command.offsets[3:]
        command.target_rotation = pin.exp3(rotation_offset) @ task.rotation if rotation_offset.any() else task.rotation
        if self.variable:
            lo, hi = self.log_k
            kp = self.nominal_kp.copy()
            kp[axes] = np.exp(lo + (a[k : 2 * k] + 1.0) * 0.5 * (hi - lo))
            zlo, zhi = self.zeta_range
            zeta = zlo + (a[2 * k] + 1.0) * 0.5 * (zhi - zlo)
            # within the bounds by construction (a is finite and clipped to [-1, 1])
            self.controller.set_gains(kp, np.full(6, zeta), check=False)
            if self.polishing:
                command.force_offset = float(a[2 * k + 1]) * self.max_force_offset
                command.kd_approach = (float(a[2 * k + 2]) + 1.0) * 0.5 * self.kd_max
                command.kd_contact = (float(a[2 * k + 3]) + 1.0) * 0.5 * self.kd_max
                tlo, thi = self.log_threshold
                command.threshold = math.exp(tlo + (float(a[2 * k + 4]) + 1.0) * 0.5 * (thi - tlo))
        if self.polishing:
            fz = task.force_setpoint + command.force_offset
            command.force_target = ForceTarget(_EYE3, (False, False, True), np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0]))


def _finite(value: object) -> bool:
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool) and math.isfinite(value)


def _numeric(value: object) -> bool:
    if isinstance(value, (list, tuple)):
        return all(_finite(v) for v in value)
    return _finite(value)
