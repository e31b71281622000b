"""Operational-space control laws of the thesis (chapters 3-4), free of any simulator.

Every function takes model quantities (Jacobian, mass matrix, bias torques, pose, wrench) as
plain arrays and returns arrays, so each law is tested with synthetic matrices. Where Lambda is
computed: :func:`task_inertia` (eq. 3.40). The controller class
:class:`OperationalSpaceController` composes them:

    Gamma = J^T F + N^T Gamma_0,        F = Lambda Omega F*_motion + mu + p + F_active_force

with F*_motion from eq. 4.1 (plus the approach damping of eq. 4.18-4.19), F_active_force from
eq. 4.16, N^T = I - J^T Jbar^T (eq. 3.41-3.43) and Gamma_0 the null-space torques of eq. 4.3
(dissipation and singularity escape) and 4.6 (obstacle potentials).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pinocchio as pin

from js10_env.control.kernels import HAVE_NUMBA, approach_damping, osc_scratch_size, osc_torque, singularity_escape_gradient
from js10_env.errors import ConfigError, InputError
from js10_env.model import ModelState

InverseMethod = Literal["robust", "plain"]
ForceLaw = Literal["servo", "printed"]
SingularityPotential = Literal["one_sided", "two_sided"]
Backend = Literal["auto", "numba", "numpy"]
OrientationError = Literal["axis_angle", "euler_zxz"]

POSITION_AXES: tuple[int, ...] = (0, 1, 2)
ALL_AXES: tuple[int, ...] = (0, 1, 2, 3, 4, 5)


# --------------------------------------------------------------------------- model quantities


def task_inertia(
    jacobian: np.ndarray,
    mass_matrix_inv: np.ndarray,
    method: InverseMethod = "robust",
    floor: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray]:
    """Lambda and Lambda^-1 of the task (eq. 3.40: Lambda^-1 = J A^-1 J^T).

    ``plain`` inverts Lambda^-1 exactly (the thesis; unbounded near a singularity). ``robust``
    (default) inverts Lambda^-1 = V diag(sigma) V^T eigenvalue by eigenvalue: 1/sigma where
    sigma >= ``floor`` (exactly the plain inverse away from singularities), and sigma/floor^2
    below it, which falls to 0 instead of growing without bound in a singular direction. The
    apparent task mass is then at most 1/floor (units of Lambda), and the task force J^T Lambda
    F* stays bounded at the singularity.
    """
    lambda_inv = jacobian @ mass_matrix_inv @ jacobian.T
    if method == "plain":
        return np.linalg.inv(lambda_inv), lambda_inv
    try:
        lam = np.linalg.inv(lambda_inv)
        # trace(Lambda) >= 1/sigma_min: below 1/floor every eigenvalue of Lambda^-1 is >= floor.
        if 0.0 < lam.trace() < 1.0 / floor:
            return lam, lambda_inv
    except np.linalg.LinAlgError:
        pass
    sigma, vecs = np.linalg.eigh(lambda_inv)
    if sigma[0] >= floor:
        inv_sigma = 1.0 / sigma
    else:
        inv_sigma = np.where(sigma >= floor, 1.0 / np.maximum(sigma, floor), np.maximum(sigma, 0.0) / (floor * floor))
    return (vecs * inv_sigma) @ vecs.T, lambda_inv


def dynamically_consistent_inverse(jacobian: np.ndarray, mass_matrix_inv: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Jbar = A^-1 J^T Lambda, the dynamically consistent generalized inverse of J (eq. 3.41-3.43)."""
    return mass_matrix_inv @ jacobian.T @ lam


def null_space_projector(jacobian: np.ndarray, jbar: np.ndarray) -> np.ndarray:
    """N^T = I - J^T Jbar^T (eq. 3.41): torques N^T Gamma_0 cause no task acceleration (eq. 3.43)."""
    n = jacobian.shape[1]
    return np.eye(n) - jacobian.T @ jbar.T


def operational_space_terms(
    jacobian: np.ndarray,
    jdot_qdot: np.ndarray,
    mass_matrix_inv: np.ndarray,
    coriolis: np.ndarray,
    gravity: np.ndarray,
    method: InverseMethod = "robust",
    floor: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Lambda, mu, p and Jbar of eq. 3.38 (redundant form): mu = Jbar^T b - Lambda Jdot qdot,
    p = Jbar^T g."""
    lam, _ = task_inertia(jacobian, mass_matrix_inv, method, floor)
    jbar = dynamically_consistent_inverse(jacobian, mass_matrix_inv, lam)
    mu = jbar.T @ coriolis - lam @ jdot_qdot
    p = jbar.T @ gravity
    return lam, mu, p, jbar


def decoupled_force(lam: np.ndarray, f_star: np.ndarray, mu: np.ndarray, p: np.ndarray) -> np.ndarray:
    """F = Lambda F* + mu + p (eq. 3.44): the task behaves as a unit mass, Xddot = F* (eq. 3.46)."""
    return lam @ f_star + mu + p


# --------------------------------------------------------------------------- errors and motion


def orientation_error_axis_angle(rotation: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """World-frame rotation-vector error log(R R_d^T) (3,): no Euler-angle singularity."""
    return pin.log3(rotation @ desired.T)


def euler_zxz(rotation: np.ndarray) -> np.ndarray:
    """ZXZ Euler angles (psi, theta, phi) of R = Rz(psi) Rx(theta) Rz(phi), theta in [0, pi]
    (the representation of the thesis's E_r, eq. 3.14; singular at theta = 0 and pi)."""
    theta = math.acos(max(-1.0, min(1.0, rotation[2, 2])))
    psi = math.atan2(rotation[0, 2], -rotation[1, 2])
    phi = math.atan2(rotation[2, 0], rotation[2, 1])
    return np.array([psi, theta, phi])


def euler_rate_matrix(angles: np.ndarray) -> np.ndarray:
    """E_r(X_r) of eq. 3.14: Euler-angle rates = E_r omega, for ZXZ angles (psi, theta, phi).

    (The thesis's third row prints cos(theta) in one denominator; sin(theta) is correct.)
    """
    psi, theta = angles[0], angles[1]
    s, c = math.sin(theta), math.cos(theta)
    if abs(s) < 1e-9:
        raise InputError(f"euler_zxz orientation is singular at theta = {theta!r} (sin(theta) = 0)")
    sp, cp = math.sin(psi), math.cos(psi)
    return np.array([[-sp * c / s, cp * c / s, 1.0], [cp, sp, 0.0], [sp / s, -cp / s, 0.0]])


def motion_command(
    error: np.ndarray,
    velocity_error: np.ndarray,
    desired_acceleration: np.ndarray,
    kp: np.ndarray,
    kv: np.ndarray,
) -> np.ndarray:
    """F* = Xddot_d - k_v (Xdot - Xdot_d) - k_p (X - X_d) (eq. 4.1); closed loop eq. 4.2."""
    return desired_acceleration - kv * velocity_error - kp * error


APPROACH_PROFILES: tuple[str, ...] = ("linear", "quadratic", "parabolic")
"""The eq. 4.19 profiles: ``linear`` as printed, Kd (1 - eps/eps_th); thesis 5.5's "second-order
curve" read two ways, ``quadratic`` Kd (1 - eps/eps_th)^2 and ``parabolic`` Kd (1 - (eps/eps_th)^2)."""


def approach_damping_gain(distance: float, kd: float, threshold: float, profile: str = "linear") -> float:
    """Distance-dependent damping gain of eq. 4.19: Kd (1 - eps/eps_th) inside the threshold, 0 outside.

    ``profile="quadratic"`` uses Kd (1 - eps/eps_th)^2 and ``"parabolic"`` Kd (1 - (eps/eps_th)^2),
    the two readings of thesis 5.5's "second-order curve". The damping acceleration is then
    F*_damping = -gain Xdot (eq. 4.18).
    """
    if threshold <= 0:
        raise ConfigError(f"threshold must be > 0 m, got {threshold!r}")
    if profile not in APPROACH_PROFILES:
        raise ConfigError(f"profile must be one of {list(APPROACH_PROFILES)}, got {profile!r}")
    return approach_damping(distance, kd, threshold, APPROACH_PROFILES.index(profile))  # the env's compiled step uses the same


# --------------------------------------------------------------------------- null-space torques


def singularity_measures(q: np.ndarray) -> np.ndarray:
    """S(q) of eq. 4.4 for the JS-10: cos(q3) (elbow lock at q3 = 90 deg) and sin(q5)
    (wrist lock at q5 = 0); det J vanishes where either does."""
    return np.array([math.cos(q[2]), math.sin(q[4])])


def singularity_escape_torque(
    q: np.ndarray,
    qd: np.ndarray,
    mass_matrix: np.ndarray,
    gain: float,
    threshold: float,
    dissipation: float,
    two_sided: bool = False,
) -> np.ndarray:
    """Gamma_0 = -A(q) [grad V_0(q) + k_vq qdot] (eq. 4.3) with V_0 = sum 1/2 k (|S| - S_0)^2
    (eq. 4.4): a push away from the elbow and wrist locks plus joint dissipation. One-sided
    (default) for |S| < S_0 only; ``two_sided`` everywhere, as printed (see
    :func:`~js10_env.control.kernels.singularity_escape_gradient`). Project it with N^T before
    applying it."""
    if gain <= 0:
        return -dissipation * mass_matrix.dot(qd)
    return -mass_matrix @ (singularity_escape_gradient(q, gain, threshold, two_sided) + dissipation * qd)


def joint_limit_torque(q: np.ndarray, mass_matrix: np.ndarray, lower: np.ndarray, upper: np.ndarray, gain: float, margin: float) -> np.ndarray:
    """Gamma_jl = -A(q) grad V_jl with V_jl = sum 1/2 k (m - d)^2 over the joints whose distance d
    to a limit is below the margin m: a null-space potential that keeps the redundancy's motion
    (e.g. the obstacle avoidance of eq. 4.6) off the joint limits. Beyond the thesis (Khatib's
    joint-limit potential, in the form of eq. 4.3); project it with N^T. Zero away from the limits."""
    if gain < 0 or margin <= 0:
        raise ConfigError(f"joint-limit gain must be >= 0 and margin > 0 rad, got {gain!r}, {margin!r}")
    to_lower = q - lower
    to_upper = upper - q
    if gain == 0 or (to_lower.min() >= margin and to_upper.min() >= margin):
        return np.zeros(q.shape[0])
    grad = gain * (np.maximum(margin - to_upper, 0.0) - np.maximum(margin - to_lower, 0.0))
    return -mass_matrix @ grad


@dataclass(frozen=True)
class SphereObstacle:
    """A known spherical obstacle (thesis 5.3)."""

    center: tuple[float, float, float]
    radius: float


def obstacle_potential_force(point: np.ndarray, point_radius: float, obstacle: SphereObstacle, gain: float, influence: float) -> tuple[np.ndarray, float]:
    """F*_psp = -grad U_o of eq. 4.7 at one PSP, and the clearance f(X) used.

    U_o = 1/2 k_o (1/f - 1/f_0)^2 for f <= f_0 (influence distance), 0 beyond, with f the
    clearance between the PSP's sphere (``point_radius``) and the obstacle's surface.
    """
    offset = point - np.asarray(obstacle.center)
    dist = float(np.linalg.norm(offset))
    clearance = dist - obstacle.radius - point_radius
    if clearance >= influence or dist < 1e-12:
        return np.zeros(3), clearance
    f = max(clearance, 1e-3)
    magnitude = gain * (1.0 / f - 1.0 / influence) / (f * f)
    return magnitude * offset / dist, clearance


def obstacle_avoidance_torque(
    points: list[np.ndarray],
    point_jacobians: list[np.ndarray],
    point_radii: list[float],
    mass_matrix_inv: np.ndarray,
    obstacle: SphereObstacle,
    gain: float,
    influence: float,
    floor: float = 1e-3,
    tool_jacobian: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """Gamma_o = sum_i J_i^T Lambda_i F*_psp_i (eq. 4.5-4.6) and the smallest PSP clearance.

    Lambda_i is the PSP's own (robust) task inertia, so F*_psp is an acceleration of that point
    (Khatib 1986). With ``tool_jacobian`` (the tool's Jacobian, (3, n) or (6, n)), every PSP takes
    the printed Lambda(X) read as the tool's, (J_v A^-1 J_v^T)^-1 of its translational rows J_v
    (Lambda(X) is the thesis's symbol for the end effector's inertia, eq. 3.31). Project the
    result with N^T to keep the main task undisturbed (thesis 4.3).
    """
    torque = np.zeros(mass_matrix_inv.shape[0])
    min_clearance = math.inf
    tool_lam = None
    for point, jac, radius in zip(points, point_jacobians, point_radii, strict=True):
        force, clearance = obstacle_potential_force(point, radius, obstacle, gain, influence)
        min_clearance = min(min_clearance, clearance)
        if force.any():
            if tool_jacobian is None:
                lam, _ = task_inertia(jac, mass_matrix_inv, "robust", floor)
            else:
                if tool_lam is None:
                    tool_lam, _ = task_inertia(np.asarray(tool_jacobian)[:3], mass_matrix_inv, "robust", floor)
                lam = tool_lam
            torque += jac.T @ (lam @ force)
    return torque, min_clearance


# --------------------------------------------------------------------------- selection matrices


def selection_matrices(
    task_rotation: np.ndarray, force_axes: tuple[bool, bool, bool], moment_axes: tuple[bool, bool, bool] = (False, False, False)
) -> tuple[np.ndarray, np.ndarray]:
    """Omega and Omega-bar (eq. 4.8-4.13) for a task frame with rotation S (task axes in world).

    ``force_axes[i]`` is True where task-frame axis i is force-controlled (sigma_F = 0 there);
    ``moment_axes`` likewise for moments. Omega selects motion, Omega-bar = I - Omega force.
    """
    sigma_f = np.diag([0.0 if f else 1.0 for f in force_axes])
    sigma_m = np.diag([0.0 if m else 1.0 for m in moment_axes])
    s = np.asarray(task_rotation, dtype=float)
    omega = np.zeros((6, 6))
    omega[:3, :3] = s @ sigma_f @ s.T
    omega[3:, 3:] = s @ sigma_m @ s.T
    return omega, np.eye(6) - omega


# --------------------------------------------------------------------------- the controller


def _check_vector(name: str, value: np.ndarray, size: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {arr}")
    return arr


def _real(value: object) -> bool:
    """A real number: an int or float (numpy's too), not a bool (or a numeric string)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def _per_axis(name: str, value: float | tuple[float, ...] | np.ndarray, low: float, high: float) -> np.ndarray:
    """``value`` as 6 floats (a copy), each within [low, high] (NaN and inf fail the bounds);
    a number or 6 numbers (no bools or strings)."""
    raw = np.asarray(value) if not isinstance(value, (list, tuple)) or all(_real(v) for v in value) else None
    if raw is None or raw.dtype.kind not in "iuf":
        raise ConfigError(f"{name} must be a number or 6 numbers in [{low}, {high}], got {value!r}")
    arr = np.array(raw, dtype=float)
    if arr.ndim == 0:
        arr = np.full(6, float(arr))
    if arr.shape != (6,) or not (low <= arr.min() and arr.max() <= high):
        raise ConfigError(f"{name} must be a number or 6 numbers in [{low}, {high}], got {value!r}")
    return arr


def _target_array(owner: str, name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` with finite entries (the same object where it
    is one already), or an InputError naming ``owner.name`` (checked in Python floats: a
    third of numpy's time on such small arrays)."""
    arr = np.asarray(value)
    if arr.shape != shape or arr.dtype.kind not in "iuf" or not all(map(math.isfinite, arr.ravel().tolist())):
        raise InputError(f"{owner}.{name} must be {'x'.join(map(str, shape))} finite numbers, got {value!r}")
    return arr if arr.dtype == np.float64 else arr.astype(np.float64)


def _check_rotation(owner: str, name: str, value: object) -> np.ndarray:
    """``value`` as a rotation matrix (R R^T = I to 1e-2: a rounded or hand-written rotation
    passes, a scaled, sheared or reflected matrix does not; det > 0), or an InputError (NaN and
    inf fail the comparisons)."""
    arr = np.asarray(value)
    if arr.shape == (3, 3) and arr.dtype.kind in "iuf":
        (a, b, c), (d, e, f), (g, h, i) = arr.tolist()
        worst = max(
            abs(a * a + b * b + c * c - 1.0), abs(d * d + e * e + f * f - 1.0), abs(g * g + h * h + i * i - 1.0),
            abs(a * d + b * e + c * f), abs(a * g + b * h + c * i), abs(d * g + e * h + f * i),
        )  # fmt: skip
        if worst < 1e-2 and a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) > 0:
            return arr if arr.dtype == np.float64 else arr.astype(np.float64)
    raise InputError(f"{owner}.{name} must be a rotation matrix (3x3, orthonormal, det +1), got {value!r}")


def _axes_flags(owner: str, name: str, value: object) -> None:
    if not (isinstance(value, (tuple, list)) and len(value) == 3 and all(isinstance(v, (bool, np.bool_)) for v in value)):
        raise InputError(f"{owner}.{name} must be 3 bools (x, y, z), got {value!r}")


@dataclass(frozen=True)
class OSCConfig:
    """Gains and options of :class:`OperationalSpaceController`."""

    task_axes: tuple[int, ...] = ALL_AXES
    """Controlled operational axes, indices into (x, y, z, rx, ry, rz): (0, 1, 2) for the
    3-DOF position task, all six for the 6-DOF task."""
    kp: float | tuple[float, ...] = (400.0, 400.0, 400.0, 400.0, 400.0, 400.0)
    """Stiffness k_p of eq. 4.1 per axis (1/s^2; the decoupled task is a unit mass)."""
    damping_ratio: float | tuple[float, ...] = 1.0
    """k_v = 2 zeta sqrt(k_p) per axis."""
    compensate_coriolis: bool = True
    """Use mu-hat = mu; False gives mu-hat = 0, which the thesis prefers to a poor estimate."""
    compensate_null_space_bias: bool = True
    """Also compensate g (and b) in the null space, N^T (b + g), so that redundant joints do not
    sag under gravity. False is the thesis's literal F = Lambda F* + mu + p, Gamma = J^T F."""
    inertia_inverse: InverseMethod = "robust"
    """How Lambda = (J A^-1 J^T)^-1 is inverted: ``robust`` damped inverse or ``plain``."""
    inverse_floor: float = 5e-4
    """Eigenvalue floor of the robust inverse (units of Lambda^-1, 1/kg for position axes):
    Lambda is exact above it and bounded by 1/floor below it. The smallest eigenvalue in the
    JS-10's ordinary workspace is about 4e-3 for the 6-DOF task."""
    orientation_error: OrientationError = "axis_angle"
    """``axis_angle`` (default, no representation singularity) or the thesis's ``euler_zxz``
    with E(X) of eq. 3.13-3.14."""
    null_space_dissipation: float = 10.0
    """k_vq of eq. 4.3 (1/s): joint damping through -A k_vq qdot in the null space."""
    singularity_gain: float = 0.0
    """k of the escape potential eq. 4.4 (0 disables it)."""
    singularity_threshold: float = 0.2
    """S_0 of eq. 4.4: the potential acts where |cos q3| or |sin q5| is below it."""
    singularity_potential: SingularityPotential = "one_sided"
    """Eq. 4.4's extent: ``one_sided`` (default) acts only where |S| < S_0, a push away from the
    lock; ``two_sided`` acts everywhere, as printed (no condition), and so also pulls |S| back
    down to S_0 from above."""
    force_law: ForceLaw = "servo"
    """The active-force part of eq. 4.16. ``servo`` (default): F_active = Omega-bar (F_d +
    k_pf (F_d - F) + k_if int (F_d - F)), a force set-point with P and I correction, no Lambda.
    ``printed``: F_active = Lambda Omega-bar F*_force + F_sensor with F*_force = k_pf (F_d - F) +
    k_if int (F_d - F), the thesis's form: the sensed wrench (every task axis) fed forward and
    the force servo an acceleration through Lambda, so ``force_kp`` is then in 1/kg and
    ``force_ki`` in 1/(kg s)."""
    force_kp: float = 0.3
    """Proportional force gain on the force error, eq. 4.16: dimensionless with the ``servo``
    law, 1/kg (m/s^2 per N) with the ``printed`` one."""
    force_ki: float = 10.0
    """Integral force gain (1/s; 1/(kg s) with the ``printed`` law), active only while in
    contact, with anti-windup."""
    force_kv: float = 0.0
    """Velocity damping on force-controlled axes (1/s), times Lambda."""
    force_integral_limit: float = 5.0
    """Anti-windup: the integrator runs only while the force error is below this (N), and is
    clamped to it."""
    contact_threshold: float = 1.0
    """Measured normal force (N) above which the tool is taken to be in contact."""

    def __post_init__(self) -> None:
        axes = tuple(self.task_axes) if isinstance(self.task_axes, (tuple, list)) else ()
        if (
            not axes
            or len(set(axes)) != len(axes)
            or any(not isinstance(a, (int, np.integer)) or isinstance(a, (bool, np.bool_)) or a not in ALL_AXES for a in axes)
        ):
            raise ConfigError(f"task_axes must be distinct indices in 0..5, got {self.task_axes!r}")
        _per_axis("kp", self.kp, 0.0, 1e5)
        _per_axis("damping_ratio", self.damping_ratio, 0.0, 10.0)
        for name in ("compensate_coriolis", "compensate_null_space_bias"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if not isinstance(self.inertia_inverse, str) or self.inertia_inverse not in ("robust", "plain"):
            raise ConfigError(f"inertia_inverse must be 'robust' or 'plain', got {self.inertia_inverse!r}")
        if not isinstance(self.orientation_error, str) or self.orientation_error not in ("axis_angle", "euler_zxz"):
            raise ConfigError(f"orientation_error must be 'axis_angle' or 'euler_zxz', got {self.orientation_error!r}")
        if not isinstance(self.force_law, str) or self.force_law not in ("servo", "printed"):
            raise ConfigError(f"force_law must be 'servo' or 'printed', got {self.force_law!r}")
        if not isinstance(self.singularity_potential, str) or self.singularity_potential not in ("one_sided", "two_sided"):
            raise ConfigError(f"singularity_potential must be 'one_sided' or 'two_sided', got {self.singularity_potential!r}")
        for name in (
            "inverse_floor",
            "null_space_dissipation",
            "singularity_gain",
            "singularity_threshold",
            "force_kp",
            "force_ki",
            "force_kv",
            "force_integral_limit",
            "contact_threshold",
        ):
            value = getattr(self, name)
            if not (_real(value) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.inertia_inverse == "robust" and self.inverse_floor <= 0:
            raise ConfigError("inverse_floor must be > 0 with inertia_inverse='robust'")
        if not 0 < self.singularity_threshold <= 1:
            raise ConfigError(f"singularity_threshold must be in (0, 1], got {self.singularity_threshold!r}")


@dataclass
class MotionTarget:
    """Desired operational motion X_d, Xdot_d, Xddot_d (eq. 4.1); rotation is ignored for
    position-only tasks. Checked when made (shapes, finite, a rotation matrix; InputError),
    the arrays kept as given where they are float64 already; not when a field is reassigned."""

    position: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(6))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(6))

    def __post_init__(self) -> None:
        self.position = _target_array("MotionTarget", "position", self.position, (3,))
        self.rotation = _check_rotation("MotionTarget", "rotation", self.rotation)
        self.velocity = _target_array("MotionTarget", "velocity", self.velocity, (6,))
        self.acceleration = _target_array("MotionTarget", "acceleration", self.acceleration, (6,))


@dataclass(frozen=True)
class ForceTarget:
    """Force-controlled axes and set-point (eq. 4.8-4.16). Frozen: make a new one to change it
    (the controller reuses its selection matrices while it is handed the same object).

    ``wrench`` is the wrench the tool applies to the environment, in the world frame (the
    thesis's F_contact; -5 N along z presses down on a horizontal surface).
    """

    task_rotation: np.ndarray
    force_axes: tuple[bool, bool, bool]
    wrench: np.ndarray
    moment_axes: tuple[bool, bool, bool] = (False, False, False)

    def __post_init__(self) -> None:  # checked, not converted (the controller caches by the arrays given)
        _check_rotation("ForceTarget", "task_rotation", self.task_rotation)
        _axes_flags("ForceTarget", "force_axes", self.force_axes)
        _axes_flags("ForceTarget", "moment_axes", self.moment_axes)
        _target_array("ForceTarget", "wrench", self.wrench, (6,))

    @classmethod
    def unchecked(
        cls, task_rotation: np.ndarray, force_axes: tuple[bool, bool, bool], wrench: np.ndarray,
        moment_axes: tuple[bool, bool, bool] = (False, False, False),
    ) -> ForceTarget:  # fmt: skip
        """A ForceTarget without the checks, for a caller that guarantees valid fields (the env's
        decoded action, once per policy step: the checks cost about 5 µs there)."""
        target = object.__new__(cls)
        for name, value in (("task_rotation", task_rotation), ("force_axes", force_axes), ("wrench", wrench), ("moment_axes", moment_axes)):
            object.__setattr__(target, name, value)
        return target


@dataclass
class ControlOutput:
    """Torques and the terms that made them (for logging and tests)."""

    torque: np.ndarray
    """Gamma (n,), before the actuator limits."""
    f_star: np.ndarray
    """The task acceleration that Lambda decouples (k,): Omega F*_motion (eq. 4.1) plus the
    damping of eq. 4.18-4.19 and -k_vf Omega-bar Xdot, before -Jdot qdot."""
    null_torque: np.ndarray
    """Gamma_0 (n,) before the projection N^T (zero when the task has no null space)."""
    lam: np.ndarray
    """Lambda (k, k), eq. 3.40."""
    error: np.ndarray
    """Pose error X - X_d (6,) in the representation of ``orientation_error`` (zeros for
    uncontrolled rotation axes of a position task)."""


try:  # numpy's LAPACK gufunc without np.linalg.inv's wrapper: 1.4 us instead of 4 us for 3x3
    from numpy.linalg import _umath_linalg

    def _fast_inverse(matrix: np.ndarray) -> np.ndarray:
        """Inverse of a small matrix; NaN entries and a RuntimeWarning (no LinAlgError) if it is
        exactly singular, which the callers' trace check turns into the robust path."""
        return _umath_linalg.inv(matrix, signature="d->d")

except ImportError:  # pragma: no cover - other numpy layouts

    def _fast_inverse(matrix: np.ndarray) -> np.ndarray:
        """Inverse of a small matrix; non-finite entries (no LinAlgError) if it is singular."""
        try:
            return np.linalg.inv(matrix)
        except np.linalg.LinAlgError:
            return np.full_like(matrix, np.nan)


class OperationalSpaceController:
    """The thesis's unified motion and force controller (eq. 3.44, 4.1, 4.3, 4.6, 4.15-4.19).

    It holds only its configuration and the force integrator; the model quantities come in
    each call as a :class:`ModelState`, so it never touches a simulator.

    :meth:`compute` is the lean production path (about 10 numpy calls); :meth:`compute_reference`
    is the same law written equation by equation, and a test holds the two equal.
    """

    def __init__(self, config: OSCConfig | None = None, backend: Backend = "auto") -> None:
        self.config = config or OSCConfig()
        c = self.config
        if backend not in ("auto", "numba", "numpy"):
            raise ConfigError(f"backend must be 'auto', 'numba' or 'numpy', got {backend!r}")
        if backend == "numba" and not HAVE_NUMBA:
            raise ConfigError("backend='numba' needs numba installed (and JS10_NO_NUMBA unset)")
        self.backend: Backend = "numba" if backend == "auto" and HAVE_NUMBA else ("numpy" if backend == "auto" else backend)
        """``numba``: :meth:`compute` runs the compiled kernel; ``numpy``: numpy calls."""
        self.axes = np.array(c.task_axes)
        self.kp = _per_axis("kp", c.kp, 0.0, 1e5)
        zeta = _per_axis("damping_ratio", c.damping_ratio, 0.0, 10.0)
        self.kv = 2.0 * zeta * np.sqrt(self.kp)
        self.force_integral = np.zeros(6)
        self._position_only = tuple(c.task_axes) == POSITION_AXES
        self._all_axes = tuple(c.task_axes) == ALL_AXES
        self._lean = (self._position_only or self._all_axes) and c.orientation_error == "axis_angle"
        self._two_sided = c.singularity_potential == "two_sided"
        self._set_axis_gains()
        self._diagonal = {k: np.eye(k).reshape(-1) for k in range(1, 7)}  # trace(L) = diag . vec(L)
        self._last_force: ForceTarget | None = None
        self._last_selection: tuple[np.ndarray, np.ndarray] = (np.eye(0), np.eye(0))
        self._selection_cache: dict[tuple[bytes, tuple[bool, ...], tuple[bool, ...]], tuple[np.ndarray, np.ndarray]] = {}
        self._last_wrench = np.zeros(6)
        k = 3 if self._position_only else 6
        self._eye_k, self._zeros6 = np.eye(k), np.zeros(6)  # stand-ins for absent inputs (not read)
        self._osc_scratch = np.empty(0)  # osc_torque's working arrays, sized on first use
        # the kernel's flags and parameters (see kernels.osc_torque); dt and the per-call flags change
        self._flags = np.array(
            [0, 0, 0, c.compensate_coriolis, c.compensate_null_space_bias, c.inertia_inverse == "plain", c.force_law == "printed", self._two_sided],
            dtype=np.int64,
        )
        self._params = np.array(
            [
                c.force_kv,
                c.force_kp,
                c.force_ki,
                c.force_integral_limit,
                c.contact_threshold,
                0.001,
                c.singularity_gain,
                c.singularity_threshold,
                c.null_space_dissipation,
                c.inverse_floor,
            ]
        )

    def _set_axis_gains(self) -> None:
        k = 3 if self._position_only else 6
        self._kp_k, self._kv_k = self.kp[:k].copy(), self.kv[:k].copy()

    def reset(self) -> None:
        """Clear the force integrator (call at episode start)."""
        self.force_integral[:] = 0.0

    def set_gains(self, kp: np.ndarray, damping_ratio: np.ndarray | float, check: bool = True) -> None:
        """Variable impedance: new k_p (6,) and damping ratios (6,), checked (``check=False``:
        the caller guarantees 6 finite values each within the bounds, e.g. the env's decoded
        action, and hands over the arrays; the damping ratio may then be one float for every axis).
        K_v = 2 zeta sqrt(K_p) (critical damping at zeta = 1, eq. 4.2's gains)."""
        if check:
            self.kp = _per_axis("kp", kp, 0.0, 1e5)
            zeta = _per_axis("damping_ratio", damping_ratio, 0.0, 10.0)
        else:
            self.kp, zeta = kp, damping_ratio
        self.kv = 2.0 * zeta * np.sqrt(self.kp)
        self._set_axis_gains()

    def task_error(self, state: ModelState, target: MotionTarget) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose error (6,), the operational Jacobian rows (6, n) and Jdot qdot (6,) in the
        representation of ``orientation_error``."""
        err = np.empty(6)
        err[:3] = state.position - target.position
        if self.config.orientation_error == "axis_angle":
            err[3:] = orientation_error_axis_angle(state.rotation, target.rotation)
            return err, state.jacobian, state.jdot_qdot
        angles = euler_zxz(state.rotation)
        diff = angles - euler_zxz(target.rotation)
        err[3:] = (diff + np.pi) % (2 * np.pi) - np.pi
        e_r = euler_rate_matrix(angles)
        jac = state.jacobian.copy()
        jac[3:] = e_r @ state.jacobian[3:]
        jdqd = state.jdot_qdot.copy()
        jdqd[3:] = e_r @ state.jdot_qdot[3:]  # the Edot term is neglected (thesis uses mu-hat = 0)
        return err, jac, jdqd

    @property
    def compiled(self) -> bool:
        """Whether :meth:`compute` runs the compiled kernel (and :meth:`kernel_inputs` applies)."""
        return self._lean and self.backend == "numba"

    def kernel_inputs(
        self, force: ForceTarget | None, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(kp, kv, Omega, Omega-bar, F_d, force integral, flags, params): the controller's inputs
        of :func:`~js10_env.control.kernels.osc_torque` for ``force`` (None: motion only), for a
        caller that fuses the law into its own compiled step (the env's physics loop,
        :func:`~js10_env.control.kernels.physics_step`). Valid until the next :meth:`set_gains`;
        flags[1] (extra F*) and flags[2] (null-space torque) are the caller's to set per call."""
        if not self.compiled:
            raise ConfigError("kernel_inputs needs the compiled lean law (backend 'numba', axes (0, 1, 2) or all six, axis-angle error)")
        flags, params = self._flags, self._params
        if force is not None:
            omega, omega_bar = self._selection(force)
            wrench_d = self._last_wrench
            flags[0] = 1
            params[5] = dt
        else:
            omega = omega_bar = self._eye_k
            wrench_d = self._zeros6
            flags[0] = 0
        return self._kp_k, self._kv_k, omega, omega_bar, wrench_d, self.force_integral, flags, params

    def _selection(self, force: ForceTarget) -> tuple[np.ndarray, np.ndarray]:
        """Omega, Omega-bar restricted to the task axes, cached per task frame and axes (and
        for the same ForceTarget object, or one with the same ``task_rotation`` array and axes,
        without rebuilding the key every step: a target's arrays are not to be changed in place)."""
        last = self._last_force
        if force is last:
            return self._last_selection
        if last is not None and force.task_rotation is last.task_rotation and force.force_axes == last.force_axes and force.moment_axes == last.moment_axes:
            hit = self._last_selection
        else:
            hit = self._cached_selection(force)
        self._last_force, self._last_selection = force, hit
        self._last_wrench = np.ascontiguousarray(force.wrench, dtype=np.float64)
        return hit

    def _cached_selection(self, force: ForceTarget) -> tuple[np.ndarray, np.ndarray]:
        key = (np.asarray(force.task_rotation, dtype=float).tobytes(), tuple(force.force_axes), tuple(force.moment_axes))
        hit = self._selection_cache.get(key)
        if hit is None:
            omega, omega_bar = selection_matrices(force.task_rotation, force.force_axes, force.moment_axes)
            ix = np.ix_(self.axes, self.axes)
            hit = (np.ascontiguousarray(omega[ix]), np.ascontiguousarray(omega_bar[ix]))
            if len(self._selection_cache) > 64:
                self._selection_cache.clear()
            self._selection_cache[key] = hit
        return hit

    def _force_servo(self, force: ForceTarget, measured_wrench: np.ndarray, omega_bar: np.ndarray, dt: float, lam: np.ndarray) -> np.ndarray:
        """F_active of eq. 4.16: Omega-bar (F_d + k_pf (F_d - F) + k_if int (F_d - F)) (``servo``)
        or Lambda Omega-bar (k_pf (F_d - F) + k_if int (F_d - F)) + F_sensor (``printed``), with the
        integrator running only in contact and away from the impact transient (no windup)."""
        c, axes = self.config, self.axes
        wrench_d = np.asarray(force.wrench, dtype=float)[axes]
        measured = measured_wrench[axes]
        f_err = wrench_d - measured
        sel_measured = omega_bar.dot(measured)
        in_contact = math.sqrt(sel_measured.dot(sel_measured)) > c.contact_threshold
        if in_contact and float(np.abs(omega_bar.dot(f_err)).max()) < c.force_integral_limit:
            self.force_integral[axes] = np.clip(self.force_integral[axes] + c.force_ki * dt * f_err, -c.force_integral_limit, c.force_integral_limit)
        if c.force_law == "printed":
            return lam.dot(omega_bar.dot(c.force_kp * f_err + self.force_integral[axes])) + measured
        return omega_bar.dot(wrench_d + c.force_kp * f_err + self.force_integral[axes])

    def _task_inverse(self, lambda_inv: np.ndarray, jac: np.ndarray, ainv: np.ndarray) -> np.ndarray:
        """Lambda from Lambda^-1 (eq. 3.40) as :func:`task_inertia` computes it, fast when regular."""
        c = self.config
        lam = _fast_inverse(lambda_inv)
        trace = float(self._diagonal[len(lam)].dot(lam.reshape(-1)))
        if c.inertia_inverse == "plain":
            if not math.isfinite(trace):
                raise np.linalg.LinAlgError("Lambda^-1 is singular (inertia_inverse='plain')")
            return lam
        if 0.0 < trace < 1.0 / c.inverse_floor:
            return lam
        return task_inertia(jac, ainv, "robust", c.inverse_floor)[0]

    def compute(
        self,
        state: ModelState,
        target: MotionTarget,
        force: ForceTarget | None = None,
        measured_wrench: np.ndarray | None = None,
        extra_f_star: np.ndarray | None = None,
        null_torque: np.ndarray | None = None,
        dt: float = 0.001,
        out: ControlOutput | None = None,
    ) -> ControlOutput:
        """Joint torques for one control step (lean path; see :meth:`compute_reference`).

        Gamma = J^T Lambda (F* - Jdot qdot - J A^-1 Gamma_0) + J^T F_active + Gamma_0 + b + g,
        which is J^T F + N^T Gamma_0 (eq. 3.41, 3.44) with Jbar^T = Lambda J A^-1.

        Args:
            state: model quantities at the current (q, qdot).
            target: desired motion of the operational point.
            force: force-controlled axes and set-point; None for pure motion control.
            measured_wrench: wrench the tool applies to the environment (6,), from the F/T sensor.
            extra_f_star: added to F* (6,), e.g. the approach damping -Kd Xdot of eq. 4.18-4.19.
            null_torque: Gamma_0 additions (n,), e.g. obstacle torques of eq. 4.6; projected by N^T.
            dt: control period (s), for the force integrator.
            out: an output of an earlier ``compute`` of this controller, overwritten and returned
                (its arrays reused where they can be) instead of a new one, as the env's physics
                loop does.
        """
        if self._lean and self.backend == "numba":
            return self._compute_kernel(state, target, force, measured_wrench, extra_f_star, null_torque, dt, out)
        if self._lean:
            result = self._compute_numpy(state, target, force, measured_wrench, extra_f_star, null_torque, dt)
        else:
            result = self.compute_reference(state, target, force, measured_wrench, extra_f_star, null_torque, dt)
        if out is None:
            return result
        out.torque, out.f_star, out.null_torque, out.lam, out.error = result.torque, result.f_star, result.null_torque, result.lam, result.error
        return out

    def _compute_kernel(
        self,
        state: ModelState,
        target: MotionTarget,
        force: ForceTarget | None,
        measured_wrench: np.ndarray | None,
        extra_f_star: np.ndarray | None,
        null_torque: np.ndarray | None,
        dt: float,
        out: ControlOutput | None = None,
    ) -> ControlOutput:
        """:meth:`compute` in one call of the compiled :func:`~js10_env.control.kernels.osc_torque`,
        written into ``out``'s arrays (a new output if None)."""
        if force is not None and measured_wrench is None:
            raise InputError("measured_wrench is required with a force target")
        kp, kv, omega, omega_bar, wrench_d, integral, flags, params = self.kernel_inputs(force, dt)
        flags[1] = extra_f_star is not None
        flags[2] = null_torque is not None
        k, n = kp.shape[0], state.qd.shape[0]
        if out is None or out.lam.shape != (k, k) or out.torque.shape != (n,):
            out = ControlOutput(np.empty(n), np.empty(k), np.empty(n), np.empty((k, k)), np.empty(6))
        zeros = self._zeros6
        if self._osc_scratch.shape[0] != osc_scratch_size(n):
            self._osc_scratch = np.empty(osc_scratch_size(n))
        status = osc_torque(
            state.jacobian, state.mass_matrix_inv, state.mass_matrix, state.q, state.qd, state.position, state.rotation,
            state.twist, state.jdot_qdot, state.coriolis, state.gravity,
            target.position, target.rotation, target.velocity, target.acceleration,
            kp, kv, omega, omega_bar, wrench_d, zeros if measured_wrench is None else measured_wrench, integral,
            zeros if extra_f_star is None else extra_f_star, zeros if null_torque is None else null_torque, flags, params,
            out.torque, out.f_star, out.null_torque, out.lam, out.error, self._osc_scratch,
        )  # fmt: skip
        if status:
            raise np.linalg.LinAlgError("Lambda^-1 is singular (inertia_inverse='plain')")
        return out

    def _compute_numpy(
        self,
        state: ModelState,
        target: MotionTarget,
        force: ForceTarget | None,
        measured_wrench: np.ndarray | None,
        extra_f_star: np.ndarray | None,
        null_torque: np.ndarray | None,
        dt: float,
    ) -> ControlOutput:
        """:meth:`compute` with numpy calls (the path without numba)."""
        c = self.config
        if self._position_only:
            jac = state.jacobian[:3]
            err = state.position - target.position
            drive = target.acceleration[:3] - self._kv_k * (state.twist[:3] - target.velocity[:3]) - self._kp_k * err
            jdqd = state.jdot_qdot[:3]
            k = 3
        else:
            jac = state.jacobian
            err = np.empty(6)
            err[:3] = state.position - target.position
            err[3:] = pin.log3(state.rotation.dot(target.rotation.T))
            drive = target.acceleration - self._kv_k * (state.twist - target.velocity) - self._kp_k * err
            jdqd = state.jdot_qdot
            k = 6
        ainv = state.mass_matrix_inv
        jai = jac.dot(ainv)  # J A^-1, reused for Lambda and the null-space projection
        lam = self._task_inverse(jai.dot(jac.T), jac, ainv)
        active = None
        if force is not None:
            if measured_wrench is None:
                raise InputError("measured_wrench is required with a force target")
            omega, omega_bar = self._selection(force)
            drive = omega.dot(drive)
            if c.force_kv:
                drive = drive - c.force_kv * omega_bar.dot(state.twist[:k])
            active = self._force_servo(force, measured_wrench, omega_bar, dt, lam)
        if extra_f_star is not None:
            drive = drive + extra_f_star[:k]
        f_star = drive
        if c.compensate_coriolis:
            drive = drive - jdqd
            bias = state.coriolis + state.gravity
        else:
            bias = state.gravity
        n = state.qd.shape[0]
        if k < n or null_torque is not None:
            gamma0 = singularity_escape_torque(
                state.q, state.qd, state.mass_matrix, c.singularity_gain, c.singularity_threshold, c.null_space_dissipation, self._two_sided
            )
            if null_torque is not None:
                gamma0 = gamma0 + null_torque
            drive = drive - jai.dot(gamma0)
            if c.compensate_null_space_bias:
                tail = gamma0 + bias
            else:
                drive = drive + jai.dot(bias)
                tail = gamma0
        else:
            gamma0 = np.zeros(n)
            tail = bias
        task_force = lam.dot(drive)
        if active is not None:
            task_force = task_force + active
        torque = jac.T.dot(task_force) + tail
        if k == 3:
            err = np.concatenate((err, np.zeros(3)))
        return ControlOutput(torque, f_star, gamma0, lam, err)

    def compute_reference(
        self,
        state: ModelState,
        target: MotionTarget,
        force: ForceTarget | None = None,
        measured_wrench: np.ndarray | None = None,
        extra_f_star: np.ndarray | None = None,
        null_torque: np.ndarray | None = None,
        dt: float = 0.001,
    ) -> ControlOutput:
        """The same law as :meth:`compute`, equation by equation, for any axes and both
        orientation errors: F* (eq. 4.1), Lambda (3.40), Omega/Omega-bar (4.15-4.16), decoupling
        (3.44), N^T Gamma_0 (3.41, 4.3)."""
        c = self.config
        axes = self.axes
        err, jac_full, jdqd_full = self.task_error(state, target)
        vel_err = jac_full @ state.qd - target.velocity
        f_motion = motion_command(err, vel_err, target.acceleration, self.kp, self.kv)[axes]
        jac, jdqd = jac_full[axes], jdqd_full[axes]
        extra = np.zeros(len(axes)) if extra_f_star is None else np.asarray(extra_f_star)[axes]
        lam, _ = task_inertia(jac, state.mass_matrix_inv, c.inertia_inverse, c.inverse_floor)
        f_active = np.zeros(len(axes))
        if force is None:
            f_star = f_motion + extra
        else:
            if measured_wrench is None:
                raise InputError("measured_wrench is required with a force target")
            omega, omega_bar = selection_matrices(force.task_rotation, force.force_axes, force.moment_axes)
            omega, omega_bar = omega[np.ix_(axes, axes)], omega_bar[np.ix_(axes, axes)]
            # Motion on Omega; on Omega-bar only the damping (eq. 4.18) and -k_vf Xdot act through Lambda.
            f_star = omega @ f_motion + extra - c.force_kv * (omega_bar @ (jac @ state.qd))
            f_active = self._force_servo(force, measured_wrench, omega_bar, dt, lam)
        bias_terms = state.coriolis + state.gravity if c.compensate_coriolis else state.gravity
        task_accel = f_star - jdqd if c.compensate_coriolis else f_star
        f_task = lam @ task_accel + f_active  # F = Lambda F* + mu + p (eq. 3.44), mu and p via the bias below
        torque = jac.T @ f_task
        n = state.qd.shape[0]
        gamma0 = np.zeros(n)
        if len(axes) < n or null_torque is not None:
            gamma0 = singularity_escape_torque(
                state.q, state.qd, state.mass_matrix, c.singularity_gain, c.singularity_threshold, c.null_space_dissipation, self._two_sided
            )
            if null_torque is not None:
                gamma0 = gamma0 + null_torque
            jbar = dynamically_consistent_inverse(jac, state.mass_matrix_inv, lam)
            n_t = null_space_projector(jac, jbar)
            torque = torque + n_t @ gamma0
            # J^T Jbar^T (b + g) + N^T (b + g) = b + g: full compensation, or the task part only.
            torque = torque + (bias_terms if c.compensate_null_space_bias else jac.T @ (jbar.T @ bias_terms))
        else:
            torque = torque + bias_terms
        if len(axes) < 6:
            full = np.zeros(6)
            full[axes] = err[axes]
            err = full
        return ControlOutput(torque, f_star, gamma0, lam, err)
