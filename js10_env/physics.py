"""One policy step of physics behind one interface: :meth:`PhysicsLoop.run`.

At every physics step (1 kHz) the OSC torque is recomputed from the analytic model, the
reference advances, and the task's metric inputs are recorded; the policy's command is held.
Two paths give the same episodes to the bit:

- **compiled**: all physics steps of a policy step in one call of
  :func:`~js10_env.sim_loop.run_physics_steps` (model, obstacle and joint-limit potentials, the
  posture target of the null-space actions, the control step, ``mj_step`` and the pad's
  contacts). Any step that needs Python (a possible
  instability, another contact, a joint limit, a force limit) is handed back, classified here
  (:meth:`PhysicsLoop._classify`) and the loop resumes.
- **step by step**: one compiled control step (:func:`~js10_env.control.kernels.physics_step`)
  or, without numba, the numpy OSC per physics step, then ``mj_step``; used while a trace is
  recorded and wherever the compiled loop does not apply.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import mujoco
import numpy as np

from js10_env import sim_loop
from js10_env.actions import HeldCommand
from js10_env.config import EnvConfig
from js10_env.control.kernels import (
    HAVE_NUMBA,
    apply_and_record,
    approach_damping,
    joint_limit_null_torque,
    physics_step,
    physics_workspace,
    policy_step_records,
)
from js10_env.control.osc import APPROACH_PROFILES, ControlOutput, MotionTarget, joint_limit_torque
from js10_env.errors import ConfigError, InputError
from js10_env.model import AnalyticModel, ModelState
from js10_env.obstacle import ObstaclePotential, geom_clearance
from js10_env.plant import Plant
from js10_env.references import ReferenceTable
from js10_env.sim_loop import mujoco_layout, run_physics_steps, terms_record, torques_finite
from js10_env.tasks import PhysicsBatch
from js10_env.trace import TraceRecorder


class PhysicsLoop:
    """The plant stepped under the OSC for one policy step at a time.

    Holds the episode's physical state: the analytic model's :attr:`state` (overwritten in
    place at every physics step: copy what you keep), :attr:`time`, :attr:`physics_step_count`,
    the F/T reading and tare, the impact latch, the true normal force and the last torques.
    """

    def __init__(
        self, config: EnvConfig, task: Any, plant: Plant, model: AnalyticModel, controller: Any,
        references: ReferenceTable, potential: ObstaclePotential | None, trace: TraceRecorder | None,
    ) -> None:  # fmt: skip
        self.task, self.plant, self.model, self.controller = task, plant, model, controller
        self.references, self.potential, self.trace = references, potential, trace
        self.polishing = task.name == "Polishing"
        self.frame_skip, self.physics_dt = config.frame_skip, plant.timestep
        self.impact_detect_force, self.force_safety_limit = config.impact_detect_force, config.force_safety_limit
        self.joint_limit_gain, self.joint_limit_margin = config.joint_limit_gain, config.joint_limit_margin
        self.terminate_on_collision = config.terminate_on_collision
        self.damp_all_axes = config.approach_damping_axes == "all"
        """Eq. 4.18-4.19's -Kd Xdot on every task axis (as printed) instead of z only."""
        self.approach_profile = APPROACH_PROFILES.index(config.approach_damping_profile)
        """Eq. 4.19's profile as its index in :data:`~js10_env.control.osc.APPROACH_PROFILES`
        (0: linear, as printed)."""
        self.avoidance = potential is not None and config.obstacle_avoidance
        """Whether the obstacle potential of eq. 4.5-4.7 acts (ObstacleCircling)."""
        self.null_space_actions = config.null_space_actions
        """Whether each policy step's command sets the potentials' gains and the posture target."""
        self.posture_gain = 0.0
        """Gain k of the posture torque A(q) k (q_pref - q) (1/s^2; 0: off)."""
        self.posture_start = np.zeros(model.nv)
        """The episode's start configuration, from which the posture offsets count."""
        self.posture_target = np.zeros(model.nv)
        """q_pref of the present policy step."""
        self.q_lower = np.array(model.model.lowerPositionLimit)
        self.q_upper = np.array(model.model.upperPositionLimit)
        self._geoms()
        self._buffers()
        effects = plant.effects
        self.ft_noise = np.array([effects.ft_force_noise] * 3 + [effects.ft_torque_noise] * 3)
        self.has_ft_noise = bool(self.ft_noise.any())
        self.ft_drift: np.ndarray | None = None
        """Rate of the F/T bias after the tare (N/s, N m/s), or None (no drift)."""
        self._tare0 = np.zeros(6)
        self._loop = self._compiled_inputs(config.physics_loop)
        self.kind = "compiled" if self._loop is not None else "per_step"
        """The physics loop in use (``compiled`` or ``per_step``)."""
        self.state: ModelState | None = None
        self.time = 0.0
        self.physics_step_count = 0
        self.contact_latched = False
        self.normal_force = 0.0
        self.last_torque = np.zeros(6)
        self.terminated_reason = ""

    def _geoms(self) -> None:
        m = self.plant.model
        self.workpiece_geom = m.geom("workpiece").id if self.polishing else -1
        self.pad_geom = m.geom("tool_pad").id
        self.obstacle_geom = m.geom("obstacle").id if self.task.name == "ObstacleCircling" else -1
        self.arm_geom_mask = np.zeros(m.ngeom, dtype=bool)
        self.arm_geom_mask[list(self.plant.arm_geoms)] = True
        self._fromto = np.zeros(6)
        self._warning_counts = self.plant.data.warning.number  # MuJoCo's warning counters (a live view)
        self._warnings_at_start = self._warning_counts.copy()
        """The counters at the start of the policy step: any change ends the episode (unstable)."""

    def _buffers(self) -> None:
        """The compiled control step's record of arrays (kernels.physics_step), of which the
        state and the control output are views, and the loop's constant buffers."""
        plant, nv, k = self.plant, self.model.nv, len(self.task.task_axes)
        self.fused = HAVE_NUMBA and self.controller.compiled and (not self.polishing or (plant.has_ft and plant.sensors_every_step))
        self.workspace = physics_workspace(nv, k, self.frame_skip) if self.fused else None
        if self.workspace is not None:
            view = {name: self.workspace[name][0] for name in self.workspace.dtype.names}
            self.ws = view
            self.ws_state: ModelState | None = ModelState(**{f.name: view[f.name] for f in fields(ModelState)})
            self.control_output = ControlOutput(view["torque"], view["f_star"][:k], view["null_torque"], view["lam"][:k, :k], view["error"])
            view["torque_limit"][:] = plant.torque_limit
            view["ft_address"][:] = [plant._force_adr, plant._torque_adr] if plant.has_ft else [0, 0]
        else:
            self.ws_state = None
            self.control_output = ControlOutput(np.zeros(nv), np.zeros(k), np.zeros(nv), np.zeros((k, k)), np.zeros(6))
        self.ft_reading = np.zeros(6)
        self.ft_tare = np.zeros(6)
        self._extra_f_star = np.zeros(6)
        self._zero_noise = np.zeros(6)
        self._zero_noise_rows = np.zeros((self.frame_skip, 6))
        self._ft_xmat = plant.data.site_xmat[plant.ft_site] if plant.has_ft else np.eye(3).reshape(-1)

    def _compiled_inputs(self, physics_loop: str) -> dict[str, Any] | None:
        """The compiled loop's fixed inputs (:func:`~js10_env.sim_loop.run_physics_steps`), or
        None where it does not apply (an error naming why with ``physics_loop='compiled'``)."""
        if physics_loop == "per_step":
            return None
        layout = mujoco_layout() if HAVE_NUMBA else None
        why = ""
        if not self.fused or run_physics_steps is None:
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
        ints, floats = np.zeros(sim_loop.N_INTS, dtype=np.int64), np.zeros(8)
        ints[sim_loop.I_STEP_FN], ints[sim_loop.I_OBJVEL_FN] = layout.mj_step, layout.mj_object_velocity
        ints[sim_loop.I_MODEL], ints[sim_loop.I_DATA] = m._address, d._address
        ints[sim_loop.I_OFF_NCON], ints[sim_loop.I_OFF_NL] = layout.ncon, layout.nl
        ints[sim_loop.I_OFF_CONTACT], ints[sim_loop.I_OFF_EFC_FORCE] = layout.contact, layout.efc_force
        ints[sim_loop.I_CONTACT_SIZE], ints[sim_loop.I_C_GEOM], ints[sim_loop.I_C_DIM] = layout.contact_size, layout.contact_geom, layout.contact_dim
        ints[sim_loop.I_C_EFC_ADDRESS], ints[sim_loop.I_C_POS], ints[sim_loop.I_C_FRAME] = layout.contact_efc_address, layout.contact_pos, layout.contact_frame
        ints[sim_loop.I_OBJ_BODY] = int(mujoco.mjtObj.mjOBJ_BODY)
        floats[sim_loop.F_FORCE_LIMIT] = self.force_safety_limit
        pair, sf = plant.friction_pair(), plant.surface_friction
        if pair is not None and sf is not None:
            ints[sim_loop.I_FRICTION] = 1
            ints[sim_loop.I_SURFACE_GEOM], ints[sim_loop.I_PAD_GEOM], ints[sim_loop.I_PAD_BODY], ints[sim_loop.I_PYRAMIDAL] = pair
            floats[sim_loop.F_MU], floats[sim_loop.F_SLIP] = sf.mu, sf.slip_velocity
        potential = self.potential
        if self.avoidance and potential.kernel_args is not None:  # type: ignore[union-attr]
            psp = potential.kernel_args  # type: ignore[union-attr]
            floats[sim_loop.F_OBSTACLE_RADIUS], floats[sim_loop.F_OBSTACLE_GAIN] = potential.obstacle.radius, potential.gain  # type: ignore[union-attr]
            floats[sim_loop.F_OBSTACLE_INFLUENCE] = potential.influence  # type: ignore[union-attr]
            ints[sim_loop.I_TOOL_INERTIA] = int(potential.tool_inertia)  # type: ignore[union-attr]
        else:
            nv = self.model.nv
            psp = (np.zeros((nv, 4, 4)), np.zeros(1, dtype=np.int64), np.zeros((1, 4, 4)), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(1))
        chain = self.model.chain
        assert chain is not None  # checked above
        return {
            "ints": ints, "floats": floats, "terms": terms_record(self.model.nv), "psp": psp, "chain": chain.args(),
            "views": (d.qpos, d.qvel, d.ctrl, d.sensordata, self._warning_counts, self._warnings_at_start),  # MjData's, fixed in memory for its lifetime
        }  # fmt: skip

    def set_plant(self, params: Any) -> None:
        """The sensor side of a :class:`~js10_env.randomization.PlantParameters` (the plant has
        taken the rest, :meth:`Plant.apply_parameters <js10_env.plant.Plant.apply_parameters>`):
        F/T noise, F/T bias drift, and the pad friction in the compiled loop's inputs."""
        self.ft_noise = np.array([params.ft_force_noise] * 3 + [params.ft_torque_noise] * 3)
        self.has_ft_noise = bool(self.ft_noise.any())
        drift = np.asarray(params.ft_bias_drift, dtype=float)
        self.ft_drift = drift if drift.any() else None
        if self._loop is not None and self.plant.surface_friction is not None:
            self._loop["floats"][sim_loop.F_MU] = self.plant.surface_friction.mu

    def _drift_tare(self) -> None:
        """The tare less the bias the sensor has drifted by since it was tared (a bias that
        grows linearly with time, held over each policy step)."""
        self.ft_tare = self._tare0 - self.ft_drift * self.time  # type: ignore[operator]
        if self.workspace is not None:
            self.ws["ft_tare"][:] = self.ft_tare

    # ------------------------------------------------------------------ episode start
    def reset(self, q0: np.ndarray) -> ModelState:
        """The model state at rest at ``q0`` (the plant already reset there), the F/T tared."""
        self.time = 0.0
        self.physics_step_count = 0
        self.posture_start[:] = q0
        self.state = self.model.update(q0, np.zeros(6), check=False, out=self.ws_state)
        self._tare_with_static_tool()
        self._tare0 = self.ft_tare.copy()
        if self.workspace is not None:
            self.ws["ft_tare"][:] = self.ft_tare
        # the F/T reading; on the compiled path the workspace's, which physics_step updates at
        # every physics step (the trace records it there)
        self.ft_reading = self.ws["wrench"] if self.workspace is not None else np.zeros(6)
        self.ft_reading[:] = 0.0
        self.contact_latched = False
        self.last_torque = np.zeros(6)
        self.normal_force = 0.0
        self.terminated_reason = ""
        return self.state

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

    def read_ft(self, rng: np.random.Generator, noise: np.ndarray | None = None) -> np.ndarray:
        """The wrist F/T reading: tared, with the plant's sensor noise (drawn from ``rng`` unless
        given), as the wrench the tool applies to the environment (the thesis's F_contact)."""
        if noise is None:
            noise = rng.standard_normal(6) * self.ft_noise if self.has_ft_noise else np.zeros(6)
        self.ft_reading = self.plant.ft_wrench_world(self.ft_tare, noise, out=self.ft_reading)
        return self.ft_reading

    def clearance(self) -> float:
        """Smallest distance between any arm/tool geometry and the obstacle (m)."""
        return geom_clearance(self.plant.model, self.plant.data, self.plant.arm_geoms, self.obstacle_geom, self._fromto)

    # ------------------------------------------------------------------ one policy step
    def run(self, command: HeldCommand, rng: np.random.Generator) -> tuple[PhysicsBatch | None, bool]:
        """``frame_skip`` physics steps under ``command``; returns the steps' measurements (None
        if no step was valid) and whether the episode ended (:attr:`terminated_reason`)."""
        n_steps = self.frame_skip
        if self.null_space_actions:
            self._set_null_space(command)
        if self.ft_drift is not None:
            self._drift_tare()
        times, ref_pos, vel6, acc6 = self.references.physics(self.physics_step_count)
        target_pos = ref_pos + command.offsets[:3]
        noise = rng.standard_normal((n_steps, 6)) * self.ft_noise if self.polishing and self.has_ft_noise else None
        avoid = self.avoidance and self.potential.near(self.state, self.physics_dt * n_steps)  # type: ignore[union-attr]
        self._warnings_at_start[:] = self._warning_counts
        normal = np.zeros(n_steps)
        touch = np.zeros(n_steps, dtype=bool)
        if self.fused:
            records = self._fused_records()
            gains = self._fused_inputs(command, avoid)
        else:
            records = (np.empty((n_steps, 3)), np.empty((n_steps, 6)), np.empty(n_steps), np.zeros(n_steps), np.empty(n_steps))
            gains = ()
        references = (times, ref_pos, target_pos, vel6, acc6)
        if self._loop is not None and self.trace is None:
            noise_rows = self._zero_noise_rows if noise is None else noise
            done, terminated = self._run_compiled(gains, target_pos, vel6, acc6, noise_rows, avoid, normal, touch)
        else:
            done, terminated = self._run_step_by_step(command, gains, references, noise, avoid, normal, touch, records)
        if self.fused and self.polishing:
            self.contact_latched = self.ws["approach"][5] != 0.0
        self.time = self.physics_step_count * self.physics_dt
        if done == 0:
            return None, terminated
        return self._batch(records, times, ref_pos, normal, touch, done), terminated

    def _set_null_space(self, command: HeldCommand) -> None:
        """The null-space actions' settings for this policy step (:mod:`js10_env.actions`): the
        potentials' gains and influence (held in the potential and the compiled loop's inputs)
        and the posture target."""
        self.joint_limit_gain = command.joint_limit_gain
        self.posture_gain = command.posture_gain
        np.add(self.posture_start, command.posture_offsets, out=self.posture_target)
        potential = self.potential
        if potential is not None:
            potential.gain, potential.influence = command.obstacle_gain, command.obstacle_influence
            if self._loop is not None:
                floats = self._loop["floats"]
                floats[sim_loop.F_OBSTACLE_GAIN], floats[sim_loop.F_OBSTACLE_INFLUENCE] = potential.gain, potential.influence

    def _fused_records(self) -> tuple[np.ndarray, ...]:
        view = self.ws
        return view["positions"], view["torques"], view["speeds"], view["orientation_errors"], view["demands"]

    def _fused_inputs(self, command: HeldCommand, avoid: bool) -> tuple[np.ndarray, ...]:
        """The controller's kernel inputs for this policy step, with eq. 4.18-4.19's settings and
        the set-point rotation written into the workspace."""
        view = self.ws
        gains = self.controller.kernel_inputs(command.force_target if self.polishing else None, self.physics_dt)
        if self.polishing:
            task = self.task
            latched = float(self.contact_latched)
            view["approach"][:] = (
                task.surface_z, command.kd_approach, command.threshold, command.kd_contact, self.impact_detect_force, latched,
                float(self.damp_all_axes), float(self.approach_profile),
            )  # fmt: skip
        view["target_rotation"][:] = command.target_rotation
        gains[6][2] = avoid or bool(self.joint_limit_gain) or bool(self.posture_gain)  # flags: a null-space torque computed from the packed state
        return gains

    def _run_compiled(
        self, gains: tuple[np.ndarray, ...], target_pos: np.ndarray, vel6: np.ndarray, acc6: np.ndarray, noise_rows: np.ndarray,
        avoid: bool, normal: np.ndarray, touch: np.ndarray,
    ) -> tuple[int, bool]:  # fmt: skip
        """The policy step's physics steps through :func:`~js10_env.sim_loop.run_physics_steps`
        (``gains``: the controller's ``kernel_inputs``), handing the steps it stops at to
        :meth:`_classify` and resuming after them. Returns (valid steps, terminated)."""
        loop, plant, view = self._loop, self.plant, self.ws
        assert loop is not None
        ints, floats = loop["ints"], loop["floats"]
        ints[sim_loop.I_AVOID] = int(avoid)
        floats[sim_loop.F_JL_GAIN], floats[sim_loop.F_JL_MARGIN] = self.joint_limit_gain, self.joint_limit_margin
        center = self.potential.center if avoid else floats[:3]  # type: ignore[union-attr]
        n_steps, start = self.frame_skip, 0
        while start < n_steps:
            step, code = run_physics_steps(
                ints, floats, start, n_steps, self.workspace, loop["terms"], *loop["chain"], *loop["views"], self._ft_xmat, *gains,
                target_pos, vel6, acc6, noise_rows, view["zero_null"], *loop["psp"], center, self.q_lower, self.q_upper,
                self.posture_target, self.posture_gain, *plant.contact_arrays(), normal,
            )  # fmt: skip
            ran = step - start + (1 if code == sim_loop.NEEDS_PYTHON else 0)  # mj_steps taken
            self.physics_step_count += ran
            plant.after_steps(pending=bool(ints[sim_loop.I_PENDING]))
            if code == sim_loop.LAMBDA_SINGULAR:
                raise np.linalg.LinAlgError("Lambda^-1 is singular (inertia_inverse='plain')")
            if code == sim_loop.MASS_SINGULAR:
                raise InputError(f"A(q) is singular at q = {self.state.q}")
            if code == sim_loop.DONE:
                if self.polishing:
                    self.normal_force = plant.surface_normal_force
                return n_steps, False
            if code == sim_loop.NONFINITE_TORQUE:  # stopped before that step's mj_step
                return self._nonfinite_torque(step)
            reason = self._classify(step, normal, touch)
            if reason:
                self.terminated_reason = reason
                return (step if reason == "unstable_simulation" else step + 1), True
            start = step + 1
        return n_steps, False

    def _run_step_by_step(
        self, command: HeldCommand, gains: tuple[np.ndarray, ...], references: tuple[np.ndarray, ...], noise: np.ndarray | None,
        avoid: bool, normal: np.ndarray, touch: np.ndarray, records: tuple[np.ndarray, ...],
    ) -> tuple[int, bool]:  # fmt: skip
        """One control step and one ``mj_step`` at a time. Returns (valid steps, terminated)."""
        times, ref_pos, target_pos, vel6, acc6 = references
        data = self.plant.data
        if self.fused:
            noise_rows = self._zero_noise_rows if noise is None else noise
            step_args = (gains, target_pos, vel6, acc6, noise_rows, avoid)
        else:
            target = MotionTarget(target_pos[0], command.target_rotation, vel6[0], acc6[0])
        state, out = self.state, self.control_output  # overwritten in place at every physics step
        for i in range(self.frame_skip):
            if self.fused:
                self._fused_control_step(i, *step_args)
            else:
                target.position, target.velocity, target.acceleration = target_pos[i], vel6[i], acc6[i]
                out = self._python_control_step(i, state, target, command, noise, avoid, records)
            if not torques_finite(out.torque):  # before MuJoCo gets it (BADCTRL) or the limits clip an inf
                return self._nonfinite_torque(i)
            if self.trace is not None:
                self.trace.physics_step(times[i], state, ref_pos[i], out.error, self.normal_force, float(self.ft_reading[2]), data.ctrl)
            self.plant.advance()
            self.physics_step_count += 1
            reason = self._classify(i, normal, touch)
            if reason:
                self.terminated_reason = reason
                return (i if reason == "unstable_simulation" else i + 1), True  # an unstable step is no valid measurement
        self.control_output = out
        return self.frame_skip, False

    def _null_torque(self, state: ModelState, avoid: bool, initial: np.ndarray | None) -> np.ndarray | None:
        """The obstacle potential's (eq. 4.6), the joint-limit potential's and the posture
        target's null-space torques (summed in this order, as the compiled loop does)."""
        null_torque = self.potential.torque(state) if avoid else initial  # type: ignore[union-attr]
        if self.joint_limit_gain:
            jl_torque = joint_limit_null_torque if HAVE_NUMBA else joint_limit_torque
            jl = jl_torque(state.q, state.mass_matrix, self.q_lower, self.q_upper, self.joint_limit_gain, self.joint_limit_margin)
            null_torque = jl if null_torque is None or (not avoid and null_torque is initial) else null_torque + jl
        if self.posture_gain:
            posture = sim_loop.posture_null_torque(state.q, state.mass_matrix, self.posture_target, self.posture_gain)
            null_torque = posture if not (avoid or self.joint_limit_gain) else null_torque + posture  # type: ignore[operator]
        return null_torque

    def _fused_control_step(
        self, i: int, gains: tuple[np.ndarray, ...], target_pos: np.ndarray, vel6: np.ndarray, acc6: np.ndarray, noise_rows: np.ndarray, avoid: bool
    ) -> None:
        """Physics step ``i``'s control by :func:`~js10_env.control.kernels.physics_step`."""
        d, model, view = self.plant.data, self.model, self.ws
        qpos, qvel = d.qpos, d.qvel
        raw = model.terms(qpos, qvel)
        null_from_state = bool(gains[6][2])
        null_torque = view["zero_null"]
        if null_from_state:
            model.pack(qpos, qvel, raw, self.state)  # the state's arrays are views of the workspace
            null_torque = self._null_torque(self.state, avoid, null_torque)
        status = physics_step(
            self.workspace, *raw, qpos, qvel, d.ctrl, d.sensordata, self._ft_xmat, *gains,
            target_pos, vel6, acc6, noise_rows, null_torque, i, not null_from_state,
        )  # fmt: skip
        if status == 1:
            raise np.linalg.LinAlgError("Lambda^-1 is singular (inertia_inverse='plain')")
        if status == 2:
            raise InputError(f"A(q) is singular at q = {self.state.q}")

    def _python_control_step(
        self, i: int, state: ModelState, target: MotionTarget, command: HeldCommand, noise: np.ndarray | None, avoid: bool, records: tuple[np.ndarray, ...]
    ) -> ControlOutput:
        """Physics step ``i``'s control call by call: model, F/T, eq. 4.18-4.19, OSC, torques."""
        d = self.plant.data
        state = self.model.update(d.qpos, d.qvel, check=False, out=state)  # in place: the loop's state
        force = wrench = extra = None
        if self.polishing:
            wrench = self.read_ft(None, self._zero_noise if noise is None else noise[i])  # type: ignore[arg-type]
            force = command.force_target
            if -wrench[2] > self.impact_detect_force:
                self.contact_latched = True
            distance = float(state.position[2]) - self.task.surface_z
            gain = approach_damping(distance, command.kd_approach, command.threshold, self.approach_profile)  # eq. 4.19
            if self.contact_latched:
                gain += command.kd_contact  # eq. 4.18
            if gain > 0:
                extra = self._extra_f_star  # read by compute right away (its first k entries)
                if self.damp_all_axes:
                    np.multiply(state.twist, -gain, out=extra)
                else:
                    extra[2] = -gain * state.twist[2]
        null_torque = self._null_torque(state, avoid, None)
        out = self.controller.compute(state, target, force, wrench, extra, null_torque, self.physics_dt, self.control_output)
        self.control_output = out
        self._apply_torque(i, state, out, records)
        return out

    def _apply_torque(self, i: int, state: ModelState, out: ControlOutput, records: tuple[np.ndarray, ...]) -> None:
        """The torques clipped to the actuator limits into MuJoCo, and step ``i``'s records."""
        positions, torques, speeds, ori_err, demands = records
        d, limit = self.plant.data, self.plant.torque_limit
        if HAVE_NUMBA:
            apply_and_record(out.torque, limit, d.ctrl, i, torques, demands, state.position, positions, state.twist, speeds, out.error, ori_err)
            return
        demands[i] = float(np.max(np.abs(out.torque) / limit))
        np.minimum(np.maximum(out.torque, -limit, out=d.ctrl), limit, out=d.ctrl)
        torques[i] = d.ctrl
        positions[i] = state.position
        twist = state.twist
        speeds[i] = math.sqrt(twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2])
        if len(self.task.task_axes) == 6:
            e = out.error
            ori_err[i] = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])

    def _nonfinite_torque(self, i: int) -> tuple[int, bool]:
        """Physics step ``i``'s torque is not finite: the episode ends there, unstable, before
        that step's ``mj_step``, with the controls it wrote zeroed. Returns (valid steps, True)."""
        self.plant.data.ctrl[:] = 0.0
        self.terminated_reason = "unstable_simulation"
        return i, True

    def _classify(self, i: int, normal: np.ndarray, touch: np.ndarray) -> str:
        """Classify physics step ``i`` after its ``mj_step``: the termination reason, or ""; sets
        ``normal[i]`` (Polishing) and ``touch[i]`` (the arm touches the obstacle)."""
        plant, d = self.plant, self.plant.data
        qvel = d.qvel
        qv = float(qvel.dot(qvel))
        # NaN or > 50 rad/s, or any MuJoCo warning since the policy step began: bad controls
        # (zeroed), bad qpos, qvel or qacc (the data reset), a full contact or constraint arena
        # (contacts or constraints dropped), a singular inertia
        if not (qv < 2500.0) or self._warning_counts.tobytes() != self._warnings_at_start.tobytes():
            return "unstable_simulation"
        if self.polishing:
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

    def _contact_check(self) -> tuple[bool, str]:
        """(arm touches the obstacle, termination reason or ""): any contact of an arm or tool
        geometry with anything but the workpiece ends the episode if ``terminate_on_collision``."""
        mask = self.arm_geom_mask
        touching = False
        for g1, g2 in self.plant.contact_pairs():
            if self.polishing and (g1 == self.workpiece_geom or g2 == self.workpiece_geom) and (g1 == self.pad_geom or g2 == self.pad_geom):
                continue
            if mask[g1] or mask[g2]:
                other = g2 if mask[g1] else g1
                if other == self.obstacle_geom:
                    touching = True
                if self.terminate_on_collision:
                    name = mujoco.mj_id2name(self.plant.model, mujoco.mjtObj.mjOBJ_GEOM, other) or str(other)
                    return touching, f"collision_with_{name}"
        return touching, ""

    def _batch(self, records: tuple[np.ndarray, ...], times: np.ndarray, ref_pos: np.ndarray, normal: np.ndarray, touch: np.ndarray, done: int) -> PhysicsBatch:
        """The valid steps' measurements as one :class:`PhysicsBatch`."""
        positions, torques, speeds, ori_err, demands = records
        limit = self.plant.torque_limit
        if HAVE_NUMBA:
            position_error, effort, peak_torque = policy_step_records(positions, ref_pos, torques, limit, self.polishing, done)
        else:
            pos_diff = positions[:done] - ref_pos[:done]
            if self.polishing:
                pos_diff = pos_diff[:, :2]
            scaled = torques[:done] / limit
            position_error = np.sqrt(np.einsum("ij,ij->i", pos_diff, pos_diff))
            effort = np.einsum("ij,ij->i", scaled, scaled)
            peak_torque = np.abs(torques[:done]).max(axis=1)
        self.last_torque = torques[done - 1].copy()
        return PhysicsBatch(
            time=times[:done] + self.physics_dt,
            position_error=position_error,
            orientation_error=ori_err[:done].copy(),  # copies: the fused path's rows are reused
            effort=effort,
            peak_torque=peak_torque,
            torque_demand=demands[:done].copy(),
            speed=speeds[:done].copy(),
            normal_force=normal[:done],
            obstacle_contact=touch[:done],
        )
