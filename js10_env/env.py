"""One Gymnasium environment class that composes plant, analytic model, OSC and task.

Timing: physics at 1 kHz; the OSC torque is recomputed at every physics step from the analytic
model; the policy acts every ``frame_skip`` physics steps (default 20: 50 Hz) and its action is
held in between; the reference advances at every physics step and the task's metrics (impact
peaks included) are taken at the physics rate.

The parts, each in its own module: :class:`~js10_env.config.EnvConfig` (every option,
validated), :class:`~js10_env.actions.ActionCodec` (the action layout and its decoding),
:class:`~js10_env.physics.PhysicsLoop` (one policy step of physics, compiled or step by step),
:class:`~js10_env.obstacle.ObstaclePotential` (eq. 4.5-4.7),
:class:`~js10_env.observation.ObservationBuilder`, :class:`~js10_env.references.ReferenceTable`,
:class:`~js10_env.trace.TraceRecorder` and :class:`~js10_env.rendering.SceneRenderer`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np

from js10_env import _numba_cache
from js10_env.actions import ActionCodec, ForceServoGate, HeldCommand
from js10_env.arm import ArmSpec
from js10_env.config import RENDER_MODES, EnvConfig
from js10_env.control.osc import OperationalSpaceController
from js10_env.errors import ConfigError
from js10_env.kinematics import solve_ik
from js10_env.model import AnalyticModel, ModelState
from js10_env.observation import NEAR_GAP_SCALE, OBS_LAYOUT, OBS_SIZE, ObservationBuilder
from js10_env.obstacle import LinkSegment, ObstaclePotential, link_segments, thesis_points
from js10_env.physics import PhysicsLoop
from js10_env.plant import Plant
from js10_env.randomization import PlantParameters
from js10_env.references import ReferenceTable
from js10_env.rendering import SceneRenderer
from js10_env.tasks import TASKS, Task
from js10_env.trace import TraceRecorder

_OBS_ERROR = slice(*OBS_LAYOUT["position_error_dm"])
"""The observed position error (dm), which the offset servo acts on."""

__all__ = ["JS10Env", "OBS_LAYOUT", "OBS_SIZE", "NEAR_GAP_SCALE", "LinkSegment", "link_segments"]

INSTABILITY_PENALTY = -10.0
"""The reward's ``instability`` term when the simulation goes unstable."""
TERMINATION_PENALTY = -10.0
"""The reward's ``termination`` term when an episode ends early for any other reason."""


class JS10Env(gym.Env):
    """JS-10 arm under the analytic operational-space controller, on one of four tasks.

    ``JS10Env(task, **options)``: every option is a field of :class:`~js10_env.config.EnvConfig`
    (documented there), validated once; a bad value raises :class:`~js10_env.errors.ConfigError`
    naming it. ``config=`` passes a whole :class:`EnvConfig` instead.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def __init__(self, task: str = "FreeMotion", *, config: EnvConfig | None = None, **options: Any) -> None:
        _numba_cache.announce_compile()  # one line where the kernels are not compiled yet (a first use takes 30-60 s)
        if config is not None and options:
            raise ConfigError(f"give either config= or options, not both (got {sorted(options)})")
        cfg = config if config is not None else EnvConfig.from_kwargs(task=task, **options)
        if not isinstance(cfg, EnvConfig):
            raise ConfigError(f"config must be an EnvConfig, got {type(cfg).__name__}")
        self.config = cfg
        self.task: Task = TASKS[cfg.task](thesis_setting=cfg.thesis_setting, **cfg.task_options())
        self.is_polishing = cfg.task == "Polishing"
        self.reward_weights = self._reward_weights(cfg.reward_weights)
        self.frame_skip, self.render_mode = cfg.frame_skip, cfg.render_mode
        spec = ArmSpec.js10(d1=cfg.d1)
        surface = self.task.surface_friction()
        self.plant = Plant(spec, cfg.effects(), scene=self.task.scene_xml(), surface_friction=surface, sensors_every_step=self.is_polishing)
        self.model = AnalyticModel(spec, frame=self.task.frame, dynamics=cfg.model_dynamics)
        self.physics_dt = self.plant.timestep
        self.dt = self.physics_dt * cfg.frame_skip
        self.base_osc = cfg.osc_config()
        self.controller = OperationalSpaceController(replace(self.base_osc, task_axes=self.task.task_axes))
        self.nominal_kp = np.broadcast_to(np.asarray(self.base_osc.kp, dtype=float), (6,)).copy()
        self.actions = ActionCodec(cfg, self.task, self.nominal_kp, self.controller, policy_dt=self.dt)
        self.force_servo_gate = ForceServoGate(self.task.impact_window) if cfg.force_servo_gain > 0 else None  # type: ignore[attr-defined]
        """When the force servo acts (Polishing with ``force_servo_gain``; None without it)."""
        self.action_space = self.actions.space
        self.max_steps = int(round(self.task.duration / self.dt))
        self.references = ReferenceTable(
            self.task, cfg.frame_skip, self.physics_dt, self.max_steps, at_measurement=cfg.observation_reference_time == "measurement"
        )
        self.obstacle_potential = self._obstacle_potential()
        self.tracer = TraceRecorder(self.is_polishing, len(self.task.task_axes) == 6) if cfg.record_trace else None
        self.physics = PhysicsLoop(cfg, self.task, self.plant, self.model, self.controller, self.references, self.obstacle_potential, self.tracer)
        self.plant_kind, source = cfg.plant_source()
        self.plant_parameters = source if isinstance(source, PlantParameters) else PlantParameters.from_effects(self.plant.effects)
        """The present episode's plant (drawn at reset with ``plant_randomization``)."""
        if self.plant_kind == "fixed":
            self._apply_plant(self.plant_parameters)
        self.physics_loop = self.physics.kind
        """The physics loop in use (``compiled`` or ``per_step``); see ``EnvConfig.physics_loop``."""
        self.observer = ObservationBuilder(
            self.task, self.controller, self.is_polishing, cfg.observation_extras,
            dt=self.dt, timeconst=cfg.error_integral_timeconst, action_size=self.action_space.shape[0],
        )  # fmt: skip
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self.observer.size,), dtype=np.float64)
        self.observation_layout = self.observer.layout
        """Name -> (start, stop) of every observation entry (:data:`OBS_LAYOUT` and the extras)."""
        self.renderer = SceneRenderer(self.plant, self.task, cfg.render_mode, cfg.width, cfg.height)
        m = self.plant.model
        self._mocap_workpiece = m.body("workpiece").mocapid[0] if self.is_polishing else -1
        self._mocap_obstacle = m.body("obstacle").mocapid[0] if self.obstacle_potential is not None else -1
        self.command = HeldCommand(threshold=cfg.approach_threshold)
        self.record_trace = cfg.record_trace
        self.last_clearance = math.inf
        self.step_force_mean = self.step_force_peak = 0.0
        self.terminated_reason = ""
        self.steps = 0

    def _reward_weights(self, weights: dict[str, float] | None) -> dict[str, float]:
        known_terms = (*self.task.reward_term_names(), "termination", "instability")
        out = dict(weights or {})
        for name, weight in out.items():
            if name not in known_terms:
                raise ConfigError(f"reward_weights: unknown term {name!r} for {self.task.name}; known terms: {list(known_terms)}")
            if isinstance(weight, bool) or not (isinstance(weight, (int, float)) and math.isfinite(weight)):
                raise ConfigError(f"reward_weights[{name!r}] must be a finite number, got {weight!r}")
        return out

    def _apply_plant(self, params: PlantParameters) -> None:
        self.plant_parameters = params
        self.plant.apply_parameters(params)
        self.physics.set_plant(params)

    def _obstacle_potential(self) -> ObstaclePotential | None:
        if self.task.name != "ObstacleCircling":
            return None
        segments = thesis_points() if self.config.obstacle_points == "thesis" else link_segments(self.plant.model, self.plant.arm_geoms)
        return ObstaclePotential(
            self.model, segments, self.task.obstacle, self.config.obstacle_gain, self.config.obstacle_influence,  # type: ignore[attr-defined]
            tool_inertia=self.config.obstacle_inertia == "tool",
        )  # fmt: skip

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise ConfigError(f"options are not supported, got {sorted(options)}")
        task = self.task
        task.reset(self.np_random)
        if self.plant_kind == "randomized":
            self._apply_plant(self.config.plant_source()[1].sample(self.np_random))  # type: ignore[union-attr]
        q0 = solve_ik(self.model, task.start_position(), task.rotation if len(task.task_axes) == 6 else None, task.q_seed)
        self.q_start = q0.copy()
        self._place_scene(q0)
        self.controller.reset()
        self.steps = 0
        self.physics.reset(q0)
        self.references.tabulate()
        self.actions.reset(self.command)
        if self.force_servo_gate is not None:
            self.force_servo_gate.reset()
        self.last_clearance = self.physics.clearance() if self.obstacle_potential is not None else math.inf
        task.reset_metrics()
        self.terminated_reason = ""
        self.step_force_mean = self.step_force_peak = 0.0
        if self.tracer is not None:
            self.tracer.clear()
            self._trace_policy_step()
        self.observer.reset()
        obs = self._observation()
        self._last_obs = obs
        return obs, {"task": task.name, "plant": self.plant_parameters.as_dict()}

    def _place_scene(self, q0: np.ndarray) -> None:
        """The plant at rest at ``q0``, the workpiece and the obstacle where the task put them."""
        task, d = self.task, self.plant.data
        self.plant.reset(q0)  # mj_resetData also puts the mocap bodies back: place them after it
        if self._mocap_workpiece >= 0:
            d.mocap_pos[self._mocap_workpiece] = [task.center[0], task.center[1], task.surface_z - 0.05]  # type: ignore[attr-defined]
        if self._mocap_obstacle >= 0:
            d.mocap_pos[self._mocap_obstacle] = task.obstacle.center  # type: ignore[attr-defined]
            self.obstacle_potential.place(task.obstacle)  # type: ignore[union-attr, attr-defined]
        if self._mocap_workpiece >= 0 or self._mocap_obstacle >= 0:
            self.plant.forward()

    def _force_servo_error(self) -> float | None:
        """The force servo's error, F - F_d (N) from the latest F/T reading, once its gate opens
        (:class:`~js10_env.actions.ForceServoGate`, on the measured gap); None before, or without the servo."""
        gate = self.force_servo_gate
        if gate is None or not gate.update(self.task.task_distance(self), self.time):
            return None
        return float(self.physics.ft_reading[2]) - self.task.force_setpoint  # type: ignore[attr-defined]

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.physics.state is None:
            raise RuntimeError("call reset() before step()")
        return self.step_prepared(self.actions.prepare(action))

    def step_prepared(self, prepared: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """:meth:`step` with an action already through :meth:`ActionCodec.prepare
        <js10_env.actions.ActionCodec.prepare>` (or its batch form, which the native vector env
        applies to all its arms at once): float64 of the action's shape, finite, clipped."""
        if self.physics.state is None:
            raise RuntimeError("call reset() before step()")
        servo_error = self._last_obs[_OBS_ERROR] * 0.1 if self.actions.servo_step > 0.0 else None  # dm -> m
        self.actions.decode(prepared, self.command, servo_error, self._force_servo_error())
        task = self.task
        batch, terminated = self.physics.run(self.command, self.np_random)
        self.terminated_reason = self.physics.terminated_reason
        self.steps += 1
        means = self._record(batch)
        if self.obstacle_potential is not None:
            self.last_clearance = self.physics.clearance()
        if hasattr(task, "policy_update"):
            task.policy_update(self)  # type: ignore[attr-defined]
        self.physics.read_ft(self.np_random)
        if self.tracer is not None:
            self._trace_policy_step()
        obs, terms, terminated, unstable = self._outcome(terminated, means, prepared)
        reward = float(sum(terms.values()))
        truncated = not terminated and self.steps >= self.max_steps
        info: dict[str, Any] = {f"reward_{k}": v for k, v in terms.items()}
        info["is_success"] = bool(task.is_success(self)) and not terminated  # an episode that ends early is no success
        if terminated:
            info["termination"] = self.terminated_reason
        if terminated or truncated:
            info["episode_metrics"] = task.metrics(self)
            info["episode_metrics"]["terminated"] = float(terminated)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def _record(self, batch: Any) -> tuple[float, float, float]:
        """Hand the policy step's measurements to the task; their means (position and
        orientation error, effort) for the reward, and the step's normal-force mean and peak."""
        if batch is None:
            self.step_force_mean = self.step_force_peak = 0.0
            return 0.0, 0.0, 0.0
        self.task.record(self, batch)
        n = len(batch.time)
        self.step_force_mean = float(batch.normal_force.sum()) / n
        self.step_force_peak = float(batch.normal_force.max())
        return float(batch.position_error.sum()) / n, float(batch.orientation_error.sum()) / n, float(batch.effort.sum()) / n

    def _outcome(self, terminated: bool, means: tuple[float, float, float], action: np.ndarray) -> tuple[np.ndarray, dict[str, float], bool, bool]:
        """(observation, weighted reward terms, terminated, unstable) after a policy step: an
        unstable simulation keeps the last finite observation and pays the instability term."""
        unstable = self.terminated_reason == "unstable_simulation"
        if not unstable:
            obs = self._observation(action)
            if not np.isfinite(obs).all():
                self.terminated_reason, terminated, unstable = "unstable_simulation", True, True
        if unstable:
            obs = self._last_obs.copy()
            terms = {"instability": INSTABILITY_PENALTY}
        else:
            terms = self.task.reward_terms(self, *means)
            if terminated:
                terms["termination"] = TERMINATION_PENALTY
        for name, weight in self.reward_weights.items():
            if name in terms:
                terms[name] *= weight
        self._last_obs = obs
        return obs, terms, terminated, unstable

    def action_for(
        self, kp: float, damping_ratio: float = 1.0, kd_approach: float = 0.0, kd_contact: float = 0.0, approach_threshold: float | None = None
    ) -> np.ndarray:
        """The thesis controller as an action: :meth:`ActionCodec.action_for <js10_env.actions.ActionCodec.action_for>`."""
        return self.actions.action_for(kp, damping_ratio, kd_approach, kd_contact, approach_threshold)

    def _observation(self, action: np.ndarray | None = None) -> np.ndarray:
        """The observation now; after a step (``action``: the step's, prepared) the extras'
        memory advances first."""
        physics = self.physics
        references = self.references.observed(physics.physics_step_count, physics.time)
        force_setpoint = self.task.force_setpoint + self.command.force_offset if self.is_polishing else 0.0  # type: ignore[attr-defined]
        if action is not None:
            self.observer.advance(physics.state, references[0], physics.ft_reading, force_setpoint, action, self.command.offsets)
        return self.observer.build(physics.state, references, physics.ft_reading, force_setpoint, self.task.task_distance(self), physics.time)

    def _trace_policy_step(self) -> None:
        clearance = self.last_clearance if self.obstacle_potential is not None else None
        self.tracer.policy_step(self.physics.time, clearance, self.physics.state.jacobian)  # type: ignore[union-attr]

    def obstacle_clearance(self) -> float:
        """Smallest distance between any arm/tool geometry and the obstacle (m; MuJoCo mj_geomDistance)."""
        return self.physics.clearance()

    # ------------------------------------------------------------------ the physical state
    @property
    def state(self) -> ModelState | None:
        """The analytic model's state at the latest physics step; overwritten in place by the
        physics loop, so copy what you keep."""
        return self.physics.state

    @property
    def time(self) -> float:
        """Simulation time of the episode (s)."""
        return self.physics.time

    @property
    def physics_step_count(self) -> int:
        return self.physics.physics_step_count

    @property
    def normal_force(self) -> float:
        """True normal contact force of the workpiece on the tool at the latest step (N)."""
        return self.physics.normal_force

    @property
    def contact_latched(self) -> bool:
        """Whether the impact was detected (the after-impact damping of eq. 4.18 is on)."""
        return self.physics.contact_latched

    @property
    def ft_reading(self) -> np.ndarray:
        """The latest wrist F/T reading (tared, noisy; the wrench the tool applies)."""
        return self.physics.ft_reading

    @property
    def ft_tare(self) -> np.ndarray:
        return self.physics.ft_tare

    @property
    def last_torque(self) -> np.ndarray:
        """The torques applied at the latest valid physics step (N m)."""
        return self.physics.last_torque

    @property
    def threshold_now(self) -> float:
        """eps_threshold of eq. 4.19 held for the present policy step (m)."""
        return self.command.threshold

    @property
    def n_offsets(self) -> int:
        return self.actions.n_offsets

    @property
    def trace(self) -> dict[str, np.ndarray]:
        """Time series of the current (or last) episode with ``record_trace=True``: at the physics
        rate ``time`` (s), ``position``, ``reference`` (m, (T, 3)), ``position_error_mm``,
        ``orientation_error_deg``, ``normal_force_N`` (true contact force), ``ft_force_z_N``
        (measured, noisy), ``torque_Nm`` and ``q`` ((T, 6)); at the policy rate ``policy_time``,
        ``clearance_mm`` (ObstacleCircling, else NaN) and ``min_singular_value`` (of the position
        Jacobian)."""
        if self.tracer is None:
            raise RuntimeError("construct the env with record_trace=True to record a trace")
        return self.tracer.arrays()

    def __getattr__(self, name: str) -> Any:
        """The env's options read as attributes (``env.kd_max``, ``env.obstacle_gain``, ...)."""
        config = self.__dict__.get("config")
        if config is not None and name in EnvConfig.__dataclass_fields__:
            return getattr(config, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        state = self.physics.state
        return self.renderer.render(state.position if state is not None else np.zeros(3), self.physics.normal_force)

    def close(self) -> None:
        self.renderer.close()
