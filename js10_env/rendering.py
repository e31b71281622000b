"""What a person looks at: an offscreen image or the passive viewer, with the reference path,
the singular target and the measured contact force drawn over the scene."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np


class SceneRenderer:
    """Renders ``plant``'s scene for ``task`` in ``mode`` (``rgb_array`` or ``human``)."""

    def __init__(self, plant: Any, task: Any, mode: str | None, width: int, height: int) -> None:
        self.plant = plant
        self.task = task
        self.mode = mode
        self.width, self.height = width, height
        self._renderer: mujoco.Renderer | None = None
        self._viewer: Any = None

    def render(self, tool_position: np.ndarray, normal_force: float) -> np.ndarray | None:
        if self.mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.plant.model, self.height, self.width)
            cam = mujoco.MjvCamera()
            cam.lookat[:] = [0.5, 0.0, 0.9]
            cam.distance, cam.azimuth, cam.elevation = 2.8, 135.0, -20.0
            self._renderer.update_scene(self.plant.data, cam)
            self.draw_overlays(self._renderer.scene, tool_position, normal_force)
            return self._renderer.render()
        if self.mode == "human":
            if self._viewer is None:
                from mujoco import viewer as mj_viewer

                self._viewer = mj_viewer.launch_passive(self.plant.model, self.plant.data)
            with self._viewer.lock():
                self._viewer.user_scn.ngeom = 0
                self.draw_overlays(self._viewer.user_scn, tool_position, normal_force)
            self._viewer.sync()
        return None

    def draw_overlays(self, scene: mujoco.MjvScene, tool_position: np.ndarray, normal_force: float) -> None:
        """Reference path (dots), the singular target, and the measured contact force (arrow)."""
        from js10_env.tasks import SingularApproachTask

        task = self.task
        for t in np.linspace(0.0, task.duration, 40):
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
        if normal_force > 0.1 and scene.ngeom < scene.maxgeom:
            length = min(0.02 * normal_force, 0.4)
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, int(mujoco.mjtGeom.mjGEOM_ARROW), np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.array([1, 0.1, 0.1, 1]))
            mujoco.mjv_connector(g, int(mujoco.mjtGeom.mjGEOM_ARROW), 0.01, tool_position, tool_position + np.array([0, 0, length]))
            scene.ngeom += 1

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
