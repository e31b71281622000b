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
from typing import Any, Literal

import gymnasium as gym
import mujoco
import numpy as np
import pinocchio as pin

from js10_env.arm import ArmSpec, PlantEffects
from js10_env.control.osc import (
    ForceTarget,
    MotionTarget,
    OperationalSpaceController,
    OSCConfig,
    approach_damping_gain,
    obstacle_avoidance_torque,
)
from js10_env.errors import ConfigError
from js10_env.kinematics import solve_ik
from js10_env.model import AnalyticModel
from js10_env.plant import Plant
from js10_env.tasks import TASKS, ObstacleCirclingTask, PolishingTask, SingularApproachTask, Task

ActionMode = Literal["variable_impedance", "fixed_gains"]

OBS_SIZE = 53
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
    "task_distance_m": (48, 49),
    "singularity_cos_q3_sin_q5": (49, 51),
    "force_setpoint_over_10N": (51, 52),
    "episode_phase": (52, 53),
}

# PSPs (eq. 4.5): frame, offset in that frame, sphere radius; they cover elbow, forearm, wrist and tool.
_PSPS: tuple[tuple[str, tuple[float, float, float], float], ...] = (
    ("link3", (0.0, 0.0, 0.0), 0.07),
    ("link3", (0.0, -0.16, 0.0), 0.055),
    ("link3", (0.0, -0.32, 0.0), 0.055),
    ("link3", (0.0, -0.48, 0.0), 0.055),
    ("link4", (0.0, 0.0, 0.06), 0.05),
    ("link5", (0.0, 0.0, 0.0), 0.045),
    ("tool", (0.0, 0.0, 0.045), 0.02),
)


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
        approach_threshold: eps_threshold of eq. 4.19 (m).
        max_force_offset: force set-point offset at action +-1 (N).
        osc: base OSC configuration (task axes are set by the task).
        obstacle_avoidance: apply the potential field of eq. 4.5-4.7 (ObstacleCircling).
        obstacle_gain / obstacle_influence: k_o and f(X_o) of eq. 4.7.
        force_safety_limit: true contact force that ends the episode (N).
        terminate_on_collision: end the episode when the arm touches anything but the workpiece.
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
        max_force_offset: float = 4.0,
        osc: OSCConfig | None = None,
        obstacle_avoidance: bool = True,
        obstacle_gain: float = 2e-4,
        obstacle_influence: float = 0.08,
        force_safety_limit: float = 3000.0,
        terminate_on_collision: bool = True,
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
        ):
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be finite and > 0, got {value!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.task: Task = TASKS[task](thesis_setting=thesis_setting, task_dof=task_dof) if task == "FreeMotion" else TASKS[task](thesis_setting=thesis_setting)  # type: ignore[call-arg]
        if task != "FreeMotion" and task_dof != 3:
            raise ConfigError(f"task_dof applies to FreeMotion only, got task_dof={task_dof!r} for {task}")
        self.is_polishing = isinstance(self.task, PolishingTask)
        self.action_mode = action_mode
        self.frame_skip = frame_skip
        self.max_position_offset = max_position_offset
        self.max_rotation_offset = max_rotation_offset
        self.log_k = (math.log(lo_k), math.log(hi_k))
        self.zeta_range = (lo_z, hi_z)
        self.kd_max = kd_max
        self.approach_threshold = approach_threshold
        self.max_force_offset = max_force_offset
        self.obstacle_avoidance = obstacle_avoidance and isinstance(self.task, ObstacleCirclingTask)
        self.obstacle_gain = obstacle_gain
        self.obstacle_influence = obstacle_influence
        self.force_safety_limit = force_safety_limit
        self.terminate_on_collision = terminate_on_collision
        self.impact_detect_force = 3.0
        self.render_mode = render_mode
        self.width, self.height = width, height

        spec = ArmSpec.js10(d1=d1)
        effects = plant_effects if plant_effects is not None else (PlantEffects.exact() if exact_plant else PlantEffects())
        self.plant = Plant(spec, effects, scene=self.task.scene_xml())
        self.model = AnalyticModel(spec, frame=self.task.frame)
        self.physics_dt = self.plant.timestep
        self.dt = self.physics_dt * frame_skip
        base = osc or OSCConfig()
        self.base_osc = base
        self.controller = OperationalSpaceController(_with_axes(base, self.task.task_axes))
        self.nominal_kp = np.broadcast_to(np.asarray(base.kp, dtype=float), (6,)).copy()
        self.nominal_zeta = float(np.mean(np.broadcast_to(np.asarray(base.damping_ratio, dtype=float), (6,))))

        k = len(self.task.motion_axes)
        self.n_offsets = k
        size = k if action_mode == "fixed_gains" else 2 * k + 1 + (3 if self.is_polishing else 0)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (size,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_SIZE,), dtype=np.float64)
        self.max_steps = int(round(self.task.duration / self.dt))

        m = self.plant.model
        self.workpiece_geom = m.geom("workpiece").id if self.is_polishing else -1
        self.pad_geom = m.geom("tool_pad").id
        self.obstacle_geom = m.geom("obstacle").id if isinstance(self.task, ObstacleCirclingTask) else -1
        self._mocap_workpiece = m.body("workpiece").mocapid[0] if self.is_polishing else -1
        self._mocap_obstacle = m.body("obstacle").mocapid[0] if self.obstacle_geom >= 0 else -1
        self._arm_geom_mask = np.zeros(m.ngeom, dtype=bool)
        self._arm_geom_mask[list(self.plant.arm_geoms)] = True
        self._renderer: mujoco.Renderer | None = None
        self._viewer: Any = None
        self._ft_noise = np.array([effects.ft_force_noise] * 3 + [effects.ft_torque_noise] * 3)
        self._fromto = np.zeros(6)
        self.state = None
        self.time = 0.0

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
        if self._mocap_workpiece >= 0:
            d.mocap_pos[self._mocap_workpiece] = [task.center[0], task.center[1], task.surface_z - 0.05]  # type: ignore[attr-defined]
        if self._mocap_obstacle >= 0:
            d.mocap_pos[self._mocap_obstacle] = task.obstacle.center  # type: ignore[attr-defined]
        self.plant.reset(q0)
        if self._mocap_workpiece >= 0 or self._mocap_obstacle >= 0:
            mujoco.mj_forward(self.plant.model, d)
        self.controller.reset()
        self.time = 0.0
        self.steps = 0
        self.state = self.model.update(q0, np.zeros(6), check=False)
        # The F/T is tared with the arm held at rest (static tool weight, payload error included).
        self._tare_with_static_tool()
        self.ft_reading = np.zeros(6)
        self.kp = self.nominal_kp.copy()
        self.zeta = self.nominal_zeta
        self.offsets = np.zeros(6)
        self.force_offset = 0.0
        self.kd_approach = 0.0
        self.kd_contact = 0.0
        self.contact_latched = False
        self.last_torque = np.zeros(6)
        self.normal_force = 0.0
        self.last_clearance = self.obstacle_clearance() if self.obstacle_geom >= 0 else math.inf
        task.reset_metrics()
        self.terminated_reason = ""
        obs = self._observation()
        self._last_obs = obs
        return obs, {"task": task.name}

    def _tare_with_static_tool(self) -> None:
        """Tare the F/T sensor: the static reading with the arm held at rest (real practice)."""
        d = self.plant.data
        qacc_saved = d.qacc.copy()
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        mujoco.mj_inverse(self.plant.model, d)
        mujoco.mj_rnePostConstraint(self.plant.model, d)
        mujoco.mj_sensorAcc(self.plant.model, d)
        self.ft_tare = self.plant.ft_wrench_world()
        d.qacc[:] = qacc_saved
        mujoco.mj_forward(self.plant.model, d)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a}")
        a = np.clip(a, -1.0, 1.0)
        self._apply_action(a)
        task = self.task
        pos_sum = ori_sum = effort_sum = force_sum = 0.0
        force_peak = 0.0
        terminated = False
        n = 0
        for _ in range(self.frame_skip):
            ok, pos_err, ori_err, effort = self._physics_step()
            if not ok:
                terminated = True
                break
            n += 1
            pos_sum += pos_err
            ori_sum += ori_err
            effort_sum += effort
            force_sum += self.normal_force
            force_peak = max(force_peak, self.normal_force)
            task.physics_update(self, pos_err, ori_err, effort)
            reason = self._check_termination()
            if reason:
                self.terminated_reason = reason
                terminated = True
                break
        self.steps += 1
        n = max(n, 1)
        self.step_force_mean = force_sum / n
        self.step_force_peak = force_peak
        if hasattr(task, "policy_update"):
            task.policy_update(self)  # type: ignore[attr-defined]
        if self.obstacle_geom >= 0:
            self.last_clearance = self.obstacle_clearance()
        unstable = self.terminated_reason == "unstable_simulation"
        if unstable:
            obs = self._last_obs.copy()
            terms = {"instability": -10.0}
        else:
            obs = self._observation()
            if not np.all(np.isfinite(obs)):
                self.terminated_reason, terminated, unstable = "unstable_simulation", True, True
                obs = self._last_obs.copy()
                terms = {"instability": -10.0}
            else:
                terms = task.reward_terms(self, pos_sum / n, ori_sum / n, effort_sum / n)
                if terminated:
                    terms["termination"] = -10.0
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

    # ------------------------------------------------------------------ internals
    def _apply_action(self, a: np.ndarray) -> None:
        task = self.task
        k = self.n_offsets
        axes = task.motion_axes
        scale = np.array([self.max_position_offset if ax < 3 else self.max_rotation_offset for ax in axes])
        self.offsets = np.zeros(6)
        self.offsets[list(axes)] = a[:k] * scale
        if self.action_mode == "fixed_gains":
            return
        lo, hi = self.log_k
        kp = self.nominal_kp.copy()
        kp[list(axes)] = np.exp(lo + (a[k : 2 * k] + 1.0) * 0.5 * (hi - lo))
        zlo, zhi = self.zeta_range
        zeta = zlo + (a[2 * k] + 1.0) * 0.5 * (zhi - zlo)
        self.controller.set_gains(kp, np.full(6, zeta))
        if self.is_polishing:
            self.force_offset = float(a[2 * k + 1]) * self.max_force_offset
            self.kd_approach = (float(a[2 * k + 2]) + 1.0) * 0.5 * self.kd_max
            self.kd_contact = (float(a[2 * k + 3]) + 1.0) * 0.5 * self.kd_max

    def _physics_step(self) -> tuple[bool, float, float, float]:
        plant, task = self.plant, self.task
        d = plant.data
        state = self.model.update(d.qpos, d.qvel, check=False)
        self.state = state
        pos, vel, acc = task.reference(self.time)
        target_pos = pos + self.offsets[:3]
        rot = task.rotation
        if self.offsets[3:].any():
            rot = pin.exp3(self.offsets[3:]) @ rot
        target = MotionTarget(target_pos, rot, np.concatenate([vel, np.zeros(3)]), np.concatenate([acc, np.zeros(3)]))
        force = None
        extra = None
        null_torque = None
        wrench = None
        if plant.has_ft:
            raw = plant.ft_wrench_world() - self.ft_tare
            noise = self.np_random.standard_normal(6) * self._ft_noise if self._ft_noise.any() else 0.0
            # Reading as the wrench the tool applies to the environment (thesis's F_contact).
            self.ft_reading = raw + noise
        if self.is_polishing:
            p_task: PolishingTask = task  # type: ignore[assignment]
            wrench = self.ft_reading
            fz = p_task.force_setpoint + self.force_offset
            force = ForceTarget(np.eye(3), (False, False, True), np.array([0, 0, fz, 0, 0, 0.0]))
            distance = float(state.position[2] - p_task.surface_z)
            if -wrench[2] > self.impact_detect_force:
                self.contact_latched = True
            gain = approach_damping_gain(distance, self.kd_approach, self.approach_threshold)
            if self.contact_latched:
                gain += self.kd_contact
            if gain > 0:
                extra = np.zeros(6)
                extra[2] = -gain * state.twist[2]
        if self.obstacle_avoidance:
            null_torque = self._obstacle_torque(state)
        out = self.controller.compute(state, target, force, wrench, extra, null_torque, self.physics_dt)
        self.last_torque = np.clip(out.torque, -plant.torque_limit, plant.torque_limit)
        plant.step(out.torque)
        self.time += self.physics_dt
        if not plant.step_ok() or float(np.max(np.abs(d.qvel))) > 50.0:
            self.terminated_reason = "unstable_simulation"
            return False, 0.0, 0.0, 0.0
        if self.is_polishing:
            self.normal_force = self._workpiece_normal_force()
        axes = task.task_axes
        err = out.error
        pos_err = float(np.linalg.norm(state.position - pos)) if not self.is_polishing else float(np.linalg.norm((state.position - pos)[:2]))
        ori_err = float(np.linalg.norm(err[3:])) if len(axes) == 6 else 0.0
        effort = float(np.sum((self.last_torque / plant.torque_limit) ** 2))
        return True, pos_err, ori_err, effort

    def _obstacle_torque(self, state: Any) -> np.ndarray:
        obstacle = self.task.obstacle  # type: ignore[attr-defined]
        points, jacs, radii = [], [], []
        for frame, offset, radius in _PSPS:
            p, j = self.model.point_jacobian(state.q, frame, np.array(offset))
            points.append(p)
            jacs.append(j)
            radii.append(radius)
        torque, _ = obstacle_avoidance_torque(points, jacs, radii, state.mass_matrix_inv, obstacle, self.obstacle_gain, self.obstacle_influence)
        return torque

    def _workpiece_normal_force(self) -> float:
        d = self.plant.data
        total = 0.0
        buf = np.zeros(6)
        for i in range(d.ncon):
            con = d.contact[i]
            if (con.geom1 == self.workpiece_geom and con.geom2 == self.pad_geom) or (
                con.geom2 == self.workpiece_geom and con.geom1 == self.pad_geom
            ):
                mujoco.mj_contactForce(self.plant.model, d, i, buf)
                total += buf[0]
        return total

    def obstacle_contact(self) -> bool:
        d = self.plant.data
        og = self.obstacle_geom
        return any((d.contact[i].geom1 == og or d.contact[i].geom2 == og) for i in range(d.ncon))

    def obstacle_clearance(self) -> float:
        """Smallest distance between any arm/tool geometry and the obstacle (m; MuJoCo mj_geomDistance)."""
        m, d = self.plant.model, self.plant.data
        best = math.inf
        for g in self.plant.arm_geoms:
            dist = mujoco.mj_geomDistance(m, d, g, self.obstacle_geom, 0.5, self._fromto)
            best = min(best, dist)
        return best

    def _check_termination(self) -> str:
        d = self.plant.data
        m = self.plant.model
        for i in range(d.ncon):
            con = d.contact[i]
            g1, g2 = int(con.geom1), int(con.geom2)
            if self.is_polishing and {g1, g2} == {self.workpiece_geom, self.pad_geom}:
                continue
            if (self._arm_geom_mask[g1] or self._arm_geom_mask[g2]) and self.terminate_on_collision:
                other = g2 if self._arm_geom_mask[g1] else g1
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other) or str(other)
                return f"collision_with_{name}"
        q = d.qpos
        if np.any(q <= m.jnt_range[:, 0] + 1e-3) or np.any(q >= m.jnt_range[:, 1] - 1e-3):
            return "joint_limit"
        if self.normal_force > self.force_safety_limit:
            return "force_limit"
        return ""

    def _observation(self) -> np.ndarray:
        s = self.state
        task = self.task
        t = self.time
        pos, _, _ = task.reference(t)
        ahead1 = task.reference(t + 0.1)[0]
        ahead2 = task.reference(t + 0.2)[0]
        rot = s.rotation
        err = s.position - pos
        ori = self.controller.task_error(s, MotionTarget(pos, task.rotation))[0][3:] if len(task.task_axes) == 6 else np.zeros(3)
        ft = self.ft_reading
        fset = (task.force_setpoint + self.force_offset) / 10.0 if self.is_polishing else 0.0  # type: ignore[attr-defined]
        dist = task.task_distance(self) if not isinstance(task, ObstacleCirclingTask) else self.last_clearance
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
                [dist, math.cos(s.q[2]), math.sin(s.q[4]), fset, t / task.duration],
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
