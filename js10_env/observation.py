"""The observation vector (53 values, plus the opt-in extras) and its layout.

Every entry is something a real robot measures or knows (joint state, tool pose and twist by
forward kinematics, the wrist F/T reading, the task's reference and set-point, the episode's
phase); nothing about the plant's unmodelled effects. Scales are in docs/environments.md.

``EnvConfig.observation_extras`` appends short-memory terms, in the order given, after the 53
(:data:`OBSERVATION_EXTRAS`): the tool's position error at millimetre resolution, a leaky
integral of it, a leaky integral of Polishing's force error, the held set-point offset and the
previous action. They are
computed from the same measurements, so a policy that sees them can infer what the plant does
(a steady error is friction or payload the model lacks) instead of memorising one plant's offset.
Without extras the observation is exactly the 53 values, to the bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from js10_env.control.osc import MotionTarget, orientation_error_axis_angle

OBS_SIZE = 53
"""The size of the observation without extras."""
NEAR_GAP_SCALE = 0.01
"""Polishing's observation 48 is tanh(gap / NEAR_GAP_SCALE): 0 at contact, 0.29 at 3 mm, 1 beyond 3 cm."""

#: Observation layout: name -> (start, stop).
OBS_LAYOUT: dict[str, tuple[int, int]] = {
    "q_over_pi": (0, 6),
    "qd_over_3": (6, 12),
    "tool_position": (12, 15),
    "tool_rotation_6d": (15, 21),
    "tool_twist": (21, 27),
    "reference_position": (27, 30),
    "reference_lookahead_0.1s_0.2s": (30, 36),
    "position_error_dm": (36, 39),
    "orientation_error_rad": (39, 42),
    "ft_force_over_10N_ft_torque_Nm": (42, 48),
    "task_distance": (48, 49),
    "singularity_cos_q3_sin_q5": (49, 51),
    "force_setpoint_over_10N": (51, 52),
    "episode_phase": (52, 53),
}

OBSERVATION_EXTRAS: dict[str, str] = {
    "position_error_mm": "tool position error x, y, z (measured minus reference) in mm, clipped to +-10 (3 values)",
    "position_error_integral": (
        "leaky integral of the tool position error over the policy steps, I_k = exp(-dt/tau) I_(k-1) + dt e_k, "
        "tau = error_integral_timeconst, in mm s, clipped to +-10 (3 values; 0 at reset)"
    ),
    "force_error_integral": (
        "Polishing only: leaky integral (as above) of the force error, F/T z reading minus the commanded force "
        "set-point, in N s, clipped to +-10 (1 value; 0 at reset)"
    ),
    "set_point_offset_mm": (
        "the held set-point offset on x, y, z (set-point minus reference) in mm, clipped to +-10 (3 values; 0 at reset); "
        "with offset_mode='incremental' it is the state the offset actions move"
    ),
    "previous_action": (
        "the action applied at the previous step, in the action box (with a residual base: base plus scaled residual, clipped) (action size values; 0 at reset)"
    ),
}
"""The opt-in observation terms of ``EnvConfig.observation_extras``: name -> what it holds."""
EXTRA_CLIP = 10.0
"""Every extra but ``previous_action`` is clipped to +-EXTRA_CLIP (mm, mm s or N s)."""


def extra_size(name: str, action_size: int) -> int:
    """How many values the extra term ``name`` adds."""
    return {"position_error_mm": 3, "position_error_integral": 3, "force_error_integral": 1, "set_point_offset_mm": 3}.get(name, action_size)


def observation_layout(extras: tuple[str, ...] = (), action_size: int = 0) -> dict[str, tuple[int, int]]:
    """:data:`OBS_LAYOUT` followed by the ``extras`` (each under its own name, in the given order)."""
    layout = dict(OBS_LAYOUT)
    start = OBS_SIZE
    for name in extras:
        stop = start + extra_size(name, action_size)
        layout[name] = (start, stop)
        start = stop
    return layout


class ObservationBuilder:
    """Builds :data:`OBS_LAYOUT`'s vector for ``task`` under ``controller`` (whose
    orientation-error convention the orientation entry uses)."""

    def __init__(
        self, task: Any, controller: Any, polishing: bool, extras: tuple[str, ...] = (), *, dt: float = 0.02, timeconst: float = 0.5, action_size: int = 0
    ) -> None:
        self.task = task
        self.controller = controller
        self.polishing = polishing
        self.six_axes = len(task.task_axes) == 6
        self.extras = tuple(extras)
        self.layout = observation_layout(self.extras, action_size)
        """Name -> (start, stop) of every entry, the extras included."""
        self.size = max(stop for _, stop in self.layout.values())
        self.decay = math.exp(-dt / timeconst)
        self.dt = dt
        self.error_integral = np.zeros(3)
        self.force_integral = 0.0
        self.previous_action = np.zeros(action_size)
        self.set_point_offset = np.zeros(3)

    def reset(self) -> None:
        """Zero the extras' memory (the integrals and the previous action) for a new episode."""
        self.error_integral[:] = 0.0
        self.force_integral = 0.0
        self.previous_action[:] = 0.0
        self.set_point_offset[:] = 0.0

    def advance(self, state: Any, reference: np.ndarray, ft: np.ndarray, force_setpoint: float, action: np.ndarray, offsets: np.ndarray | None = None) -> None:
        """One policy step of the extras' memory, from the step's end: the integrals take the error
        now, the previous action becomes ``action`` (the step's applied action, in the box) and
        the held set-point offset ``offsets`` (m, the first three of the command's six)."""
        if not self.extras:
            return
        self.error_integral *= self.decay
        self.error_integral += self.dt * (state.position - reference)
        self.force_integral = self.decay * self.force_integral + self.dt * (float(ft[2]) - force_setpoint) if self.polishing else 0.0
        self.previous_action[:] = action
        if offsets is not None:
            self.set_point_offset[:] = offsets[:3]

    def _extras(self, err: np.ndarray) -> list[np.ndarray]:
        parts: list[np.ndarray] = []
        for name in self.extras:
            if name == "position_error_mm":
                parts.append(np.clip(1e3 * err, -EXTRA_CLIP, EXTRA_CLIP))
            elif name == "position_error_integral":
                parts.append(np.clip(1e3 * self.error_integral, -EXTRA_CLIP, EXTRA_CLIP))
            elif name == "set_point_offset_mm":
                parts.append(np.clip(1e3 * self.set_point_offset, -EXTRA_CLIP, EXTRA_CLIP))
            elif name == "force_error_integral":
                parts.append(np.array([min(max(self.force_integral, -EXTRA_CLIP), EXTRA_CLIP)]))
            else:
                parts.append(self.previous_action.copy())
        return parts

    def build(self, state: Any, references: np.ndarray, ft: np.ndarray, force_setpoint: float, distance: float, time: float) -> np.ndarray:
        """The observation at ``state`` with the reference now and ahead (``references``, 3 x 3),
        the F/T reading ``ft``, the force set-point (N, Polishing), the task's distance (m) and
        the episode time (s)."""
        task = self.task
        pos, ahead1, ahead2 = references[0], references[1], references[2]
        rot = state.rotation
        err = state.position - pos
        if not self.six_axes:
            ori = np.zeros(3)
        elif self.controller.config.orientation_error == "axis_angle":  # task_error's, without building a target
            ori = orientation_error_axis_angle(state.rotation, task.rotation)
        else:
            ori = self.controller.task_error(state, MotionTarget(pos, task.rotation))[0][3:]
        fset = force_setpoint / 10.0 if self.polishing else 0.0
        # Polishing: the gap at millimetre resolution, where the approach is decided (the far gap
        # is in the position error's z); the other tasks: the distance in dm
        dist_feature = math.tanh(max(distance, 0.0) / NEAR_GAP_SCALE) if self.polishing else 10.0 * distance
        return np.concatenate(
            [
                state.q / math.pi,
                state.qd / 3.0,
                state.position,
                rot[:, 0],
                rot[:, 1],
                state.twist,
                pos,
                ahead1,
                ahead2,
                10.0 * err,
                ori,
                ft[:3] / 10.0,
                ft[3:],
                [dist_feature, math.cos(state.q[2]), math.sin(state.q[4]), fset, time / task.duration],
                *(self._extras(err) if self.extras else []),
            ]
        )
