"""The obstacle potential of thesis eq. 4.5-4.7 on the points subjected to it (PSPs).

The PSPs (eq. 4.5) are by default, on every arm and tool collision segment, the point closest
to the obstacle's centre, so the potential covers the links' whole surface rather than a few
fixed points; :func:`thesis_points` gives the thesis's own (the origins of joints 2-5 and the
tool tip; env option ``obstacle_points="thesis"``). Each PSP's potential (eq. 4.7) acts through its translational Jacobian as the joint
torque Gamma_o of eq. 4.6, which the OSC projects through N^T. :class:`ObstaclePotential` holds
the segments and evaluates them with the compiled kernel
(:func:`~js10_env.control.kernels.obstacle_psp_torque`) on the analytic model's own chain, or
with Pinocchio's frames where the chain is not a serial z-revolute one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from js10_env.control.kernels import HAVE_NUMBA, obstacle_psp_torque
from js10_env.control.osc import obstacle_avoidance_torque
from js10_env.model import AnalyticModel


@dataclass(frozen=True)
class LinkSegment:
    """One arm or tool collision primitive as a segment with a radius, in its body's frame."""

    frame: str
    start: np.ndarray
    end: np.ndarray
    radius: float

    def closest_offset(self, center_local: np.ndarray) -> np.ndarray:
        """The segment point closest to a point given in the body frame."""
        axis = self.end - self.start
        length_sq = float(axis.dot(axis))
        if length_sq == 0.0:
            return self.start
        u = min(max(float((center_local - self.start).dot(axis)) / length_sq, 0.0), 1.0)
        return self.start + u * axis


def link_segments(model: mujoco.MjModel, geoms: set[int]) -> list[LinkSegment]:
    """Segments of the capsule, cylinder and sphere geoms in ``geoms`` (the arm and tool)."""
    out = []
    for g in sorted(geoms):
        kind = int(model.geom_type[g])
        size = model.geom_size[g]
        pos = model.geom_pos[g].copy()
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        axis = rot.reshape(3, 3)[:, 2]
        if kind in (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER)):
            half = float(size[1])
        elif kind == int(mujoco.mjtGeom.mjGEOM_SPHERE):
            half = 0.0
        else:
            continue
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g]))
        out.append(LinkSegment(body, pos - half * axis, pos + half * axis, float(size[0])))
    return out


THESIS_PSP_FRAMES: tuple[str, ...] = ("link2", "link3", "link4", "link5", "tool_tip")
"""The frames of the thesis's PSPs (eq. 4.5: J_0^2 .. J_0^5, and the tool of Fig. 5.16)."""


def thesis_points() -> list[LinkSegment]:
    """The thesis's points subjected to the potential (eq. 4.5): the origins of joints 2-5 and
    the tool tip, as zero-length segments of radius 0, so f(X) of eq. 4.7 is the point's
    distance to the sphere's surface (the links between the points carry no potential)."""
    origin = np.zeros(3)
    return [LinkSegment(frame, origin, origin, 0.0) for frame in THESIS_PSP_FRAMES]


class ObstaclePotential:
    """Gamma_o of eq. 4.6 from the PSPs' potentials (eq. 4.7) for a spherical obstacle.

    Args:
        model: the controller's analytic model (its frames carry the segments).
        segments: the arm's and tool's collision segments (:func:`link_segments`).
        obstacle: the task's obstacle (``center``, ``radius``); the task draws a new one at
            each reset, handed over by :meth:`place`.
        gain, influence: k_o and f(X_o) of eq. 4.7 (validated by the env's config).
        tool_inertia: eq. 4.6's Lambda(X) as the tool's translational inertia for every PSP
            (env option ``obstacle_inertia="tool"``), instead of each PSP's own.
    """

    def __init__(
        self, model: AnalyticModel, segments: list[LinkSegment], obstacle: Any, gain: float, influence: float, tool_inertia: bool = False
    ) -> None:  # fmt: skip
        self.model = model
        self.tool_inertia = tool_inertia
        self.segments = segments
        self.segment_frames = [model.frame_id_of(seg.frame) for seg in segments]
        self.obstacle = obstacle
        self.gain = gain
        self.influence = influence
        self.center = np.array(obstacle.center, dtype=float)
        self.kernel_args = self._chain_arrays() if HAVE_NUMBA else None
        """The chain and segments as arrays for the compiled kernel; None: the numpy path."""

    def place(self, obstacle: Any) -> None:
        """The obstacle of a new episode."""
        self.obstacle = obstacle
        self.center = np.array(obstacle.center, dtype=float)

    def _chain_arrays(self) -> tuple[np.ndarray, ...] | None:
        """The analytic model's chain and the segments as arrays for
        :func:`~js10_env.control.kernels.obstacle_psp_torque`; None if the chain is not a serial
        one of z-axis revolute joints."""
        pm = self.model.model
        if [j.shortname() for j in pm.joints[1:]] != ["JointModelRZ"] * pm.nv or list(pm.parents[1:]) != list(range(pm.nv)):
            return None
        joints = np.array([pm.jointPlacements[i].homogeneous for i in range(1, pm.njoints)])
        seg_joint = np.array([pm.frames[f].parentJoint - 1 for f in self.segment_frames], dtype=np.int64)
        seg_place = np.array([pm.frames[f].placement.homogeneous for f in self.segment_frames])
        starts = np.array([seg.start for seg in self.segments])
        ends = np.array([seg.end for seg in self.segments])
        radii = np.array([seg.radius for seg in self.segments])
        return joints, seg_joint, seg_place, starts, ends, radii

    def points(self, state: Any, within: float = math.inf) -> tuple[list[np.ndarray], list[np.ndarray], list[float], float, float]:
        """The PSPs of eq. 4.5 by Pinocchio's frames: world positions, translational Jacobians and
        radii of those whose clearance is below ``within`` (Jacobians only for them), the
        smallest clearance and the fastest PSP speed among them, at ``state``."""
        center, radius = self.center, self.obstacle.radius
        pm, pd = self.model.model, self.model.data
        pin.computeJointJacobians(pm, pd, state.q)  # and the joints' placements
        pin.updateFramePlacements(pm, pd)
        points, jacs, radii = [], [], []
        worst, fastest = math.inf, 0.0
        for seg, fid in zip(self.segments, self.segment_frames, strict=True):
            pose = pd.oMf[fid].homogeneous
            origin, rot = pose[:3, 3], pose[:3, :3]
            r_world = rot.dot(seg.closest_offset(rot.T.dot(center - origin)))
            point = origin + r_world
            diff = point - center
            clearance = math.sqrt(float(diff.dot(diff))) - radius - seg.radius
            worst = min(worst, clearance)
            if clearance < within:
                jac = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                jv = jac[:3] - pin.skew(r_world).dot(jac[3:])  # v_point = v + omega x r
                points.append(point)
                jacs.append(jv)
                radii.append(seg.radius)
                v = jv.dot(state.qd)
                fastest = max(fastest, math.sqrt(float(v.dot(v))))
        return points, jacs, radii, worst, fastest

    def kernel(self, state: Any, with_torque: bool) -> tuple[np.ndarray, float, float]:
        """(Gamma_o, smallest clearance, fastest PSP speed) from the compiled kernel."""
        joints, seg_joint, seg_place, starts, ends, radii = self.kernel_args  # type: ignore[misc]
        return obstacle_psp_torque(
            state.q, state.qd, joints, seg_joint, seg_place, starts, ends, radii, self.center, self.obstacle.radius,
            self.gain, self.influence, 1e-3, state.mass_matrix_inv, with_torque, state.jacobian, self.tool_inertia,
        )  # fmt: skip

    def torque(self, state: Any) -> np.ndarray:
        """Gamma_o of eq. 4.6 from the PSPs' potentials (eq. 4.7); projected by N^T in the OSC."""
        if self.kernel_args is not None:
            return self.kernel(state, True)[0]
        points, jacs, radii, _, _ = self.points(state, within=self.influence)
        if not points:
            return np.zeros(state.qd.shape[0])
        tool_jacobian = state.jacobian if self.tool_inertia else None
        torque, _ = obstacle_avoidance_torque(points, jacs, radii, state.mass_matrix_inv, self.obstacle, self.gain, self.influence, 1e-3, tool_jacobian)
        return torque

    def near(self, state: Any, horizon: float) -> bool:
        """Whether any PSP may come within the potential's influence in the next ``horizon`` s.

        The potential of eq. 4.7 is zero beyond ``influence``; the PSP torques are only computed
        when the smallest PSP clearance, less the distance the fastest PSP can cover in the
        horizon at three times its present speed plus 0.05 m, is inside it.
        """
        if self.kernel_args is not None:
            _, worst, fastest = self.kernel(state, False)
        else:
            _, _, _, worst, fastest = self.points(state)
        return worst - (3.0 * fastest * horizon + 0.05) < self.influence

    def compiled_inputs(self) -> tuple[np.ndarray, ...] | None:
        """The arrays the compiled physics loop takes for the potential (None: numpy path)."""
        return self.kernel_args


def geom_clearance(model: mujoco.MjModel, data: mujoco.MjData, geoms: set[int], other: int, fromto: np.ndarray) -> float:
    """Smallest distance between any of ``geoms`` and geom ``other`` (m; mj_geomDistance)."""
    best = math.inf
    for g in geoms:
        best = min(best, mujoco.mj_geomDistance(model, data, g, other, 0.5, fromto))
    return best
