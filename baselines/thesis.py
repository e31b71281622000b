"""The thesis controller (chapter 4) as policies on the environments' own action space.

A thesis policy plays the analytic OSC as the thesis ran it: zero set-point offsets (the
reference itself), fixed gains, and for Polishing the approach damping of eq. 4.18-4.19. The
variant's ``env_kwargs`` choose the controller laws the thesis compares (no null-space torque vs
eq. 4.3, avoidance off vs on). Gains are in physical units and mapped onto the env's action
scaling by :func:`thesis_action`; see docs/baselines.md for how they were chosen.

Beyond the thesis, the **servo tier** (:class:`ServoVariant`): the shipped ``-v1`` policies' own
controller and plant settings (the thesis action as the residual base, the integral servos on the
set-point) with a zero residual, i.e. those policies with their network switched off. It is what
the learned part of a ``-v1`` policy is measured against beside the thesis controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import gymnasium as gym
import numpy as np

from js10_env.errors import ConfigError


def thesis_action(
    env: gym.Env, kp: float, damping_ratio: float = 1.0, kd_approach: float = 0.0, kd_contact: float = 0.0, approach_threshold: float | None = None
) -> np.ndarray:
    """The env action for zero offsets, stiffness ``kp`` (1/s^2) on every motion axis, damping
    ratio ``damping_ratio``, and for Polishing the eq. 4.19 gain ``kd_approach`` with its
    threshold ``approach_threshold`` (m) and the after-impact gain ``kd_contact`` (1/s)
    (:meth:`js10_env.env.JS10Env.action_for`). Values outside the env's ranges raise
    ConfigError. Not for an env in residual mode."""
    u = env.unwrapped
    if getattr(u, "residual_base", None) is not None:
        raise ConfigError("thesis_action needs an env without residual_base (its actions are residuals)")
    return u.action_for(kp, damping_ratio, kd_approach, kd_contact, approach_threshold)


_GAIN_NAMES: tuple[str, ...] = ("kp", "damping_ratio", "kd_approach", "kd_contact", "approach_threshold")
"""The keyword arguments of :func:`thesis_action` after ``env``."""


class ThesisPolicy:
    """A fixed-gain thesis controller with Stable-Baselines3's ``predict`` signature."""

    def __init__(
        self, env: gym.Env, kp: float, damping_ratio: float = 1.0, kd_approach: float = 0.0, kd_contact: float = 0.0, approach_threshold: float | None = None
    ) -> None:
        self.action = thesis_action(env, kp, damping_ratio, kd_approach, kd_contact, approach_threshold)
        self.observation_space = env.observation_space
        self.action_space = env.action_space

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        obs = np.asarray(observation)
        if obs.ndim == 2:  # a batch from a vector env
            return np.tile(self.action, (obs.shape[0], 1)), None
        return self.action.copy(), None


@dataclass(frozen=True)
class BaselineVariant:
    """One thesis experiment: the env it runs on, its controller options and its gains."""

    name: str
    env_id: str
    env_kwargs: dict[str, Any]
    description: str
    thesis_figure: str
    gains: dict[str, float] = field(default_factory=dict)
    """kp, damping_ratio, kd_approach, kd_contact, approach_threshold as for :func:`thesis_action`."""

    def __post_init__(self) -> None:
        """Names, kwargs and gains checked (ConfigError naming the field); the gains' ranges are
        the env's and are checked by :func:`thesis_action` when a policy is made."""
        from js10_env.config import EnvConfig

        for name in ("name", "env_id", "description", "thesis_figure"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise ConfigError(f"BaselineVariant.{name} must be a non-empty string, got {getattr(self, name)!r}")
        known = {f.name for f in fields(EnvConfig)}
        if not isinstance(self.env_kwargs, dict) or set(self.env_kwargs) - known:
            raise ConfigError(f"BaselineVariant.env_kwargs must be a dict of JS10Env options, got {self.env_kwargs!r}")
        if not isinstance(self.gains, dict):
            raise ConfigError(f"BaselineVariant.gains must be a dict of thesis_action's gains, got {self.gains!r}")
        for key, value in self.gains.items():
            if key not in _GAIN_NAMES:
                raise ConfigError(f"BaselineVariant.gains has unknown gain {key!r}; known: {list(_GAIN_NAMES)}")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ConfigError(f"BaselineVariant.gains[{key!r}] must be a finite number >= 0, got {value!r}")

    def make_policy(self, env: gym.Env) -> ThesisPolicy:
        return ThesisPolicy(env, **self.gains)


class ZeroResidualPolicy(ThesisPolicy):
    """The zero action of an env in residual mode: the env then applies its residual base's own
    action (the thesis action of ``residual_base``) with the servos of its ``env_kwargs``
    (``predict`` as :class:`ThesisPolicy`'s, with that fixed action)."""

    def __init__(self, env: gym.Env) -> None:
        if getattr(env.unwrapped, "residual_base", None) is None:
            raise ConfigError("ZeroResidualPolicy needs an env with residual_base (a zero action is then the thesis action)")
        self.action = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
        self.observation_space = env.observation_space
        self.action_space = env.action_space


SERVO_GAINS: tuple[str, ...] = ("offset_servo_gain", "force_servo_gain")
"""The env options of the integral servos (js10_env/config.py); a :class:`ServoVariant` sets one."""


@dataclass(frozen=True)
class ServoVariant(BaselineVariant):
    """The servo tier: ``env_kwargs`` with a ``residual_base`` (the thesis gains) and a servo gain
    > 0 (:data:`SERVO_GAINS`), played by :class:`ZeroResidualPolicy`; no ``gains`` of its own."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.gains:
            raise ConfigError(f"ServoVariant.gains must be empty (its action is the residual base's), got {self.gains!r}")
        if not isinstance(self.env_kwargs.get("residual_base"), dict):
            raise ConfigError(f"ServoVariant.env_kwargs must hold a residual_base dict, got {self.env_kwargs!r}")
        gains = [self.env_kwargs.get(k, 0.0) for k in SERVO_GAINS]
        if not any(isinstance(g, (int, float)) and not isinstance(g, bool) and g > 0 for g in gains):
            raise ConfigError(f"ServoVariant.env_kwargs must set one of {list(SERVO_GAINS)} > 0, got {self.env_kwargs!r}")

    def make_policy(self, env: gym.Env) -> ZeroResidualPolicy:
        return ZeroResidualPolicy(env)


# Chosen by the sweep of benchmarks/tune_baselines.py on tuning seeds (2_000_000 + i), rule per
# task printed there; docs/baselines.md gives the numbers. kp = 2500 is the top of the env's
# stiffness range: the stiffest setting the action space allows tracked best on every motion task.
_FREE_KP = 2500.0  # FreeMotion 3-DOF 0.61 mm, 6-DOF 0.21 mm (kp 400: 3.7 / 1.3 mm)
_SINGULAR_KP = 400.0  # settles in every episode, fastest; kp 900 fails to settle 2 of 3
_POLISH_KP = 2500.0  # path RMSE 0.33 mm (kp 1600: 0.50 mm), impact unchanged
_KD_IMPACT = 100.0  # rebound peak 18 N (Kd 20: 75 N); the first peak cannot change (1.4 kN)
# eq. 4.19, Kd and its threshold eps_th swept together (5 tuning episodes): 24 N at 2.4 s; at the
# env's default eps_th = 0.1 m the best Kd (60) gives 40 N at 2.8 s, and eps_th = 0.02 m 26 N at 1.1 s.
_KD_APPROACH = 100.0
_APPROACH_THRESHOLD = 0.05
# ObstacleCircling k_o (tuning seeds, 10 episodes): with the thesis's laws no k_o avoids every
# early end (1e-3 collides, 2e-3 ends 1 in 10 at a joint limit, 5e-3 and 1e-2 3 in 10), so the
# env default 2e-3 stays; with the joint-limit potential (gain 200) every k_o from 2e-3 ends no
# episode early and 1e-2 tracks best (0.52 mm) with the widest clearance (51 mm).
_OBSTACLE_GAIN_JL = 1e-2
_JOINT_LIMIT_GAIN = 200.0
# The printed-law variants (benchmarks/tune_baselines.py --only printed, each by its neighbour's rule):
# two-sided eq. 4.4 settles every tuning episode for k 5-100 (0.411 s; k 5 has the lowest residual
# speed) and fails 1 in 10 at the one-sided variant's k 200; the thesis's PSPs (joint origins, far
# from the mid-forearm that meets the sphere) collide in every episode up to k_o 0.2 at f_0 0.3 m and
# in none from k_o 1 (f_0 0.3-0.6 m), k_o 5 at f_0 0.3 m tracking best; eq. 4.18-4.19 on every axis and
# the quadratic profile are best at Kd 100, eps_th 0.05 m as the linear z-only one; eq. 4.16 as
# printed is best at k_pf 0.25 1/kg, k_if 30 1/(kg s) (0.13 N force RMSE, contact at 2.6 s).
# The second readings (benchmarks/tune_baselines.py --only readings, by the same rules): eq. 4.19's
# parabolic profile is best at Kd 100, eps_th 0.02 m (26.9 N at 1.40 s; at eps_th 0.05 m it touches
# after 3 s); eq. 4.6 with the tool's Lambda(X) ends no tuning episode early for k_o 1e-3-1e-2 and
# tracks best at 5e-3 (0.512 mm, 43 mm clearance).
# The whole obstacle law as printed (eq. 4.5's PSPs with eq. 4.6's Lambda(X) as the tool's), on the
# thesis-PSP grid (k_o 2e-3-5 x influence 0.15-0.6 m, 10 episodes; the same rule): every k_o collides at
# 0.15 m and up to 0.2 at 0.3-0.6 m; k_o 1 at 0.6 m tracks best (0.487 mm, 59.8 mm clearance), ahead of
# k_o 1 at 0.45 m (0.490 mm) and of the PSP-inertia variant's k_o 5 at 0.3 m (0.502 mm with the tool's).
_PARABOLIC_THRESHOLD = 0.02
_TOOL_INERTIA_GAIN = 5e-3
_LITERAL_PSP_GAIN, _LITERAL_PSP_INFLUENCE = 1.0, 0.6
_TWO_SIDED_GAIN = 5.0
_THESIS_PSP_GAIN, _THESIS_PSP_INFLUENCE = 5.0, 0.3
_PRINTED_FORCE = {"force_law": "printed", "force_kp": 0.25, "force_ki": 30.0}
# The learned ObstacleCircling policies' base (both versions, agents/hyperparams/ppo.yml): the obstacle law
# as printed at four times the tuned k_o, with the null-space joint-limit potential at 400 (beyond the thesis).
_POLICY_OBSTACLE_LAW = {"obstacle_points": "thesis", "obstacle_inertia": "tool", "obstacle_gain": 4.0, "obstacle_influence": 0.6}
_POLICY_JOINT_LIMIT_GAIN = 400.0
_LITERAL = {"inertia_inverse": "plain", "compensate_null_space_bias": False}
"""The thesis's literal law for SingularApproach: plain inverse, Gamma = J^T F + N^T Gamma_0."""

_VARIANTS = (
    BaselineVariant("freemotion-3dof", "JS10/FreeMotion-v0", {"task_dof": 3}, "3 position axes, circle r = 0.2 m (eq. 4.1)", "Fig. 5.1-5.5", {"kp": _FREE_KP}),
    BaselineVariant("freemotion-6dof", "JS10/FreeMotion-v0", {"task_dof": 6}, "6 axes, orientation held, circle r = 0.3 m", "Fig. 5.6-5.7", {"kp": _FREE_KP}),
    BaselineVariant(
        "singular-plain",
        "JS10/SingularApproach-v0",
        {"osc": {**_LITERAL, "null_space_dissipation": 0.0, "singularity_gain": 0.0}},
        "motion law only: no null-space torque, plain Lambda inverse",
        "Fig. 5.8-5.10",
        {"kp": _SINGULAR_KP},
    ),
    BaselineVariant(
        "singular-dissipation",
        "JS10/SingularApproach-v0",
        {"osc": {**_LITERAL, "null_space_dissipation": 10.0, "singularity_gain": 0.0}},
        "eq. 4.3 with the dissipative term only (no escape potential), plain inverse",
        "Fig. 5.11-5.14 (ablation)",
        {"kp": _SINGULAR_KP},
    ),
    BaselineVariant(
        "singular-escape",
        "JS10/SingularApproach-v0",
        {"osc": {**_LITERAL, "null_space_dissipation": 10.0, "singularity_gain": 200.0}},
        "eq. 4.3-4.4: dissipation plus the escape potential, plain inverse",
        "Fig. 5.11-5.14",
        {"kp": _SINGULAR_KP},
    ),
    BaselineVariant(
        "singular-escape-two-sided",
        "JS10/SingularApproach-v0",
        {"osc": {**_LITERAL, "null_space_dissipation": 10.0, "singularity_gain": _TWO_SIDED_GAIN, "singularity_potential": "two_sided"}},
        "eq. 4.3-4.4 with eq. 4.4 two-sided as printed (a spring holding |S| at S_0), plain inverse",
        "Fig. 5.11-5.14 (eq. 4.4 as printed)",
        {"kp": _SINGULAR_KP},
    ),
    BaselineVariant("obstacle-off", "JS10/ObstacleCircling-v0", {"obstacle_avoidance": False}, "circle, no potential field", "Fig. 5.15", {"kp": _FREE_KP}),
    BaselineVariant(
        "obstacle-on", "JS10/ObstacleCircling-v0", {"obstacle_avoidance": True}, "circle, link potential fields (eq. 4.5-4.7)", "Fig. 5.16", {"kp": _FREE_KP}
    ),
    BaselineVariant(
        "obstacle-on-tool-inertia",
        "JS10/ObstacleCircling-v0",
        {"obstacle_avoidance": True, "obstacle_inertia": "tool", "obstacle_gain": _TOOL_INERTIA_GAIN},
        "eq. 4.5-4.7 with eq. 4.6's Lambda(X) read as the tool's (eq. 3.31) for every PSP",
        "Fig. 5.16 (eq. 4.6's Lambda(X) as the tool's)",
        {"kp": _FREE_KP},
    ),
    BaselineVariant(
        "obstacle-on-thesis-literal",
        "JS10/ObstacleCircling-v0",
        {
            "obstacle_avoidance": True,
            "obstacle_points": "thesis",
            "obstacle_inertia": "tool",
            "obstacle_gain": _LITERAL_PSP_GAIN,
            "obstacle_influence": _LITERAL_PSP_INFLUENCE,
        },  # fmt: skip
        "eq. 4.5-4.7 as printed: the thesis's PSPs, with eq. 4.6's Lambda(X) as the tool's",
        "Fig. 5.15-5.16 (eq. 4.5-4.6 as printed)",
        {"kp": _FREE_KP},
    ),
    BaselineVariant(
        "obstacle-on-thesis-psps",
        "JS10/ObstacleCircling-v0",
        {"obstacle_avoidance": True, "obstacle_points": "thesis", "obstacle_gain": _THESIS_PSP_GAIN, "obstacle_influence": _THESIS_PSP_INFLUENCE},
        "eq. 4.5-4.7 on the thesis's PSPs: the origins of joints 2-5 and the tool tip",
        "Fig. 5.15-5.16 (eq. 4.5 as printed)",
        {"kp": _FREE_KP},
    ),
    BaselineVariant(
        "obstacle-on-joint-limits",
        "JS10/ObstacleCircling-v0",
        {"obstacle_avoidance": True, "obstacle_gain": _OBSTACLE_GAIN_JL, "joint_limit_gain": _JOINT_LIMIT_GAIN},
        "beyond the thesis: eq. 4.5-4.7 with a stronger potential plus a null-space joint-limit potential",
        "— (not in the thesis)",
        {"kp": _FREE_KP},
    ),
    BaselineVariant(
        "obstacle-literal-joint-limits",
        "JS10/ObstacleCircling-v0",
        {"obstacle_avoidance": True, **_POLICY_OBSTACLE_LAW, "joint_limit_gain": _POLICY_JOINT_LIMIT_GAIN},
        "beyond the thesis: eq. 4.5-4.7 as printed at k_o 4 (four times the tuned variant's) plus the null-space "
        "joint-limit potential: the -v0 policies' settings at a zero residual",
        "— (not in the thesis)",
        {"kp": _FREE_KP},
    ),
    BaselineVariant("polishing-no-damping", "JS10/Polishing-v0", {}, "no approach damping (case 1)", "Fig. 5.17", {"kp": _POLISH_KP}),
    BaselineVariant(
        "polishing-impact-damping",
        "JS10/Polishing-v0",
        {},
        "damping Kd switched on when the F/T sensor detects the impact (case 2, eq. 4.18)",
        "Fig. 5.18",
        {"kp": _POLISH_KP, "kd_contact": _KD_IMPACT},
    ),
    BaselineVariant(
        "polishing-eq4.19",
        "JS10/Polishing-v0",
        {},
        "damping growing as the tool nears the workpiece (case 3, eq. 4.19)",
        "Fig. 5.19-5.23",
        {"kp": _POLISH_KP, "kd_approach": _KD_APPROACH, "approach_threshold": _APPROACH_THRESHOLD},
    ),
    BaselineVariant(
        "polishing-eq4.19-printed",
        "JS10/Polishing-v0",
        {"approach_damping_axes": "all"},
        "eq. 4.18-4.19 as printed: -Kd Xdot on every task axis, added to the motion law",
        "Fig. 5.19-5.23 (eq. 4.18-4.19 as printed)",
        {"kp": _POLISH_KP, "kd_approach": _KD_APPROACH, "approach_threshold": _APPROACH_THRESHOLD},
    ),
    BaselineVariant(
        "polishing-eq4.19-quadratic",
        "JS10/Polishing-v0",
        {"approach_damping_profile": "quadratic"},
        "eq. 4.19 with the quadratic profile Kd (1 - eps/eps_th)^2 that thesis 5.5's text describes",
        "Fig. 5.19 (the text of 5.5)",
        {"kp": _POLISH_KP, "kd_approach": _KD_APPROACH, "approach_threshold": _APPROACH_THRESHOLD},
    ),
    BaselineVariant(
        "polishing-eq4.19-parabolic",
        "JS10/Polishing-v0",
        {"approach_damping_profile": "parabolic"},
        "eq. 4.19 with the other reading of thesis 5.5's second-order curve, Kd (1 - (eps/eps_th)^2)",
        "Fig. 5.19 (the text of 5.5, read the other way)",
        {"kp": _POLISH_KP, "kd_approach": _KD_APPROACH, "approach_threshold": _PARABOLIC_THRESHOLD},
    ),
    BaselineVariant(
        "polishing-eq4.16-printed",
        "JS10/Polishing-v0",
        {"osc": _PRINTED_FORCE},
        "eq. 4.16 as printed: Lambda Omega-bar F*_force plus the sensed wrench fed forward, with eq. 4.19",
        "Fig. 5.20-5.23 (eq. 4.16 as printed)",
        {"kp": _POLISH_KP, "kd_approach": _KD_APPROACH, "approach_threshold": _APPROACH_THRESHOLD},
    ),
)

# The servo tier: the shipped -v1 policies' env kwargs (agents/hyperparams/ppo.yml) less those that
# only shape the observation, the reward or the residual's scale, which a zero residual does not see
# (tests/test_baselines.py holds them equal to the shipped policies' own).
_OFFSET_SERVO = {"offset_mode": "incremental", "offset_servo_gain": 30.0, "observation_reference_time": "measurement"}
_SERVO_VARIANTS = (
    ServoVariant(
        "freemotion-servo",
        "JS10/FreeMotion-v1",
        {"residual_base": {"kp": _FREE_KP}, **_OFFSET_SERVO},
        "beyond the thesis: freemotion-3dof plus the integral servo on the set-point (K = 30 1/s), the -v1 policies' settings at a zero residual",
        "— (not in the thesis)",
    ),
    ServoVariant(
        "obstacle-servo",
        "JS10/ObstacleCircling-v1",
        {**_POLICY_OBSTACLE_LAW, "joint_limit_gain": _POLICY_JOINT_LIMIT_GAIN, "residual_base": {"kp": _FREE_KP}, **_OFFSET_SERVO},
        "beyond the thesis: eq. 4.5-4.7 as printed (k_o 4, 0.6 m), the joint-limit potential, the set-point servo (30 1/s): the -v1 settings, zero residual",
        "— (not in the thesis)",
    ),
    ServoVariant(
        "polishing-force-servo",
        "JS10/Polishing-v1",
        {"residual_base": {"kp": _POLISH_KP, "kd_approach": _KD_APPROACH, "approach_threshold": _APPROACH_THRESHOLD}, "force_servo_gain": 20.0},
        "beyond the thesis: polishing-eq4.19 plus the integral servo on the force set-point (20 1/s), the -v1 policies' settings at a zero residual",
        "— (not in the thesis)",
    ),
)

BASELINES: dict[str, BaselineVariant] = {v.name: v for v in (*_VARIANTS, *_SERVO_VARIANTS)}


def servo_variant_for(env_id: str) -> ServoVariant | None:
    """The servo tier's variant of ``env_id``'s task (any version), or None where its shipped
    policies use no servo."""
    task = env_id.rsplit("-", 1)[0]
    return next((v for v in _SERVO_VARIANTS if v.env_id.rsplit("-", 1)[0] == task), None)


def variants_for(env_id: str) -> list[BaselineVariant]:
    """The baseline variants that run on ``env_id`` (empty if none): a thesis variant is defined on
    its task's v0 id, a servo variant on its v1 id, and each runs unchanged on every version of
    that task (v1 has the same actions)."""
    task = env_id.rsplit("-", 1)[0]
    return [v for v in BASELINES.values() if v.env_id.rsplit("-", 1)[0] == task]


def get_variant(name: str) -> BaselineVariant:
    """The variant called ``name``; raises ConfigError listing the known names."""
    if name not in BASELINES:
        raise ConfigError(f"baseline variant {name!r} is unknown; known: {sorted(BASELINES)}")
    return BASELINES[name]
