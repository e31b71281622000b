"""Every option of :class:`~js10_env.env.JS10Env`, as one validated, documented dataclass.

``JS10Env(task=..., **options)`` builds an :class:`EnvConfig` from its keyword arguments, so a
bad value is refused once, here, with a :class:`~js10_env.errors.ConfigError` that names the
argument and what is allowed; the env's parts (actions, physics, observation) then read their
settings from the config and never validate again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Literal

from js10_env.arm import PlantEffects
from js10_env.control.osc import APPROACH_PROFILES, OSCConfig
from js10_env.errors import ConfigError
from js10_env.randomization import PlantParameters, PlantRanges, named_plant

ActionMode = Literal["variable_impedance", "fixed_gains"]
ACTION_MODES: tuple[str, ...] = ("variable_impedance", "fixed_gains")
OFFSET_MODES: tuple[str, ...] = ("absolute", "incremental")
REFERENCE_TIMES: tuple[str, ...] = ("step_end", "measurement")
PHYSICS_LOOPS: tuple[str, ...] = ("auto", "per_step", "compiled")
MODEL_DYNAMICS: tuple[str, ...] = ("auto", "compiled", "pinocchio")
RENDER_MODES: tuple[str, ...] = ("rgb_array", "human")
DAMPING_AXES: tuple[str, ...] = ("normal", "all")
OBSTACLE_POINTS: tuple[str, ...] = ("segments", "thesis")
OBSTACLE_INERTIAS: tuple[str, ...] = ("point", "tool")
"""Whose inertia is eq. 4.6's Lambda(X): each PSP's own (``point``) or the tool's (``tool``)."""
BOOL_OPTIONS: tuple[str, ...] = (
    "thesis_setting", "exact_plant", "plant_randomization", "obstacle_avoidance", "terminate_on_collision", "record_trace", "null_space_actions",
    "thesis_literal",
)  # fmt: skip
"""The options that must be True or False."""
THESIS_LITERAL_ENV: dict[str, str] = {
    "approach_damping_axes": "all", "approach_damping_profile": "linear", "obstacle_points": "thesis", "obstacle_inertia": "tool",
}  # fmt: skip
"""The env options that ``thesis_literal=True`` sets (the printed eq. 4.18-4.19, 4.5 and 4.6)."""
THESIS_LITERAL_OSC: dict[str, Any] = {
    "force_law": "printed", "singularity_potential": "two_sided", "compensate_null_space_bias": False, "inertia_inverse": "plain",
}  # fmt: skip
"""The OSC fields that ``thesis_literal=True`` sets: eq. 4.16 and 4.4 as printed, the literal torque
Gamma = J^T F + N^T Gamma_0 (eq. 3.44, 4.3: no bias compensation in the null space) and the plain
inverse of eq. 3.40."""


@dataclass(frozen=True, eq=False)
class EnvConfig:
    """The options of one JS10 environment (every field is a keyword of ``JS10Env``)."""

    task: str = "FreeMotion"
    """``FreeMotion``, ``SingularApproach``, ``ObstacleCircling`` or ``Polishing``."""
    task_dof: int = 3
    """FreeMotion only: 3 (position) or 6 (position and orientation) task axes."""
    thesis_setting: bool = False
    """Use the thesis's exact setting instead of randomizing the task around it."""
    action_mode: ActionMode = "variable_impedance"
    """``variable_impedance``: offsets, log-stiffness, damping ratio (and Polishing's force
    offset, Kd and eps_th); ``fixed_gains``: the offsets only."""
    exact_plant: bool = False
    """A plant equal to the analytic model (no friction, damping, payload error, F/T noise)."""
    plant_effects: PlantEffects | None = None
    """Explicit unmodelled effects of the plant (overrides ``exact_plant``)."""
    plant_randomization: bool = False
    """Draw a new plant at every reset from ``plant_ranges`` (the ``-v1`` tasks; see
    :mod:`js10_env.randomization`); the analytic model stays the nominal one. ``plant``,
    ``plant_effects`` or ``exact_plant`` fix one plant instead."""
    plant_ranges: PlantRanges | dict[str, Any] | None = None
    """The plant distribution of ``plant_randomization`` (default :class:`PlantRanges`): a
    :class:`PlantRanges`, or a dict of some of its fields, each a (min, max) pair, over the
    defaults (``{"joint_friction_scale": (0.1, 2.0)}``; YAML and ``--env-kwargs`` give lists)."""
    plant: PlantParameters | str | None = None
    """One fixed plant: a :class:`PlantParameters`, ``"nominal"`` or the name of an OOD plant
    (:data:`~js10_env.randomization.OOD_PLANTS`); it turns ``plant_randomization`` off."""
    d1: float = 0.49
    """Base height (m), between 0.2 and 1.0."""
    frame_skip: int = 20
    """Physics steps (1 kHz) per policy step, 1..1000."""
    max_position_offset: float = 0.02
    """Set-point offset (m) at action +-1 on a translational axis."""
    max_rotation_offset: float = 0.1
    """Set-point offset (rad) at action +-1 on a rotational axis."""
    offset_mode: str = "absolute"
    """How the offset dimensions set the set-point offsets: ``absolute`` (default), the offset
    is the action times ``max_position_offset`` (``max_rotation_offset``); ``incremental``, the
    action is the offset's rate: each policy step adds action * max offset * dt /
    ``offset_ramp_time`` to the held offset, clipped to +-max offset, zero at reset. A zero
    action then holds the offset, so an offset is a state the policy moves from what it
    measures, not a value it must output at every step (a "relative" target, as Isaac Lab's
    OSC and robosuite's delta actions)."""
    offset_ramp_time: float = 1.0
    """``incremental`` offsets: the time (s, 0.02..60) an action of +-1 takes to move an
    offset from 0 to its maximum."""
    offset_servo_gain: float = 0.0
    """``incremental`` offsets (beyond the thesis): each policy step also moves the held
    position offsets by -K e dt, K this gain (1/s, 0..200), e the observed position error and dt
    the policy step; an integral action on the OSC's set-point, which removes the slowly varying
    error of any plant without a model of it. The actions are then residuals on that servo. It
    needs ``observation_reference_time="measurement"`` (e is then the scored error); 0 (the
    default) leaves it off."""
    stiffness_range: tuple[float, float] = (25.0, 2500.0)
    """(k_min, k_max) of the log-scaled stiffness action (1/s^2), 0 < k_min < k_max <= 1e5."""
    damping_ratio_range: tuple[float, float] = (0.3, 2.0)
    """(zeta_min, zeta_max) of the damping-ratio action, 0 <= zeta_min < zeta_max <= 10."""
    kd_max: float = 100.0
    """Largest approach/contact damping gain Kd (1/s) of eq. 4.18-4.19."""
    approach_damping_axes: str = "normal"
    """Where F*_damping = -Kd Xdot of eq. 4.18-4.19 acts (Polishing): ``normal`` (default) on the
    force-controlled z axis only, through Lambda; ``all`` on every task axis, as printed (added
    to the motion law, so it also damps the tangential tracking)."""
    approach_damping_profile: str = "linear"
    """Eq. 4.19's gain profile: ``linear``, Kd (1 - eps/eps_th), as printed; the "second-order
    curve" of thesis 5.5's text read two ways: ``quadratic``, Kd (1 - eps/eps_th)^2 (the gain
    starts flat at the threshold), ``parabolic``, Kd (1 - (eps/eps_th)^2) (it ends flat at contact)."""
    approach_threshold: float = 0.1
    """eps_threshold of eq. 4.19 (m): :meth:`~js10_env.env.JS10Env.action_for`'s default and
    the ``fixed_gains`` mode's value."""
    approach_threshold_range: tuple[float, float] = (0.005, 0.2)
    """(min, max) of the log-scaled eps_threshold action (m, Polishing), around
    ``approach_threshold``, within (0, 1]."""
    max_force_offset: float = 4.0
    """Force set-point offset (N) at action +-1 (Polishing)."""
    force_servo_gain: float = 0.0
    """Polishing (beyond the thesis): an integral servo on the force set-point, K_f in 1/s
    (0..100; 0, the default, leaves it off). Once the tool has held contact for the metrics'
    impact window, 0.2 s (the measured gap to the known workpiece under
    ``FORCE_SERVO_CONTACT_GAP``, js10_env/actions.py), each policy step moves a held force
    offset by -K_f (F - F_d) dt, F the F/T reading's normal force and F_d the set-point, within
    +-``max_force_offset``; it adds to the force offset action, which is then a residual on it."""
    osc: OSCConfig | dict[str, Any] | None = None
    """Base OSC configuration (the task sets the task axes): an :class:`OSCConfig` or a dict of
    its fields, e.g. ``{"null_space_dissipation": 0.0}``."""
    obstacle_avoidance: bool = True
    """Apply the potential field of eq. 4.5-4.7 (ObstacleCircling)."""
    obstacle_gain: float = 2e-3
    """k_o of eq. 4.7 (> 0)."""
    obstacle_influence: float = 0.15
    """f(X_o) of eq. 4.7: the distance (m, > 0) beyond which the potential is zero."""
    obstacle_points: str = "segments"
    """The points subjected to the potential (PSPs, eq. 4.5): ``segments`` (default), on every arm
    and tool collision segment the point closest to the obstacle (the whole link surface);
    ``thesis``, the origins of joints 2-5 and the tool tip, as the thesis (points: their clearance
    is the distance to the sphere's surface, so a link between two origins can touch it)."""
    obstacle_inertia: str = "point"
    """Whose inertia is Lambda(X) in eq. 4.6, Gamma_o = sum_i J_i^T Lambda(X) F*_psp_i:
    ``point`` (default), each PSP's own translational inertia (J_i A^-1 J_i^T)^-1, so F*_psp is
    that point's acceleration (Khatib 1986); ``tool``, the tool's (J_v A^-1 J_v^T)^-1 for every
    PSP, the printed symbol as the thesis uses it from eq. 3.31 on (the end effector's kinetic
    energy matrix), which ``thesis_literal`` selects."""
    joint_limit_gain: float = 0.0
    """Gain (1/s^2, >= 0) of the null-space joint-limit potential (beyond the thesis,
    :func:`~js10_env.control.osc.joint_limit_torque`); 0 leaves it off, as in the thesis."""
    joint_limit_margin: float = 0.4
    """Distance from a joint limit (rad, > 0) within which that potential acts."""
    null_space_actions: bool = False
    """ObstacleCircling only (True on ``JS10/ObstacleCircling-v1``): append the null-space
    dimensions to the action (:mod:`js10_env.actions`): the obstacle potential's gain and
    influence distance and the joint-limit potential's gain (log-scaled around ``obstacle_gain``,
    ``obstacle_influence`` and ``joint_limit_gain``), and a posture target (offsets from the
    episode's start configuration) with its gain. All of it acts through N^T, in the null space
    of the tool's position task."""
    obstacle_gain_factor: float = 10.0
    """The obstacle-gain action spans ``obstacle_gain`` / f .. ``obstacle_gain`` * f (log-scaled,
    ``obstacle_gain`` at action 0); f in (1, 1000]."""
    obstacle_influence_factor: float = 2.0
    """The influence action spans ``obstacle_influence`` / f .. ``obstacle_influence`` * f
    (log-scaled); f in (1, 10], and with ``null_space_actions`` ``obstacle_influence`` * f <= 2 m."""
    joint_limit_gain_factor: float = 10.0
    """The joint-limit-gain action spans g / f .. g * f (log-scaled, g at action 0) and is off
    (0) at action -1, where g is ``joint_limit_gain`` or, if that is 0,
    ``joint_limit_gain_reference``; f in (1, 1000]."""
    joint_limit_gain_reference: float = 200.0
    """The centre (1/s^2, > 0) of the joint-limit-gain action when ``joint_limit_gain`` is 0
    (then the thesis action, which has the potential off, is action -1)."""
    max_posture_offset: float = 0.5
    """Posture-target offset (rad) from the episode's start configuration at action +-1, per
    joint; in (0, pi]."""
    posture_gain_max: float = 25.0
    """Posture gain k (1/s^2) at action +1 (linear, 0 at action -1): Gamma_p = A(q) k (q_pref - q),
    damped by the OSC's null-space dissipation; in (0, 1e4]."""
    circling_setting: Any = None
    """ObstacleCircling's randomized setting: None or ``"v0"`` (the v0 ranges, drawn as
    ``-v0`` draws them), ``"v1"`` (the feasible ranges of ``-v1``, :data:`~js10_env.tasks.CIRCLING_V1`),
    ``"v2"`` (those ranges with the start drawn at -60..-30 deg on the circle, :data:`~js10_env.tasks.CIRCLING_V2`)
    or a :class:`~js10_env.tasks.CirclingSetting`."""
    impact_detect_force: float = 10.0
    """Measured F/T normal force (N) that detects the impact and switches on the after-impact
    damping (eq. 4.18): above the F/T noise and the tool's inertial reading on the approach
    (about 4 N at the start), far below an impact."""
    force_safety_limit: float = 3000.0
    """True contact force (N) that ends the episode (``force_limit``)."""
    terminate_on_collision: bool = True
    """End the episode when the arm touches anything but the workpiece."""
    record_trace: bool = False
    """Keep per-physics-step time series of the episode (:attr:`JS10Env.trace`, figures)."""
    physics_loop: str = "auto"
    """``auto``: one compiled call per policy step where it applies, else one compiled control
    step per physics step; ``per_step``: always the latter; ``compiled``: the former or an
    error saying why not. The same episodes to the bit either way (see
    :mod:`js10_env.physics`)."""
    model_dynamics: str = "auto"
    """Who evaluates the analytic model: ``auto``, ``compiled`` or ``pinocchio``
    (:class:`~js10_env.model.AnalyticModel`; ``pinocchio`` also rules out the compiled loop)."""
    residual_base: dict[str, float] | None = None
    """Thesis gains (``kp``, ``damping_ratio``, ``kd_approach``, ``kd_contact``,
    ``approach_threshold``, as for ``action_for``); then an action is a residual on that thesis
    action: ``clip(action_for(**residual_base) + residual_scale * action, -1, 1)``."""
    residual_scale: float | list[float] | tuple[float, ...] = 1.0
    """Scale of the residual, one value or one per action dimension, in [0, 2]."""
    clearance_reward_distance: float | None = None
    """ObstacleCircling, a training aid beyond the task's published reward: add the reward term
    ``clearance_margin``, which pays at each policy step the growth of the episode's worst
    shortfall below this d (m, in (0.03, 1]), max(0, d - c_min) / d with c_min the running
    minimum of the clearance (the ``min_clearance_mm`` metric), as a negative reward; an episode's
    terms sum to -max(0, d - c_min) / d of its ``min_clearance_mm``, and a step that sets no new
    minimum pays 0. Weight it with ``reward_weights``. None (the default, every ``-v0``/``-v1``
    episode as published) has no such term, so only the step at 30 mm asks for clearance."""
    reward_weights: dict[str, float] | None = None
    """Multipliers of reward terms by name (``{"impact": 2.5}``), applied to the terms in
    ``info`` too (the reward stays their sum); names from the task's ``reward_term_names``,
    ``termination`` and ``instability``."""
    observation_extras: tuple[str, ...] = ()
    """Opt-in observation terms appended after the 53, in this order, from
    :data:`~js10_env.observation.OBSERVATION_EXTRAS`: ``position_error_mm``,
    ``position_error_integral``, ``force_error_integral`` (Polishing only), ``set_point_offset_mm``,
    ``previous_action``.
    Each is computed from what the robot measures; () (the default) leaves the observation as it is."""
    observation_reference_time: str = "step_end"
    """When the observation's reference (now and its look-ahead, and so the observed position
    error and its extras) is taken. The observed state is the last control step's measurement,
    one physics step before the policy step's end. ``step_end`` (the default, and every
    ``-v0``/``-v1`` episode as published): the reference at the step's end, so the observed
    error also holds the reference's motion over one physics step, v dt (0.29 mm on
    FreeMotion's circle at 0.29 m/s, along the path), which no plant has; ``measurement``: the
    reference at the measured state's time, so the observed error is the error the metrics
    score (docs/environments.md)."""
    error_integral_timeconst: float = 0.5
    """Time constant (s, 0.02..60) of the leaky integrals of ``observation_extras``."""
    thesis_literal: bool = False
    """Run the thesis exactly as printed: every law of :data:`THESIS_LITERAL_ENV` and
    :data:`THESIS_LITERAL_OSC` at once (eq. 3.40 plain inverse, the literal torque without
    null-space bias, two-sided eq. 4.4, the thesis's PSPs, eq. 4.16's printed force law, eq.
    4.18-4.19's damping on every axis with the linear profile). Giving any of those options a
    non-default value as well is refused."""
    render_mode: str | None = None
    """``rgb_array``, ``human`` or None."""
    width: int = 640
    """Rendered image width (pixels, 16..8192)."""
    height: int = 480
    """Rendered image height (pixels, 16..8192)."""

    def __post_init__(self) -> None:
        self._check_modes()
        self._check_numbers()
        _interval("stiffness_range", self.stiffness_range, 0.0, 1e5, open_low=True)
        _interval("damping_ratio_range", self.damping_ratio_range, 0.0, 10.0)
        _interval("approach_threshold_range", self.approach_threshold_range, 0.0, 1.0, open_low=True)
        lo_t, hi_t = self.approach_threshold_range
        if not lo_t <= self.approach_threshold <= hi_t:
            raise ConfigError(f"approach_threshold must lie within approach_threshold_range {self.approach_threshold_range!r}, got {self.approach_threshold!r}")
        if self.plant_effects is not None and not isinstance(self.plant_effects, PlantEffects):
            raise ConfigError(f"plant_effects must be a PlantEffects or None, got {type(self.plant_effects).__name__}")
        self._check_plant()
        self._check_observation_extras()
        if self.residual_base is not None and not isinstance(self.residual_base, dict):
            raise ConfigError(f"residual_base must be a dict of action_for's arguments or None, got {self.residual_base!r}")
        if self.clearance_reward_distance is not None:
            from js10_env.tasks import check_clearance_reward_distance

            if self.task != "ObstacleCircling":
                raise ConfigError(f"clearance_reward_distance is for ObstacleCircling only, got task={self.task!r}")
            check_clearance_reward_distance(self.clearance_reward_distance)
        if self.reward_weights is not None and not isinstance(self.reward_weights, dict):
            raise ConfigError(f"reward_weights must be a dict of term name -> weight or None, got {self.reward_weights!r}")
        object.__setattr__(self, "osc", self.osc_config())
        if self.thesis_literal:
            self._apply_thesis_literal()

    def _check_modes(self) -> None:
        """The task, the string options and the servos' mode requirements, and the bool options."""
        from js10_env.tasks import TASKS

        _choice("task", self.task, tuple(TASKS))
        _choice("task", self.task, tuple(TASKS))
        _choice("action_mode", self.action_mode, ACTION_MODES)
        _choice("offset_mode", self.offset_mode, OFFSET_MODES)
        _choice("observation_reference_time", self.observation_reference_time, REFERENCE_TIMES)
        _number("offset_ramp_time", self.offset_ramp_time, low=0.02, high=60.0)
        _number("offset_servo_gain", self.offset_servo_gain, low=0.0, high=200.0)
        if self.offset_servo_gain > 0 and (self.offset_mode != "incremental" or self.observation_reference_time != "measurement"):
            raise ConfigError(
                "offset_servo_gain > 0 needs offset_mode='incremental' and observation_reference_time='measurement', "
                f"got offset_mode={self.offset_mode!r}, observation_reference_time={self.observation_reference_time!r}"
            )
        _number("force_servo_gain", self.force_servo_gain, low=0.0, high=100.0)
        if self.force_servo_gain > 0 and self.task != "Polishing":
            raise ConfigError(f"force_servo_gain > 0 acts on the force set-point: it needs task 'Polishing', got task {self.task!r}")
        _choice("physics_loop", self.physics_loop, PHYSICS_LOOPS)
        _choice("model_dynamics", self.model_dynamics, MODEL_DYNAMICS)
        _choice("approach_damping_axes", self.approach_damping_axes, DAMPING_AXES)
        _choice("approach_damping_profile", self.approach_damping_profile, APPROACH_PROFILES)
        _choice("obstacle_points", self.obstacle_points, OBSTACLE_POINTS)
        _choice("obstacle_inertia", self.obstacle_inertia, OBSTACLE_INERTIAS)
        if self.render_mode is not None:
            _choice("render_mode", self.render_mode, RENDER_MODES)
        for name in BOOL_OPTIONS:
            _boolean(name, getattr(self, name))

    def _check_numbers(self) -> None:
        """The integer and number options, and the null-space actions' settings."""
        _integer("task_dof", self.task_dof, 3, 6)
        if self.task_dof not in (3, 6) or (self.task != "FreeMotion" and self.task_dof != 3):
            raise ConfigError(f"task_dof must be 3, or 6 for FreeMotion, got task_dof={self.task_dof!r} for {self.task}")
        _integer("frame_skip", self.frame_skip, 1, 1000)
        _integer("width", self.width, 16, 8192)
        _integer("height", self.height, 16, 8192)
        _number("d1", self.d1, low=0.2, high=1.0)
        for name in ("max_position_offset", "max_rotation_offset", "kd_max", "approach_threshold", "max_force_offset", "force_safety_limit"):
            _number(name, getattr(self, name), positive=True)
        _number("impact_detect_force", self.impact_detect_force, positive=True)
        _number("obstacle_gain", self.obstacle_gain, positive=True)
        _number("obstacle_influence", self.obstacle_influence, positive=True, high=2.0)
        _number("joint_limit_gain", self.joint_limit_gain, low=0.0)
        _number("joint_limit_margin", self.joint_limit_margin, positive=True, high=math.pi)
        self._check_null_space()

    def _apply_thesis_literal(self) -> None:
        """Set the printed laws of ``thesis_literal``, refusing an option that says otherwise."""
        defaults = EnvConfig.__dataclass_fields__
        osc_defaults = OSCConfig()
        for name, value in THESIS_LITERAL_ENV.items():
            if getattr(self, name) not in (defaults[name].default, value):
                raise ConfigError(f"thesis_literal=True sets {name}={value!r}; got {name}={getattr(self, name)!r} as well")
            object.__setattr__(self, name, value)
        osc = self.osc
        for name, value in THESIS_LITERAL_OSC.items():
            if getattr(osc, name) not in (getattr(osc_defaults, name), value):
                raise ConfigError(f"thesis_literal=True sets osc {name}={value!r}; got {name}={getattr(osc, name)!r} as well")
        object.__setattr__(self, "osc", replace(osc, **THESIS_LITERAL_OSC))  # type: ignore[arg-type]

    def _check_observation_extras(self) -> None:
        from js10_env.observation import OBSERVATION_EXTRAS

        extras = self.observation_extras
        if isinstance(extras, str) or not isinstance(extras, (tuple, list)):
            raise ConfigError(f"observation_extras must be a tuple of names from {list(OBSERVATION_EXTRAS)}, got {extras!r}")
        for name in extras:
            if name not in OBSERVATION_EXTRAS:
                raise ConfigError(f"observation_extras: unknown term {name!r}; known: {list(OBSERVATION_EXTRAS)}")
        if len(set(extras)) != len(extras):
            raise ConfigError(f"observation_extras names a term twice: {list(extras)}")
        if "force_error_integral" in extras and self.task != "Polishing":
            raise ConfigError(f"observation_extras: force_error_integral is for Polishing only, got task={self.task!r}")
        object.__setattr__(self, "observation_extras", tuple(extras))
        _number("error_integral_timeconst", self.error_integral_timeconst, low=0.02, high=60.0)

    def _check_null_space(self) -> None:
        """The null-space action options and the circling setting."""
        from js10_env.tasks import circling_setting

        if self.null_space_actions and self.task != "ObstacleCircling":
            raise ConfigError(f"null_space_actions is for ObstacleCircling only, got task={self.task!r}")
        for name, high in (("obstacle_gain_factor", 1000.0), ("obstacle_influence_factor", 10.0), ("joint_limit_gain_factor", 1000.0)):
            value = getattr(self, name)
            if not _is_real(value) or not 1.0 < value <= high:
                raise ConfigError(f"{name} must be a number in (1, {high:g}], got {value!r}")
        if self.null_space_actions and self.obstacle_influence * self.obstacle_influence_factor > 2.0:
            raise ConfigError(
                f"obstacle_influence * obstacle_influence_factor must be <= 2 m, got {self.obstacle_influence!r} * {self.obstacle_influence_factor!r}"
            )
        _number("joint_limit_gain_reference", self.joint_limit_gain_reference, positive=True)
        _number("max_posture_offset", self.max_posture_offset, positive=True, high=math.pi)
        _number("posture_gain_max", self.posture_gain_max, positive=True, high=1e4)
        if self.circling_setting is not None and self.task != "ObstacleCircling":
            raise ConfigError(f"circling_setting is for ObstacleCircling only, got task={self.task!r}")
        object.__setattr__(self, "circling_setting", circling_setting(self.circling_setting))

    def task_options(self) -> dict[str, Any]:
        """The keyword arguments of the task's constructor besides ``thesis_setting``."""
        if self.task == "FreeMotion":
            return {"task_dof": self.task_dof}
        if self.task == "ObstacleCircling":
            return {"setting": self.circling_setting, "clearance_reward_distance": self.clearance_reward_distance}
        return {}

    def _check_plant(self) -> None:
        if isinstance(self.plant_ranges, dict):
            known = [f.name for f in fields(PlantRanges)]
            unknown = sorted(set(self.plant_ranges) - set(known))
            if unknown:
                raise ConfigError(f"plant_ranges has unknown fields {unknown}; known: {known}")
            pairs = {k: tuple(v) if isinstance(v, list) else v for k, v in self.plant_ranges.items()}
            object.__setattr__(self, "plant_ranges", PlantRanges(**pairs))
        if self.plant_ranges is not None and not isinstance(self.plant_ranges, PlantRanges):
            raise ConfigError(f"plant_ranges must be a PlantRanges, a dict of its fields or None, got {type(self.plant_ranges).__name__}")
        if self.plant is None:
            return
        if isinstance(self.plant, str):
            object.__setattr__(self, "plant", named_plant(self.plant))
        elif not isinstance(self.plant, PlantParameters):
            raise ConfigError(f"plant must be a PlantParameters, 'nominal', an OOD plant's name or None, got {self.plant!r}")
        if self.plant_effects is not None or self.exact_plant:
            raise ConfigError("give one plant: plant, plant_effects or exact_plant, not several")

    def plant_source(self) -> tuple[str, PlantParameters | PlantRanges | None]:
        """Where each episode's plant comes from: ``("effects", None)`` (built once from
        :meth:`effects`, as the v0 tasks), ``("fixed", PlantParameters)`` or
        ``("randomized", PlantRanges)``."""
        if isinstance(self.plant, PlantParameters):
            return "fixed", self.plant
        if self.plant_randomization and self.plant_effects is None and not self.exact_plant:
            return "randomized", self.plant_ranges or PlantRanges()
        return "effects", None

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """The config of ``JS10Env(**kwargs)``; an unknown keyword is refused with the known ones."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ConfigError(f"JS10Env got unknown options {unknown}; known: {sorted(known)}")
        return cls(**kwargs)

    def osc_config(self) -> OSCConfig:
        """The base :class:`OSCConfig` (a dict of its fields checked for unknown names)."""
        osc = self.osc
        if isinstance(osc, dict):
            unknown = sorted(set(osc) - {f.name for f in fields(OSCConfig)})
            if unknown:
                raise ConfigError(f"osc has unknown fields {unknown}; known: {sorted(f.name for f in fields(OSCConfig))}")
            return OSCConfig(**osc)
        if osc is None:
            return OSCConfig()
        if isinstance(osc, OSCConfig):
            return osc
        raise ConfigError(f"osc must be an OSCConfig, a dict of its fields or None, got {type(osc).__name__}")

    def effects(self) -> PlantEffects:
        """The plant's unmodelled effects: ``plant_effects``, else exact or the realistic default."""
        if self.plant_effects is not None:
            return self.plant_effects
        return PlantEffects.exact() if self.exact_plant else PlantEffects()


def _choice(name: str, value: object, allowed: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in allowed:
        raise ConfigError(f"{name} must be one of {list(allowed)}, got {value!r}")


def _boolean(name: str, value: object) -> None:
    if not isinstance(value, bool):
        raise ConfigError(f"{name} must be True or False, got {value!r}")


def _integer(name: str, value: object, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"{name} must be an int in [{low}, {high}], got {value!r}")


def _is_real(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _number(name: str, value: object, *, positive: bool = False, low: float = -math.inf, high: float = math.inf) -> None:
    """A finite real number (not a bool or a string), > 0 if ``positive``, within [low, high]."""
    if not _is_real(value) or (positive and value <= 0) or not low <= value <= high:  # type: ignore[operator]
        need = "> 0" if positive else f">= {low:g}" if math.isfinite(low) else "a number"
        bound = f" and <= {high:g}" if math.isfinite(high) else ""
        raise ConfigError(f"{name} must be finite and {need}{bound}, got {value!r}")


def _interval(name: str, value: object, low: float, high: float, open_low: bool = False) -> None:
    """A (min, max) pair of finite numbers with low (<) <= min < max <= high."""
    ok = isinstance(value, (tuple, list)) and len(value) == 2 and all(_is_real(v) for v in value)
    if ok:
        lo, hi = value  # type: ignore[misc]
        ok = (lo > low if open_low else lo >= low) and lo < hi <= high
    if not ok:
        sign = "<" if open_low else "<="
        raise ConfigError(f"{name} must be (min, max) with {low:g} {sign} min < max <= {high:g}, got {value!r}")
