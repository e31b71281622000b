"""One Gymnasium environment class that composes plant, analytic model, OSC and task.

Timing: physics at 1 kHz (``physics_dt``); the OSC torque is recomputed at every physics step
from the analytic model; the policy acts every ``frame_skip`` physics steps (default 20: 50 Hz)
and its action is held in between; the reference advances at every physics step and the task's
metrics (impact peaks included) are taken at the physics rate.

Action (Box [-1, 1], out-of-range values are clipped; NaN/inf raise ValueError):
    [offsets (k)] [log-stiffness (k)] [damping ratio (1)] [Polishing: force offset, Kd approach, Kd contact]
with k = len(task.motion_axes). ``action_mode="fixed_gains"`` keeps only the offsets (and, for
Polishing, nothing else: the gains and Kd come from the constructor). See README, "Actions".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Literal

import gymnasium as gym
import mujoco
import numpy as np
import pinocchio as pin

from js10_env import sim_loop
from js10_env.arm import ArmSpec, PlantEffects
from js10_env.control.kernels import (
    HAVE_NUMBA,
    apply_and_record,
    joint_limit_null_torque,
    obstacle_psp_torque,
    physics_step,
    physics_workspace,
    policy_step_records,
)
from js10_env.control.osc import (
    ControlOutput,
    ForceTarget,
    MotionTarget,
    OperationalSpaceController,
    OSCConfig,
    approach_damping_gain,
    joint_limit_torque,
    obstacle_avoidance_torque,
    orientation_error_axis_angle,
)
from js10_env.errors import ConfigError, InputError
from js10_env.kinematics import solve_ik
from js10_env.model import AnalyticModel, ModelState
from js10_env.plant import Plant
from js10_env.sim_loop import mujoco_layout, run_physics_steps, terms_record
from js10_env.tasks import TASKS, ObstacleCirclingTask, PhysicsBatch, PolishingTask, SingularApproachTask, Task

ActionMode = Literal["variable_impedance", "fixed_gains"]

OBS_SIZE = 53
NEAR_GAP_SCALE = 0.01
"""Polishing's observation 48 is tanh(gap / NEAR_GAP_SCALE): 0 at contact, 0.29 at 3 mm, 1 beyond 3 cm."""
_BAD_QACC = int(mujoco.mjtWarning.mjWARN_BADQACC)

#: Observation layout: name -> (start, stop). Scales in the README.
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


@dataclass(frozen=True)
class LinkSegment:
    """One arm or tool collision primitive as a segment with a radius, in its body's frame: the
    points subjected to the potential (PSPs, eq. 4.5) are the segments' points closest to the
    obstacle, so the potential covers the links' whole surface (not a few fixed points)."""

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


class JS10Env(gym.Env):
    """JS-10 arm under the analytic operational-space controller, on one of four tasks.

    Args:
        task: ``FreeMotion``, ``SingularApproach``, ``ObstacleCircling`` or ``Polishing``.
        task_dof: FreeMotion only: 3 (position) or 6 (position and orientation).
        thesis_setting: use the thesis's exact setting instead of randomizing around it.
        action_mode: ``variable_impedance`` (default) or ``fixed_gains``.
        exact_plant: plant equal to the analytic model (no friction, damping, payload error,
            F/T noise); default False (realistic unmodelled effects, ``PlantEffects()``).
        plant_effects: explicit unmodelled effects (overrides ``exact_plant``).
        d1: base height (m).
        frame_skip: physics steps per policy step (physics at 1 kHz).
        max_position_offset / max_rotation_offset: offset bounds (m, rad) at action +-1.
        stiffness_range: (k_min, k_max) of the log-scaled stiffness action (1/s^2).
        damping_ratio_range: (zeta_min, zeta_max) of the damping-ratio action.
        kd_max: largest approach/contact damping gain Kd (1/s) of eq. 4.18-4.19.
        approach_threshold: eps_threshold of eq. 4.19 (m): the value of :meth:`action_for` by
            default and of the ``fixed_gains`` mode.
        approach_threshold_range: (min, max) of the log-scaled eps_threshold action (m, Polishing).
        max_force_offset: force set-point offset at action +-1 (N).
        osc: base OSC configuration (task axes are set by the task); an :class:`OSCConfig` or a
            dict of its fields (e.g. ``{"null_space_dissipation": 0.0}``).
        obstacle_avoidance: apply the potential field of eq. 4.5-4.7 (ObstacleCircling).
        obstacle_gain / obstacle_influence: k_o and f(X_o) of eq. 4.7.
        joint_limit_gain / joint_limit_margin: null-space joint-limit potential (1/s^2, rad;
            :func:`~js10_env.control.osc.joint_limit_torque`, beyond the thesis), acting within the
            margin of a joint limit; gain 0 (default) leaves it off, as in the thesis.
        impact_detect_force: measured F/T normal force (N) that detects the impact and switches on
            the after-impact damping (eq. 4.18); above the F/T noise and the tool's inertial
            reading during the approach (about 4 N at the start), far below an impact.
        force_safety_limit: true contact force that ends the episode (N).
        terminate_on_collision: end the episode when the arm touches anything but the workpiece.
        record_trace: keep per-physics-step time series of the episode in :attr:`trace` (figures).
        physics_loop: ``auto`` (default): one compiled call per policy step
            (:func:`~js10_env.sim_loop.run_physics_steps`) where it applies, else one compiled
            control step per physics step; ``per_step``: always the latter; ``compiled``: the
            former or an error saying why not. The same episodes to the bit either way. The
            compiled loop needs numba, the compiled dynamics (:attr:`AnalyticModel.dynamics
            <js10_env.model.AnalyticModel.dynamics>`) and MuJoCo's struct layout checked
            (:func:`~js10_env.sim_loop.mujoco_layout`); it is not used while a trace is recorded.
        model_dynamics: who evaluates the analytic model: ``auto``, ``compiled`` or ``pinocchio``
            (:class:`~js10_env.model.AnalyticModel`'s ``dynamics``; ``pinocchio`` also rules out
            the compiled loop).
        residual_base: thesis gains (``kp``, ``damping_ratio``, ``kd_approach``, ``kd_contact``, as
            for :meth:`action_for`); then an action is a residual on that thesis action:
            ``clip(action_for(**residual_base) + residual_scale * action, -1, 1)`` (residual RL).
        residual_scale: scale of the residual, one value or one per action dimension (1: the
            whole action box stays reachable; small values keep a dimension near the baseline).
        reward_weights: multipliers of reward terms by name (``{"impact": 2.5}``), applied to the
            terms in ``info`` too (the reward stays their sum); names from the task's
            :meth:`~js10_env.tasks.Task.reward_term_names`, ``termination`` and ``instability``.
        render_mode: ``rgb_array`` or ``human``.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 50}

    def __init__(
        self,
        task: str = "FreeMotion",
        task_dof: int = 3,
        thesis_setting: bool = False,
        action_mode: ActionMode = "variable_impedance",
        exact_plant: bool = False,
        plant_effects: PlantEffects | None = None,
        d1: float = 0.49,
        frame_skip: int = 20,
        max_position_offset: float = 0.02,
        max_rotation_offset: float = 0.1,
        stiffness_range: tuple[float, float] = (25.0, 2500.0),
        damping_ratio_range: tuple[float, float] = (0.3, 2.0),
        kd_max: float = 100.0,
        approach_threshold: float = 0.1,
        approach_threshold_range: tuple[float, float] = (0.005, 0.2),
        max_force_offset: float = 4.0,
        osc: OSCConfig | dict[str, Any] | None = None,
        obstacle_avoidance: bool = True,
        obstacle_gain: float = 2e-3,
        obstacle_influence: float = 0.15,
        joint_limit_gain: float = 0.0,
        joint_limit_margin: float = 0.4,
        impact_detect_force: float = 10.0,
        force_safety_limit: float = 3000.0,
        terminate_on_collision: bool = True,
        record_trace: bool = False,
        physics_loop: str = "auto",
        model_dynamics: str = "auto",
        residual_base: dict[str, float] | None = None,
        residual_scale: float | list[float] | tuple[float, ...] = 1.0,
        reward_weights: dict[str, float] | None = None,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
    ) -> None:
        if task not in TASKS:
            raise ConfigError(f"task must be one of {sorted(TASKS)}, got {task!r}")
        if action_mode not in ("variable_impedance", "fixed_gains"):
            raise ConfigError(f"action_mode must be 'variable_impedance' or 'fixed_gains', got {action_mode!r}")
        if not (isinstance(frame_skip, int) and 1 <= frame_skip <= 1000):
            raise ConfigError(f"frame_skip must be an int in [1, 1000], got {frame_skip!r}")
        lo_k, hi_k = stiffness_range
        if not (0 < lo_k < hi_k <= 1e5):
            raise ConfigError(f"stiffness_range must be 0 < k_min < k_max <= 1e5, got {stiffness_range!r}")
        lo_t, hi_t = approach_threshold_range
        if not (0 < lo_t < hi_t <= 1.0 and lo_t <= approach_threshold <= hi_t):
            raise ConfigError(
                f"approach_threshold_range must be 0 < min < max <= 1 m around approach_threshold {approach_threshold!r}, got {approach_threshold_range!r}"
            )
        lo_z, hi_z = damping_ratio_range
        if not (0 <= lo_z < hi_z <= 10):
            raise ConfigError(f"damping_ratio_range must be 0 <= min < max <= 10, got {damping_ratio_range!r}")
        for name, value in (
            ("max_position_offset", max_position_offset),
            ("max_rotation_offset", max_rotation_offset),
            ("kd_max", kd_max),
            ("approach_threshold", approach_threshold),
            ("max_force_offset", max_force_offset),
            ("force_safety_limit", force_safety_limit),
            ("impact_detect_force", impact_detect_force),
        ):
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be finite and > 0, got {value!r}")
        if physics_loop not in ("auto", "per_step", "compiled"):
            raise ConfigError(f"physics_loop must be 'auto', 'per_step' or 'compiled', got {physics_loop!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.task: Task = TASKS[task](thesis_setting=thesis_setting, task_dof=task_dof) if task == "FreeMotion" else TASKS[task](thesis_setting=thesis_setting)  # type: ignore[call-arg]
        if task != "FreeMotion" and task_dof != 3:
            raise ConfigError(f"task_dof applies to FreeMotion only, got task_dof={task_dof!r} for {task}")
        self.is_polishing = isinstance(self.task, PolishingTask)
        known_terms = (*self.task.reward_term_names(), "termination", "instability")
        self.reward_weights = dict(reward_weights or {})
        for name, weight in self.reward_weights.items():
            if name not in known_terms:
                raise ConfigError(f"reward_weights: unknown term {name!r} for {task}; known terms: {list(known_terms)}")
            if not (isinstance(weight, (int, float)) and math.isfinite(weight)):
                raise ConfigError(f"reward_weights[{name!r}] must be a finite number, got {weight!r}")
        self.action_mode = action_mode
        self.frame_skip = frame_skip
        self.max_position_offset = max_position_offset
        self.max_rotation_offset = max_rotation_offset
        self.log_k = (math.log(lo_k), math.log(hi_k))
        self.zeta_range = (lo_z, hi_z)
        self.kd_max = kd_max
        self.approach_threshold = approach_threshold
        self.log_threshold = (math.log(lo_t), math.log(hi_t))
        self.threshold_now = approach_threshold
        """eps_threshold of eq. 4.19 held for the present policy step (m)."""
        self.max_force_offset = max_force_offset
        self.obstacle_avoidance = obstacle_avoidance and isinstance(self.task, ObstacleCirclingTask)
        self.obstacle_gain = obstacle_gain
        self.obstacle_influence = obstacle_influence
        if not (math.isfinite(joint_limit_gain) and joint_limit_gain >= 0 and math.isfinite(joint_limit_margin) and joint_limit_margin > 0):
            raise ConfigError(f"joint_limit_gain must be >= 0 and joint_limit_margin > 0 rad, got {joint_limit_gain!r}, {joint_limit_margin!r}")
        self.joint_limit_gain = joint_limit_gain
        self.joint_limit_margin = joint_limit_margin
        self.force_safety_limit = force_safety_limit
        self.terminate_on_collision = terminate_on_collision
        self.impact_detect_force = impact_detect_force
        self.render_mode = render_mode
        self.width, self.height = width, height

        spec = ArmSpec.js10(d1=d1)
        effects = plant_effects if plant_effects is not None else (PlantEffects.exact() if exact_plant else PlantEffects())
        self.plant = Plant(
            spec, effects, scene=self.task.scene_xml(), surface_friction=self.task.surface_friction(), sensors_every_step=isinstance(self.task, PolishingTask)
        )
        self._warning_counts = self.plant.data.warning.number  # MuJoCo's warning counters (a live view)
        self.model = AnalyticModel(spec, frame=self.task.frame, dynamics=model_dynamics)
        self.physics_dt = self.plant.timestep
        self.dt = self.physics_dt * frame_skip
        if isinstance(osc, dict):
            unknown = sorted(set(osc) - {f.name for f in fields(OSCConfig)})
            if unknown:
                raise ConfigError(f"osc has unknown fields {unknown}; known: {sorted(f.name for f in fields(OSCConfig))}")
            base = OSCConfig(**osc)
        elif osc is None or isinstance(osc, OSCConfig):
            base = osc or OSCConfig()
        else:
            raise ConfigError(f"osc must be an OSCConfig, a dict of its fields or None, got {type(osc).__name__}")
        self.base_osc = base
        self.controller = OperationalSpaceController(_with_axes(base, self.task.task_axes))
        self.nominal_kp = np.broadcast_to(np.asarray(base.kp, dtype=float), (6,)).copy()
        self.nominal_zeta = float(np.mean(np.broadcast_to(np.asarray(base.damping_ratio, dtype=float), (6,))))

        k = len(self.task.motion_axes)
        self.n_offsets = k
        size = k if action_mode == "fixed_gains" else 2 * k + 1 + (4 if self.is_polishing else 0)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (size,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_SIZE,), dtype=np.float64)
        self.max_steps = int(round(self.task.duration / self.dt))
        scale = np.asarray(residual_scale, dtype=float)
        if scale.ndim == 0:
            scale = np.full(self.action_space.shape, float(scale))
        if scale.shape != self.action_space.shape or not np.all(np.isfinite(scale)) or np.any(scale < 0) or np.any(scale > 2):
            raise ConfigError(f"residual_scale must be one value or {self.action_space.shape[0]} values in [0, 2], got {residual_scale!r}")
        self.residual_scale = scale.copy()
        self.residual_base = dict(residual_base) if residual_base is not None else None
        self._residual_action = self.action_for(**self.residual_base).astype(np.float64) if self.residual_base is not None else None

        m = self.plant.model
        self.workpiece_geom = m.geom("workpiece").id if self.is_polishing else -1
        self.pad_geom = m.geom("tool_pad").id
        self.obstacle_geom = m.geom("obstacle").id if isinstance(self.task, ObstacleCirclingTask) else -1
        self._mocap_workpiece = m.body("workpiece").mocapid[0] if self.is_polishing else -1
        self._mocap_obstacle = m.body("obstacle").mocapid[0] if self.obstacle_geom >= 0 else -1
        self._arm_geom_mask = np.zeros(m.ngeom, dtype=bool)
        self._arm_geom_mask[list(self.plant.arm_geoms)] = True
        self._segments = link_segments(m, self.plant.arm_geoms)
        self._segment_frames = [self.model.frame_id_of(seg.frame) for seg in self._segments]
        self._psp_kernel_args = self._psp_chain() if HAVE_NUMBA else None
        self._lookahead = np.array([0.0, 0.1, 0.2])
        self._q_lower = np.array(self.model.model.lowerPositionLimit)
        self._q_upper = np.array(self.model.model.upperPositionLimit)
        # The physics loop's compiled path (kernels.physics_step) and its record of arrays, of
        # which the env's state and control output are views.
        plant, nv, k = self.plant, self.model.nv, len(self.task.task_axes)
        self._fused_control = HAVE_NUMBA and self.controller.compiled and (not self.is_polishing or (plant.has_ft and plant.sensors_every_step))
        self._workspace = physics_workspace(nv, k, self.frame_skip) if self._fused_control else None
        if self._workspace is not None:
            view = {name: self._workspace[name][0] for name in self._workspace.dtype.names}
            self._ws = view
            self._ws_state: ModelState | None = ModelState(**{f.name: view[f.name] for f in fields(ModelState)})
            self._control_output = ControlOutput(view["torque"], view["f_star"][:k], view["null_torque"], view["lam"][:k, :k], view["error"])
            view["torque_limit"][:] = plant.torque_limit
            view["ft_address"][:] = [plant._force_adr, plant._torque_adr] if plant.has_ft else [0, 0]
        else:
            self._ws_state = None
            self._control_output = ControlOutput(np.zeros(nv), np.zeros(k), np.zeros(nv), np.zeros((k, k)), np.zeros(6))
        self._extra_f_star = np.zeros(6)
        self._zero_noise = np.zeros(6)
        self._zero_noise_rows = np.zeros((self.frame_skip, 6))
        self._ft_xmat = plant.data.site_xmat[plant.ft_site] if plant.has_ft else np.eye(3).reshape(-1)
        self._loop = self._compiled_loop(physics_loop)
        self.physics_loop = "compiled" if self._loop is not None else "per_step"
        """The physics loop in use (``compiled`` or ``per_step``); see the ``physics_loop`` argument."""
        self._renderer: mujoco.Renderer | None = None
        self._viewer: Any = None
        self._ft_noise = np.array([effects.ft_force_noise] * 3 + [effects.ft_torque_noise] * 3)
        self._has_ft_noise = bool(self._ft_noise.any())
        self._offset_scale = np.array([max_position_offset if ax < 3 else max_rotation_offset for ax in self.task.motion_axes])
        self._motion_axes = np.array(self.task.motion_axes, dtype=np.intp)
        self._eye3 = np.eye(3)  # the Polishing force target's task frame (never written)
        self._fromto = np.zeros(6)
        self.record_trace = record_trace
        self._trace: dict[str, list[Any]] = {}
        self.state = None
        """The analytic model's :class:`ModelState` at the latest physics step; the physics loop
        overwrites it in place (``AnalyticModel.update(out=...)``), so copy what you keep."""
        self.time = 0.0
        self.physics_step_count = 0

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise ConfigError(f"options are not supported, got {sorted(options)}")
        task = self.task
        task.reset(self.np_random)
        start = task.start_position()
        q0 = solve_ik(self.model, start, task.rotation if len(task.task_axes) == 6 else None, task.q_seed)
        self.q_start = q0.copy()
        d = self.plant.data
        self.plant.reset(q0)  # mj_resetData also puts the mocap bodies back: place them after it
        if self._mocap_workpiece >= 0:
            d.mocap_pos[self._mocap_workpiece] = [task.center[0], task.center[1], task.surface_z - 0.05]  # type: ignore[attr-defined]
        if self._mocap_obstacle >= 0:
            d.mocap_pos[self._mocap_obstacle] = task.obstacle.center  # type: ignore[attr-defined]
            self._obstacle_center = np.array(task.obstacle.center, dtype=float)  # type: ignore[attr-defined]
        if self._mocap_workpiece >= 0 or self._mocap_obstacle >= 0:
            self.plant.forward()
        self.controller.reset()
        self.time = 0.0
        self.physics_step_count = 0
        self.steps = 0
        self.state = self.model.update(q0, np.zeros(6), check=False, out=self._ws_state)
        self._tabulate_references()
        # The F/T is tared with the arm held at rest (static tool weight, payload error included).
        self._tare_with_static_tool()
        if self._workspace is not None:
            self._ws["ft_tare"][:] = self.ft_tare
        # the F/T reading; on the compiled path the workspace's, which physics_step updates at
        # every physics step (the trace records it there)
        self.ft_reading = self._ws["wrench"] if self._workspace is not None else np.zeros(6)
        self.ft_reading[:] = 0.0
        self.kp = self.nominal_kp.copy()
        self.zeta = self.nominal_zeta
        self.offsets = np.zeros(6)
        self.target_rotation = task.rotation
        self.force_offset = 0.0
        self.kd_approach = 0.0
        self.kd_contact = 0.0
        self.threshold_now = self.approach_threshold
        self.contact_latched = False
        self.last_torque = np.zeros(6)
        self.normal_force = 0.0
        self.last_clearance = self.obstacle_clearance() if self.obstacle_geom >= 0 else math.inf
        if self.is_polishing:
            self.force_target = ForceTarget(np.eye(3), (False, False, True), np.array([0.0, 0.0, task.force_setpoint, 0.0, 0.0, 0.0]))  # type: ignore[attr-defined]
        task.reset_metrics()
        self.terminated_reason = ""
        self.step_force_mean = self.step_force_peak = 0.0
        self._trace = {}
        if self.record_trace:
            self._trace_policy_step()
        obs = self._observation()
        self._last_obs = obs
        return obs, {"task": task.name}

    def _compiled_loop(self, physics_loop: str) -> dict[str, Any] | None:
        """The compiled loop's fixed inputs (:func:`~js10_env.sim_loop.run_physics_steps`), or
        None where it does not apply (an error naming why with ``physics_loop='compiled'``)."""
        if physics_loop == "per_step":
            return None
        layout = mujoco_layout() if HAVE_NUMBA else None
        why = ""
        if not self._fused_control or run_physics_steps is None:
            why = "needs numba and the compiled control step"
        elif self.model.chain is None:
            why = f"needs the compiled dynamics (the model's dynamics are {self.model.dynamics!r})"
        elif layout is None:
            why = "needs MuJoCo's mjData layout, which did not check out against the bindings"
        if why:
            if physics_loop == "compiled":
                raise ConfigError(f"physics_loop='compiled' {why}")
            return None
        plant, m, d = self.plant, self.plant.model, self.plant.data
        ints = np.zeros(24, dtype=np.int64)
        floats = np.zeros(8)
        ints[sim_loop.I_STEP_FN], ints[sim_loop.I_OBJVEL_FN] = layout.mj_step, layout.mj_object_velocity
        ints[sim_loop.I_MODEL], ints[sim_loop.I_DATA] = m._address, d._address
        ints[sim_loop.I_OFF_NCON], ints[sim_loop.I_OFF_NL] = layout.ncon, layout.nl
        ints[sim_loop.I_OFF_CONTACT], ints[sim_loop.I_OFF_EFC_FORCE] = layout.contact, layout.efc_force
        ints[sim_loop.I_CONTACT_SIZE], ints[sim_loop.I_C_GEOM], ints[sim_loop.I_C_DIM] = layout.contact_size, layout.contact_geom, layout.contact_dim
        ints[sim_loop.I_C_EFC_ADDRESS], ints[sim_loop.I_C_POS], ints[sim_loop.I_C_FRAME] = layout.contact_efc_address, layout.contact_pos, layout.contact_frame
        ints[sim_loop.I_BAD_QACC] = _BAD_QACC
        ints[sim_loop.I_OBJ_BODY] = int(mujoco.mjtObj.mjOBJ_BODY)
        floats[sim_loop.F_FORCE_LIMIT] = self.force_safety_limit
        pair, sf = plant.friction_pair(), plant.surface_friction
        if pair is not None and sf is not None:
            ints[sim_loop.I_FRICTION] = 1
            ints[sim_loop.I_SURFACE_GEOM], ints[sim_loop.I_PAD_GEOM], ints[sim_loop.I_PAD_BODY], ints[sim_loop.I_PYRAMIDAL] = pair
            floats[sim_loop.F_MU], floats[sim_loop.F_SLIP] = sf.mu, sf.slip_velocity
        if self.obstacle_avoidance and self._psp_kernel_args is not None:
            psp = self._psp_kernel_args
            obstacle = self.task.obstacle  # type: ignore[attr-defined]
            floats[sim_loop.F_OBSTACLE_RADIUS], floats[sim_loop.F_OBSTACLE_GAIN] = obstacle.radius, self.obstacle_gain
            floats[sim_loop.F_OBSTACLE_INFLUENCE] = self.obstacle_influence
        else:
            nv = self.model.nv
            psp = (np.zeros((nv, 4, 4)), np.zeros(1, dtype=np.int64), np.zeros((1, 4, 4)), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(1))
        chain = self.model.chain
        assert chain is not None  # checked above
        return {
            "ints": ints, "floats": floats, "terms": terms_record(self.model.nv), "psp": psp, "chain": chain.args(),
            "views": (d.qpos, d.qvel, d.ctrl, d.sensordata, self._warning_counts),  # MjData's, fixed in memory for its lifetime
        }  # fmt: skip

    def _tare_with_static_tool(self) -> None:
        """Tare the F/T sensor: the static reading with the arm held at rest (real practice)."""
        d = self.plant.data
        qacc_saved = d.qacc.copy()
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        mujoco.mj_inverse(self.plant.model, d)
        self.plant.update_sensors()
        self.ft_tare = self.plant.ft_wrench_world()
        d.qacc[:] = qacc_saved
        self.plant.forward()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a}")
        a = np.minimum(np.maximum(a, -1.0), 1.0)  # np.clip's values, at a third of its overhead
        if self._residual_action is not None:
            a = np.clip(self._residual_action + self.residual_scale * a, -1.0, 1.0)
        self._apply_action(a)
        task = self.task
        batch, terminated = self._physics_steps()
        self.steps += 1
        if batch is not None:
            task.record(self, batch)
            n = len(batch.time)
            pos_mean = float(batch.position_error.sum()) / n
            ori_mean = float(batch.orientation_error.sum()) / n
            effort_mean = float(batch.effort.sum()) / n
            self.step_force_mean = float(batch.normal_force.sum()) / n
            self.step_force_peak = float(batch.normal_force.max())
        else:
            pos_mean = ori_mean = effort_mean = self.step_force_mean = self.step_force_peak = 0.0
        if self.obstacle_geom >= 0:
            self.last_clearance = self.obstacle_clearance()
        if hasattr(task, "policy_update"):
            task.policy_update(self)  # type: ignore[attr-defined]
        self._read_ft()
        if self.record_trace:
            self._trace_policy_step()
        unstable = self.terminated_reason == "unstable_simulation"
        if unstable:
            obs = self._last_obs.copy()
            terms = {"instability": -10.0}
        else:
            obs = self._observation()
            if not np.isfinite(obs).all():
                self.terminated_reason, terminated, unstable = "unstable_simulation", True, True
                obs = self._last_obs.copy()
                terms = {"instability": -10.0}
            else:
                terms = task.reward_terms(self, pos_mean, ori_mean, effort_mean)
                if terminated:
                    terms["termination"] = -10.0
        for name, weight in self.reward_weights.items():
            if name in terms:
                terms[name] *= weight
        self._last_obs = obs
        reward = float(sum(terms.values()))
        truncated = not terminated and self.steps >= self.max_steps
        info: dict[str, Any] = {f"reward_{k}": v for k, v in terms.items()}
        info["is_success"] = bool(task.is_success(self)) if not unstable else False
        if terminated:
            info["termination"] = self.terminated_reason
        if terminated or truncated:
            info["episode_metrics"] = task.metrics(self)
            info["episode_metrics"]["terminated"] = float(terminated)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def action_for(
        self, kp: float, damping_ratio: float = 1.0, kd_approach: float = 0.0, kd_contact: float = 0.0, approach_threshold: float | None = None
    ) -> np.ndarray:
        """The action (of the plain action space, before any residual) for zero offsets,
        stiffness ``kp`` (1/s^2) on every motion axis, damping ratio ``damping_ratio`` and, for
        Polishing, the eq. 4.19 gain ``kd_approach`` with its threshold ``approach_threshold`` (m;
        default the env's) and the after-impact gain ``kd_contact`` (1/s): the thesis controller
        as an action. Values outside the env's ranges raise."""
        a = np.zeros(self.action_space.shape, dtype=np.float32)
        if self.action_mode == "fixed_gains":
            return a
        lo, hi = self.log_k
        if not math.exp(lo) * (1 - 1e-9) <= kp <= math.exp(hi) * (1 + 1e-9):
            raise ConfigError(f"kp must be within the env's stiffness_range {math.exp(lo):g}..{math.exp(hi):g}, got {kp!r}")
        zlo, zhi = self.zeta_range
        if not zlo <= damping_ratio <= zhi:
            raise ConfigError(f"damping_ratio must be within {zlo:g}..{zhi:g}, got {damping_ratio!r}")
        k = self.n_offsets
        a[k : 2 * k] = min(max(2.0 * (math.log(kp) - lo) / (hi - lo) - 1.0, -1.0), 1.0)
        a[2 * k] = 2.0 * (damping_ratio - zlo) / (zhi - zlo) - 1.0
        if self.is_polishing:
            for name, value in (("kd_approach", kd_approach), ("kd_contact", kd_contact)):
                if not 0.0 <= value <= self.kd_max:
                    raise ConfigError(f"{name} must be within 0..{self.kd_max:g} (the env's kd_max), got {value!r}")
            a[2 * k + 2] = 2.0 * kd_approach / self.kd_max - 1.0
            a[2 * k + 3] = 2.0 * kd_contact / self.kd_max - 1.0
            threshold = self.approach_threshold if approach_threshold is None else approach_threshold
            tlo, thi = self.log_threshold
            if not (math.isfinite(threshold) and math.exp(tlo) * (1 - 1e-9) <= threshold <= math.exp(thi) * (1 + 1e-9)):
                raise ConfigError(
                    f"approach_threshold must be within the env's approach_threshold_range {math.exp(tlo):g}..{math.exp(thi):g} m, got {threshold!r}"
                )
            a[2 * k + 4] = 2.0 * (math.log(threshold) - tlo) / (thi - tlo) - 1.0
        return np.clip(a, -1.0, 1.0)

    # ------------------------------------------------------------------ internals
    def _apply_action(self, a: np.ndarray) -> None:
        """Decode the action (README, "Actions"); held for the next ``frame_skip`` physics steps."""
        task = self.task
        k = self.n_offsets
        axes = self._motion_axes
        self.offsets = np.zeros(6)
        self.offsets[axes] = a[:k] * self._offset_scale
        rotation_offset = self.offsets[3:]
        self.target_rotation = pin.exp3(rotation_offset) @ task.rotation if rotation_offset.any() else task.rotation
        if self.action_mode == "variable_impedance":
            lo, hi = self.log_k
            kp = self.nominal_kp.copy()
            kp[axes] = np.exp(lo + (a[k : 2 * k] + 1.0) * 0.5 * (hi - lo))
            zlo, zhi = self.zeta_range
            zeta = zlo + (a[2 * k] + 1.0) * 0.5 * (zhi - zlo)
            # within the bounds by construction (a is finite and clipped to [-1, 1])
            self.controller.set_gains(kp, np.full(6, zeta), check=False)
            if self.is_polishing:
                self.force_offset = float(a[2 * k + 1]) * self.max_force_offset
                self.kd_approach = (float(a[2 * k + 2]) + 1.0) * 0.5 * self.kd_max
                self.kd_contact = (float(a[2 * k + 3]) + 1.0) * 0.5 * self.kd_max
                tlo, thi = self.log_threshold
                self.threshold_now = math.exp(tlo + (float(a[2 * k + 4]) + 1.0) * 0.5 * (thi - tlo))
        if self.is_polishing:
            fz = self.task.force_setpoint + self.force_offset  # type: ignore[attr-defined]
            self.force_target = ForceTarget(self._eye3, (False, False, True), np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0]))

    def _tabulate_references(self) -> None:
        """The task's reference at every physics step of the episode and the observation's
        look-ahead at every policy step, computed once at reset (the reference depends on the
        episode's randomization only); the times are the ones the steps would compute."""
        fs, dt, n = self.frame_skip, self.physics_dt, self.max_steps
        starts = (np.arange(n + 1) * fs) * dt  # physics_step_count * dt at each policy step
        times = starts[:n, None] + dt * np.arange(fs)
        rows = self._reference_rows(times.reshape(-1))
        self._reference_table = (times, *(r.reshape(n, fs, -1) for r in rows[1:]))
        self._lookahead_table = self.task.reference_batch((starts[:, None] + self._lookahead).reshape(-1))[0].reshape(n + 1, -1, 3)

    def _physics_references(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Times, positions (fs, 3), velocities and accelerations (fs, 6; rotational part zero)
        of the reference over the next ``frame_skip`` physics steps."""
        step, rest = divmod(self.physics_step_count, self.frame_skip)
        table = self._reference_table
        if rest == 0 and step < len(table[0]):
            return table[0][step], table[1][step], table[2][step], table[3][step]
        dt = self.physics_dt  # beyond the episode's duration
        return self._reference_rows(self.physics_step_count * dt + dt * np.arange(self.frame_skip))

    def _reference_rows(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """times, positions (m, 3) and 6-wide velocities and accelerations (rotational part zero)."""
        pos, vel, acc = self.task.reference_batch(times)
        vel6 = np.zeros((len(times), 6))
        vel6[:, :3] = vel
        acc6 = np.zeros((len(times), 6))
        acc6[:, :3] = acc
        return times, pos, vel6, acc6

    def _observation_references(self) -> np.ndarray:
        """The reference position now and at the look-ahead times (3, 3)."""
        step, rest = divmod(self.physics_step_count, self.frame_skip)
        if rest == 0 and step < len(self._lookahead_table):
            return self._lookahead_table[step]
        return self.task.reference_batch(self.time + self._lookahead)[0]

    def _read_ft(self, noise: np.ndarray | None = None) -> np.ndarray:
        """The wrist F/T reading: tared, with the plant's sensor noise, as the wrench the tool
        applies to the environment (the thesis's F_contact)."""
        if noise is None:
            noise = self.np_random.standard_normal(6) * self._ft_noise if self._has_ft_noise else np.zeros(6)
        self.ft_reading = self.plant.ft_wrench_world(self.ft_tare, noise, out=self.ft_reading)
        return self.ft_reading

    def _physics_steps(self) -> tuple[Any, bool]:
        """``frame_skip`` physics steps under the held action: the OSC torque is recomputed at
        each one, the reference advances at each one, and the metrics' inputs are recorded at
        each one (returned as one :class:`PhysicsBatch`)."""
        plant, task, model, ctrl = self.plant, self.task, self.model, self.controller
        d = plant.data
        dt, n_steps = self.physics_dt, self.frame_skip
        times, ref_pos, vel6, acc6 = self._physics_references()
        target_pos = ref_pos + self.offsets[:3]
        fused = self._fused_control
        target = None if fused else MotionTarget(target_pos[0], self.target_rotation, vel6[0], acc6[0])
        polishing = self.is_polishing
        noise = self.np_random.standard_normal((n_steps, 6)) * self._ft_noise if polishing and self._has_ft_noise else None
        zero_noise, extra_buf = self._zero_noise, self._extra_f_star  # extra F*: only its z entry is ever set
        if polishing:
            surface_z, threshold, kd_approach = task.surface_z, self.threshold_now, self.kd_approach  # type: ignore[attr-defined]
        six_axes = len(task.task_axes) == 6
        avoid = self.obstacle_avoidance and self._obstacle_near()
        jl_gain, jl_margin = self.joint_limit_gain, self.joint_limit_margin
        jl_lower, jl_upper = self._q_lower, self._q_upper
        jl_torque = joint_limit_null_torque if HAVE_NUMBA else joint_limit_torque
        limit, neg_limit = plant.torque_limit, -plant.torque_limit
        bad_count = int(self._warning_counts[_BAD_QACC])
        normal = np.zeros(n_steps)
        touch = np.zeros(n_steps, dtype=bool)
        trace = self.record_trace
        terminated = False
        done = 0
        state, out = self.state, self._control_output  # overwritten in place at every physics step
        if fused:  # the model terms, the F/T reading, eq. 4.18-4.19, the OSC and the bookkeeping in one compiled call
            ws, view = self._workspace, self._ws
            positions, torques, speeds = view["positions"], view["torques"], view["speeds"]
            ori_err, demands = view["orientation_errors"], view["demands"]
            kp_k, kv_k, omega, omega_bar, wrench_d, force_integral, flags, params = ctrl.kernel_inputs(self.force_target if polishing else None, dt)
            approach = view["approach"]
            if polishing:
                approach[:] = (surface_z, kd_approach, threshold, self.kd_contact, self.impact_detect_force, float(self.contact_latched))
            view["target_rotation"][:] = self.target_rotation
            noise_rows = self._zero_noise_rows if noise is None else noise
            zero_null, sensordata, ft_xmat = view["zero_null"], d.sensordata, self._ft_xmat
            terms, pack = model.terms, model.pack
            null_from_state = avoid or bool(jl_gain)  # a null-space torque computed from the packed state
            flags[2] = null_from_state
        else:
            positions = np.empty((n_steps, 3))
            torques = np.empty((n_steps, 6))
            speeds = np.empty(n_steps)
            ori_err = np.zeros(n_steps)
            demands = np.empty(n_steps)
        qpos, qvel, ctrl_in, update, advance = d.qpos, d.qvel, d.ctrl, model.update, plant.advance  # live views of MjData
        if self._loop is not None and not trace:  # the whole policy step in compiled calls
            gains = (kp_k, kv_k, omega, omega_bar, wrench_d, force_integral, flags, params)
            done, terminated = self._run_compiled_loop(gains, target_pos, vel6, acc6, noise_rows, avoid, bad_count, normal, touch)
        else:  # step by step
            for i in range(n_steps):
                if fused:
                    raw = terms(qpos, qvel)
                    null_torque = zero_null
                    if null_from_state:
                        pack(qpos, qvel, raw, state)  # the state's arrays are views of the workspace
                        if avoid:
                            null_torque = self._obstacle_torque(state)
                        if jl_gain:
                            jl = jl_torque(state.q, state.mass_matrix, jl_lower, jl_upper, jl_gain, jl_margin)
                            null_torque = jl if not avoid else null_torque + jl
                    status = physics_step(
                        ws, *raw, qpos, qvel, ctrl_in, sensordata, ft_xmat, kp_k, kv_k, omega, omega_bar, wrench_d, force_integral,
                        flags, params, target_pos, vel6, acc6, noise_rows, null_torque, i, not null_from_state,
                    )  # fmt: skip
                    if status == 1:
                        raise np.linalg.LinAlgError("Lambda^-1 is singular (inertia_inverse='plain')")
                    if status == 2:
                        raise InputError(f"A(q) is singular at q = {state.q}")
                else:
                    state = update(qpos, qvel, check=False, out=state)  # in place: env.state
                    target.position, target.velocity, target.acceleration = target_pos[i], vel6[i], acc6[i]
                    force = wrench = extra = null_torque = None
                    if polishing:
                        wrench = self._read_ft(zero_noise if noise is None else noise[i])
                        force = self.force_target
                        if -wrench[2] > self.impact_detect_force:
                            self.contact_latched = True
                        gain = approach_damping_gain(float(state.position[2]) - surface_z, kd_approach, threshold)  # eq. 4.19
                        if self.contact_latched:
                            gain += self.kd_contact  # eq. 4.18
                        if gain > 0:
                            extra = extra_buf  # read by compute right away
                            extra[2] = -gain * state.twist[2]
                    if avoid:
                        null_torque = self._obstacle_torque(state)
                    if jl_gain:
                        jl_torque = joint_limit_null_torque if HAVE_NUMBA else joint_limit_torque
                        jl = jl_torque(state.q, state.mass_matrix, jl_lower, jl_upper, jl_gain, jl_margin)
                        null_torque = jl if null_torque is None else null_torque + jl
                    out = ctrl.compute(state, target, force, wrench, extra, null_torque, dt, out)
                    if HAVE_NUMBA:
                        apply_and_record(out.torque, limit, d.ctrl, i, torques, demands, state.position, positions, state.twist, speeds, out.error, ori_err)
                    else:
                        demands[i] = float(np.max(np.abs(out.torque) / limit))
                        np.minimum(np.maximum(out.torque, neg_limit, out=d.ctrl), limit, out=d.ctrl)
                        torques[i] = d.ctrl
                        positions[i] = state.position
                        twist = state.twist
                        speeds[i] = math.sqrt(twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2])
                        if six_axes:
                            e = out.error
                            ori_err[i] = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
                if trace:
                    self._trace_physics_step(times[i], state, ref_pos[i], out)
                advance()
                self.physics_step_count += 1
                done = i + 1
                reason = self._after_physics_step(i, normal, touch, bad_count)
                if reason:
                    self.terminated_reason, terminated = reason, True
                    if reason == "unstable_simulation":
                        done = i  # this step's outcome is not a valid measurement
                    break
        self._control_output = out
        if fused and polishing:
            self.contact_latched = approach[5] != 0.0
        self.time = self.physics_step_count * dt
        if done == 0:
            return None, terminated
        if HAVE_NUMBA:
            position_error, effort, peak_torque = policy_step_records(positions, ref_pos, torques, limit, polishing, done)
        else:
            pos_diff = positions[:done] - ref_pos[:done]
            if polishing:
                pos_diff = pos_diff[:, :2]
            scaled = torques[:done] / limit
            position_error = np.sqrt(np.einsum("ij,ij->i", pos_diff, pos_diff))
            effort = np.einsum("ij,ij->i", scaled, scaled)
            peak_torque = np.abs(torques[:done]).max(axis=1)
        batch = PhysicsBatch(
            time=times[:done] + dt,
            position_error=position_error,
            orientation_error=ori_err[:done].copy(),  # copies: the fused path's rows are reused
            effort=effort,
            peak_torque=peak_torque,
            torque_demand=demands[:done].copy(),
            speed=speeds[:done].copy(),
            normal_force=normal[:done],
            obstacle_contact=touch[:done],
        )
        self.last_torque = torques[done - 1].copy()
        return batch, terminated

    def _run_compiled_loop(
        self,
        gains: tuple[np.ndarray, ...],
        target_pos: np.ndarray,
        vel6: np.ndarray,
        acc6: np.ndarray,
        noise_rows: np.ndarray,
        avoid: bool,
        bad_count: int,
        normal: np.ndarray,
        touch: np.ndarray,
    ) -> tuple[int, bool]:
        """The policy step's physics steps through :func:`~js10_env.sim_loop.run_physics_steps`
        (``gains``: the controller's ``kernel_inputs``), handing the steps it stops at to
        :meth:`_after_physics_step` (the step-by-step path's classification) and resuming after
        them. Returns (valid steps, terminated)."""
        loop, plant, view = self._loop, self.plant, self._ws
        assert loop is not None
        ints, floats = loop["ints"], loop["floats"]
        ints[sim_loop.I_BAD_COUNT], ints[sim_loop.I_AVOID] = bad_count, int(avoid)
        floats[sim_loop.F_JL_GAIN], floats[sim_loop.F_JL_MARGIN] = self.joint_limit_gain, self.joint_limit_margin
        center = self._obstacle_center if avoid else floats[:3]
        n_steps, start = self.frame_skip, 0
        while start < n_steps:
            step, code = run_physics_steps(
                ints, floats, start, n_steps, self._workspace, loop["terms"], *loop["chain"], *loop["views"], self._ft_xmat, *gains,
                target_pos, vel6, acc6, noise_rows, view["zero_null"], *loop["psp"], center, self._q_lower, self._q_upper,
                *plant.contact_arrays(), normal,
            )  # fmt: skip
            ran = step - start + (1 if code == sim_loop.NEEDS_PYTHON else 0)  # mj_steps taken
            self.physics_step_count += ran
            plant.after_steps(pending=bool(ints[sim_loop.I_PENDING]))
            if code == sim_loop.LAMBDA_SINGULAR:
                raise np.linalg.LinAlgError("Lambda^-1 is singular (inertia_inverse='plain')")
            if code == sim_loop.MASS_SINGULAR:
                raise InputError(f"A(q) is singular at q = {self.state.q}")
            if code == sim_loop.DONE:
                if self.is_polishing:
                    self.normal_force = plant.surface_normal_force
                return n_steps, False
            reason = self._after_physics_step(step, normal, touch, bad_count)
            if reason:
                self.terminated_reason = reason
                return (step if reason == "unstable_simulation" else step + 1), True
            start = step + 1
        return n_steps, False

    def _after_physics_step(self, i: int, normal: np.ndarray, touch: np.ndarray, bad_count: int) -> str:
        """Classify physics step ``i`` after its ``mj_step``: the termination reason, or ""; sets
        ``normal[i]`` (Polishing) and ``touch[i]`` (the arm touches the obstacle)."""
        plant, d = self.plant, self.plant.data
        qvel = d.qvel
        qv = float(qvel.dot(qvel))
        # NaN or > 50 rad/s, or MuJoCo reset the data after a bad acceleration
        if not (qv < 2500.0) or self._warning_counts[_BAD_QACC] != bad_count:
            return "unstable_simulation"
        if self.is_polishing:
            normal[i] = self.normal_force = plant.surface_normal_force  # the pad-workpiece contacts, scanned in advance()
        ncon = d.ncon
        if ncon and ncon > plant.n_surface_contacts:  # contacts besides the pad on the workpiece
            touch[i], reason = self._contact_check()
            if reason:
                return reason
        if d.nl:  # a joint within JOINT_LIMIT_MARGIN of its range
            return "joint_limit"
        if normal[i] > self.force_safety_limit:
            return "force_limit"
        return ""

    def _psps(self, state: Any, within: float = math.inf) -> tuple[list[np.ndarray], list[np.ndarray], list[float], float, float]:
        """The PSPs of eq. 4.5: on every arm and tool segment, the point closest to the obstacle's
        centre. Returns the world positions, translational Jacobians and radii of those whose
        clearance is below ``within`` (Jacobians are only computed for them), the smallest
        clearance and the fastest PSP speed among them, at ``state``."""
        obstacle = self.task.obstacle  # type: ignore[attr-defined]
        center = np.asarray(obstacle.center)
        pm, pd = self.model.model, self.model.data
        pin.computeJointJacobians(pm, pd, state.q)  # and the joints' placements
        pin.updateFramePlacements(pm, pd)
        points, jacs, radii = [], [], []
        worst, fastest = math.inf, 0.0
        for seg, fid in zip(self._segments, self._segment_frames, strict=True):
            pose = pd.oMf[fid].homogeneous
            origin, rot = pose[:3, 3], pose[:3, :3]
            r_world = rot.dot(seg.closest_offset(rot.T.dot(center - origin)))
            point = origin + r_world
            diff = point - center
            clearance = math.sqrt(float(diff.dot(diff))) - obstacle.radius - seg.radius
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

    def _psp_chain(self) -> tuple[np.ndarray, ...] | None:
        """The analytic model's chain and the segments as arrays for the compiled PSP kernel
        (:func:`~js10_env.control.kernels.obstacle_psp_torque`); None if the chain is not a
        serial one of z-axis revolute joints (then the numpy path runs)."""
        pm = self.model.model
        if [j.shortname() for j in pm.joints[1:]] != ["JointModelRZ"] * pm.nv or list(pm.parents[1:]) != list(range(pm.nv)):
            return None
        joints = np.array([pm.jointPlacements[i].homogeneous for i in range(1, pm.njoints)])
        seg_joint = np.array([pm.frames[f].parentJoint - 1 for f in self._segment_frames], dtype=np.int64)
        seg_place = np.array([pm.frames[f].placement.homogeneous for f in self._segment_frames])
        starts = np.array([seg.start for seg in self._segments])
        ends = np.array([seg.end for seg in self._segments])
        radii = np.array([seg.radius for seg in self._segments])
        return joints, seg_joint, seg_place, starts, ends, radii

    def _psp_kernel(self, state: Any, with_torque: bool) -> tuple[np.ndarray, float, float]:
        joints, seg_joint, seg_place, starts, ends, radii = self._psp_kernel_args  # type: ignore[misc]
        obstacle = self.task.obstacle  # type: ignore[attr-defined]
        return obstacle_psp_torque(
            state.q, state.qd, joints, seg_joint, seg_place, starts, ends, radii, self._obstacle_center, obstacle.radius,
            self.obstacle_gain, self.obstacle_influence, 1e-3, state.mass_matrix_inv, with_torque,
        )  # fmt: skip

    def _obstacle_torque(self, state: Any) -> np.ndarray:
        """Gamma_o of eq. 4.6 from the PSPs' potentials (eq. 4.7); projected by N^T in the OSC."""
        if self._psp_kernel_args is not None:
            return self._psp_kernel(state, True)[0]
        points, jacs, radii, _, _ = self._psps(state, within=self.obstacle_influence)
        if not points:
            return np.zeros(state.qd.shape[0])
        torque, _ = obstacle_avoidance_torque(points, jacs, radii, state.mass_matrix_inv, self.task.obstacle, self.obstacle_gain, self.obstacle_influence)  # type: ignore[attr-defined]
        return torque

    def _obstacle_near(self) -> bool:
        """Whether any PSP may come within the potential's influence during the next policy step.

        The potential of eq. 4.7 is zero beyond ``obstacle_influence``; the PSP torques are only
        computed when the smallest PSP clearance, less the distance the fastest PSP can cover in
        one policy step at three times its present speed plus 0.05 m, is inside it.
        """
        if self._psp_kernel_args is not None:
            _, worst, fastest = self._psp_kernel(self.state, False)
        else:
            _, _, _, worst, fastest = self._psps(self.state)
        return worst - (3.0 * fastest * self.dt + 0.05) < self.obstacle_influence

    def _trace_physics_step(self, t: float, state: Any, reference: np.ndarray, out: Any) -> None:
        tr = self._trace
        tr.setdefault("time", []).append(t)
        tr.setdefault("position", []).append(state.position.copy())
        tr.setdefault("reference", []).append(reference.copy())
        diff = state.position - reference
        tr.setdefault("position_error_mm", []).append(1e3 * float(np.linalg.norm(diff[:2] if self.is_polishing else diff)))
        tr.setdefault("orientation_error_deg", []).append(math.degrees(float(np.linalg.norm(out.error[3:]))) if len(self.task.task_axes) == 6 else 0.0)
        tr.setdefault("normal_force_N", []).append(self.normal_force)
        tr.setdefault("ft_force_z_N", []).append(float(self.ft_reading[2]))
        tr.setdefault("torque_Nm", []).append(self.plant.data.ctrl.copy())
        tr.setdefault("q", []).append(state.q.copy())

    def _trace_policy_step(self) -> None:
        tr = self._trace
        tr.setdefault("policy_time", []).append(self.time)
        tr.setdefault("clearance_mm", []).append(1e3 * self.last_clearance if self.obstacle_geom >= 0 else math.nan)
        sigma = np.linalg.svd(self.state.jacobian[:3], compute_uv=False)
        tr.setdefault("min_singular_value", []).append(float(sigma[-1]))

    @property
    def trace(self) -> dict[str, np.ndarray]:
        """Time series of the current (or last) episode with ``record_trace=True``: at the physics
        rate ``time`` (s), ``position``, ``reference`` (m, (T, 3)), ``position_error_mm``,
        ``orientation_error_deg``, ``normal_force_N`` (true contact force), ``ft_force_z_N``
        (measured, noisy), ``torque_Nm`` and ``q`` ((T, 6)); at the policy rate ``policy_time``,
        ``clearance_mm`` (ObstacleCircling, else NaN) and ``min_singular_value`` (of the position
        Jacobian)."""
        if not self.record_trace:
            raise RuntimeError("construct the env with record_trace=True to record a trace")
        return {k: np.asarray(v) for k, v in self._trace.items()}

    def obstacle_clearance(self) -> float:
        """Smallest distance between any arm/tool geometry and the obstacle (m; MuJoCo mj_geomDistance)."""
        m, d = self.plant.model, self.plant.data
        best = math.inf
        for g in self.plant.arm_geoms:
            dist = mujoco.mj_geomDistance(m, d, g, self.obstacle_geom, 0.5, self._fromto)
            best = min(best, dist)
        return best

    def _contact_check(self) -> tuple[bool, str]:
        """(arm touches the obstacle, termination reason or ""): any contact of an arm or tool
        geometry with anything but the workpiece ends the episode if ``terminate_on_collision``."""
        mask = self._arm_geom_mask
        touching = False
        for g1, g2 in self.plant.contact_pairs():
            if self.is_polishing and (g1 == self.workpiece_geom or g2 == self.workpiece_geom) and (g1 == self.pad_geom or g2 == self.pad_geom):
                continue
            if mask[g1] or mask[g2]:
                other = g2 if mask[g1] else g1
                if other == self.obstacle_geom:
                    touching = True
                if self.terminate_on_collision:
                    name = mujoco.mj_id2name(self.plant.model, mujoco.mjtObj.mjOBJ_GEOM, other) or str(other)
                    return touching, f"collision_with_{name}"
        return touching, ""

    def _observation(self) -> np.ndarray:
        s = self.state
        task = self.task
        refs = self._observation_references()  # now, 0.1 s and 0.2 s ahead
        pos, ahead1, ahead2 = refs[0], refs[1], refs[2]
        rot = s.rotation
        err = s.position - pos
        if len(task.task_axes) != 6:
            ori = np.zeros(3)
        elif self.controller.config.orientation_error == "axis_angle":  # task_error's, without building a target
            ori = orientation_error_axis_angle(s.rotation, task.rotation)
        else:
            ori = self.controller.task_error(s, MotionTarget(pos, task.rotation))[0][3:]
        ft = self.ft_reading
        fset = (task.force_setpoint + self.force_offset) / 10.0 if self.is_polishing else 0.0  # type: ignore[attr-defined]
        dist = task.task_distance(self)
        # Polishing: the gap at millimetre resolution, where the approach is decided (the far gap
        # is in the position error's z); the other tasks: the distance in dm
        dist_feature = math.tanh(max(dist, 0.0) / NEAR_GAP_SCALE) if self.is_polishing else 10.0 * dist
        return np.concatenate(
            [
                s.q / math.pi,
                s.qd / 3.0,
                s.position,
                rot[:, 0],
                rot[:, 1],
                s.twist,
                pos,
                ahead1,
                ahead2,
                10.0 * err,
                ori,
                ft[:3] / 10.0,
                ft[3:],
                [dist_feature, math.cos(s.q[2]), math.sin(s.q[4]), fset, self.time / task.duration],
            ]
        )

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.plant.model, self.height, self.width)
            cam = mujoco.MjvCamera()
            cam.lookat[:] = [0.5, 0.0, 0.9]
            cam.distance, cam.azimuth, cam.elevation = 2.8, 135.0, -20.0
            self._renderer.update_scene(self.plant.data, cam)
            self._draw_overlays(self._renderer.scene)
            return self._renderer.render()
        if self.render_mode == "human":
            if self._viewer is None:
                from mujoco import viewer as mj_viewer

                self._viewer = mj_viewer.launch_passive(self.plant.model, self.plant.data)
            with self._viewer.lock():
                self._viewer.user_scn.ngeom = 0
                self._draw_overlays(self._viewer.user_scn)
            self._viewer.sync()
        return None

    def _draw_overlays(self, scene: mujoco.MjvScene) -> None:
        """Reference path (dots), target, and the measured contact force (arrow)."""
        task = self.task
        times = np.linspace(0.0, task.duration, 40)
        for t in times:
            if scene.ngeom >= scene.maxgeom:
                return
            p = task.reference(float(t))[0]
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom], int(mujoco.mjtGeom.mjGEOM_SPHERE), np.array([0.006, 0, 0]), p, np.eye(3).ravel(), np.array([0.1, 0.7, 0.2, 0.8])
            )
            scene.ngeom += 1
        if isinstance(task, SingularApproachTask) and scene.ngeom < scene.maxgeom:
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom], int(mujoco.mjtGeom.mjGEOM_SPHERE), np.array([0.02, 0, 0]), task.target, np.eye(3).ravel(), np.array([1, 0.8, 0, 0.8])
            )
            scene.ngeom += 1
        if self.is_polishing and self.normal_force > 0.1 and scene.ngeom < scene.maxgeom:
            tip = self.state.position
            length = min(0.02 * self.normal_force, 0.4)
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, int(mujoco.mjtGeom.mjGEOM_ARROW), np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.array([1, 0.1, 0.1, 1]))
            mujoco.mjv_connector(g, int(mujoco.mjtGeom.mjGEOM_ARROW), 0.01, tip, tip + np.array([0, 0, length]))
            scene.ngeom += 1

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


def _with_axes(config: OSCConfig, axes: tuple[int, ...]) -> OSCConfig:
    from dataclasses import replace

    return replace(config, task_axes=axes)
