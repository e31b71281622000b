"""Plant randomization (the ``-v1`` tasks): what the plant has and the controller's model does not.

One :class:`PlantParameters` is one plant: per-joint viscous damping and Coulomb friction, the
unmodelled payload's mass and its offset from the pad centre, the F/T sensor's noise and the
drift of its bias after the tare, and (Polishing) the workpiece's contact stiffness and
friction. :class:`PlantRanges` is the training distribution, drawn once per ``reset`` from the
env's ``np_random``; :data:`OOD_PLANTS` are fixed plants outside it for the ``ood`` split.
The analytic model always stays the nominal one: randomization changes the plant only.

Where the ranges come from (a 10 kg-payload, 6-axis arm with harmonic/RV gears, as
``PlantEffects``' defaults):

- joint friction and damping, 0.5x-2x of nominal per joint (log-uniform): identified friction
  of industrial joints changes by about a factor two with gear temperature and load
  (Bittencourt and Gunnarsson 2012, an ABB industrial arm), and between units of one model
  by tens of per cent;
- payload 0-0.5 kg, its centre within +-2 cm (x, y) and +-1 cm (z) of the pad centre: the
  pad, its holder and the polishing compound that the tool model leaves out (nominal 0.15 kg);
- F/T noise 0.05-0.3 N and 2.5-15 mN m (1 sigma): a small six-axis sensor with its amplifier
  (ATI Mini45-class resolution is about 1/16 N) up to a noisy drive cabinet's pickup;
- F/T bias drift +-0.02 N/s and +-1 mN m/s per axis after the tare: thermal drift of strain
  gauge sensors in the first minutes after a tool change, tenths of a newton per minute;
- workpiece contact time constant 4-8 ms (MuJoCo ``solref``, nominal 5 ms; stiffness goes as
  1 / timeconst^2, so a factor four in stiffness) and pad friction mu 0.2-0.45 (nominal 0.3):
  a polishing pad on machined steel, dry to wet.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from js10_env import _libm
from js10_env.arm import PlantEffects
from js10_env.errors import ConfigError

NOMINAL_SURFACE_TIMECONST = 0.005
"""The workpiece's contact time constant (s) in the Polishing scene (``solref``)."""
NOMINAL_SURFACE_FRICTION = 0.3
"""The pad's Coulomb friction on the workpiece in the Polishing scene."""


def _log_uniform(rng: np.random.Generator, bounds: tuple[float, float], n: int) -> np.ndarray:
    lo, hi = bounds
    return _libm.exp(rng.uniform(math.log(lo), math.log(hi), n))


def _floats(values: np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


def _real(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _scalar(name: str, value: object, low: float, high: float) -> None:
    if not (_real(value) and low <= value <= high):  # type: ignore[operator]
        raise ConfigError(f"{name} must be a finite number in [{low:g}, {high:g}], got {value!r}")


def _vector(name: str, values: object, n: int, low: float = -math.inf, high: float = math.inf) -> None:
    ok = isinstance(values, (tuple, list)) and len(values) == n and all(_real(v) and low <= v <= high for v in values)
    if not ok:
        raise ConfigError(f"{name} must be {n} finite values in [{low:g}, {high:g}], got {values!r}")


@dataclass(frozen=True)
class PlantParameters:
    """One plant: every unmodelled effect the env applies at reset (SI units)."""

    joint_damping: tuple[float, ...] = PlantEffects.joint_damping
    """Viscous joint damping (N m s/rad), six values >= 0."""
    joint_friction: tuple[float, ...] = PlantEffects.joint_friction
    """Coulomb joint friction (N m), six values >= 0."""
    payload_mass: float = PlantEffects.payload_error
    """Unmodelled extra mass in the tool (kg), 0..20."""
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Its centre of mass relative to the pad centre, in the tool frame (m), each within 0.2 m."""
    ft_force_noise: float = PlantEffects.ft_force_noise
    """F/T force noise, 1 sigma per axis (N), >= 0."""
    ft_torque_noise: float = PlantEffects.ft_torque_noise
    """F/T torque noise, 1 sigma per axis (N m), >= 0."""
    ft_bias_drift: tuple[float, ...] = (0.0,) * 6
    """Rate of the F/T bias after the tare (N/s, N m/s; world-aligned axes), six values."""
    surface_timeconst: float = NOMINAL_SURFACE_TIMECONST
    """Workpiece contact time constant (s, MuJoCo solref), 0.002..0.1 (Polishing)."""
    surface_friction: float = NOMINAL_SURFACE_FRICTION
    """Pad-on-workpiece Coulomb coefficient, 0..2 (Polishing)."""

    def __post_init__(self) -> None:
        for name in ("joint_damping", "joint_friction"):
            _vector(name, getattr(self, name), 6, low=0.0)
        _vector("payload_offset", self.payload_offset, 3, low=-0.2, high=0.2)
        _vector("ft_bias_drift", self.ft_bias_drift, 6, low=-10.0, high=10.0)
        _scalar("payload_mass", self.payload_mass, 0.0, 20.0)
        _scalar("ft_force_noise", self.ft_force_noise, 0.0, 100.0)
        _scalar("ft_torque_noise", self.ft_torque_noise, 0.0, 10.0)
        _scalar("surface_timeconst", self.surface_timeconst, 0.002, 0.1)
        _scalar("surface_friction", self.surface_friction, 0.0, 2.0)

    @classmethod
    def nominal(cls) -> PlantParameters:
        """The v0 default plant (``PlantEffects()``), on the nominal workpiece."""
        return cls()

    @classmethod
    def exact(cls) -> PlantParameters:
        """The plant equal to the analytic model: no friction, damping, payload or F/T error."""
        return cls((0.0,) * 6, (0.0,) * 6, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0)

    @classmethod
    def from_effects(cls, effects: PlantEffects) -> PlantParameters:
        """The parameters of a v0 plant built from ``effects`` (nominal workpiece, no drift)."""
        return cls(
            tuple(effects.joint_damping), tuple(effects.joint_friction), effects.payload_error, (0.0, 0.0, 0.0),
            effects.ft_force_noise, effects.ft_torque_noise,
        )  # fmt: skip

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready values (lists for the vectors)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class PlantRanges:
    """The plant distribution of the ``-v1`` tasks; each field a (min, max) range.

    Scales multiply the nominal plant's value per joint and are drawn log-uniformly; the other
    ranges are drawn uniformly. Sources are in the module docstring.
    """

    joint_damping_scale: tuple[float, float] = (0.5, 2.0)
    """Per-joint factor on the nominal viscous damping (log-uniform)."""
    joint_friction_scale: tuple[float, float] = (0.5, 2.0)
    """Per-joint factor on the nominal Coulomb friction (log-uniform)."""
    payload_mass: tuple[float, float] = (0.0, 0.5)
    """Unmodelled payload (kg)."""
    payload_offset_xy: tuple[float, float] = (-0.02, 0.02)
    """Payload centre offset from the pad centre along the tool's x and y (m)."""
    payload_offset_z: tuple[float, float] = (-0.01, 0.01)
    """Payload centre offset along the tool's z (m)."""
    ft_force_noise: tuple[float, float] = (0.05, 0.3)
    """F/T force noise, 1 sigma (N)."""
    ft_torque_noise: tuple[float, float] = (0.0025, 0.015)
    """F/T torque noise, 1 sigma (N m)."""
    ft_force_drift: tuple[float, float] = (-0.02, 0.02)
    """F/T force bias drift per axis (N/s)."""
    ft_torque_drift: tuple[float, float] = (-0.001, 0.001)
    """F/T torque bias drift per axis (N m/s)."""
    surface_timeconst: tuple[float, float] = (0.004, 0.008)
    """Workpiece contact time constant (s; log-uniform)."""
    surface_friction: tuple[float, float] = (0.2, 0.45)
    """Pad-on-workpiece Coulomb coefficient."""

    def __post_init__(self) -> None:
        limits = {
            "joint_damping_scale": (0.0, 100.0), "joint_friction_scale": (0.0, 100.0), "payload_mass": (0.0, 20.0),
            "payload_offset_xy": (-0.2, 0.2), "payload_offset_z": (-0.2, 0.2), "ft_force_noise": (0.0, 100.0),
            "ft_torque_noise": (0.0, 10.0), "ft_force_drift": (-10.0, 10.0), "ft_torque_drift": (-10.0, 10.0),
            "surface_timeconst": (0.002, 0.1), "surface_friction": (0.0, 2.0),
        }  # fmt: skip
        for f in fields(self):
            low, high = limits[f.name]
            value = getattr(self, f.name)
            ok = isinstance(value, (tuple, list)) and len(value) == 2 and all(_real(v) for v in value)
            if not (ok and low <= value[0] <= value[1] <= high):
                raise ConfigError(f"PlantRanges.{f.name} must be (min, max) with {low:g} <= min <= max <= {high:g}, got {value!r}")
        for name in ("joint_damping_scale", "joint_friction_scale", "surface_timeconst"):
            if getattr(self, name)[0] <= 0:
                raise ConfigError(f"PlantRanges.{name} is log-uniform: its min must be > 0, got {getattr(self, name)!r}")

    def sample(self, rng: np.random.Generator, nominal: PlantParameters | None = None) -> PlantParameters:
        """One plant drawn from ``rng`` (always the same number of draws, in field order)."""
        base = nominal or PlantParameters.nominal()
        damping = np.asarray(base.joint_damping) * _log_uniform(rng, self.joint_damping_scale, 6)
        friction = np.asarray(base.joint_friction) * _log_uniform(rng, self.joint_friction_scale, 6)
        mass = float(rng.uniform(*self.payload_mass))
        offset = np.concatenate([rng.uniform(*self.payload_offset_xy, 2), rng.uniform(*self.payload_offset_z, 1)])
        force_noise = float(rng.uniform(*self.ft_force_noise))
        torque_noise = float(rng.uniform(*self.ft_torque_noise))
        drift = np.concatenate([rng.uniform(*self.ft_force_drift, 3), rng.uniform(*self.ft_torque_drift, 3)])
        timeconst = float(_log_uniform(rng, self.surface_timeconst, 1)[0])
        mu = float(rng.uniform(*self.surface_friction))
        return PlantParameters(
            _floats(damping), _floats(friction), mass, _floats(offset), force_noise, torque_noise, _floats(drift), timeconst, mu  # type: ignore[arg-type]
        )  # fmt: skip

    def contains(self, plant: PlantParameters, nominal: PlantParameters | None = None) -> bool:
        """Whether ``plant`` lies inside these ranges (around ``nominal``)."""
        base = nominal or PlantParameters.nominal()

        def within(values: Any, bounds: tuple[float, float], scale: Any = None) -> bool:
            v = np.atleast_1d(np.asarray(values, dtype=float))
            lo, hi = bounds
            if scale is not None:
                s = np.atleast_1d(np.asarray(scale, dtype=float))
                return bool(np.all((v >= lo * s * (1 - 1e-12)) & (v <= hi * s * (1 + 1e-12))))
            return bool(np.all((v >= lo) & (v <= hi)))

        return all(
            (
                within(plant.joint_damping, self.joint_damping_scale, base.joint_damping),
                within(plant.joint_friction, self.joint_friction_scale, base.joint_friction),
                within(plant.payload_mass, self.payload_mass),
                within(plant.payload_offset[:2], self.payload_offset_xy),
                within(plant.payload_offset[2], self.payload_offset_z),
                within(plant.ft_force_noise, self.ft_force_noise),
                within(plant.ft_torque_noise, self.ft_torque_noise),
                within(plant.ft_bias_drift[:3], self.ft_force_drift),
                within(plant.ft_bias_drift[3:], self.ft_torque_drift),
                within(plant.surface_timeconst, self.surface_timeconst),
                within(plant.surface_friction, self.surface_friction),
            )
        )


def _scaled(factor: float) -> PlantParameters:
    n = PlantParameters.nominal()
    return PlantParameters(tuple(factor * v for v in n.joint_damping), tuple(factor * v for v in n.joint_friction))


#: The ``ood`` split: fixed plants outside :class:`PlantRanges`' defaults, each its own row.
OOD_PLANTS: dict[str, PlantParameters] = {
    "exact": PlantParameters.exact(),
    "high_friction": _scaled(4.0),  # joint damping and friction 4x nominal (the range ends at 2x)
    "heavy_payload": PlantParameters(payload_mass=1.5),  # the range ends at 0.5 kg
    "noisy_ft": PlantParameters(ft_force_noise=1.0, ft_torque_noise=0.05),  # the range ends at 0.3 N
    "soft_surface": PlantParameters(surface_timeconst=0.03),  # 36x softer than nominal; the range ends at 0.008 s
    "stiff_surface": PlantParameters(surface_timeconst=0.002),  # 6x stiffer; the range ends at 0.004 s (0.002 = 2 dt, MuJoCo's floor)
}
SURFACE_PLANTS = ("soft_surface", "stiff_surface")
"""OOD plants that differ only in the workpiece: Polishing's rows only."""
SPLITS: tuple[str, ...] = ("nominal", "randomized", "ood")
"""The evaluation splits: the fixed default plant, the v1 distribution, the OOD plants."""


def ood_plants(task: str) -> dict[str, PlantParameters]:
    """The OOD plants that apply to ``task`` (the surface ones to Polishing only)."""
    return {name: p for name, p in OOD_PLANTS.items() if task == "Polishing" or name not in SURFACE_PLANTS}


def named_plant(name: str) -> PlantParameters:
    """``nominal`` or one of :data:`OOD_PLANTS` by name."""
    if name == "nominal":
        return PlantParameters.nominal()
    if name not in OOD_PLANTS:
        raise ConfigError(f"plant must be 'nominal' or one of {sorted(OOD_PLANTS)}, got {name!r}")
    return OOD_PLANTS[name]
