"""The MuJoCo plant: physics, contact, the wrist F/T sensor and rendering of the JS-10 arm."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np

from js10_env.arm import FT_SITE, JOINT_NAMES, TOOL_TIP_SITE, ArmSpec, PlantEffects, build_mjcf
from js10_env.control.kernels import HAVE_NUMBA, rotate_wrench, surface_contact_friction
from js10_env.errors import ConfigError, InputError


@dataclass(frozen=True)
class SurfaceFriction:
    """Regularized Coulomb friction between the tool pad and a frictionless (condim 1) surface,
    applied by the plant: F_t = -mu f_n v_t / sqrt(|v_t|^2 + v_s^2) at the contact point.

    Why not MuJoCo's own contact friction: a rigidly held pad sliding under MuJoCo's soft
    friction chatters instead of resting at the commanded normal force. The same happens with a
    bare sphere on two slide joints (``benchmarks/sliding_friction_chatter.py``: out of contact
    in about 90 % of the steps for every integrator and both cones), so it is a property of the
    soft friction model at this mass-to-load ratio, not of the controller. This friction uses the normal force of the
    previous step (explicit) and is felt by the F/T sensor (it is a body force on the tool).
    """

    geom: str
    """The surface geom (its contacts with the pad get the friction)."""
    pad_geom: str = "tool_pad"
    mu: float = 0.3
    """Coulomb coefficient (polishing pad on a machined metal surface)."""
    slip_velocity: float = 0.005
    """Regularization v_s (m/s): below it friction grows linearly with the slip speed."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mu) and 0 <= self.mu <= 2):
            raise ConfigError(f"mu must be in [0, 2], got {self.mu!r}")
        if not (math.isfinite(self.slip_velocity) and self.slip_velocity > 0):
            raise ConfigError(f"slip_velocity must be > 0 m/s, got {self.slip_velocity!r}")


class Plant:
    """A thin wrapper of one MuJoCo model and data built from an :class:`ArmSpec`.

    Args:
        spec: the arm.
        effects: unmodelled effects (friction, damping, payload error, F/T noise);
            ``PlantEffects.exact()`` gives the plant equal to the analytic model.
        scene: extra MJCF in the world body (workpiece, obstacle, markers).
        timestep: physics step (s).
        surface_friction: Coulomb friction of the pad on a frictionless surface geom of ``scene``.
        sensors_every_step: compute the F/T sensor in every ``mj_step`` (needed when a controller
            reads it at the physics rate); False skips it there and computes it on demand in
            :meth:`ft_wrench_world` (about 20 % of a step saved).
    """

    def __init__(
        self,
        spec: ArmSpec,
        effects: PlantEffects | None = None,
        scene: str = "",
        timestep: float = 0.001,
        surface_friction: SurfaceFriction | None = None,
        sensors_every_step: bool = True,
    ) -> None:
        self.spec = spec
        self.effects = effects if effects is not None else PlantEffects()
        self.xml = build_mjcf(spec, self.effects, scene=scene, timestep=timestep)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.timestep = float(self.model.opt.timestep)
        self.nv = self.model.nv
        self.joint_ids = np.array([self.model.joint(n).id for n in JOINT_NAMES])
        self.tool_tip_site = self.model.site(TOOL_TIP_SITE).id
        self.has_ft = spec.tool is not None
        if self.has_ft:
            self.ft_site = self.model.site(FT_SITE).id
            self._force_adr = int(self.model.sensor("ft_force").adr[0])
            self._torque_adr = int(self.model.sensor("ft_torque").adr[0])
        self._zeros6 = np.zeros(6)
        self.torque_limit = np.array(spec.torque_limit)
        self._neg_torque_limit = -self.torque_limit
        self.surface_friction = surface_friction
        self._sensor_bit = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        self._options = self.model.opt
        """``model.opt``, held: each ``model.opt`` builds a new wrapper (0.5 µs)."""
        self.sensors_every_step = sensors_every_step
        if not sensors_every_step:
            self.model.opt.disableflags |= self._sensor_bit
        if surface_friction is not None:
            self._friction_geoms = (self.model.geom(surface_friction.geom).id, self.model.geom(surface_friction.pad_geom).id)
            self._pad_body = int(self.model.geom_bodyid[self._friction_geoms[1]])
            self._contact_force = np.zeros(6)
            self._velocity = np.zeros(6)
            self._obj_body = int(mujoco.mjtObj.mjOBJ_BODY)
            self._friction_applied = False
            self._pad_xfrc = self.data.xfrc_applied[self._pad_body]  # live views of MjData rows
            self._pad_xipos = self.data.xipos[self._pad_body]
            self._pyramidal = int(self.model.opt.cone) == int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
            self._contact_summary = np.zeros(3)  # count, total normal force, friction applied
            self._surface_index = np.zeros(8, dtype=np.int64)
            self._surface_force = np.zeros(8)
        self._no_contact_arrays = (np.zeros(6), np.zeros(3), np.zeros(6), np.zeros(3), np.zeros(1, dtype=np.int64), np.zeros(1))
        self._pairs: list[list[int]] | None = None
        self.n_surface_contacts = 0
        """How many of the contacts in ``data`` are the friction pair's (the surface on the pad)."""
        self.surface_normal_force = 0.0
        """Their total normal force (N): the true contact force of the surface on the pad."""
        self.arm_geoms = {i for i in range(self.model.ngeom) if int(self.model.geom_bodyid[i]) != 0 and int(self.model.geom_contype[i]) & 1}

    def apply_parameters(self, params: Any) -> None:
        """Set the unmodelled effects of ``params`` (a
        :class:`~js10_env.randomization.PlantParameters`) in the model, in place: joint damping
        and friction, the payload body's mass, centre and inertia (a solid sphere of the pad's
        radius), the workpiece's contact time constant and the pad friction; then MuJoCo's
        derived constants (``mj_setConst``). Call before :meth:`reset`."""
        m = self.model
        dofs = m.jnt_dofadr[self.joint_ids]
        m.dof_damping[dofs] = params.joint_damping
        m.dof_frictionloss[dofs] = params.joint_friction
        payload = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload_error")
        if payload < 0:
            if params.payload_mass > 0:
                raise ConfigError("this plant was built without a payload body (payload_error 0): it cannot take a payload")
        else:
            r = self.spec.tool.pad_radius if self.spec.tool is not None else 0.0
            m.body_mass[payload] = params.payload_mass
            m.body_ipos[payload] = params.payload_offset
            m.body_inertia[payload] = 0.4 * params.payload_mass * r * r
        if self.surface_friction is not None:
            m.geom_solref[self._friction_geoms[0], 0] = params.surface_timeconst
            self.surface_friction = replace(self.surface_friction, mu=params.surface_friction)
        mujoco.mj_setConst(m, self.data)
        self.effects = PlantEffects(
            tuple(params.joint_damping), tuple(params.joint_friction), params.payload_mass, params.ft_force_noise, params.ft_torque_noise
        )

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Set the joint state and recompute derived quantities."""
        mujoco.mj_resetData(self.model, self.data)
        if self.surface_friction is not None:
            self._friction_applied = False
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0 if qd is None else qd
        mujoco.mj_forward(self.model, self.data)
        self._pairs = None
        self._update_surface_contacts()

    def forward(self) -> None:
        """``mj_forward`` at the present state (e.g. after moving a mocap body), contacts rescanned."""
        mujoco.mj_forward(self.model, self.data)
        self._pairs = None
        self._update_surface_contacts()

    @property
    def surface_contacts(self) -> list[tuple[int, float]]:
        """(contact index, normal force N) of the friction pair's contacts in ``data`` now."""
        if self.surface_friction is None:
            return []
        n = self.n_surface_contacts
        return list(zip(self._surface_index[:n].tolist(), self._surface_force[:n].tolist(), strict=True))

    @property
    def q(self) -> np.ndarray:
        return self.data.qpos.copy()

    @property
    def qd(self) -> np.ndarray:
        return self.data.qvel.copy()

    def step(self, torque: np.ndarray) -> None:
        """One physics step with joint torques clipped to the actuator limits."""
        np.minimum(np.maximum(torque, self._neg_torque_limit, out=self.data.ctrl), self.torque_limit, out=self.data.ctrl)
        self.advance()

    def advance(self) -> None:
        """One physics step with the present ``data.ctrl`` (and the surface friction, if any:
        set from the contacts after each step, for the next one)."""
        mujoco.mj_step(self.model, self.data)
        self._pairs = None
        if self.surface_friction is not None:
            self._update_surface_contacts()

    def friction_pair(self) -> tuple[int, int, int, bool] | None:
        """(surface geom, pad geom, pad body, pyramidal cone) of the surface friction, for code
        that runs the steps itself (:mod:`js10_env.sim_loop`); None without surface friction."""
        if self.surface_friction is None:
            return None
        surface, pad = self._friction_geoms
        return surface, pad, self._pad_body, self._pyramidal

    def contact_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arrays :func:`~js10_env.control.kernels.surface_contact_friction` works in, as the
        compiled loop needs them before it runs steps: (pad velocity scratch (6,), pad COM (3,),
        pad ``xfrc_applied`` row (6,), summary [count, total force, friction applied] (3,), contact
        indices, normal forces). The summary's flag is this plant's; :meth:`after_steps` reads the
        summary back. Without surface friction: unused placeholders of the same types."""
        if self.surface_friction is None:
            return self._no_contact_arrays
        self._contact_summary[2] = self._friction_applied
        return self._velocity, self._pad_xipos, self._pad_xfrc, self._contact_summary, self._surface_index, self._surface_force

    def after_steps(self, pending: bool = False) -> None:
        """Bring the wrapper up to date after ``mj_step`` ran outside it (the env's compiled loop,
        :mod:`js10_env.sim_loop`, which keeps the surface contacts in this plant's arrays):
        the contact list is stale, the surface contacts' count, force and friction flag are
        read back, and with ``pending`` the last step's contacts are scanned here."""
        self._pairs = None
        if self.surface_friction is None:
            return
        summary = self._contact_summary
        self.n_surface_contacts = int(summary[0])
        self.surface_normal_force = float(summary[1])
        self._friction_applied = summary[2] != 0.0
        if pending:
            self._update_surface_contacts()

    def contact_pairs(self) -> list[list[int]]:
        """[geom1, geom2] of each contact in ``data``, listed once per physics step (the env's
        collision check uses it)."""
        if self._pairs is None:
            self._pairs = self.data.contact.geom.tolist() if self.data.ncon else []
        return self._pairs

    def _update_surface_contacts(self) -> None:
        """Find the friction pair's contacts in ``data`` and their normal forces, and set the pad
        body's ``xfrc_applied`` to their regularized Coulomb friction for the next step (once per
        step, after it: the env's force metric reads the forces, ``mj_step`` the friction)."""
        sf = self.surface_friction
        if sf is None:
            return
        m, d = self.model, self.data
        xfrc = self._pad_xfrc
        ncon = d.ncon
        if not ncon:
            if self._friction_applied:
                xfrc[:] = 0.0
                self._friction_applied = False
            self.n_surface_contacts = 0
            self.surface_normal_force = 0.0
            return
        # velocity (omega, v) of the pad body at its COM, world frame
        mujoco.mj_objectVelocity(m, d, self._obj_body, self._pad_body, self._velocity, 0)
        if ncon > len(self._surface_index):
            self._surface_index = np.zeros(2 * ncon, dtype=np.int64)
            self._surface_force = np.zeros(2 * ncon)
        contact = d.contact
        surface, pad = self._friction_geoms
        if HAVE_NUMBA:
            summary = self._contact_summary
            summary[2] = self._friction_applied
            surface_contact_friction(
                contact.geom, contact.efc_address, contact.dim, d.efc_force, self._pyramidal, surface, pad, contact.pos,
                contact.frame, self._velocity, self._pad_xipos, sf.mu, sf.slip_velocity, xfrc, summary,
                self._surface_index, self._surface_force,
            )  # fmt: skip
            self.n_surface_contacts = int(summary[0])
            self.surface_normal_force = float(summary[1])
            self._friction_applied = summary[2] != 0.0
            return
        count, total = 0, 0.0
        for i, (g1, g2) in enumerate(self.contact_pairs()):
            if (g1 == surface and g2 == pad) or (g1 == pad and g2 == surface):
                mujoco.mj_contactForce(m, d, i, self._contact_force)
                normal_force = float(self._contact_force[0])
                self._surface_index[count], self._surface_force[count] = i, normal_force
                count += 1
                total += normal_force
        self.n_surface_contacts, self.surface_normal_force = count, total
        if self._friction_applied:
            xfrc[:] = 0.0
            self._friction_applied = False
        com, omega, v_com = self._pad_xipos, self._velocity[:3], self._velocity[3:]
        for c in range(count):
            i, normal_force = int(self._surface_index[c]), float(self._surface_force[c])
            if normal_force <= 0.0:
                continue
            point, normal = contact.pos[i].copy(), contact.frame[i, :3].copy()
            v_point = v_com + np.cross(omega, point - com)
            v_t = v_point - normal * float(normal.dot(v_point))
            speed = math.sqrt(float(v_t.dot(v_t)) + sf.slip_velocity**2)
            force = -sf.mu * normal_force * v_t / speed
            xfrc[:3] += force
            xfrc[3:] += np.cross(point - com, force)
            self._friction_applied = True

    def ft_wrench_world(self, tare: np.ndarray | None = None, noise: np.ndarray | None = None, out: np.ndarray | None = None) -> np.ndarray:
        """F/T reading as the wrench the tool applies to the sensor's outside (environment plus
        the tool's own weight and inertia), in the world frame (6,), less ``tare`` and plus
        ``noise`` if given (noise-free and untared by default); written into ``out`` (6,) and
        returned if given.

        MuJoCo's force/torque sensors give the force the child (tool) exerts on its parent in
        the site frame, with sign such that a tool hanging at rest reads its weight along -z.
        """
        if not self.has_ft:
            raise InputError("this arm has no F/T sensor (tool=None)")
        if not self.sensors_every_step:
            self.update_sensors(forward=True)
        tare = self._zeros6 if tare is None else tare
        noise = self._zeros6 if noise is None else noise
        if HAVE_NUMBA:
            out = np.empty(6) if out is None else out
            rotate_wrench(self.data.site_xmat[self.ft_site], self.data.sensordata, self._force_adr, self._torque_adr, tare, noise, out)
            return out
        rot = self.data.site_xmat[self.ft_site].reshape(3, 3)
        sd = self.data.sensordata
        f = rot @ sd[self._force_adr : self._force_adr + 3]
        t = rot @ sd[self._torque_adr : self._torque_adr + 3]
        wrench = np.concatenate([f, t]) - tare + noise
        if out is None:
            return wrench
        out[:] = wrench
        return out

    def update_sensors(self, forward: bool = False) -> None:
        """Compute the F/T sensor, also when it is skipped in ``mj_step``: with ``forward`` at the
        present (qpos, qvel) through ``mj_forward``; otherwise from the derived quantities already
        in ``data`` (right after an ``mj_forward`` or ``mj_inverse``)."""
        m, d, opt = self.model, self.data, self._options
        flags = int(opt.disableflags)
        opt.disableflags = flags & ~self._sensor_bit
        if forward:
            mujoco.mj_forward(m, d)
            self._pairs = None
            self._update_surface_contacts()  # mj_forward recomputed the contacts
        else:
            mujoco.mj_rnePostConstraint(m, d)
            mujoco.mj_sensorAcc(m, d)
        opt.disableflags = flags
