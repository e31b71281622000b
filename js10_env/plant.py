"""The MuJoCo plant: physics, contact, the wrist F/T sensor and rendering of the JS-10 arm."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from js10_env.arm import FT_SITE, JOINT_NAMES, TOOL_TIP_SITE, ArmSpec, PlantEffects, build_mjcf
from js10_env.control.kernels import HAVE_NUMBA, add_sliding_friction, rotate_wrench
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
        self._pairs: list[list[int]] | None = None
        self.surface_contacts: list[tuple[int, float]] = []
        """(contact index, normal force N) of the friction pair's contacts in ``data`` now."""
        self.surface_normal_force = 0.0
        """Their total normal force (N): the true contact force of the surface on the pad."""
        self.arm_geoms = {
            i for i in range(self.model.ngeom) if int(self.model.geom_bodyid[i]) != 0 and int(self.model.geom_contype[i]) & 1
        }

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Set the joint state and recompute derived quantities."""
        mujoco.mj_resetData(self.model, self.data)
        if self.surface_friction is not None:
            self._friction_applied = False
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0 if qd is None else qd
        mujoco.mj_forward(self.model, self.data)
        self._pairs = None
        self._scan_surface_contacts()

    def forward(self) -> None:
        """``mj_forward`` at the present state (e.g. after moving a mocap body), contacts rescanned."""
        mujoco.mj_forward(self.model, self.data)
        self._pairs = None
        self._scan_surface_contacts()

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
        """One physics step with the present ``data.ctrl`` (and the surface friction, if any)."""
        if self.surface_friction is not None:
            self._apply_surface_friction()
        mujoco.mj_step(self.model, self.data)
        self._pairs = None
        self._scan_surface_contacts()

    def contact_pairs(self) -> list[list[int]]:
        """[geom1, geom2] of each contact in ``data``, listed once per physics step (the friction
        scan and the env's collision check share it)."""
        if self._pairs is None:
            self._pairs = self.data.contact.geom.tolist() if self.data.ncon else []
        return self._pairs

    def _scan_surface_contacts(self) -> None:
        """Find the friction pair's contacts in ``data`` and their normal forces (once per step:
        the friction of the next step and the env's force metric both use them)."""
        if self.surface_friction is None:
            return
        d = self.data
        found: list[tuple[int, float]] = []
        total = 0.0
        if d.ncon:
            surface, pad = self._friction_geoms
            for i, (g1, g2) in enumerate(self.contact_pairs()):
                if (g1 == surface and g2 == pad) or (g1 == pad and g2 == surface):
                    mujoco.mj_contactForce(self.model, d, i, self._contact_force)
                    normal_force = float(self._contact_force[0])
                    found.append((i, normal_force))
                    total += normal_force
        self.surface_contacts = found
        self.surface_normal_force = total

    def _apply_surface_friction(self) -> None:
        """Set the pad body's xfrc_applied to the regularized Coulomb friction of its contacts."""
        m, d = self.model, self.data
        xfrc = self._pad_xfrc
        if self._friction_applied:
            xfrc[:] = 0.0
            self._friction_applied = False
        if not self.surface_contacts:
            return
        sf = self.surface_friction
        contact = d.contact
        points, frames = contact.pos, contact.frame
        com = self._pad_xipos
        have_velocity = False
        for i, normal_force in self.surface_contacts:
            if normal_force <= 0.0:
                continue
            if not have_velocity:  # velocity (omega, v) of the pad body at its COM, world frame
                mujoco.mj_objectVelocity(m, d, self._obj_body, self._pad_body, self._velocity, 0)
                have_velocity = True
            if HAVE_NUMBA:
                add_sliding_friction(self._velocity, points[i], com, frames[i, :3], sf.mu, normal_force, sf.slip_velocity, xfrc)
            else:
                point, normal = points[i].copy(), frames[i, :3].copy()
                omega, v_com = self._velocity[:3], self._velocity[3:]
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
        m, d = self.model, self.data
        flags = int(m.opt.disableflags)
        m.opt.disableflags = flags & ~self._sensor_bit
        if forward:
            mujoco.mj_forward(m, d)
        else:
            mujoco.mj_rnePostConstraint(m, d)
            mujoco.mj_sensorAcc(m, d)
        m.opt.disableflags = flags
