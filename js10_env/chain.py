"""The analytic model's terms as one compiled call: forward kinematics, J, Jdot qdot, A(q),
b(q, qdot) + g(q) and g(q) of a serial chain of revolute joints about their local z axes,
with the link parameters read from Pinocchio's model of the arm.

Pinocchio builds the controller's model from the nominal MJCF (joint placements, link
inertias, rotor armature) and is the reference: :class:`~js10_env.model.AnalyticModel`
checks this kernel against ``pinocchio.computeAllTerms`` when it is built, and the tests at
random states. What the kernel adds is speed inside the env's compiled physics loop
(:mod:`js10_env.sim_loop`), where a Python call per physics step into Pinocchio's bindings
costs more than the algorithms themselves.

Everything is in the world frame; the Jacobian is Pinocchio's LOCAL_WORLD_ALIGNED one at the
operational frame (rows: linear; angular).

* Forward kinematics (thesis eq. 3.1-3.8): ^0T_i = ^0T_{i-1} T_placement,i Rz(q_i).
* Jacobian (eq. 3.9-3.14): column j = (z_j x (p_f - p_j); z_j) for the joints that move the frame.
* Mass matrix (eq. 3.15-3.22): A = sum_i m_i Jv_ci^T Jv_ci + Jw_i^T I_i Jw_i + diag(armature).
* b + g (eq. 3.23-3.26): recursive Newton-Euler at qddot = 0 with the base accelerating at -g;
  g alone: the same at qdot = 0.
* Jdot qdot: the operational frame's classical acceleration at qddot = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from js10_env import _numba_cache  # noqa: F401  (numba's cache dir, keyed by the kernel sources: before any kernel is defined)
from js10_env.control.kernels import HAVE_NUMBA, _jit, _jit_inline


@dataclass(frozen=True)
class ChainParameters:
    """A serial chain of z-revolute joints as arrays for :func:`chain_terms` (n joints)."""

    placements: np.ndarray
    """(n, 4, 4): each joint's frame in its parent joint's frame (the world for the first) at q = 0."""
    masses: np.ndarray
    """(n,): link masses (kg), everything rigidly attached to each joint merged."""
    coms: np.ndarray
    """(n, 3): link centres of mass in the joint frame (m)."""
    inertias: np.ndarray
    """(n, 3, 3): link rotational inertias about their centres of mass, joint frame (kg m^2)."""
    armature: np.ndarray
    """(n,): rotor inertias reflected to the joints, added to A's diagonal (kg m^2)."""
    gravity: np.ndarray
    """(3,): gravity (m/s^2) in the world frame."""
    frame_joint: int
    """Index (0-based) of the joint the operational frame is attached to."""
    frame_placement: np.ndarray
    """(4, 4): the operational frame in that joint's frame."""

    @staticmethod
    def from_pinocchio(model: pin.Model, frame_id: int) -> ChainParameters | None:
        """The chain of a Pinocchio model, or None unless it is a serial chain of z-revolute
        joints with no joint offsets, damping or friction (then only Pinocchio evaluates it)."""
        n = model.nv
        if model.nq != n or [j.shortname() for j in model.joints[1:]] != ["JointModelRZ"] * n or list(model.parents[1:]) != list(range(n)):
            return None
        if np.any(np.asarray(model.damping) != 0) or np.any(np.asarray(model.friction) != 0) or np.any(np.asarray(model.gravity.angular) != 0):
            return None
        frame = model.frames[frame_id]
        return ChainParameters(
            placements=np.array([model.jointPlacements[i].homogeneous for i in range(1, n + 1)]),
            masses=np.array([model.inertias[i].mass for i in range(1, n + 1)]),
            coms=np.array([model.inertias[i].lever for i in range(1, n + 1)]),
            inertias=np.array([model.inertias[i].inertia for i in range(1, n + 1)]),
            armature=np.array(model.armature, dtype=float),
            gravity=np.array(model.gravity.linear, dtype=float),
            frame_joint=int(frame.parentJoint) - 1,
            frame_placement=np.array(frame.placement.homogeneous),
        )

    def args(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, np.ndarray]:
        """The positional arguments of :func:`chain_terms` after (q, qd)."""
        return (self.placements, self.masses, self.coms, self.inertias, self.armature, self.gravity, self.frame_joint, self.frame_placement)


@_jit
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    z = a[0] * b[1] - a[1] * b[0]
    out[0], out[1], out[2] = x, y, z


@_jit_inline
def _operational_frame(
    k: int, fp: np.ndarray, rot: np.ndarray, org: np.ndarray, axis: np.ndarray, omega: np.ndarray, alpha: np.ndarray,
    acc0: np.ndarray, pose: np.ndarray, jac: np.ndarray, jdot_qdot: np.ndarray, r: np.ndarray, tmp: np.ndarray, tmp2: np.ndarray,
) -> None:  # fmt: skip
    """The operational frame (placement ``fp`` on joint ``k``): ``pose`` (4, 4), J (eq. 3.11) and Jdot qdot."""
    n = jac.shape[1]
    for a in range(3):
        for b in range(3):
            pose[a, b] = rot[k, a, 0] * fp[0, b] + rot[k, a, 1] * fp[1, b] + rot[k, a, 2] * fp[2, b]
        pose[a, 3] = org[k, a] + rot[k, a, 0] * fp[0, 3] + rot[k, a, 1] * fp[1, 3] + rot[k, a, 2] * fp[2, 3]
        pose[3, a] = 0.0
    pose[3, 3] = 1.0
    for j in range(n):
        if j <= k:
            for a in range(3):
                r[a] = pose[a, 3] - org[j, a]
            _cross(axis[j], r, tmp)
            for a in range(3):
                jac[a, j] = tmp[a]
                jac[3 + a, j] = axis[j, a]
        else:
            for a in range(6):
                jac[a, j] = 0.0
    for a in range(3):
        r[a] = pose[a, 3] - org[k, a]
    _cross(omega[k], r, tmp)
    _cross(omega[k], tmp, tmp2)
    _cross(alpha[k], r, tmp)
    for a in range(3):
        jdot_qdot[a] = acc0[k, a] + tmp[a] + tmp2[a]
        jdot_qdot[3 + a] = alpha[k, a]


@_jit_inline
def _joint_space_inertia(
    masses: np.ndarray, armature: np.ndarray, org: np.ndarray, axis: np.ndarray, com_w: np.ndarray, inertia_world: np.ndarray,
    mass: np.ndarray, r: np.ndarray, tmp: np.ndarray, jv: np.ndarray,
) -> None:  # fmt: skip
    """A(q) = sum_i m_i Jv_ci^T Jv_ci + Jw_i^T I_i^world Jw_i + diag(armature) (eq. 3.22), full and
    symmetric; ``jv`` (3, n) is scratch."""
    n = mass.shape[0]
    for a in range(n):
        for b in range(n):
            mass[a, b] = 0.0
    for i in range(n):
        for j in range(i + 1):
            for a in range(3):
                r[a] = com_w[i, a] - org[j, a]
            _cross(axis[j], r, tmp)
            for a in range(3):
                jv[a, j] = tmp[a]
        inertia_w = inertia_world[i]
        mi = masses[i]
        for a in range(i + 1):
            for b in range(a, i + 1):
                lin = jv[0, a] * jv[0, b] + jv[1, a] * jv[1, b] + jv[2, a] * jv[2, b]
                ang = 0.0
                for u in range(3):
                    ang += axis[a, u] * (inertia_w[u, 0] * axis[b, 0] + inertia_w[u, 1] * axis[b, 1] + inertia_w[u, 2] * axis[b, 2])
                mass[a, b] += mi * lin + ang
    for a in range(n):
        mass[a, a] += armature[a]
        for b in range(a + 1, n):
            mass[b, a] = mass[a, b]


@_jit_inline
def _newton_euler_bias(
    masses: np.ndarray, gravity: np.ndarray, org: np.ndarray, axis: np.ndarray, omega: np.ndarray, alpha: np.ndarray,
    acc: np.ndarray, com_w: np.ndarray, inertia_world: np.ndarray, nle: np.ndarray, grav: np.ndarray, r: np.ndarray,
    tmp: np.ndarray, tmp2: np.ndarray, vectors: np.ndarray,
) -> None:  # fmt: skip
    """b + g and g by Newton-Euler (eq. 3.23-3.26): link forces at the COMs, moments summed inward;
    ``vectors`` (7, 3) is scratch."""
    n = nle.shape[0]
    force, moment = vectors[0], vectors[1]  # f_{i+1}: force of link i+1 on link i's outboard side, accumulated;
    gforce, gmoment = vectors[2], vectors[3]  # n_{i+1} about the origin of joint i+1; the same for gravity alone
    fi, ni, iw = vectors[4], vectors[5], vectors[6]
    for a in range(3):
        force[a], moment[a], gforce[a], gmoment[a] = 0.0, 0.0, 0.0, 0.0
    for i in range(n - 1, -1, -1):
        inertia_w = inertia_world[i]
        for a in range(3):
            r[a] = com_w[i, a] - org[i, a]
        # COM acceleration: a_i + alpha_i x r + omega_i x (omega_i x r)
        _cross(omega[i], r, tmp)
        _cross(omega[i], tmp, tmp2)
        _cross(alpha[i], r, tmp)
        mi = masses[i]
        for a in range(3):
            fi[a] = mi * (acc[i, a] + tmp[a] + tmp2[a])
        # moment about the COM: I alpha + omega x (I omega)
        for a in range(3):
            iw[a] = inertia_w[a, 0] * omega[i, 0] + inertia_w[a, 1] * omega[i, 1] + inertia_w[a, 2] * omega[i, 2]
        _cross(omega[i], iw, tmp)
        for a in range(3):
            ni[a] = inertia_w[a, 0] * alpha[i, 0] + inertia_w[a, 1] * alpha[i, 1] + inertia_w[a, 2] * alpha[i, 2] + tmp[a]
        # about joint i's origin: n_i = N_i + r_c x F_i + n_{i+1} + (p_{i+1} - p_i) x f_{i+1}
        _cross(r, fi, tmp)
        if i + 1 < n:
            for a in range(3):
                tmp2[a] = org[i + 1, a] - org[i, a]
            _cross(tmp2, force, iw)
        else:
            iw[0], iw[1], iw[2] = 0.0, 0.0, 0.0
        for a in range(3):
            moment[a] = ni[a] + tmp[a] + moment[a] + iw[a]
            force[a] = fi[a] + force[a]
        nle[i] = axis[i, 0] * moment[0] + axis[i, 1] * moment[1] + axis[i, 2] * moment[2]
        # gravity alone: F_i = -m_i g at the COM
        for a in range(3):
            fi[a] = -mi * gravity[a]
        _cross(r, fi, tmp)
        if i + 1 < n:
            _cross(tmp2, gforce, iw)
        else:
            iw[0], iw[1], iw[2] = 0.0, 0.0, 0.0
        for a in range(3):
            gmoment[a] = tmp[a] + gmoment[a] + iw[a]
            gforce[a] = fi[a] + gforce[a]
        grav[i] = axis[i, 0] * gmoment[0] + axis[i, 1] * gmoment[1] + axis[i, 2] * gmoment[2]


def chain_scratch_size(n: int) -> int:
    """The length of :func:`chain_terms`'s scratch array for ``n`` joints."""
    return 42 * n + 30


@_jit
def chain_terms(
    q: np.ndarray,
    qd: np.ndarray,
    placements: np.ndarray,
    masses: np.ndarray,
    coms: np.ndarray,
    inertias: np.ndarray,
    armature: np.ndarray,
    gravity: np.ndarray,
    frame_joint: int,
    frame_placement: np.ndarray,
    pose: np.ndarray,
    jac: np.ndarray,
    mass: np.ndarray,
    nle: np.ndarray,
    grav: np.ndarray,
    jdot_qdot: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """The terms :meth:`AnalyticModel.terms <js10_env.model.AnalyticModel.terms>` takes from
    Pinocchio, at (q, qd), into the caller's arrays: the operational frame's ``pose`` (4, 4),
    ``jac`` (6, n) J in LOCAL_WORLD_ALIGNED (eq. 3.11), ``mass`` (n, n) A(q) (eq. 3.22, full
    and symmetric), ``nle`` (n,) b + g (eq. 3.24 + 3.26), ``grav`` (n,) g and ``jdot_qdot`` (6,).

    The working arrays are carved out of ``scratch`` (at least :func:`chain_scratch_size` long,
    contents ignored) instead of allocated: the env's physics loop calls this at every physics
    step, where some 20 small allocations cost about a third of the kernel."""
    n = q.shape[0]
    rot, inertia_world = scratch[: 9 * n].reshape((n, 3, 3)), scratch[30 * n : 39 * n].reshape((n, 3, 3))  # joint frames, link inertias (world)
    vectors = scratch[9 * n : 30 * n].reshape((7, n, 3))
    org, axis, com_w = vectors[0], vectors[1], vectors[2]
    omega, alpha = vectors[3], vectors[4]  # link angular velocity, and angular acceleration at qddot = 0
    acc, acc0 = vectors[5], vectors[6]  # joint origin acceleration at qddot = 0, gravity as a base acceleration; without (Jdot qdot)
    jv = scratch[39 * n : 42 * n].reshape((3, n))
    small = scratch[42 * n : 42 * n + 30].reshape((10, 3))
    tmp, tmp2, r = small[0], small[1], small[2]
    # the forward recursion: frames, velocities, accelerations at qddot = 0, COMs, inertias (one loop here: as
    # per-joint helpers, even inlined, the model update took 5 % longer in benchmarks/bench_core.py)
    for i in range(n):
        c, s = np.cos(q[i]), np.sin(q[i])
        pl = placements[i]
        for a in range(3):  # parent rotation times placement rotation
            for b in range(3):
                if i == 0:
                    m_ab = pl[a, b]
                else:
                    m_ab = rot[i - 1, a, 0] * pl[0, b] + rot[i - 1, a, 1] * pl[1, b] + rot[i - 1, a, 2] * pl[2, b]
                tmp2[b] = m_ab
            rot[i, a, 0] = tmp2[0] * c + tmp2[1] * s  # times Rz(q)
            rot[i, a, 1] = -tmp2[0] * s + tmp2[1] * c
            rot[i, a, 2] = tmp2[2]
            if i == 0:
                org[i, a] = pl[a, 3]
            else:
                org[i, a] = org[i - 1, a] + rot[i - 1, a, 0] * pl[0, 3] + rot[i - 1, a, 1] * pl[1, 3] + rot[i - 1, a, 2] * pl[2, 3]
        for a in range(3):
            axis[i, a] = rot[i, a, 2]
        if i == 0:
            for a in range(3):
                omega[i, a] = axis[i, a] * qd[i]
                alpha[i, a] = 0.0
                acc[i, a] = -gravity[a]
                acc0[i, a] = 0.0
        else:
            for a in range(3):
                r[a] = org[i, a] - org[i - 1, a]
            # origin acceleration: a_p + alpha_p x r + omega_p x (omega_p x r)
            _cross(omega[i - 1], r, tmp)
            _cross(omega[i - 1], tmp, tmp2)
            _cross(alpha[i - 1], r, tmp)
            for a in range(3):
                acc[i, a] = acc[i - 1, a] + tmp[a] + tmp2[a]
                acc0[i, a] = acc0[i - 1, a] + tmp[a] + tmp2[a]
            # alpha_i = alpha_p + omega_p x z_i qd_i
            _cross(omega[i - 1], axis[i], tmp)
            for a in range(3):
                alpha[i, a] = alpha[i - 1, a] + tmp[a] * qd[i]
                omega[i, a] = omega[i - 1, a] + axis[i, a] * qd[i]
        for a in range(3):
            com_w[i, a] = org[i, a] + rot[i, a, 0] * coms[i, 0] + rot[i, a, 1] * coms[i, 1] + rot[i, a, 2] * coms[i, 2]
        ii = inertias[i]
        for a in range(3):  # the link's inertia in the world frame, R I R^T
            for b in range(3):
                acc_ab = 0.0
                for u in range(3):
                    for v in range(3):
                        acc_ab += rot[i, a, u] * ii[u, v] * rot[i, b, v]
                inertia_world[i, a, b] = acc_ab
    _operational_frame(frame_joint, frame_placement, rot, org, axis, omega, alpha, acc0, pose, jac, jdot_qdot, r, tmp, tmp2)
    _joint_space_inertia(masses, armature, org, axis, com_w, inertia_world, mass, r, tmp, jv)
    _newton_euler_bias(masses, gravity, org, axis, omega, alpha, acc, com_w, inertia_world, nle, grav, r, tmp, tmp2, small[3:])


__all__ = ["HAVE_NUMBA", "ChainParameters", "chain_scratch_size", "chain_terms"]
