"""The observation vector (53 values) and its layout.

Every entry is something a real robot measures or knows (joint state, tool pose and twist by
forward kinematics, the wrist F/T reading, the task's reference and set-point, the episode's
phase); nothing about the plant's unmodelled effects. Scales are in docs/environments.md.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from js10_env.control.osc import MotionTarget, orientation_error_axis_angle

OBS_SIZE = 53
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


class ObservationBuilder:
    """Builds :data:`OBS_LAYOUT`'s vector for ``task`` under ``controller`` (whose
    orientation-error convention the orientation entry uses)."""

    def __init__(self, task: Any, controller: Any, polishing: bool) -> None:
        self.task = task
        self.controller = controller
        self.polishing = polishing
        self.six_axes = len(task.task_axes) == 6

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
            ]
        )
