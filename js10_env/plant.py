"""The MuJoCo plant: physics, contact, the wrist F/T sensor and rendering of the JS-10 arm."""

from __future__ import annotations

import mujoco
import numpy as np

from js10_env.arm import FT_SITE, JOINT_NAMES, TOOL_TIP_SITE, ArmSpec, PlantEffects, build_mjcf
from js10_env.errors import InputError


class Plant:
    """A thin wrapper of one MuJoCo model and data built from an :class:`ArmSpec`.

    Args:
        spec: the arm.
        effects: unmodelled effects (friction, damping, payload error, F/T noise);
            ``PlantEffects.exact()`` gives the plant equal to the analytic model.
        scene: extra MJCF in the world body (workpiece, obstacle, markers).
        timestep: physics step (s).
    """

    def __init__(self, spec: ArmSpec, effects: PlantEffects | None = None, scene: str = "", timestep: float = 0.001) -> None:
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
            self._force_adr = self.model.sensor("ft_force").adr[0]
            self._torque_adr = self.model.sensor("ft_torque").adr[0]
        self.torque_limit = np.array(spec.torque_limit)
        self.arm_geoms = {
            i for i in range(self.model.ngeom) if int(self.model.geom_bodyid[i]) != 0 and int(self.model.geom_contype[i]) & 1
        }

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Set the joint state and recompute derived quantities."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0 if qd is None else qd
        mujoco.mj_forward(self.model, self.data)

    @property
    def q(self) -> np.ndarray:
        return self.data.qpos.copy()

    @property
    def qd(self) -> np.ndarray:
        return self.data.qvel.copy()

    def step(self, torque: np.ndarray) -> None:
        """One physics step with joint torques clipped to the actuator limits."""
        np.clip(torque, -self.torque_limit, self.torque_limit, out=self.data.ctrl)
        mujoco.mj_step(self.model, self.data)

    def ft_wrench_world(self) -> np.ndarray:
        """Noise-free F/T reading as the wrench the tool applies to the sensor's outside
        (environment plus the tool's own weight and inertia), in the world frame (6,).

        MuJoCo's force/torque sensors give the force the child (tool) exerts on its parent in
        the site frame, with sign such that a tool hanging at rest reads its weight along -z.
        """
        if not self.has_ft:
            raise InputError("this arm has no F/T sensor (tool=None)")
        rot = self.data.site_xmat[self.ft_site].reshape(3, 3)
        sd = self.data.sensordata
        f = rot @ sd[self._force_adr : self._force_adr + 3]
        t = rot @ sd[self._torque_adr : self._torque_adr + 3]
        return np.concatenate([f, t])

    def step_ok(self) -> bool:
        """False if the state went non-finite or the solver warned of instability."""
        d = self.data
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return False
        return int(d.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)].number) == 0
