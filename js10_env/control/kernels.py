"""Compiled kernels (numba) of the per-physics-step hot paths.

* :func:`pack_model_state`: Pinocchio's raw outputs into the arrays of a
  :class:`~js10_env.model.ModelState`: A(q) symmetrized (``crba`` fills only the upper
  triangle), A^-1, the twist J qdot and b = nle - g (eq. 3.22-3.26).
* :func:`osc_torque`: the lean law of :meth:`OperationalSpaceController.compute
  <js10_env.control.osc.OperationalSpaceController.compute>`, Gamma = J^T F + N^T Gamma_0
  with F = Lambda F* + mu + p (eq. 3.40-3.44, 4.1, 4.3-4.4, 4.15-4.18), in one call.
* :func:`physics_step`: the env's whole physics step of control (the two above, the F/T reading,
  eq. 4.18-4.19's approach damping, the bookkeeping) on the record of :func:`physics_workspace`.
* :func:`surface_contact_friction`: the pad-workpiece contacts and the pad's friction after
  each ``mj_step``.

They are the numpy code of :mod:`js10_env.model` and :mod:`js10_env.control.osc` written as
loops over 6x6 matrices, so that one call replaces about 25 numpy calls (each ~1 us of
overhead on such small matrices). Tests hold them equal to the numpy path and to
``compute_reference``. Without numba, or with ``JS10_NO_NUMBA=1`` in the environment,
``HAVE_NUMBA`` is False and the callers use the numpy path.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from js10_env import _numba_cache  # noqa: F401  (numba's cache dir, keyed by the kernel sources: before any kernel is defined)

try:
    if os.environ.get("JS10_NO_NUMBA", "") not in ("", "0"):
        raise ImportError("disabled by JS10_NO_NUMBA")
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised with JS10_NO_NUMBA=1
    numba = None
    HAVE_NUMBA = False


def _jit(fn: Callable[..., Any]) -> Callable[..., Any]:
    return numba.njit(cache=True, nogil=True)(fn) if HAVE_NUMBA else fn


def _jit_inline(fn: Callable[..., Any]) -> Callable[..., Any]:
    """:func:`_jit` for a part of a larger kernel, inlined into its caller by numba (no call per use)."""
    return numba.njit(cache=True, nogil=True, inline="always")(fn) if HAVE_NUMBA else fn


@_jit_inline
def _invert_in_place(m: np.ndarray, inv: np.ndarray) -> bool:
    """Gauss-Jordan elimination with partial pivoting of ``m`` (destroyed) into ``inv``, which
    must hold the identity on entry; False if a pivot is zero or not finite (``inv`` partial)."""
    n = m.shape[0]
    for col in range(n):
        piv = col
        best = abs(m[col, col])
        for r in range(col + 1, n):
            if abs(m[r, col]) > best:
                best, piv = abs(m[r, col]), r
        if not best > 0.0 or not math.isfinite(best):
            return False
        if piv != col:
            for c in range(n):
                m[col, c], m[piv, c] = m[piv, c], m[col, c]
                inv[col, c], inv[piv, c] = inv[piv, c], inv[col, c]
        d = 1.0 / m[col, col]
        for c in range(n):
            m[col, c] *= d
            inv[col, c] *= d
        for r in range(n):
            if r != col:
                f = m[r, col]
                if f != 0.0:
                    for c in range(n):
                        m[r, c] -= f * m[col, c]
                        inv[r, c] -= f * inv[col, c]
    return True


@_jit_inline
def _invert_into(a: np.ndarray, work: np.ndarray, inv: np.ndarray) -> bool:
    """:func:`invert` of ``a`` into ``inv``, with ``work`` (the same shape, contents ignored) for
    the elimination; ``a`` is left as it is."""
    n = a.shape[0]
    for i in range(n):
        for j in range(n):
            work[i, j] = a[i, j]
            inv[i, j] = 1.0 if i == j else 0.0
    return _invert_in_place(work, inv)


@_jit
def invert(a: np.ndarray) -> tuple[np.ndarray, bool]:
    """Inverse of a small square matrix by Gauss-Jordan elimination with partial pivoting (as
    LAPACK's LU in ``np.linalg.inv``); ``ok`` is False if a pivot is zero or not finite."""
    inv = np.empty(a.shape)
    ok = _invert_into(a, np.empty(a.shape), inv)
    return inv, ok


@_jit
def symmetric_eigen(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and eigenvectors (columns) of a small symmetric matrix by cyclic
    Jacobi rotations (to machine precision; the rare singular path of the robust inverse)."""
    n = a.shape[0]
    m = a.copy()
    v = np.eye(n)
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale += m[i, j] * m[i, j]
    for _sweep in range(100):
        off = 0.0
        for i in range(n):
            for j in range(i + 1, n):
                off += m[i, j] * m[i, j]
        if off <= 1e-32 * scale or off == 0.0:
            break
        for p in range(n):
            for r in range(p + 1, n):
                if m[p, r] == 0.0:
                    continue
                theta = (m[r, r] - m[p, p]) / (2.0 * m[p, r])
                t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    mkp, mkr = m[k, p], m[k, r]
                    m[k, p], m[k, r] = c * mkp - s * mkr, s * mkp + c * mkr
                for k in range(n):
                    mpk, mrk = m[p, k], m[r, k]
                    m[p, k], m[r, k] = c * mpk - s * mrk, s * mpk + c * mrk
                for k in range(n):
                    vkp, vkr = v[k, p], v[k, r]
                    v[k, p], v[k, r] = c * vkp - s * vkr, s * vkp + c * vkr
    w = np.empty(n)
    for i in range(n):
        w[i] = m[i, i]
    order = np.argsort(w)
    return w[order].copy(), v[:, order].copy()


@_jit
def log3(r: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix, log(R): pin.log3's formula theta / (2 sin theta)
    vee(R - R^T) below theta = pi - 1e-2 (so equal to pin.log3 there, tested), and above it the
    unit quaternion by Shepperd's branch on its largest component, accurate to machine precision
    up to pi (the axis sign is ambiguous at exactly pi)."""
    out = np.empty(3)
    _log3_into(r, out)
    return out


@_jit_inline
def _log3_into(r: np.ndarray, out: np.ndarray) -> None:
    """:func:`log3` into ``out`` (3,)."""
    r00, r11, r22 = r[0, 0], r[1, 1], r[2, 2]
    tr = r00 + r11 + r22
    if tr >= 3.0:
        theta = 0.0
    elif tr <= -1.0:
        theta = math.pi
    else:
        theta = math.acos((tr - 1.0) / 2.0)
    if theta < math.pi - 1e-2:
        t = (theta / math.sin(theta) if theta > 1e-5 else 1.0) / 2.0
        out[0] = t * (r[2, 1] - r[1, 2])
        out[1] = t * (r[0, 2] - r[2, 0])
        out[2] = t * (r[1, 0] - r[0, 1])
        return
    if r00 >= r11 and r00 >= r22:
        s = 2.0 * math.sqrt(max(1.0 + r00 - r11 - r22, 0.0))
        qw, qx, qy, qz = (r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s
    elif r11 >= r22:
        s = 2.0 * math.sqrt(max(1.0 + r11 - r00 - r22, 0.0))
        qw, qx, qy, qz = (r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(max(1.0 + r22 - r00 - r11, 0.0))
        qw, qx, qy, qz = (r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s
    if qw < 0.0:
        qw, qx, qy, qz = -qw, -qx, -qy, -qz
    nv = math.sqrt(qx * qx + qy * qy + qz * qz)  # near pi, |v| ~ 1 and w ~ 0
    factor = 2.0 * math.atan2(nv, qw) / nv
    out[0], out[1], out[2] = factor * qx, factor * qy, factor * qz


@_jit
def floored_inverse(lambda_inv: np.ndarray, floor: float) -> np.ndarray:
    """The robust inverse of :func:`~js10_env.control.osc.task_inertia` (eq. 3.40): Lambda^-1 =
    V diag(sigma) V^T inverted eigenvalue by eigenvalue, 1/sigma at or above ``floor`` and
    sigma/floor^2 below it (bounded at a singularity)."""
    k = lambda_inv.shape[0]
    sigma, vecs = symmetric_eigen(0.5 * (lambda_inv + lambda_inv.T))
    lam = np.empty((k, k))
    for i in range(k):
        for j in range(k):
            acc = 0.0
            for m in range(k):
                s = sigma[m]
                acc += vecs[i, m] * (1.0 / s if s >= floor else max(s, 0.0) / (floor * floor)) * vecs[j, m]
            lam[i, j] = acc
    return lam


@_jit_inline
def _exact_inverse_into(lambda_inv: np.ndarray, floor: float, work: np.ndarray, lam: np.ndarray) -> bool:
    """Lambda = (Lambda^-1)^-1 by :func:`_invert_in_place` into ``lam`` (``work``: scratch of the same
    shape); True while its trace shows every eigenvalue of Lambda^-1 at or above ``floor``."""
    k = lambda_inv.shape[0]
    ok = _invert_into(lambda_inv, work, lam)
    trace = 0.0
    for i in range(k):
        trace += lam[i, i]
    return ok and 0.0 < trace < 1.0 / floor


@_jit
def task_inverse(lambda_inv: np.ndarray, floor: float) -> tuple[np.ndarray, bool]:
    """Lambda from Lambda^-1: the exact inverse while its trace shows every eigenvalue of
    Lambda^-1 at or above ``floor``, else :func:`floored_inverse`; ``regular`` says which."""
    k = lambda_inv.shape[0]
    lam = np.empty((k, k))
    if _exact_inverse_into(lambda_inv, floor, np.empty((k, k)), lam):
        return lam, True
    return floored_inverse(lambda_inv, floor), False


@_jit
def singularity_escape_gradient(q: np.ndarray, gain: float, threshold: float, two_sided: bool = False) -> np.ndarray:
    """grad V_0 of eq. 4.4 with V_0 = sum 1/2 k (|S| - S_0)^2, S = cos q3 (elbow lock) and
    sin q5 (wrist lock); zero for k <= 0.

    One-sided (default): only where |S| < S_0, a push away from the lock that vanishes at
    |S| = S_0. ``two_sided``: everywhere, as eq. 4.4 is printed (no condition), so the potential
    also pulls |S| back to S_0 from above: a spring holding the elbow and wrist at |S| = S_0.
    (|S|, not the signed S: with S = cos q3 the printed square would pull the JS-10's working
    elbow, cos q3 < 0, through the lock towards cos q3 = +S_0.)"""
    grad = np.empty(q.shape[0])
    _singularity_escape_gradient_into(q, gain, threshold, two_sided, grad)
    return grad


@_jit_inline
def _singularity_escape_gradient_into(q: np.ndarray, gain: float, threshold: float, two_sided: bool, grad: np.ndarray) -> None:
    """:func:`singularity_escape_gradient` into ``grad`` (n,)."""
    for i in range(grad.shape[0]):
        grad[i] = 0.0
    if gain > 0:
        s_elbow, s_wrist = math.cos(q[2]), math.sin(q[4])
        if two_sided or abs(s_elbow) < threshold:
            grad[2] += gain * (abs(s_elbow) - threshold) * math.copysign(1.0, s_elbow) * (-math.sin(q[2]))
        if two_sided or abs(s_wrist) < threshold:
            grad[4] += gain * (abs(s_wrist) - threshold) * math.copysign(1.0, s_wrist) * math.cos(q[4])


@_jit
def pack_model_state(
    q: np.ndarray,
    qd: np.ndarray,
    pose: np.ndarray,
    jac: np.ndarray,
    mass_upper: np.ndarray,
    nle: np.ndarray,
    gravity: np.ndarray,
    jdot_qdot: np.ndarray,
    position: np.ndarray,
    rotation: np.ndarray,
    twist: np.ndarray,
    jac_out: np.ndarray,
    jdot_qdot_out: np.ndarray,
    mass: np.ndarray,
    mass_inv: np.ndarray,
    coriolis: np.ndarray,
    grav: np.ndarray,
    q_out: np.ndarray,
    qd_out: np.ndarray,
    inverse_scratch: np.ndarray,
) -> bool:
    """Pinocchio's outputs into the caller's arrays (a :class:`~js10_env.model.ModelState`'s):
    position, rotation, twist J qdot, copies of J and Jdot qdot, A(q) (symmetrized from its upper
    triangle), A^-1, b = nle - g, g, and copies of q and qd; False if A is singular. Writing into
    the caller's arrays saves boxing returned ones (~1 us each): the env's physics loop reuses
    one state (and views of it). ``inverse_scratch`` (2, n, n, contents ignored) holds the
    inverse's elimination, so that the physics loop allocates nothing here."""
    n = qd.shape[0]
    for i in range(n):
        q_out[i] = q[i]
        qd_out[i] = qd[i]
    for i in range(6):
        jdot_qdot_out[i] = jdot_qdot[i]
        for j in range(n):
            jac_out[i, j] = jac[i, j]
    for i in range(3):
        position[i] = pose[i, 3]
        for j in range(3):
            rotation[i, j] = pose[i, j]
    for i in range(6):
        acc = 0.0
        for j in range(n):
            acc += jac[i, j] * qd[j]
        twist[i] = acc
    for i in range(n):
        for j in range(n):
            mass[i, j] = mass_upper[i, j] if j >= i else mass_upper[j, i]
    inverse = inverse_scratch[1]
    ok = _invert_into(mass, inverse_scratch[0], inverse)
    for i in range(n):  # exactly symmetric, as the numpy path's mirrored upper triangle
        for j in range(n):
            mass_inv[i, j] = inverse[i, j] if j >= i else inverse[j, i]
    for i in range(n):
        grav[i] = gravity[i]
        coriolis[i] = nle[i] - gravity[i]
    return ok


@_jit
def _write_outputs(
    torque: np.ndarray,
    f_star: np.ndarray,
    gamma0: np.ndarray,
    lam: np.ndarray,
    error: np.ndarray,
    torque_out: np.ndarray,
    f_star_out: np.ndarray,
    gamma0_out: np.ndarray,
    lam_out: np.ndarray,
    error_out: np.ndarray,
) -> None:
    torque_out[:] = torque
    f_star_out[:] = f_star
    gamma0_out[:] = gamma0
    lam_out[:, :] = lam
    error_out[:] = error


@_jit_inline
def _task_error_into(
    position: np.ndarray, rotation: np.ndarray, target_position: np.ndarray, target_rotation: np.ndarray, k: int, err: np.ndarray,
    rel: np.ndarray, w: np.ndarray,
) -> None:  # fmt: skip
    """The task error into ``err`` (6,): X - X_d, and for k = 6 the rotation error log(R R_d^T)
    (eq. 4.1-4.2), else zeros; ``rel`` (3, 3) and ``w`` (3,) are scratch."""
    for i in range(6):
        err[i] = 0.0
    for i in range(3):
        err[i] = position[i] - target_position[i]
    if k == 6:
        for i in range(3):  # R R_d^T
            for j in range(3):
                rel[i, j] = rotation[i, 0] * target_rotation[j, 0] + rotation[i, 1] * target_rotation[j, 1] + rotation[i, 2] * target_rotation[j, 2]
        _log3_into(rel, w)
        for i in range(3):
            err[3 + i] = w[i]


@_jit_inline
def _task_inertia_inverse_into(jac: np.ndarray, mass_inv: np.ndarray, k: int, jai: np.ndarray, lam_inv: np.ndarray) -> None:
    """J A^-1 into ``jai`` (k, n) and Lambda^-1 = J A^-1 J^T into ``lam_inv`` (k, k), of the k
    leading task rows (eq. 3.40)."""
    n = mass_inv.shape[0]
    for i in range(k):
        for j in range(n):
            acc = 0.0
            for m in range(n):
                acc += jac[i, m] * mass_inv[m, j]
            jai[i, j] = acc
    for i in range(k):
        for j in range(k):
            acc = 0.0
            for m in range(n):
                acc += jai[i, m] * jac[j, m]
            lam_inv[i, j] = acc


@_jit_inline
def _task_inertia_inverse(jac: np.ndarray, mass_inv: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """J A^-1 (k, n) and Lambda^-1 = J A^-1 J^T (k, k) of the k leading task rows (eq. 3.40)."""
    jai = np.empty((k, mass_inv.shape[0]))
    lam_inv = np.empty((k, k))
    _task_inertia_inverse_into(jac, mass_inv, k, jai, lam_inv)
    return jai, lam_inv


@_jit_inline
def _selected_motion_drive_into(drive: np.ndarray, omega: np.ndarray, omega_bar: np.ndarray, twist: np.ndarray, force_kv: float, tmp: np.ndarray) -> None:
    """Omega F*_motion - k_vf Omega-bar Xdot (eq. 4.15-4.16) into ``tmp`` (k,)."""
    k = drive.shape[0]
    for i in range(k):
        acc = 0.0
        for j in range(k):
            acc += omega[i, j] * drive[j]
        tmp[i] = acc
    if force_kv != 0.0:
        for i in range(k):
            acc = 0.0
            for j in range(k):
                acc += omega_bar[i, j] * twist[j]
            tmp[i] -= force_kv * acc


@_jit_inline
def _integrate_force_error(
    f_err: np.ndarray, omega_bar: np.ndarray, wrench_measured: np.ndarray, force_integral: np.ndarray, params: np.ndarray,
) -> None:  # fmt: skip
    """Eq. 4.16's integral of F_d - F, in place, while the selected measured force exceeds the
    contact threshold and no selected error reaches the anti-windup limit, clamped to that limit."""
    k = f_err.shape[0]
    sel_sq = 0.0
    worst = 0.0
    for i in range(k):
        a = 0.0
        b = 0.0
        for j in range(k):
            a += omega_bar[i, j] * wrench_measured[j]
            b += omega_bar[i, j] * f_err[j]
        sel_sq += a * a
        worst = max(worst, abs(b))
    limit = params[3]
    if math.sqrt(sel_sq) > params[4] and worst < limit:
        for i in range(k):
            force_integral[i] = min(max(force_integral[i] + params[2] * params[5] * f_err[i], -limit), limit)


@_jit_inline
def _active_force_into(
    lam: np.ndarray, omega_bar: np.ndarray, wrench_desired: np.ndarray, wrench_measured: np.ndarray, f_err: np.ndarray,
    force_integral: np.ndarray, force_kp: float, printed_force: bool, active: np.ndarray, servo: np.ndarray,
) -> None:  # fmt: skip
    """F_active into ``active`` (k,): Omega-bar (F_d + k_pf (F_d - F) + k_if int (F_d - F))
    (eq. 4.16), or as printed Lambda Omega-bar (k_pf (F_d - F) + k_if int) + F_sensor; ``servo``
    (k,) is scratch."""
    k = lam.shape[0]
    for i in range(k):
        active[i] = 0.0
    if printed_force:
        for i in range(k):
            acc = 0.0
            for j in range(k):
                acc += omega_bar[i, j] * (force_kp * f_err[j] + force_integral[j])
            servo[i] = acc
        for i in range(k):
            acc = 0.0
            for j in range(k):
                acc += lam[i, j] * servo[j]
            active[i] = acc + wrench_measured[i]
    else:
        for i in range(k):
            acc = 0.0
            for j in range(k):
                acc += omega_bar[i, j] * (wrench_desired[j] + force_kp * f_err[j] + force_integral[j])
            active[i] = acc


@_jit_inline
def _null_space_terms_into(
    q: np.ndarray, qd: np.ndarray, mass: np.ndarray, jai: np.ndarray, bias: np.ndarray, null_torque: np.ndarray, use_null: bool,
    comp_null: bool, two_sided: bool, params: np.ndarray, drive: np.ndarray, gamma0: np.ndarray, tail: np.ndarray, grad: np.ndarray,
) -> None:  # fmt: skip
    """Gamma_0 = -A (grad V_0 + k_vq qdot) + the null-space torque (eq. 4.3-4.4, 4.6), applied as
    N^T Gamma_0 = Gamma_0 - J^T Lambda J A^-1 Gamma_0 (eq. 3.41) through the task force: ``drive``
    (F*) is updated in place. Writes Gamma_0 into ``gamma0`` and the joint torque added to J^T F
    into ``tail`` (n,); ``grad`` (n,) is scratch."""
    n = qd.shape[0]
    k = drive.shape[0]
    _singularity_escape_gradient_into(q, params[6], params[7], two_sided, grad)
    dissipation = params[8]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += mass[i, j] * (grad[j] + dissipation * qd[j])
        gamma0[i] = -acc + (null_torque[i] if use_null else 0.0)
    for i in range(k):
        acc = 0.0
        for j in range(n):
            acc += jai[i, j] * gamma0[j]
        drive[i] -= acc
    if comp_null:
        for i in range(n):
            tail[i] = gamma0[i] + bias[i]
    else:
        for i in range(k):
            acc = 0.0
            for j in range(n):
                acc += jai[i, j] * bias[j]
            drive[i] += acc
        for i in range(n):
            tail[i] = gamma0[i]


@_jit_inline
def _joint_torque_into(
    lam: np.ndarray, drive: np.ndarray, active: np.ndarray, jac: np.ndarray, tail: np.ndarray, task_force: np.ndarray, torque: np.ndarray
) -> None:
    """Gamma = J^T (Lambda F* + F_active) + tail into ``torque`` (n,), with F = Lambda F* + mu + p
    (eq. 3.44); ``task_force`` (k,) is scratch."""
    k = lam.shape[0]
    n = tail.shape[0]
    for i in range(k):
        acc = 0.0
        for j in range(k):
            acc += lam[i, j] * drive[j]
        task_force[i] = acc + active[i]
    for i in range(n):
        acc = 0.0
        for j in range(k):
            acc += jac[j, i] * task_force[j]
        torque[i] = acc + tail[i]


def osc_scratch_size(n: int) -> int:
    """The length of :func:`osc_torque`'s scratch array for ``n`` joints (up to 6 task axes)."""
    return 168 + 11 * n


@_jit
def osc_torque(
    jac: np.ndarray,
    mass_inv: np.ndarray,
    mass: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    position: np.ndarray,
    rotation: np.ndarray,
    twist: np.ndarray,
    jdot_qdot: np.ndarray,
    coriolis: np.ndarray,
    gravity: np.ndarray,
    target_position: np.ndarray,
    target_rotation: np.ndarray,
    target_velocity: np.ndarray,
    target_acceleration: np.ndarray,
    kp: np.ndarray,
    kv: np.ndarray,
    omega: np.ndarray,
    omega_bar: np.ndarray,
    wrench_desired: np.ndarray,
    wrench_measured: np.ndarray,
    force_integral: np.ndarray,
    extra_f_star: np.ndarray,
    null_torque: np.ndarray,
    flags: np.ndarray,
    params: np.ndarray,
    torque_out: np.ndarray,
    f_star_out: np.ndarray,
    gamma0_out: np.ndarray,
    lam_out: np.ndarray,
    error_out: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """One step of the lean OSC law for k = len(kp) leading task axes (3: position, 6: all),
    written into the caller's arrays: torque (n,), f_star (k,), gamma0 (n,), Lambda (k, k),
    error (6,) (writing saves boxing five returned arrays per call).

    ``flags``: [force, extra, null, compensate_coriolis, compensate_null_space_bias, plain,
    printed force law (eq. 4.16 as printed), two-sided eq. 4.4].
    ``params``: [force_kv, force_kp, force_ki, force_integral_limit, contact_threshold, dt,
    singularity_gain, singularity_threshold, null_space_dissipation, inverse_floor].
    ``force_integral`` (6,) is updated in place (eq. 4.16's integrator). Returns the status,
    1 when Lambda^-1 is singular with the plain inverse (torque and gamma0 then zero).

    ``scratch`` (at least :func:`osc_scratch_size` long, contents ignored) holds the working
    arrays, so that the env's physics loop allocates nothing here at each physics step (only the
    rare floored inverse of Lambda^-1 and the singular plain one still allocate).
    """
    n = qd.shape[0]
    k = kp.shape[0]
    use_force, use_extra, use_null = flags[0] != 0, flags[1] != 0, flags[2] != 0
    comp_cor, comp_null, plain = flags[3] != 0, flags[4] != 0, flags[5] != 0
    printed_force, two_sided = flags[6] != 0, flags[7] != 0
    err, drive, selected, active = scratch[0:6], scratch[6 : 6 + k], scratch[12 : 12 + k], scratch[18 : 18 + k]
    f_err, servo, f_star, task_force = scratch[24 : 24 + k], scratch[30 : 30 + k], scratch[36 : 36 + k], scratch[42 : 42 + k]
    rel, w = scratch[48:57].reshape((3, 3)), scratch[57:60]
    jai = scratch[60 : 60 + k * n].reshape((k, n))
    lam_inv = scratch[60 + 6 * n : 60 + 6 * n + k * k].reshape((k, k))
    lam = scratch[96 + 6 * n : 96 + 6 * n + k * k].reshape((k, k))
    work = scratch[132 + 6 * n : 132 + 6 * n + k * k].reshape((k, k))
    joint = scratch[168 + 6 * n : 168 + 11 * n].reshape((5, n))
    bias, gamma0, tail, grad, torque = joint[0], joint[1], joint[2], joint[3], joint[4]
    _task_error_into(position, rotation, target_position, target_rotation, k, err, rel, w)
    for i in range(k):  # F*_motion (eq. 4.1)
        drive[i] = target_acceleration[i] - kv[i] * (twist[i] - target_velocity[i]) - kp[i] * err[i]
    _task_inertia_inverse_into(jac, mass_inv, k, jai, lam_inv)
    if plain:
        ok = _invert_into(lam_inv, work, lam)
        trace = 0.0
        for i in range(k):
            trace += lam[i, i]
        if not ok or not math.isfinite(trace):
            _write_outputs(np.zeros(n), drive, np.zeros(n), lam, err, torque_out, f_star_out, gamma0_out, lam_out, error_out)
            return 1
    elif not _exact_inverse_into(lam_inv, params[9], work, lam):  # task_inverse
        lam = floored_inverse(lam_inv, params[9])
    for i in range(k):
        active[i] = 0.0
    if use_force:
        _selected_motion_drive_into(drive, omega, omega_bar, twist, params[0], selected)
        drive = selected
        for i in range(k):
            f_err[i] = wrench_desired[i] - wrench_measured[i]
        _integrate_force_error(f_err, omega_bar, wrench_measured, force_integral, params)
        _active_force_into(lam, omega_bar, wrench_desired, wrench_measured, f_err, force_integral, params[1], printed_force, active, servo)
    if use_extra:
        for i in range(k):
            drive[i] += extra_f_star[i]
    for i in range(k):
        f_star[i] = drive[i]
    for i in range(n):
        bias[i] = coriolis[i] + gravity[i] if comp_cor else gravity[i]
    if comp_cor:
        for i in range(k):
            drive[i] -= jdot_qdot[i]
    if k < n or use_null:
        _null_space_terms_into(q, qd, mass, jai, bias, null_torque, use_null, comp_null, two_sided, params, drive, gamma0, tail, grad)
    else:
        for i in range(n):
            gamma0[i] = 0.0
            tail[i] = bias[i]
    _joint_torque_into(lam, drive, active, jac, tail, task_force, torque)
    _write_outputs(torque, f_star, gamma0, lam, err, torque_out, f_star_out, gamma0_out, lam_out, error_out)
    return 0


@_jit
def add_sliding_friction(
    velocity: np.ndarray, point: np.ndarray, com: np.ndarray, normal: np.ndarray, mu: float, normal_force: float, slip_velocity: float, xfrc: np.ndarray
) -> None:
    """Add the regularized Coulomb friction of one contact to a body's ``xfrc_applied`` row:
    F = -mu F_n v_t / sqrt(|v_t|^2 + v_s^2) at ``point``, v_t the tangential velocity of the
    body's material point there; ``velocity`` is (omega, v_com) from ``mj_objectVelocity``."""
    rx, ry, rz = point[0] - com[0], point[1] - com[1], point[2] - com[2]
    wx, wy, wz = velocity[0], velocity[1], velocity[2]
    vx = velocity[3] + wy * rz - wz * ry
    vy = velocity[4] + wz * rx - wx * rz
    vz = velocity[5] + wx * ry - wy * rx
    vn = normal[0] * vx + normal[1] * vy + normal[2] * vz
    tx, ty, tz = vx - normal[0] * vn, vy - normal[1] * vn, vz - normal[2] * vn
    scale = -mu * normal_force / math.sqrt(tx * tx + ty * ty + tz * tz + slip_velocity * slip_velocity)
    fx, fy, fz = scale * tx, scale * ty, scale * tz
    xfrc[0] += fx
    xfrc[1] += fy
    xfrc[2] += fz
    xfrc[3] += ry * fz - rz * fy
    xfrc[4] += rz * fx - rx * fz
    xfrc[5] += rx * fy - ry * fx


@_jit
def surface_contact_friction(
    geom: np.ndarray,
    efc_address: np.ndarray,
    dim: np.ndarray,
    efc_force: np.ndarray,
    pyramidal: bool,
    surface: int,
    pad: int,
    points: np.ndarray,
    frames: np.ndarray,
    velocity: np.ndarray,
    com: np.ndarray,
    mu: float,
    slip_velocity: float,
    xfrc: np.ndarray,
    summary: np.ndarray,
    index_out: np.ndarray,
    force_out: np.ndarray,
) -> None:
    """The surface-pad contacts among MuJoCo's contacts (``geom`` (ncon, 2), ``efc_address``,
    ``dim``: ``MjData.contact``'s), their normal forces as ``mj_contactForce`` gives them
    (``efc_force`` at the contact's address; the sum of the pyramid's edges for a pyramidal
    cone), into ``index_out`` / ``force_out``, and the pad body's ``xfrc_applied`` row set to
    their friction (:func:`add_sliding_friction`; ``velocity`` is the pad's (omega, v_com)).
    ``summary`` = [count, total normal force, friction applied 0/1]: its applied flag in says
    whether ``xfrc`` holds an earlier step's friction (cleared first)."""
    count = 0
    total = 0.0
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        if (g1 == surface and g2 == pad) or (g1 == pad and g2 == surface):
            address = efc_address[i]
            normal_force = 0.0
            if address >= 0:
                if dim[i] == 1 or not pyramidal:
                    normal_force = efc_force[address]
                else:
                    for j in range(2 * (dim[i] - 1)):
                        normal_force += efc_force[address + j]
            index_out[count] = i
            force_out[count] = normal_force
            count += 1
            total += normal_force
    if summary[2] != 0.0:
        for j in range(6):
            xfrc[j] = 0.0
        summary[2] = 0.0
    for c in range(count):
        if force_out[c] > 0.0:
            i = index_out[c]
            add_sliding_friction(velocity, points[i], com, frames[i, :3], mu, force_out[c], slip_velocity, xfrc)
            summary[2] = 1.0
    summary[0] = count
    summary[1] = total


@_jit
def rotate_wrench(site_xmat: np.ndarray, sensordata: np.ndarray, force_adr: int, torque_adr: int, tare: np.ndarray, noise: np.ndarray, out: np.ndarray) -> None:
    """(R f, R t) - tare + noise into ``out`` (6,): a force/torque sensor pair from its site frame
    into the world frame, tared, with the sensor noise added."""
    for i in range(6):
        out[i] = 0.0
    for i in range(3):
        for j in range(3):
            out[i] += site_xmat[3 * i + j] * sensordata[force_adr + j]
            out[3 + i] += site_xmat[3 * i + j] * sensordata[torque_adr + j]
    for i in range(6):
        out[i] = out[i] - tare[i] + noise[i]


@_jit
def translational_inertia(jv: np.ndarray, mass_inv: np.ndarray, floor: float) -> np.ndarray:
    """Lambda = (J_v A^-1 J_v^T)^-1 of a point with translational Jacobian ``jv`` (3, n), robust
    as :func:`~js10_env.control.osc.task_inertia` (eq. 3.40)."""
    return task_inverse(_task_inertia_inverse(jv, mass_inv, 3)[1], floor)[0]


@_jit_inline
def _translational_inertia_into(jv: np.ndarray, mass_inv: np.ndarray, floor: float, scratch: np.ndarray) -> np.ndarray:
    """:func:`translational_inertia` (eq. 3.40 for a point) with its intermediates in ``scratch``
    (3, 9 + n): Lambda^-1 in columns 0-2, the elimination's work in 3-5, Lambda in 6-8, J A^-1 in the
    rest; the same functions, so the same bits, without an allocation. Returns the view of Lambda
    (overwritten by the next call), or on the rare path below the floor a new array from
    :func:`floored_inverse`."""
    lam_inv, work, lam, jai = scratch[:, 0:3], scratch[:, 3:6], scratch[:, 6:9], scratch[:, 9:]
    _task_inertia_inverse_into(jv, mass_inv, 3, jai, lam_inv)
    if _exact_inverse_into(lam_inv, floor, work, lam):
        return lam
    return floored_inverse(lam_inv.copy(), floor)


@_jit_inline
def _chain_frames(q: np.ndarray, joint_placements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint frames of a serial chain of z-axis revolute joints: rotation (n, 3, 3) and origin
    (n, 3) of oMi = oMi-1 jointPlacement_i Rz(q_i)."""
    n = q.shape[0]
    rot = np.empty((n, 3, 3))
    origin = np.empty((n, 3))
    prev_r = np.eye(3)
    prev_p = np.zeros(3)
    r0 = np.empty((3, 3))  # frame of joint i before its rotation: prev * jointPlacement
    for i in range(n):
        jp = joint_placements[i]
        for a in range(3):
            origin[i, a] = prev_p[a] + prev_r[a, 0] * jp[0, 3] + prev_r[a, 1] * jp[1, 3] + prev_r[a, 2] * jp[2, 3]
            for b in range(3):
                r0[a, b] = prev_r[a, 0] * jp[0, b] + prev_r[a, 1] * jp[1, b] + prev_r[a, 2] * jp[2, b]
        c, s = math.cos(q[i]), math.sin(q[i])
        for a in range(3):  # times Rz(q_i)
            rot[i, a, 0] = r0[a, 0] * c + r0[a, 1] * s
            rot[i, a, 1] = -r0[a, 0] * s + r0[a, 1] * c
            rot[i, a, 2] = r0[a, 2]
        prev_r = rot[i]
        prev_p = origin[i]
    return rot, origin


@_jit_inline
def _segment_closest_point(
    rot: np.ndarray, origin: np.ndarray, j: int, placement: np.ndarray, start: np.ndarray, end: np.ndarray, center: np.ndarray,
    rf: np.ndarray, point: np.ndarray,
) -> None:  # fmt: skip
    """The point (world) of the segment ``start``-``end`` (in the frame ``placement`` of joint
    ``j``'s body) closest to ``center``, a segment's PSP (eq. 4.5), into ``point`` (3,); ``rf``
    (3, 3) is scratch. Scalars in place of small arrays: no allocation per segment."""
    for a in range(3):
        for b in range(3):
            rf[a, b] = rot[j, a, 0] * placement[0, b] + rot[j, a, 1] * placement[1, b] + rot[j, a, 2] * placement[2, b]
    of0 = origin[j, 0] + rot[j, 0, 0] * placement[0, 3] + rot[j, 0, 1] * placement[1, 3] + rot[j, 0, 2] * placement[2, 3]
    of1 = origin[j, 1] + rot[j, 1, 0] * placement[0, 3] + rot[j, 1, 1] * placement[1, 3] + rot[j, 1, 2] * placement[2, 3]
    of2 = origin[j, 2] + rot[j, 2, 0] * placement[0, 3] + rot[j, 2, 1] * placement[1, 3] + rot[j, 2, 2] * placement[2, 3]
    c0, c1, c2 = center[0] - of0, center[1] - of1, center[2] - of2
    ax0, ax1, ax2 = end[0] - start[0], end[1] - start[1], end[2] - start[2]
    length_sq = ax0 * ax0 + ax1 * ax1 + ax2 * ax2
    u = 0.0
    if length_sq > 0.0:
        u += ((rf[0, 0] * c0 + rf[1, 0] * c1 + rf[2, 0] * c2) - start[0]) * ax0
        u += ((rf[0, 1] * c0 + rf[1, 1] * c1 + rf[2, 1] * c2) - start[1]) * ax1
        u += ((rf[0, 2] * c0 + rf[1, 2] * c1 + rf[2, 2] * c2) - start[2]) * ax2
        u = min(max(u / length_sq, 0.0), 1.0)
    o0, o1, o2 = start[0] + u * ax0, start[1] + u * ax1, start[2] + u * ax2
    point[0] = of0 + rf[0, 0] * o0 + rf[0, 1] * o1 + rf[0, 2] * o2
    point[1] = of1 + rf[1, 0] * o0 + rf[1, 1] * o1 + rf[1, 2] * o2
    point[2] = of2 + rf[2, 0] * o0 + rf[2, 1] * o1 + rf[2, 2] * o2


@_jit_inline
def _point_jacobian(point: np.ndarray, rot: np.ndarray, origin: np.ndarray, j: int, jv: np.ndarray) -> None:
    """The translational Jacobian of ``point`` on joint ``j``'s body into ``jv`` (3, n): columns
    z_k x (x - o_k) for k <= j, zero beyond."""
    n = jv.shape[1]
    for k in range(n):
        if k <= j:
            zx, zy, zz = rot[k, 0, 2], rot[k, 1, 2], rot[k, 2, 2]
            rx, ry, rz = point[0] - origin[k, 0], point[1] - origin[k, 1], point[2] - origin[k, 2]
            jv[0, k] = zy * rz - zz * ry
            jv[1, k] = zz * rx - zx * rz
            jv[2, k] = zx * ry - zy * rx
        else:
            jv[0, k] = jv[1, k] = jv[2, k] = 0.0


@_jit_inline
def _add_psp_torque(jv: np.ndarray, lam: np.ndarray, f0: float, f1: float, f2: float, torque: np.ndarray) -> None:
    """torque += J_i^T Lambda_i F*_psp_i (eq. 4.6), in place; F*_psp_i = (f0, f1, f2)."""
    t0 = lam[0, 0] * f0 + lam[0, 1] * f1 + lam[0, 2] * f2
    t1 = lam[1, 0] * f0 + lam[1, 1] * f1 + lam[1, 2] * f2
    t2 = lam[2, 0] * f0 + lam[2, 1] * f1 + lam[2, 2] * f2
    for k in range(torque.shape[0]):
        torque[k] += jv[0, k] * t0 + jv[1, k] * t1 + jv[2, k] * t2


@_jit
def obstacle_psp_torque(
    q: np.ndarray,
    qd: np.ndarray,
    joint_placements: np.ndarray,
    segment_joint: np.ndarray,
    segment_placements: np.ndarray,
    segment_start: np.ndarray,
    segment_end: np.ndarray,
    segment_radius: np.ndarray,
    center: np.ndarray,
    obstacle_radius: float,
    gain: float,
    influence: float,
    floor: float,
    mass_inv: np.ndarray,
    with_torque: bool,
    tool_jacobian: np.ndarray,
    tool_inertia: bool,
) -> tuple[np.ndarray, float, float]:
    """Gamma_o = sum_i J_i^T Lambda_i F*_psp_i of eq. 4.5-4.7 over the PSPs of a serial chain of
    z-axis revolute joints (the JS-10 as Pinocchio loads it), with its own forward kinematics:
    oMi = oMi-1 jointPlacement_i Rz(q_i); a segment's PSP is its point closest to the obstacle's
    centre, J_i its translational Jacobian, z_k x (x_i - o_k) for the joints k up to its body's.

    Lambda_i is the PSP's own translational inertia (J_i A^-1 J_i^T)^-1, or with ``tool_inertia``
    the printed Lambda(X) read as the tool's (the thesis's symbol for the end effector's, eq.
    3.31): one (J_v A^-1 J_v^T)^-1 for every PSP, J_v the first three rows of ``tool_jacobian``.

    Returns (Gamma_o (n,), the smallest PSP clearance, the fastest PSP speed |J_i qdot|). With
    ``with_torque`` False only the clearance and speed are computed. Same law as
    :func:`~js10_env.control.osc.obstacle_avoidance_torque` on the env's PSPs (tested).
    """
    n = q.shape[0]
    rot, origin = _chain_frames(q, joint_placements)
    torque = np.zeros(n)
    worst = math.inf
    fastest = 0.0
    jv = np.empty((3, n))
    rf = np.empty((3, 3))
    point = np.empty(3)
    scratch = np.empty((3, 9 + n))  # for the PSPs' own Lambda
    tool_lam = rf  # a placeholder until the tool's Lambda is computed (no allocation)
    have_tool_lam = False
    for g in range(segment_joint.shape[0]):
        j = segment_joint[g]
        _segment_closest_point(rot, origin, j, segment_placements[g], segment_start[g], segment_end[g], center, rf, point)
        dx, dy, dz = point[0] - center[0], point[1] - center[1], point[2] - center[2]
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        clearance = dist - obstacle_radius - segment_radius[g]
        worst = min(worst, clearance)
        _point_jacobian(point, rot, origin, j, jv)
        speed_sq = 0.0
        for a in range(3):
            v = 0.0
            for k in range(n):
                v += jv[a, k] * qd[k]
            speed_sq += v * v
        fastest = max(fastest, math.sqrt(speed_sq))
        if not with_torque or clearance >= influence or dist < 1e-12:
            continue
        f = max(clearance, 1e-3)  # F*_psp = -grad U_o (eq. 4.7)
        magnitude = gain * (1.0 / f - 1.0 / influence) / (f * f)
        f0, f1, f2 = magnitude * dx / dist, magnitude * dy / dist, magnitude * dz / dist
        if f0 == 0.0 and f1 == 0.0 and f2 == 0.0:
            continue
        if tool_inertia:  # the printed Lambda(X) as the tool's, the same for every PSP
            if not have_tool_lam:
                tool_lam = translational_inertia(tool_jacobian[:3], mass_inv, floor)
                have_tool_lam = True
            lam = tool_lam
        else:
            lam = _translational_inertia_into(jv, mass_inv, floor, scratch)
        _add_psp_torque(jv, lam, f0, f1, f2, torque)
    return torque, worst, fastest


@_jit
def apply_and_record(
    torque: np.ndarray,
    limit: np.ndarray,
    ctrl: np.ndarray,
    i: int,
    torques: np.ndarray,
    demands: np.ndarray,
    position: np.ndarray,
    positions: np.ndarray,
    twist: np.ndarray,
    speeds: np.ndarray,
    error: np.ndarray,
    orientation_errors: np.ndarray,
) -> None:
    """One physics step's bookkeeping in the env: the torque clipped to the actuator limits into
    ``ctrl`` and row ``i`` of ``torques``, the torque demand max_j |tau_j| / tau_max_j before the
    clipping (>= 1: clipped), and the operational point's position, speed |v| and rotation-error
    norm |error[3:]| into row ``i`` of the batch arrays."""
    demand = 0.0
    for j in range(torque.shape[0]):
        t = torque[j]
        demand = max(demand, abs(t) / limit[j])
        value = min(max(t, -limit[j]), limit[j])
        ctrl[j] = value
        torques[i, j] = value
    demands[i] = demand
    for j in range(3):
        positions[i, j] = position[j]
    speeds[i] = math.sqrt(twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2])
    orientation_errors[i] = math.sqrt(error[3] * error[3] + error[4] * error[4] + error[5] * error[5])


@_jit
def policy_step_records(
    positions: np.ndarray, reference: np.ndarray, torques: np.ndarray, limit: np.ndarray, in_plane: bool, done: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per physics step of a policy step, the first ``done`` rows: the position error |x - x_ref|
    (in the x-y plane with ``in_plane``), the effort sum_i (tau_i / tau_max_i)^2 and the peak
    |tau_i| (the env's :class:`~js10_env.tasks.PhysicsBatch` fields)."""
    error = np.empty(done)
    effort = np.empty(done)
    peak = np.empty(done)
    axes = 2 if in_plane else 3
    for i in range(done):
        acc = 0.0
        for a in range(axes):
            diff = positions[i, a] - reference[i, a]
            acc += diff * diff
        error[i] = math.sqrt(acc)
        acc = 0.0
        top = 0.0
        for j in range(torques.shape[1]):
            scaled = torques[i, j] / limit[j]
            acc += scaled * scaled
            top = max(top, abs(torques[i, j]))
        effort[i] = acc
        peak[i] = top
    return error, effort, peak


@_jit
def joint_limit_null_torque(q: np.ndarray, mass: np.ndarray, lower: np.ndarray, upper: np.ndarray, gain: float, margin: float) -> np.ndarray:
    """Gamma_jl = -A(q) grad V_jl of :func:`~js10_env.control.osc.joint_limit_torque` (which
    checks its arguments), compiled: zero unless a joint is within ``margin`` of a limit."""
    n = q.shape[0]
    out = np.zeros(n)
    near = False
    for i in range(n):
        if q[i] - lower[i] < margin or upper[i] - q[i] < margin:
            near = True
    if gain == 0.0 or not near:
        return out
    grad = np.empty(n)
    for i in range(n):
        grad[i] = gain * (max(margin - (upper[i] - q[i]), 0.0) - max(margin - (q[i] - lower[i]), 0.0))
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += mass[i, j] * grad[j]
        out[i] = -acc
    return out


@_jit
def approach_damping(distance: float, kd: float, threshold: float, profile: int = 0) -> float:
    """Eq. 4.19: Kd (1 - eps/eps_th) inside the threshold (``profile`` 0, as printed), 0 outside.
    Thesis 5.5's text says Kd grows "as a second-order curve", read two ways: profile 1,
    Kd (1 - eps/eps_th)^2 (zero slope where the damping starts); profile 2, Kd (1 - (eps/eps_th)^2)
    (zero slope at contact). As :func:`~js10_env.control.osc.approach_damping_gain`, which checks
    its arguments."""
    if distance >= threshold:
        return 0.0
    if profile == 2:
        x = max(distance, 0.0) / threshold
        return kd * (1.0 - x * x)
    ratio = 1.0 - max(distance, 0.0) / threshold
    return kd * (ratio * ratio) if profile == 1 else kd * ratio


def physics_workspace(n: int, k: int, frame_skip: int) -> np.ndarray:
    """The env's per-physics-step arrays as one record (a structured array of length 1), so that
    :func:`physics_step` takes them as one argument instead of about 35 (numba unboxes every
    array argument on every call). Python works on views of its fields (``ws["q"][0]``),
    which the kernel overwrites in place:

    * a :class:`~js10_env.model.ModelState`: q, qd (n,), position (3,), rotation (3, 3),
      twist (6,), jacobian (6, n), jdot_qdot (6,), mass_matrix, mass_matrix_inv (n, n),
      coriolis, gravity (n,);
    * a :class:`~js10_env.control.osc.ControlOutput`: torque (n,), f_star (6,), null_torque (n,),
      lam (6, 6), error (6,); f_star and lam are sized for six task axes whatever ``k``, and a
      task with k axes uses their first k entries (``f_star[:k]``, ``lam[:k, :k]``), so that the
      record has one type, and the compiled loop one compiled variant, for every task;
    * the inputs held over a policy step: target_rotation (3, 3), ft_tare (6,), ft_address (2,
      int: force and torque sensor addresses), approach (8,: surface height, Kd, eps_th,
      after-impact Kd, impact detection force, latched 0/1, damping on every task axis 0/1,
      eq. 4.19 profile 0/1/2, :data:`~js10_env.control.osc.APPROACH_PROFILES`' index), torque_limit (n,), zero_null (n,);
    * scratch: wrench (6,, the F/T reading), extra (6,, the extra F* of eq. 4.18-4.19),
      osc_scratch (:func:`osc_torque`'s working arrays), inverse_scratch (2, n, n: A^-1's);
    * the policy step's records, one row per physics step: torques (frame_skip, n), demands,
      speeds, orientation_errors (frame_skip,), positions (frame_skip, 3).
    """
    if not 1 <= k <= 6:
        raise ValueError(f"k (task axes) must be in 1..6, got {k!r}")
    f8 = np.float64
    dtype = np.dtype(
        [
            ("q", f8, (n,)), ("qd", f8, (n,)), ("position", f8, (3,)), ("rotation", f8, (3, 3)), ("twist", f8, (6,)),
            ("jacobian", f8, (6, n)), ("jdot_qdot", f8, (6,)), ("mass_matrix", f8, (n, n)), ("mass_matrix_inv", f8, (n, n)),
            ("coriolis", f8, (n,)), ("gravity", f8, (n,)),
            ("torque", f8, (n,)), ("f_star", f8, (6,)), ("null_torque", f8, (n,)), ("lam", f8, (6, 6)), ("error", f8, (6,)),
            ("target_rotation", f8, (3, 3)), ("ft_tare", f8, (6,)), ("ft_address", np.int64, (2,)), ("approach", f8, (8,)),
            ("torque_limit", f8, (n,)), ("zero_null", f8, (n,)), ("wrench", f8, (6,)), ("extra", f8, (6,)),
            ("osc_scratch", f8, (osc_scratch_size(n),)), ("inverse_scratch", f8, (2, n, n)),
            ("torques", f8, (frame_skip, n)), ("demands", f8, (frame_skip,)), ("positions", f8, (frame_skip, 3)),
            ("speeds", f8, (frame_skip,)), ("orientation_errors", f8, (frame_skip,)),
        ]
    )  # fmt: skip
    return np.zeros(1, dtype=dtype)


@_jit
def pack_workspace_state(
    ws: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    pose: np.ndarray,
    jac: np.ndarray,
    mass_upper: np.ndarray,
    nle: np.ndarray,
    gravity: np.ndarray,
    jdot_qdot: np.ndarray,
) -> bool:
    """:func:`pack_model_state` into the model-state fields of the record ``ws``
    (:func:`physics_workspace`); False if A is singular.

    The record's fields go in as plain arrays (``[:]``; numba types a field itself as a nested array), the types of
    :class:`~js10_env.model.AnalyticModel`'s Python calls, so that numba compiles one variant of the kernel for both."""
    w = ws[0]
    return pack_model_state(
        q, qd, pose, jac, mass_upper, nle, gravity, jdot_qdot, w.position[:], w.rotation[:], w.twist[:], w.jacobian[:],
        w.jdot_qdot[:], w.mass_matrix[:], w.mass_matrix_inv[:], w.coriolis[:], w.gravity[:], w.q[:], w.qd[:], w.inverse_scratch[:],
    )  # fmt: skip


@_jit
def physics_step(
    ws: np.ndarray,
    pose: np.ndarray,
    jac: np.ndarray,
    mass_upper: np.ndarray,
    nle: np.ndarray,
    gravity: np.ndarray,
    jdot_qdot: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    ctrl: np.ndarray,
    sensordata: np.ndarray,
    ft_xmat: np.ndarray,
    kp: np.ndarray,
    kv: np.ndarray,
    omega: np.ndarray,
    omega_bar: np.ndarray,
    wrench_desired: np.ndarray,
    force_integral: np.ndarray,
    flags: np.ndarray,
    params: np.ndarray,
    target_positions: np.ndarray,
    target_velocities: np.ndarray,
    target_accelerations: np.ndarray,
    ft_noise: np.ndarray,
    null_torque: np.ndarray,
    row: int,
    pack: bool,
) -> int:
    """One physics step of the env's controller in one call, on the record ``ws`` of
    :func:`physics_workspace`: with ``pack``, Pinocchio's terms into the model state
    (:func:`pack_model_state`; without, the caller packed them already, to compute a null-space
    torque from the state); with a force target (``flags[0]``), the F/T reading
    (:func:`rotate_wrench` into ``wrench``, with noise row ``row`` of ``ft_noise``), the impact
    latch and the damping of eq. 4.18-4.19 as the extra F* (the latch updated in place); then
    :func:`osc_torque` at row ``row`` of the reference arrays and :func:`apply_and_record` into
    row ``row`` of the records. Returns 0, 1 if Lambda^-1 is singular with the plain inverse, 2
    if A(q) is singular."""
    w = ws[0]
    position, twist, approach, extra, wrench = w.position, w.twist, w.approach, w.extra, w.wrench
    if pack and not pack_workspace_state(ws, qpos, qvel, pose, jac, mass_upper, nle, gravity, jdot_qdot):
        return 2
    if flags[0] != 0:
        address = w.ft_address
        rotate_wrench(ft_xmat, sensordata, address[0], address[1], w.ft_tare[:], ft_noise[row], wrench[:])  # [:]: see pack_workspace_state
        if -wrench[2] > approach[4]:
            approach[5] = 1.0
        gain = approach_damping(position[2] - approach[0], approach[1], approach[2], int(approach[7]))  # eq. 4.19
        if approach[5] != 0.0:
            gain += approach[3]  # eq. 4.18
        if gain > 0:
            if approach[6] != 0.0:  # -Kd Xdot on every task axis, as printed
                for i in range(omega.shape[0]):
                    extra[i] = -gain * twist[i]
            else:
                extra[2] = -gain * twist[2]
            flags[1] = 1
        else:
            flags[1] = 0
    torque, error = w.torque, w.error
    k = omega.shape[0]
    status = osc_torque(
        w.jacobian, w.mass_matrix_inv, w.mass_matrix, w.q, w.qd, position, w.rotation, twist, w.jdot_qdot, w.coriolis, w.gravity,
        target_positions[row], w.target_rotation, target_velocities[row], target_accelerations[row], kp, kv, omega, omega_bar,
        wrench_desired, wrench, force_integral, extra, null_torque, flags, params,
        torque, w.f_star[:k], w.null_torque, w.lam[:k, :k], error, w.osc_scratch,
    )  # fmt: skip
    apply_and_record(torque, w.torque_limit, ctrl, row, w.torques, w.demands, position, w.positions, twist, w.speeds, error, w.orientation_errors)
    return status


@_jit
def cos_into(x: np.ndarray, out: np.ndarray) -> None:
    """out[i] = cos(x[i]) through the C library's ``cos``, as Python's ``math.cos`` (1-D, finite x;
    :mod:`js10_env._libm`'s large arrays: a reset's reference table)."""
    for i in range(x.shape[0]):
        out[i] = math.cos(x[i])


@_jit
def sin_into(x: np.ndarray, out: np.ndarray) -> None:
    """out[i] = sin(x[i]) through the C library's ``sin``, as Python's ``math.sin`` (see :func:`cos_into`;
    a loop of its own, so that no ``sincos`` is fused from the two)."""
    for i in range(x.shape[0]):
        out[i] = math.sin(x[i])
