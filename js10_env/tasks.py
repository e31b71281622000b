"""The four tasks (thesis chapter 5): reference, scene, metrics and reward terms of each.

A task never steps physics; :class:`js10_env.env.JS10Env` calls :meth:`Task.record`
once per policy step with the arrays of its physics steps (so impact peaks are taken at 1 kHz) and :meth:`Task.reward_terms` once
per policy step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from js10_env import _libm
from js10_env.arm import FLANGE_SITE, TOOL_TIP_SITE
from js10_env.control.osc import SphereObstacle
from js10_env.errors import ConfigError
from js10_env.plant import SurfaceFriction

R_TOOL_DOWN = np.diag([-1.0, 1.0, -1.0])
"""Tool pointing straight down (q5 = +90 deg family), the polishing orientation."""


def _smooth_phase(t: float, ramp: float) -> tuple[float, float, float]:
    """Phase s(t) with ds/dt ramping smoothly 0 -> 1 over ``ramp`` s (C2): returns s, ds, dds."""
    if ramp <= 0 or t >= ramp:
        return t - ramp / 2.0 if ramp > 0 else t, 1.0, 0.0
    if t <= 0:
        return 0.0, 0.0, 0.0
    x = t / ramp
    # ds/dt = 3x^2 - 2x^3 (smoothstep); s = ramp (x^3 - x^4/2)
    return ramp * (x**3 - 0.5 * x**4), 3 * x * x - 2 * x**3, (6 * x - 6 * x * x) / ramp


def _smooth_phase_batch(t: np.ndarray, ramp: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_smooth_phase` for an array of times."""
    if ramp <= 0:
        return t.copy(), np.ones_like(t), np.zeros_like(t)
    x = np.clip(t / ramp, 0.0, 1.0)
    inside = t < ramp
    s = np.where(inside, ramp * (x**3 - 0.5 * x**4), t - ramp / 2.0)
    ds = np.where(inside, 3 * x * x - 2 * x**3, 1.0)
    dds = np.where(inside, (6 * x - 6 * x * x) / ramp, 0.0)
    return s, ds, dds


@dataclass
class Circle:
    """A horizontal circle X_d(t) with a smooth start (thesis 5.1, 5.3)."""

    center: np.ndarray
    radius: float
    period: float
    start_angle: float = 0.0
    ramp: float = 0.5
    t0: float = 0.0

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, ds, dds = _smooth_phase(t - self.t0, self.ramp)
        w = 2 * math.pi / self.period
        a = self.start_angle + w * s
        c, sn = math.cos(a), math.sin(a)
        r = self.radius
        pos = self.center + np.array([r * c, r * sn, 0.0])
        vel = np.array([-r * sn * w * ds, r * c * w * ds, 0.0])
        acc = np.array([-r * c * (w * ds) ** 2 - r * sn * w * dds, -r * sn * (w * ds) ** 2 + r * c * w * dds, 0.0])
        return pos, vel, acc

    def at_batch(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`at` for an array of times: positions, velocities, accelerations (m, 3)."""
        s, ds, dds = _smooth_phase_batch(np.asarray(t, dtype=float) - self.t0, self.ramp)
        w = 2 * math.pi / self.period
        a = self.start_angle + w * s
        c, sn = _libm.cos(a), _libm.sin(a)
        r = self.radius
        m = len(s)
        pos = np.empty((m, 3))
        pos[:, 0] = self.center[0] + r * c
        pos[:, 1] = self.center[1] + r * sn
        pos[:, 2] = self.center[2]
        wd = w * ds
        vel = np.zeros((m, 3))
        vel[:, 0] = -r * sn * wd
        vel[:, 1] = r * c * wd
        acc = np.zeros((m, 3))
        acc[:, 0] = -r * c * wd * wd - r * sn * w * dds
        acc[:, 1] = -r * sn * wd * wd + r * c * w * dds
        return pos, vel, acc


@dataclass
class PhysicsBatch:
    """What the env measured over the physics steps of one policy step (arrays of length m).

    The pose errors are of the state at the start of each physics step against the reference at
    that time; forces and contacts are measured after the step, at ``time``.
    """

    time: np.ndarray
    """Simulation time at the end of each physics step (s)."""
    position_error: np.ndarray
    """Operational-point position error (m; Polishing: in the surface plane)."""
    orientation_error: np.ndarray
    """Rotation-vector error norm (rad; zeros for position tasks)."""
    effort: np.ndarray
    """sum_i (tau_i / tau_max_i)^2 of the applied torques."""
    peak_torque: np.ndarray
    """max_i |tau_i| of the applied torques (N m)."""
    torque_demand: np.ndarray
    """max_i |tau_i| / tau_max_i of the commanded torques before the actuator limits (>= 1: a
    joint is at its limit, the commanded torque was clipped)."""
    speed: np.ndarray
    """Operational-point speed (m/s)."""
    normal_force: np.ndarray
    """True normal contact force of the workpiece on the tool (N; zeros without a workpiece)."""
    obstacle_contact: np.ndarray
    """Whether any arm geometry touches the obstacle."""


try:  # numpy's LAPACK gufunc without np.linalg.svd's wrapper (its errstate context): half the cost for 3 x 6
    from numpy.linalg import _umath_linalg

    def _singular_values(matrix: np.ndarray) -> np.ndarray:
        """Singular values of ``matrix``, descending (np.linalg.svd's, compute_uv=False, from the same
        LAPACK call); where they are not finite, np.linalg.svd itself, which raises as it always did."""
        sigma = _umath_linalg.svd(matrix, signature="d->d")
        return sigma if math.isfinite(float(sigma.sum())) else np.linalg.svd(matrix, compute_uv=False)
except ImportError:  # pragma: no cover - a numpy without the private module

    def _singular_values(matrix: np.ndarray) -> np.ndarray:
        return np.linalg.svd(matrix, compute_uv=False)


def _norm(x: np.ndarray) -> float:
    """|x| of a 1-D float64 array: np.linalg.norm's own arithmetic (sqrt(x . x)) without its wrapper."""
    return math.sqrt(float(x.dot(x)))


class Task:
    """Base class: what every task defines. Subclasses set the class attributes."""

    name: str = ""
    frame: str = TOOL_TIP_SITE
    task_axes: tuple[int, ...] = (0, 1, 2)
    motion_axes: tuple[int, ...] = (0, 1, 2)
    """Axes the policy offsets and stiffens (task axes minus force-controlled ones)."""
    duration: float = 5.0
    thesis_figure: str = ""

    def __init__(self, thesis_setting: bool = False) -> None:
        self.thesis_setting = thesis_setting
        self.rotation = np.eye(3)
        self.q_seed = np.zeros(6)

    # --- scene and episode
    def scene_xml(self) -> str:
        return ""

    def surface_friction(self) -> SurfaceFriction | None:
        """Friction the plant applies between the pad and a workpiece (None: no workpiece)."""
        return None

    def reset(self, rng: np.random.Generator) -> None:
        """Draw this episode's setting (or the thesis's exact one)."""

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def reference_batch(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`reference` at an array of times, as (m, 3) arrays (override for speed)."""
        rows = [self.reference(float(ti)) for ti in t]
        return tuple(np.array([r[i] for r in rows]) for i in range(3))  # type: ignore[return-value]

    def start_position(self) -> np.ndarray:
        return self.reference(0.0)[0]

    # --- per-step bookkeeping
    def reset_metrics(self) -> None:
        self.sq_pos_err = 0.0
        self.max_pos_err = 0.0
        self.sq_ori_err = 0.0
        self.effort = 0.0
        self.n_steps = 0

    def record(self, env: object, batch: PhysicsBatch) -> None:
        """Accumulate the metrics over one policy step's physics steps (all at the physics rate)."""
        pe = batch.position_error
        self.sq_pos_err += float(pe.dot(pe))
        self.max_pos_err = max(self.max_pos_err, float(pe.max()))
        self.sq_ori_err += float(batch.orientation_error.dot(batch.orientation_error))
        self.effort += float(batch.effort.sum())
        self.n_steps += len(pe)

    def task_distance(self, env: object) -> float:
        return 0.0

    def reward_term_names(self) -> tuple[str, ...]:
        """The keys of :meth:`reward_terms` (``info["reward_<name>"]``; the env's ``reward_weights``)."""
        return ("tracking", "effort")

    def reward_terms(self, env: object, pos_err: float, ori_err: float, effort: float) -> dict[str, float]:
        return {
            "tracking": -min(pos_err / 0.01, 10.0) * 0.1,
            "effort": -1e-3 * effort,
        }

    def is_success(self, env: object) -> bool:
        return False

    def metrics(self, env: object) -> dict[str, float]:
        n = max(self.n_steps, 1)
        return {
            "position_rmse_mm": 1e3 * math.sqrt(self.sq_pos_err / n),
            "position_max_error_mm": 1e3 * self.max_pos_err,
            "torque_effort": self.effort / n,
        }


class FreeMotionTask(Task):
    """Thesis 5.1: the tool tracks a horizontal circle; 3 position axes (r = 0.2 m, Fig. 5.1-5.5)
    or 6 axes with the orientation held parallel to the base frame (r = 0.3 m, Fig. 5.6-5.7)."""

    name = "FreeMotion"
    duration = 5.0
    thesis_figure = "Fig. 5.1-5.7"

    def __init__(self, thesis_setting: bool = False, task_dof: int = 3) -> None:
        super().__init__(thesis_setting)
        if task_dof not in (3, 6):
            raise ConfigError(f"task_dof must be 3 or 6, got {task_dof!r}")
        self.task_dof = task_dof
        if task_dof == 3:
            self.task_axes = self.motion_axes = (0, 1, 2)
            self.nominal = Circle(np.array([0.85, 0.0, 0.9]), 0.2, 4.0)
            self.q_seed = np.radians([0.0, -30.0, 30.0, 0.0, -60.0, 0.0])
        else:
            self.task_axes = self.motion_axes = (0, 1, 2, 3, 4, 5)
            self.nominal = Circle(np.array([0.8, 0.0, 1.3]), 0.3, 4.0)
            self.q_seed = np.radians([0.0, -40.0, 80.0, 0.0, -40.0, 0.0])
        self.circle = self.nominal

    def reset(self, rng: np.random.Generator) -> None:
        n = self.nominal
        if self.thesis_setting:
            self.circle = Circle(n.center.copy(), n.radius, n.period)
            return
        self.circle = Circle(
            n.center + rng.uniform(-0.03, 0.03, 3),
            n.radius * rng.uniform(0.9, 1.1),
            n.period * rng.uniform(0.85, 1.15),
            start_angle=float(rng.uniform(-0.3, 0.3)),
        )

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.circle.at(t)

    def reference_batch(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.circle.at_batch(t)

    def reward_term_names(self) -> tuple[str, ...]:
        return (*super().reward_term_names(), "orientation") if self.task_dof == 6 else super().reward_term_names()

    def reward_terms(self, env: object, pos_err: float, ori_err: float, effort: float) -> dict[str, float]:
        terms = super().reward_terms(env, pos_err, ori_err, effort)
        if self.task_dof == 6:
            terms["orientation"] = -min(ori_err / 0.02, 10.0) * 0.05
        return terms

    def is_success(self, env: object) -> bool:
        return self.n_steps > 0 and math.sqrt(self.sq_pos_err / self.n_steps) < 0.005

    def metrics(self, env: object) -> dict[str, float]:
        out = super().metrics(env)
        if self.task_dof == 6:
            out["orientation_rmse_deg"] = math.degrees(math.sqrt(self.sq_ori_err / max(self.n_steps, 1)))
        return out


class SingularApproachTask(Task):
    """Thesis 5.2 (Fig. 5.8-5.14): a step command to the near-singular flange target
    (0.125, 0, 1.86) m, 10 deg from the elbow lock with d1 = 0.49; 3 position axes, so the
    three wrist DOF are redundant and only the null-space law (eq. 4.3) governs them."""

    name = "SingularApproach"
    frame = FLANGE_SITE
    duration = 3.0
    thesis_figure = "Fig. 5.8-5.14"
    settle_tolerance = 0.005

    def __init__(self, thesis_setting: bool = False) -> None:
        super().__init__(thesis_setting)
        self.nominal_target = np.array([0.125, 0.0, 1.86])
        self.nominal_start = np.array([0.55, 0.0, 1.35])
        self.q_seed = np.radians([0.0, -60.0, 100.0, 0.0, -30.0, 0.0])
        self.target = self.nominal_target.copy()
        self.start = self.nominal_start.copy()

    def reset(self, rng: np.random.Generator) -> None:
        if self.thesis_setting:
            self.target, self.start = self.nominal_target.copy(), self.nominal_start.copy()
            return
        self.target = self.nominal_target + np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.0)])
        self.start = self.nominal_start + rng.uniform(-0.05, 0.05, 3)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zero = np.zeros(3)
        return (self.start.copy() if t < 0 else self.target), zero, zero

    def reference_batch(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        m = len(t)
        pos = np.where(np.asarray(t)[:, None] < 0, self.start, self.target)
        return pos, np.zeros((m, 3)), np.zeros((m, 3))

    def start_position(self) -> np.ndarray:
        return self.start

    def reset_metrics(self) -> None:
        super().reset_metrics()
        self.settle_time = math.inf
        self.peak_torque = 0.0
        self.min_sigma = math.inf
        self.after_settle_sq_speed = 0.0
        self.after_settle_n = 0
        self.final_error = math.inf
        self.start_q = None
        self.step_overload = 0.0

    def record(self, env: object, batch: PhysicsBatch) -> None:
        super().record(env, batch)
        pe = batch.position_error
        self.final_error = float(pe[-1])
        settled = pe <= self.settle_tolerance
        violations = np.flatnonzero(~settled)
        if violations.size:
            j = int(violations[-1])
            self.settle_time = float(batch.time[j + 1]) if j + 1 < len(pe) else math.inf
        elif math.isinf(self.settle_time):
            self.settle_time = float(batch.time[0])
        self.peak_torque = max(self.peak_torque, float(batch.peak_torque.max()))
        # torque demand above 90 % of the limit, in tenths, log-compressed (graded at any overload);
        # none above 90 % (the common step): every log1p is of 0.0, and the mean exactly 0.0
        demand = batch.torque_demand
        self.step_overload = float(_libm.log1p(np.maximum(demand - 0.9, 0.0) / 0.1).mean()) if not float(demand.max()) <= 0.9 else 0.0
        speed = batch.speed[settled]
        self.after_settle_sq_speed += float(speed.dot(speed))
        self.after_settle_n += int(settled.sum())

    def policy_update(self, env: object) -> None:
        sigma = _singular_values(env.state.jacobian[:3])  # type: ignore[attr-defined]
        self.min_sigma = min(self.min_sigma, float(sigma[-1]))

    def task_distance(self, env: object) -> float:
        return _norm(env.state.position - self.target)  # type: ignore[attr-defined]

    def reward_term_names(self) -> tuple[str, ...]:
        return ("tracking", "settled_motion", "saturation", "effort")

    def reward_terms(self, env: object, pos_err: float, ori_err: float, effort: float) -> dict[str, float]:
        speed = _norm(env.state.twist[:3])  # type: ignore[attr-defined]
        near = pos_err < 0.02
        return {
            "tracking": -min(pos_err / 0.05, 10.0) * 0.1,
            "settled_motion": -(min(speed / 0.05, 10.0) * 0.05 if near else 0.0),
            # the peak-torque metric: torque demand above 90 % of a joint's limit (docs/environments.md, "Reward")
            "saturation": -2.0 * self.step_overload,
            "effort": -1e-3 * effort,
        }

    def is_success(self, env: object) -> bool:
        return not math.isinf(self.settle_time)

    def metrics(self, env: object) -> dict[str, float]:
        settled = not math.isinf(self.settle_time)
        q = env.plant.data.qpos  # type: ignore[attr-defined]
        drift = float(np.max(np.abs(q[3:] - env.q_start[3:])))  # type: ignore[attr-defined]
        return {
            "final_error_mm": 1e3 * self.final_error,
            "settled": float(settled),
            "settling_time_s": self.settle_time if settled else self.duration,
            "residual_speed_mm_s": 1e3 * math.sqrt(self.after_settle_sq_speed / self.after_settle_n) if self.after_settle_n else math.nan,
            "peak_torque_Nm": self.peak_torque,
            "min_singular_value": self.min_sigma,
            "wrist_drift_deg": math.degrees(drift),
        }


@dataclass(frozen=True)
class CirclingSetting:
    """The ranges of ObstacleCircling's randomized setting (``-v1``; ``-v0`` keeps its own draw).

    Each reset draws, in this order: the circle centre, the nominal (0.85, 0, 0.9) m plus a
    uniform offset within +-``circle_center`` per axis; the radius, 0.2 m times
    uniform(``circle_radius_scale``); the period, 4 s times uniform(``circle_period_scale``); the
    obstacle centre, the drawn circle's centre plus uniform(``obstacle_low``, ``obstacle_high``)
    per axis. The obstacle is placed relative to the circle because the relative placement is
    what decides whether the redundancy can keep the forearm clear
    (``benchmarks/obstacle_feasibility.py``, docs/obstacle.md). Its radius is the thesis's 0.08 m.
    """

    circle_center: tuple[float, float, float] = (0.02, 0.02, 0.02)
    """Half-widths (m, >= 0) of the circle centre's uniform offset from (0.85, 0, 0.9)."""
    circle_radius_scale: tuple[float, float] = (0.95, 1.05)
    """(min, max) factor on the 0.2 m radius, within [0.5, 1.5]."""
    circle_period_scale: tuple[float, float] = (0.9, 1.1)
    """(min, max) factor on the 4 s period, within [0.5, 2]."""
    obstacle_low: tuple[float, float, float] = (-0.03, 0.14, -0.34)
    """Lowest obstacle centre minus circle centre (m), per axis."""
    obstacle_high: tuple[float, float, float] = (0.01, 0.18, -0.30)
    """Highest obstacle centre minus circle centre (m), per axis, >= ``obstacle_low``."""
    start_angle: tuple[float, float] | None = None
    """(min, max) of the angle (deg, within [-360, 360]) on the circle where the tool starts, drawn
    last; None: 0, the thesis's start, with no draw (``-v1``). ``-v2`` starts at -60..-30 deg, so
    that the forearm's closest approach to the sphere is the sweep, not the start (docs/obstacle.md)."""

    def __post_init__(self) -> None:
        _triple("circle_center", self.circle_center, 0.0, 0.1)
        _pair("circle_radius_scale", self.circle_radius_scale, 0.5, 1.5)
        _pair("circle_period_scale", self.circle_period_scale, 0.5, 2.0)
        _triple("obstacle_low", self.obstacle_low, -0.5, 0.5)
        _triple("obstacle_high", self.obstacle_high, -0.5, 0.5)
        if any(lo > hi for lo, hi in zip(self.obstacle_low, self.obstacle_high, strict=True)):
            raise ConfigError(f"obstacle_low must be <= obstacle_high per axis, got {self.obstacle_low!r} and {self.obstacle_high!r}")
        if self.start_angle is not None:
            _pair("start_angle", self.start_angle, -360.0, 360.0)


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _triple(name: str, value: object, low: float, high: float) -> None:
    if not (isinstance(value, (tuple, list)) and len(value) == 3 and all(_is_number(v) and low <= v <= high for v in value)):
        raise ConfigError(f"{name} must be three numbers within [{low:g}, {high:g}], got {value!r}")


def _pair(name: str, value: object, low: float, high: float) -> None:
    ok = isinstance(value, (tuple, list)) and len(value) == 2 and all(_is_number(v) and low <= v <= high for v in value)
    if not ok or value[0] > value[1]:  # type: ignore[index]
        raise ConfigError(f"{name} must be (min, max) with {low:g} <= min <= max <= {high:g}, got {value!r}")


CIRCLING_V1 = CirclingSetting()
"""The ``-v1`` setting (docs/obstacle.md gives the measurement behind each range)."""
CIRCLING_V2 = CirclingSetting(start_angle=(-60.0, -30.0))
"""The ``-v2`` setting: ``-v1``'s ranges, and the start drawn at -60..-30 deg on the circle, where no
controller is closest to the sphere at the start (docs/obstacle.md)."""


def circling_setting(value: object) -> CirclingSetting | None:
    """``EnvConfig.circling_setting`` resolved: None for the v0 draw (None or ``"v0"``), the
    :data:`CIRCLING_V1` setting for ``"v1"``, :data:`CIRCLING_V2` for ``"v2"``, or the
    :class:`CirclingSetting` given."""
    if value is None or value == "v0":
        return None
    if value == "v1":
        return CIRCLING_V1
    if value == "v2":
        return CIRCLING_V2
    if isinstance(value, CirclingSetting):
        return value
    raise ConfigError(f"circling_setting must be None, 'v0', 'v1', 'v2' or a CirclingSetting, got {value!r}")


def check_clearance_reward_distance(value: object) -> None:
    """Refuse a ``clearance_reward_distance`` (m) that is not None or a number in (0.03, 1]."""
    if value is not None and not (isinstance(value, (int, float)) and not isinstance(value, bool) and 0.03 < value <= 1.0):
        raise ConfigError(f"clearance_reward_distance must be a number in (0.03, 1] m or None, got {value!r}")


class ObstacleCirclingTask(Task):
    """Thesis 5.3 (Fig. 5.15-5.16): the tool circles (3 position axes) beside a sphere placed
    where the forearm would sweep through it; only the redundancy can keep the links clear."""

    name = "ObstacleCircling"
    duration = 5.0
    thesis_figure = "Fig. 5.15-5.16"

    def __init__(self, thesis_setting: bool = False, setting: CirclingSetting | None = None, clearance_reward_distance: float | None = None) -> None:
        super().__init__(thesis_setting)
        if setting is not None and not isinstance(setting, CirclingSetting):
            raise ConfigError(f"setting must be a CirclingSetting or None, got {setting!r}")
        self.setting = setting
        """The randomized setting's ranges (None: the v0 draw)."""
        check_clearance_reward_distance(clearance_reward_distance)
        self.clearance_reward_distance = clearance_reward_distance
        """d of the ``clearance_margin`` reward term (m; None: no such term), ``EnvConfig.clearance_reward_distance``."""
        self.nominal = Circle(np.array([0.85, 0.0, 0.9]), 0.2, 4.0)
        self.nominal_obstacle = SphereObstacle((0.84, 0.12, 0.58), 0.08)
        self.q_seed = np.radians([0.0, -30.0, 30.0, 0.0, -60.0, 0.0])
        self.circle = self.nominal
        self.obstacle = self.nominal_obstacle

    def scene_xml(self) -> str:
        r = self.nominal_obstacle.radius
        return (
            '<body name="obstacle" mocap="true" pos="0.84 0.12 0.58">'
            f'<geom name="obstacle" type="sphere" size="{r}" rgba="0.8 0.1 0.1 0.6" contype="0" conaffinity="1"/></body>'
        )

    def reset(self, rng: np.random.Generator) -> None:
        n = self.nominal
        if self.thesis_setting:
            self.circle, self.obstacle = Circle(n.center.copy(), n.radius, n.period), self.nominal_obstacle
            return
        if self.setting is not None:
            self._draw(rng, self.setting)
            return
        self.circle = Circle(n.center + rng.uniform(-0.02, 0.02, 3), n.radius * rng.uniform(0.95, 1.05), n.period * rng.uniform(0.9, 1.1))
        c = np.array(self.nominal_obstacle.center) + rng.uniform(-0.02, 0.02, 3)
        self.obstacle = SphereObstacle(tuple(c), self.nominal_obstacle.radius)

    def _draw(self, rng: np.random.Generator, setting: CirclingSetting) -> None:
        """One setting from ``setting``'s ranges (:class:`CirclingSetting`, in its order)."""
        n = self.nominal
        center = n.center + rng.uniform(-1.0, 1.0, 3) * np.asarray(setting.circle_center)
        radius = n.radius * rng.uniform(*setting.circle_radius_scale)
        period = n.period * rng.uniform(*setting.circle_period_scale)
        low, high = np.asarray(setting.obstacle_low), np.asarray(setting.obstacle_high)
        self.obstacle = SphereObstacle(tuple(center + low + rng.uniform(0.0, 1.0, 3) * (high - low)), self.nominal_obstacle.radius)
        start = 0.0 if setting.start_angle is None else math.radians(rng.uniform(*setting.start_angle))
        self.circle = Circle(center, radius, period, start_angle=start)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.circle.at(t)

    def reference_batch(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.circle.at_batch(t)

    def reset_metrics(self) -> None:
        super().reset_metrics()
        self.min_clearance = math.inf
        self._margin_step = 0.0
        self.collisions = 0
        self._in_collision = False

    def record(self, env: object, batch: PhysicsBatch) -> None:
        super().record(env, batch)
        touching = batch.obstacle_contact
        if not (self._in_collision or touching.any()):  # no contact before or in this step: no new one
            return
        previous = np.concatenate(([self._in_collision], touching[:-1]))
        self.collisions += int(np.count_nonzero(touching & ~previous))
        self._in_collision = bool(touching[-1])

    def policy_update(self, env: object) -> None:
        before = self.min_clearance
        self.min_clearance = min(before, env.last_clearance)  # type: ignore[attr-defined]
        d = self.clearance_reward_distance
        if d is not None:  # the clearance_margin term pays each step's growth of the worst shortfall below d
            self._margin_step = max(0.0, d - self.min_clearance) / d - max(0.0, d - before) / d

    def task_distance(self, env: object) -> float:
        return env.last_clearance  # type: ignore[attr-defined]  # the env computes it once per env step

    def reward_term_names(self) -> tuple[str, ...]:
        margin = ("clearance_margin",) if self.clearance_reward_distance is not None else ()
        return (*super().reward_term_names(), "clearance", *margin)

    def reward_terms(self, env: object, pos_err: float, ori_err: float, effort: float) -> dict[str, float]:
        terms = super().reward_terms(env, pos_err, ori_err, effort)
        clearance = env.last_clearance  # type: ignore[attr-defined]
        terms["clearance"] = -1.0 if clearance < 0.03 else 0.0
        if self.clearance_reward_distance is not None:
            terms["clearance_margin"] = -self._margin_step
        return terms

    def is_success(self, env: object) -> bool:
        return self.collisions == 0 and self.n_steps > 0 and math.sqrt(self.sq_pos_err / self.n_steps) < 0.01

    def metrics(self, env: object) -> dict[str, float]:
        out = super().metrics(env)
        out["min_clearance_mm"] = 1e3 * self.min_clearance
        out["collision_count"] = float(self.collisions)
        return out


class PolishingTask(Task):
    """Thesis 5.4-5.5 (Fig. 5.17-5.23): approach a rigid workpiece from 0.3 m under a -5 N
    normal-force command, make contact, hold -5 N along the normal (Omega-bar) while the tool
    tracks a circle on the surface with its orientation held (Omega)."""

    name = "Polishing"
    task_axes = (0, 1, 2, 3, 4, 5)
    motion_axes = (0, 1, 3, 4, 5)
    duration = 6.0
    thesis_figure = "Fig. 5.17-5.23"
    impact_window = 0.2
    rebound_delay = 0.01
    """The rebound peak is the largest normal force 10-200 ms after first contact."""
    contact_force_threshold = 0.5

    def __init__(self, thesis_setting: bool = False, force_setpoint: float = -5.0, approach_height: float = 0.3) -> None:
        super().__init__(thesis_setting)
        if not (math.isfinite(force_setpoint) and -50.0 <= force_setpoint < 0.0):
            raise ConfigError(f"force_setpoint must be in [-50, 0) N (pressing down), got {force_setpoint!r}")
        if not (0.02 <= approach_height <= 0.5):
            raise ConfigError(f"approach_height must be in [0.02, 0.5] m, got {approach_height!r}")
        self.rotation = R_TOOL_DOWN
        self.friction = 0.3
        self.force_setpoint = force_setpoint
        self.approach_height = approach_height
        self.nominal_surface = 0.5
        self.nominal_center = np.array([0.85, 0.0])
        self.q_seed = np.radians([0.0, -20.0, 110.0, 0.0, 80.0, 0.0])
        self.surface_z = self.nominal_surface
        self.center = self.nominal_center.copy()
        self.path = Circle(np.array([0.85, 0.0, 0.5]), 0.08, 4.0, t0=1.5, ramp=0.5)

    def scene_xml(self) -> str:
        # Top face at z = surface height; mocap so that the height can change per episode.
        return (
            '<body name="workpiece" mocap="true" pos="0.85 0 0.45">'
            '<geom name="workpiece" type="box" size="0.25 0.25 0.05" rgba="0.55 0.5 0.45 1" '
            'contype="0" conaffinity="1" condim="1" priority="1" solref="0.005 1" solimp="0.95 0.99 0.001 0.5 2"/>'
            "</body>"
        )

    def surface_friction(self) -> SurfaceFriction | None:
        # Frictionless in MuJoCo's solver (condim 1); the plant applies Coulomb friction (mu 0.3).
        return SurfaceFriction("workpiece", mu=self.friction)

    def reset(self, rng: np.random.Generator) -> None:
        if self.thesis_setting:
            self.surface_z, self.center = self.nominal_surface, self.nominal_center.copy()
        else:
            self.surface_z = self.nominal_surface + float(rng.uniform(-0.03, 0.03))
            self.center = self.nominal_center + rng.uniform(-0.03, 0.03, 2)
        self.path = Circle(np.array([self.center[0], self.center[1], self.surface_z]), 0.08, 4.0, start_angle=0.0, t0=1.5, ramp=0.5)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Before the path starts (t0) it holds its first point.
        return self.path.at(t)

    def reference_batch(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.path.at_batch(t)

    def start_position(self) -> np.ndarray:
        p = self.path.at(0.0)[0].copy()
        p[2] = self.surface_z + self.approach_height
        return p

    def reset_metrics(self) -> None:
        super().reset_metrics()
        self.first_contact = math.inf
        self.impact_peak = 0.0
        self.rebound_peak = 0.0
        self.sq_force_err = 0.0
        self.n_force = 0
        self.n_lost = 0
        self.sq_path_err = 0.0
        self.n_path = 0
        self.peak_force = 0.0
        self._last_gap = self.approach_height

    def record(self, env: object, batch: PhysicsBatch) -> None:
        self.effort += float(batch.effort.sum())
        self.sq_ori_err += float(batch.orientation_error.dot(batch.orientation_error))
        self.n_steps += len(batch.time)
        t, fn = batch.time, batch.normal_force
        self.peak_force = max(self.peak_force, float(fn.max()))
        if math.isinf(self.first_contact):
            touching = np.flatnonzero(fn > self.contact_force_threshold)
            if not touching.size:
                return
            self.first_contact = float(t[touching[0]])
        if t[0] - self.first_contact > self.impact_window and t[0] >= self.path.t0:
            self._record_held(fn, batch.position_error)  # the whole step after the impact window, on the path
            return
        after = t >= self.first_contact
        window = after & (t - self.first_contact <= self.impact_window)
        if window.any():
            self.impact_peak = max(self.impact_peak, float(fn[window].max()))
            rebound = window & (t - self.first_contact > self.rebound_delay)
            if rebound.any():
                self.rebound_peak = max(self.rebound_peak, float(fn[rebound].max()))
        held = after & ~window
        err = fn[held] - abs(self.force_setpoint)
        self.sq_force_err += float(err.dot(err))
        self.n_force += int(held.sum())
        self.n_lost += int(np.count_nonzero(fn[held] <= 0.0))  # no normal force at all: contact lost
        on_path = after & (t >= self.path.t0)
        pe = batch.position_error[on_path]
        self.sq_path_err += float(pe.dot(pe))
        self.n_path += int(on_path.sum())

    def _record_held(self, fn: np.ndarray, position_error: np.ndarray) -> None:
        """:meth:`record`'s sums for a policy step whose every physics step is past the impact
        window and on the path (held and on_path all true, window all false; t rises, so the
        first step decides): the same sums over the same values, without the masks."""
        err = fn - abs(self.force_setpoint)
        self.sq_force_err += float(err.dot(err))
        self.n_force += len(fn)
        self.n_lost += int(np.count_nonzero(fn <= 0.0))
        self.sq_path_err += float(position_error.dot(position_error))
        self.n_path += len(fn)

    def task_distance(self, env: object) -> float:
        return float(env.state.position[2] - self.surface_z)  # type: ignore[attr-defined]

    def reward_term_names(self) -> tuple[str, ...]:
        return ("path", "orientation", "force", "impact", "approach_time", "approach_progress", "effort")

    def reward_terms(self, env: object, pos_err: float, ori_err: float, effort: float) -> dict[str, float]:
        in_contact = not math.isinf(self.first_contact)
        fn = env.step_force_mean  # type: ignore[attr-defined]
        peak = env.step_force_peak  # type: ignore[attr-defined]
        gap = max(self.task_distance(env), 0.0)
        # Potential-based shaping (Phi = -10 gap): dense credit for closing the gap, no change of
        # the optimal policy; its sum over an approach is 10 x the start gap whatever the speed.
        progress = 10.0 * (self._last_gap - gap)
        self._last_gap = gap
        # The impact term, as the impact metric, covers the approach and the impact window after
        # first contact; after it the force term alone regulates (an impact term there would
        # charge every force peak above the set-point and teach the policy to press too lightly).
        impact_phase = not in_contact or env.time - env.dt < self.first_contact + self.impact_window  # type: ignore[attr-defined]
        return {
            "path": -min(pos_err / 0.01, 10.0) * 0.1 if env.time >= self.path.t0 else 0.0,  # type: ignore[attr-defined]
            "orientation": -min(ori_err / 0.02, 10.0) * 0.05,
            "force": -min(abs(fn - abs(self.force_setpoint)) / 5.0, 4.0) * 0.25 if in_contact else 0.0,
            "impact": -min(max(peak - abs(self.force_setpoint), 0.0), 2000.0) / 5.0 if impact_phase else 0.0,
            "approach_time": 0.0 if in_contact else -0.1,
            "approach_progress": progress,
            "effort": -1e-3 * effort,
        }

    def is_success(self, env: object) -> bool:
        return self.n_force > 0 and math.sqrt(self.sq_force_err / self.n_force) < 0.5

    def metrics(self, env: object) -> dict[str, float]:
        contact = not math.isinf(self.first_contact)
        n_f = max(self.n_force, 1)
        return {
            "impact_peak_N": self.impact_peak if contact else math.nan,
            "rebound_peak_N": self.rebound_peak if contact else math.nan,
            "peak_force_N": self.peak_force,
            "force_rmse_N": math.sqrt(self.sq_force_err / n_f) if self.n_force else math.nan,
            "path_rmse_mm": 1e3 * math.sqrt(self.sq_path_err / self.n_path) if self.n_path else math.nan,
            "time_to_contact_s": self.first_contact if contact else math.nan,
            "contact_lost_fraction": self.n_lost / n_f if self.n_force else math.nan,
            "orientation_rmse_deg": math.degrees(math.sqrt(self.sq_ori_err / max(self.n_steps, 1))),
            "torque_effort": self.effort / max(self.n_steps, 1),
        }


TASKS: dict[str, type[Task]] = {
    "FreeMotion": FreeMotionTask,
    "SingularApproach": SingularApproachTask,
    "ObstacleCircling": ObstacleCirclingTask,
    "Polishing": PolishingTask,
}
