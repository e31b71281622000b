"""The JS-10 arm description: one source of truth for the MuJoCo plant and the Pinocchio model.

Everything about the arm (modified-DH geometry, thesis eq. 3.1-3.7; PUMA 560 link inertias and
rotor inertias; joint ranges; torque limits; wrist F/T sensor; polishing tool) lives in
:class:`ArmSpec`. :func:`build_mjcf` turns a spec into MJCF text. MuJoCo loads that text as the
plant, and Pinocchio (``pin.buildModelFromMJCF``) loads the same text, generated without the
plant's unmodelled effects, as the controller's own analytic model. There is no second,
hand-kept copy of the arm; ``assets/js10.xml`` is this module's output, checked by a test.

Numbers and their sources: ``docs``-style notes beside each field and docs/arm.md
(from the project's reference page on the JS-10 model).
"""

from __future__ import annotations

import hashlib
import math
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from js10_env.errors import ConfigError

ASSETS_DIR = Path(__file__).resolve().parent / "assets"

#: Names shared by the MJCF, the plant and the analytic model.
JOINT_NAMES: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 7))
LINK_NAMES: tuple[str, ...] = tuple(f"link{i}" for i in range(1, 7))
TOOL_TIP_SITE = "tool_tip"
FLANGE_SITE = "flange"
FT_SITE = "ft_sensor"
JOINT_LIMIT_MARGIN = 1e-3
"""A joint's limit constraint becomes active this close to its range (rad); the env ends the
episode there (``joint_limit``), read cheaply from MuJoCo's count of active limits."""
PAD_CENTER_SITE = "pad_center"
"""Centre of the spherical polishing pad: the operational point of force-controlled contact."""


@dataclass(frozen=True)
class DHRow:
    """One modified-DH row (Craig; thesis eq. 3.1): frame i relative to frame i-1.

    Joint i turns about its own z axis; alpha and a belong to the previous frame.
    """

    alpha: float
    """Twist alpha_{i-1} about x_{i-1} (rad)."""
    a: float
    """Length a_{i-1} along x_{i-1} (m)."""
    d: float
    """Offset d_i along z_i (m)."""


@dataclass(frozen=True)
class LinkInertia:
    """Mass, centre of mass and principal inertia of one link, in that link's own frame."""

    mass: float
    """Mass (kg)."""
    com: tuple[float, float, float]
    """Centre of mass in the link frame (m)."""
    inertia: tuple[float, float, float]
    """Ixx, Iyy, Izz about the centre of mass (kg m^2); products of inertia are zero."""


# PUMA 560 link table (Armstrong, Khatib & Burdick 1986, as tabulated by Corke), the surrogate
# dynamics the thesis assigns to the JS-10. Link 1 has only Izz = 0.35 in the table; its Ixx and
# Iyy never enter the dynamics (link 1 only turns about the vertical z1), so they are set to
# Izz/2 each, the smallest values that satisfy MuJoCo's triangle inequality.
PUMA560_LINKS: tuple[LinkInertia, ...] = (
    LinkInertia(0.0, (0.0, 0.0, 0.0), (0.175, 0.175, 0.35)),
    LinkInertia(17.4, (0.068, 0.006, -0.016), (0.13, 0.524, 0.539)),
    LinkInertia(4.8, (0.0, -0.070, 0.014), (0.066, 0.0125, 0.066)),
    LinkInertia(0.82, (0.0, 0.0, -0.019), (1.8e-3, 1.8e-3, 1.3e-3)),
    LinkInertia(0.34, (0.0, 0.0, 0.0), (3.0e-4, 3.0e-4, 4.0e-4)),
    LinkInertia(0.09, (0.0, 0.0, 0.032), (1.5e-4, 1.5e-4, 4.0e-5)),
)
"""Link 6's centre of mass is given for d6 = 0; :func:`build_mjcf` shifts it by -d6."""

#: AKB's reflected rotor inertias Im1..Im6 (= Jm G^2, kg m^2): MuJoCo ``armature``.
PUMA560_ROTOR_INERTIA: tuple[float, ...] = (1.14, 4.71, 0.827, 0.2, 0.179, 0.193)


@dataclass(frozen=True)
class ToolSpec:
    """The wrist force/torque sensor and the polishing tool at the flange (project's choice).

    Sensor: a 45 mm x 35 mm cylinder of 0.25 kg (an ATI Mini45-class sensor). Tool: a 90 mm
    aluminium spindle holder with a 15 mm-radius spherical polishing pad, 0.45 kg together.
    The operational point ``tool_tip`` is the pad's lowest point on the flange z axis.
    """

    sensor_mass: float = 0.25
    """F/T sensor mass (kg)."""
    sensor_radius: float = 0.0225
    """F/T sensor body radius (m)."""
    sensor_length: float = 0.035
    """F/T sensor body length along the flange axis (m)."""
    tool_mass: float = 0.45
    """Tool mass beyond the sensor, spindle and pad together (kg)."""
    shaft_radius: float = 0.018
    """Tool spindle radius (m)."""
    shaft_length: float = 0.09
    """Tool spindle length (m)."""
    pad_radius: float = 0.015
    """Spherical pad radius (m)."""

    @property
    def tip_offset(self) -> float:
        """Distance from the flange to the tool tip along the flange z axis (m)."""
        return self.sensor_length + self.shaft_length + 2.0 * self.pad_radius

    @property
    def total_mass(self) -> float:
        """Sensor plus tool mass carried at the flange (kg)."""
        return self.sensor_mass + self.tool_mass


@dataclass(frozen=True)
class PlantEffects:
    """What the plant has and the controller's analytic model does not know.

    The defaults are realistic levels for a 10 kg-payload industrial arm with harmonic/RV gears
    and a small F/T sensor; :meth:`exact` removes them all (tests, thesis reproduction).
    """

    joint_damping: tuple[float, ...] = (3.0, 3.0, 2.0, 0.5, 0.5, 0.3)
    """Viscous joint damping (N m s/rad), MuJoCo ``damping``."""
    joint_friction: tuple[float, ...] = (2.0, 2.0, 1.5, 0.4, 0.4, 0.3)
    """Coulomb joint friction (N m), MuJoCo ``frictionloss``."""
    payload_error: float = 0.15
    """Unmodelled extra mass in the tool, at the pad centre (kg)."""
    ft_force_noise: float = 0.1
    """Standard deviation of the F/T sensor's force noise per axis (N)."""
    ft_torque_noise: float = 0.005
    """Standard deviation of the F/T sensor's torque noise per axis (N m)."""

    @classmethod
    def exact(cls) -> PlantEffects:
        """A plant equal to the analytic model: no friction, damping, payload error or noise."""
        return cls((0.0,) * 6, (0.0,) * 6, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("joint_damping", "joint_friction"):
            values = getattr(self, name)
            if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") or len(values) != 6 or any(not _nonnegative(v) for v in values):
                raise ConfigError(f"{name} must be 6 finite values >= 0, got {values!r}")
        for name in ("payload_error", "ft_force_noise", "ft_torque_noise"):
            value = getattr(self, name)
            if not _nonnegative(value):
                raise ConfigError(f"{name} must be finite and >= 0, got {value!r}")


def _nonnegative(value: object) -> bool:
    """A finite real number >= 0 (numpy's too), not a bool or a string."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value) and value >= 0


def _deg(values: tuple[float, float]) -> tuple[float, float]:
    return (math.radians(values[0]), math.radians(values[1]))


@dataclass(frozen=True)
class ArmSpec:
    """The whole arm: geometry, inertias, limits and tool. Build one with :meth:`js10`."""

    name: str
    dh: tuple[DHRow, ...]
    """Six modified-DH rows (thesis eq. 3.1-3.7)."""
    links: tuple[LinkInertia, ...] = PUMA560_LINKS
    rotor_inertia: tuple[float, ...] = PUMA560_ROTOR_INERTIA
    joint_range: tuple[tuple[float, float], ...] = ()
    """Joint ranges (rad), thesis joint zero."""
    torque_limit: tuple[float, ...] = (250.0, 400.0, 200.0, 60.0, 60.0, 40.0)
    """Actuator torque limits (N m)."""
    tool: ToolSpec | None = field(default_factory=ToolSpec)
    """The F/T sensor and polishing tool; None for a bare flange (PUMA check variant)."""

    @classmethod
    def js10(cls, d1: float = 0.49, tool: ToolSpec | None = None) -> ArmSpec:
        """The JS-10-shaped arm of the thesis; ``d1`` is the base height (m, default 0.49).

        Joint ranges (deg, thesis zero; no public source gives the JS-10's): q1 +-170,
        q2 [-190, 45], q3 [-45, 225], q4 +-190, q5 +-125, q6 +-360. They hold the circles, the
        near-singular target (q3 about 80 deg) and the contact poses, which a test checks.
        """
        if not (math.isfinite(d1) and 0.2 <= d1 <= 1.0):
            raise ConfigError(f"d1 must be a base height in [0.2, 1.0] m, got {d1!r}")
        dh = (
            DHRow(0.0, 0.0, d1),
            DHRow(-math.pi / 2, 0.100, 0.0),
            DHRow(0.0, 0.650, 0.0),
            DHRow(math.pi / 2, 0.0, 0.600),
            DHRow(-math.pi / 2, 0.0, 0.0),
            DHRow(math.pi / 2, 0.0, 0.125),
        )
        ranges = tuple(_deg(r) for r in ((-170, 170), (-190, 45), (-45, 225), (-190, 190), (-125, 125), (-360, 360)))
        return cls("js10", dh, joint_range=ranges, tool=tool if tool is not None else ToolSpec())

    @classmethod
    def puma560(cls) -> ArmSpec:
        """PUMA 560 geometry in the thesis's frames, bare flange: checks the dynamics pipeline
        against the closed form printed in the thesis appendix (AKB 1986)."""
        dh = (
            DHRow(0.0, 0.0, 0.0),
            DHRow(-math.pi / 2, 0.0, 0.2435),
            DHRow(0.0, 0.4318, -0.0934),
            DHRow(math.pi / 2, -0.0203, 0.4331),
            DHRow(-math.pi / 2, 0.0, 0.0),
            DHRow(math.pi / 2, 0.0, 0.0),
        )
        ranges = tuple(_deg((-360.0, 360.0)) for _ in range(6))
        return cls("puma560", dh, joint_range=ranges, tool=None)

    @property
    def d6(self) -> float:
        return self.dh[5].d

    def with_d1(self, d1: float) -> ArmSpec:
        """The same arm on a base of another height."""
        rows = (replace(self.dh[0], d=d1),) + self.dh[1:]
        return replace(self, dh=rows)


def _quat_x(angle: float) -> str:
    return f"{math.cos(angle / 2):.17g} {math.sin(angle / 2):.17g} 0 0"


def _vec(values: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(f"{float(v):.17g}" for v in values)


# Collision and visual geometry per link, in the link's own frame: (type, fromto or size, rgba).
# Capsules follow the links between joint frames; they are coarse but recognizable.
_ARM_RGBA = "0.95 0.55 0.10 1"
_DARK_RGBA = "0.25 0.25 0.28 1"


def _link_geoms(spec: ArmSpec, index: int) -> list[str]:
    """Primitive geoms of link ``index`` (1-based). Arm geoms collide with the scene only."""
    col = 'contype="1" conaffinity="0" group="1"'
    if spec.name != "js10":  # check variant: one small sphere per link, visual only
        return [f'<geom type="sphere" size="0.04" rgba="{_ARM_RGBA}" contype="0" conaffinity="0"/>']
    d4 = spec.dh[3].d
    a3 = spec.dh[2].a
    a2 = spec.dh[1].a
    if index == 1:  # turret: from base top to the shoulder
        return [
            f'<geom name="link1_turret" type="capsule" fromto="0 0 -0.12 0 0 0.02" size="0.12" rgba="{_DARK_RGBA}" {col}/>',
            f'<geom name="link1_shoulder" type="capsule" fromto="0 0 0 {a2} 0 0" size="0.09" rgba="{_ARM_RGBA}" {col}/>',
        ]
    if index == 2:  # upper arm along x2
        return [f'<geom name="link2_upper_arm" type="capsule" fromto="0 0 0 {a3} 0 0" size="0.075" rgba="{_ARM_RGBA}" {col}/>']
    if index == 3:  # forearm along -y3 up to the wrist (frame 4 sits at -d4 on y3)
        return [
            f'<geom name="link3_elbow" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.07" rgba="{_DARK_RGBA}" {col}/>',
            f'<geom name="link3_forearm" type="capsule" fromto="0 0 0 0 {-(d4 - 0.12):.6g} 0" size="0.055" rgba="{_ARM_RGBA}" {col}/>',
        ]
    if index == 4:  # wrist housing around the wrist centre
        return [f'<geom name="link4_wrist" type="capsule" fromto="0 0 0.1 0 0 0.02" size="0.05" rgba="{_ARM_RGBA}" {col}/>']
    if index == 5:
        return [f'<geom name="link5_wrist" type="capsule" fromto="0 0 -0.045 0 0 0.045" size="0.045" rgba="{_DARK_RGBA}" {col}/>']
    # index 6: flange plate, frame 6 sits on the flange face
    return [f'<geom name="link6_flange" type="cylinder" fromto="0 0 -0.05 0 0 0" size="0.04" rgba="{_DARK_RGBA}" {col}/>']


def _tool_xml(tool: ToolSpec, payload_error: float) -> str:
    """F/T sensor body and tool body welded at the flange (frame 6, z out of the flange)."""
    col = 'contype="1" conaffinity="0" group="1"'
    s_len, t_len = tool.sensor_length, tool.shaft_length
    pad_z = s_len + t_len + tool.pad_radius
    # Tool inertia: shaft as a solid cylinder, pad as a solid sphere, combined about the tool COM.
    shaft_m = tool.tool_mass * 0.7
    pad_m = tool.tool_mass - shaft_m
    shaft_c = s_len + t_len / 2
    com = (shaft_m * shaft_c + pad_m * pad_z) / tool.tool_mass
    ixx = shaft_m * (3 * tool.shaft_radius**2 + t_len**2) / 12 + shaft_m * (shaft_c - com) ** 2 + 0.4 * pad_m * tool.pad_radius**2 + pad_m * (pad_z - com) ** 2
    izz = 0.5 * shaft_m * tool.shaft_radius**2 + 0.4 * pad_m * tool.pad_radius**2
    sensor_i = (
        tool.sensor_mass * (3 * tool.sensor_radius**2 + s_len**2) / 12,
        tool.sensor_mass * (3 * tool.sensor_radius**2 + s_len**2) / 12,
        0.5 * tool.sensor_mass * tool.sensor_radius**2,
    )
    payload = ""
    if payload_error > 0:
        # Unmodelled payload: a massless-geometry body welded at the pad centre (plant only).
        r = tool.pad_radius
        pi = 0.4 * payload_error * r * r
        payload = (
            f'<body name="payload_error" pos="0 0 {pad_z - s_len:.17g}">'
            f'<inertial pos="0 0 0" mass="{payload_error:.17g}" diaginertia="{pi:.6g} {pi:.6g} {pi:.6g}"/>'
            "</body>"
        )
    return f"""
        <body name="ft_sensor_body" pos="0 0 0">
          <inertial pos="0 0 {s_len / 2:.17g}" mass="{tool.sensor_mass:.17g}" diaginertia="{_vec(sensor_i)}"/>
          <geom name="ft_sensor_geom" type="cylinder" fromto="0 0 0 0 0 {s_len:.17g}" size="{tool.sensor_radius:.17g}" rgba="0.6 0.6 0.65 1" {col}/>
          <body name="tool" pos="0 0 {s_len:.17g}">
            <inertial pos="0 0 {com - s_len:.17g}" mass="{tool.tool_mass:.17g}" diaginertia="{ixx:.9g} {ixx:.9g} {izz:.9g}"/>
            <site name="{FT_SITE}" pos="0 0 0" size="0.01" rgba="0 0.8 0 0.5"/>
            <geom name="tool_shaft" type="capsule" fromto="0 0 0.01 0 0 {t_len - 0.01:.17g}" size="{tool.shaft_radius:.17g}" rgba="0.8 0.8 0.82 1" {col}/>
            <geom name="tool_pad" type="sphere" pos="0 0 {pad_z - s_len:.17g}" size="{tool.pad_radius:.17g}" rgba="0.2 0.4 0.9 1" condim="3" {col}/>
            <site name="{TOOL_TIP_SITE}" pos="0 0 {tool.tip_offset - s_len:.17g}" size="0.006" rgba="1 0 0 1"/>
            <site name="{PAD_CENTER_SITE}" pos="0 0 {pad_z - s_len:.17g}" size="0.004" rgba="1 0.5 0 1"/>
            {payload}
          </body>
        </body>"""


def _link_body(spec: ArmSpec, effects: PlantEffects, i: int) -> str:
    """The opening MJCF of link ``i`` (1..6): its body at the DH frame (eq. 3.1-3.7), inertial,
    joint (with the plant's damping and friction) and geoms; link 6 also carries the flange and
    tool sites (and the tool). The caller closes the nested bodies."""
    indent = "    "
    row, link = spec.dh[i - 1], spec.links[i - 1]
    pos = (row.a, -math.sin(row.alpha) * row.d, math.cos(row.alpha) * row.d)
    com = np.array(link.com, dtype=float)
    if i == 6:
        com = com - np.array([0.0, 0.0, spec.d6])
    lo, hi = spec.joint_range[i - 1]
    mass = link.mass if link.mass > 0 else 1e-9  # MuJoCo needs a positive mass on a moving body
    geoms = "\n".join(indent * (i + 2) + g for g in _link_geoms(spec, i))
    site = ""
    if i == 6:
        site = f'{indent * (i + 2)}<site name="{FLANGE_SITE}" pos="0 0 0" size="0.008" rgba="1 1 0 1"/>\n'
        if spec.tool is not None:
            site += _tool_xml(spec.tool, effects.payload_error)
        else:
            site += f'{indent * (i + 2)}<site name="{TOOL_TIP_SITE}" pos="0 0 0" size="0.006"/>\n'
    return (
        f'{indent * (i + 1)}<body name="{LINK_NAMES[i - 1]}" pos="{_vec(pos)}" quat="{_quat_x(row.alpha)}">\n'
        f'{indent * (i + 2)}<inertial pos="{_vec(com)}" mass="{mass:.17g}" diaginertia="{_vec(link.inertia)}"/>\n'
        f'{indent * (i + 2)}<joint name="{JOINT_NAMES[i - 1]}" type="hinge" axis="0 0 1" '
        f'range="{lo:.17g} {hi:.17g}" margin="{JOINT_LIMIT_MARGIN:.17g}" armature="{spec.rotor_inertia[i - 1]:.17g}" '
        f'damping="{effects.joint_damping[i - 1]:.17g}" frictionloss="{effects.joint_friction[i - 1]:.17g}"/>\n'
        f"{geoms}\n{site}"
    )


def build_mjcf(
    spec: ArmSpec,
    effects: PlantEffects | None = None,
    scene: str = "",
    timestep: float = 0.001,
) -> str:
    """MJCF text of the arm (thesis eq. 3.1-3.7 frames) for MuJoCo and Pinocchio.

    Args:
        spec: the arm.
        effects: the plant's unmodelled effects; None (the analytic model) or
            ``PlantEffects.exact()`` give the nominal arm.
        scene: extra MJCF placed in ``<worldbody>`` (workpiece, obstacle, markers).
        timestep: physics step (s).
    """
    if not (math.isfinite(timestep) and 0 < timestep <= 0.01):
        raise ConfigError(f"timestep must be in (0, 0.01] s, got {timestep!r}")
    effects = effects or PlantEffects.exact()
    indent = "    "
    body_open = [_link_body(spec, effects, i) for i in range(1, 7)]
    bodies = "".join(body_open) + "".join(f"{indent * (i + 1)}</body>\n" for i in range(6, 0, -1))
    actuators = "\n".join(
        f'    <motor name="motor{i + 1}" joint="{JOINT_NAMES[i]}" gear="1" ctrllimited="true" ctrlrange="{-t:.17g} {t:.17g}"/>'
        for i, t in enumerate(spec.torque_limit)
    )
    sensors = ""
    if spec.tool is not None:
        sensors = f'    <force name="ft_force" site="{FT_SITE}"/>\n    <torque name="ft_torque" site="{FT_SITE}"/>\n'
    d1 = spec.dh[0].d
    pedestal = ""
    if spec.name == "js10":
        pedestal = (
            f'    <geom name="pedestal" type="cylinder" fromto="0 0 0 0 0 {d1 - 0.12:.6g}" size="0.16" rgba="0.3 0.3 0.32 1" contype="0" conaffinity="1"/>\n'
        )
    return f"""<mujoco model="{spec.name}">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{timestep:.17g}" gravity="0 0 -9.81" integrator="implicitfast" cone="elliptic"/>
  <visual><global offwidth="1280" offheight="960"/><quality shadowsize="2048"/></visual>
  <worldbody>
    <light name="sun" pos="1 -1 3" dir="-0.3 0.3 -1" directional="true"/>
    <geom name="floor" type="box" size="3 3 0.05" pos="0 0 -0.05" rgba="0.85 0.87 0.9 1" contype="0" conaffinity="1"/>
{pedestal}{bodies}{scene}
  </worldbody>
  <contact>
    <exclude body1="world" body2="link1"/>
  </contact>
  <actuator>
{actuators}
  </actuator>
  <sensor>
{sensors}  </sensor>
</mujoco>
"""


def write_model_file(spec: ArmSpec, directory: Path | None = None) -> Path:
    """Write the nominal (analytic-model) MJCF of ``spec`` to a file and return its path.

    Pinocchio's MJCF parser reads files only; the text is the one MuJoCo gets.
    """
    directory = directory or Path(tempfile.gettempdir())
    text = build_mjcf(spec)
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    path = directory / f"js10_env_{spec.name}_{digest}.xml"
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path
