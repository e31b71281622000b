"""Per-episode time series for figures (``record_trace=True``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class TraceRecorder:
    """Collects the physics-rate and policy-rate series that :attr:`JS10Env.trace` returns."""

    def __init__(self, polishing: bool, six_axes: bool) -> None:
        self.polishing = polishing
        self.six_axes = six_axes
        self.series: dict[str, list[Any]] = {}

    def clear(self) -> None:
        self.series = {}

    def physics_step(self, t: float, state: Any, reference: np.ndarray, error: np.ndarray, normal_force: float, ft_force_z: float, ctrl: np.ndarray) -> None:
        """One physics step: the state before it, its reference, the task error and the torques."""
        tr = self.series
        tr.setdefault("time", []).append(t)
        tr.setdefault("position", []).append(state.position.copy())
        tr.setdefault("reference", []).append(reference.copy())
        diff = state.position - reference
        tr.setdefault("position_error_mm", []).append(1e3 * float(np.linalg.norm(diff[:2] if self.polishing else diff)))
        tr.setdefault("orientation_error_deg", []).append(math.degrees(float(np.linalg.norm(error[3:]))) if self.six_axes else 0.0)
        tr.setdefault("normal_force_N", []).append(normal_force)
        tr.setdefault("ft_force_z_N", []).append(ft_force_z)
        tr.setdefault("torque_Nm", []).append(ctrl.copy())
        tr.setdefault("q", []).append(state.q.copy())

    def policy_step(self, time: float, clearance: float | None, jacobian: np.ndarray) -> None:
        """One policy step: the obstacle clearance (None without an obstacle) and the smallest
        singular value of the position Jacobian."""
        tr = self.series
        tr.setdefault("policy_time", []).append(time)
        tr.setdefault("clearance_mm", []).append(1e3 * clearance if clearance is not None else math.nan)
        sigma = np.linalg.svd(jacobian[:3], compute_uv=False)
        tr.setdefault("min_singular_value", []).append(float(sigma[-1]))

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.series.items()}
