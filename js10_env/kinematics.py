"""Inverse kinematics on the analytic model, for start poses and reachability checks."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from js10_env.errors import InputError
from js10_env.model import AnalyticModel


def solve_ik(
    model: AnalyticModel,
    position: np.ndarray,
    rotation: np.ndarray | None,
    q_init: np.ndarray,
    frame: str | None = None,
    iterations: int = 500,
    tolerance: float = 1e-9,
    posture_weight: float = 1e-3,
) -> np.ndarray:
    """Joint angles placing ``frame`` at ``position`` (and ``rotation`` if given).

    Damped least squares (Levenberg-Marquardt) from ``q_init``; a small weight keeps the
    solution near ``q_init`` in the redundant directions of a position-only target.
    Raises :class:`InputError` if the target is not reached to 1e-6 m / rad.
    """
    fid = model.frame_id if frame is None else model.frame_id_of(frame)
    pm, pd = model.model, model.data
    q = np.array(q_init, dtype=float)
    rows = 6 if rotation is not None else 3
    err = np.zeros(rows)
    for _ in range(iterations):
        pin.framesForwardKinematics(pm, pd, q)
        oMf = pd.oMf[fid]
        err[:3] = oMf.translation - position
        if rotation is not None:
            err[3:] = pin.log3(oMf.rotation @ rotation.T)
        if float(err @ err) < tolerance * tolerance:
            break
        pin.computeJointJacobians(pm, pd, q)
        jac = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:rows]
        lam = 1e-4 + posture_weight * min(float(err @ err), 1.0)
        step = np.linalg.solve(jac.T @ jac + lam * np.eye(model.nv), jac.T @ err)
        q = q - step * min(1.0, 0.5 / max(float(np.abs(step).max()), 1e-12))
        lo, hi = pm.lowerPositionLimit, pm.upperPositionLimit
        q = np.clip(q, lo, hi)
    if float(np.max(np.abs(err))) > 1e-6:
        raise InputError(f"position {np.round(position, 4).tolist()} is not reachable from q_init (error {np.abs(err).max():.2e})")
    return q
