"""Property-based tests of the inputs (Hypothesis): every bad value refused, every good one runs.

For every numeric option of :class:`~js10_env.config.EnvConfig` and every field of
:class:`~js10_env.control.osc.OSCConfig` (and of :class:`~js10_env.arm.PlantEffects`, the OSC's
targets and the baseline variants) Hypothesis draws bad values (NaN, inf, negatives where a
value must be positive, bools and strings where numbers are meant, out-of-range numbers,
inverted, empty or malformed ranges, unknown names) and the test asserts a ``ConfigError`` (an
``InputError`` for the targets, which are runtime inputs) whose message names the argument. It
also draws good values and asserts that a few steps of an episode run with a finite
observation.

The profile is derandomized (the same examples on every run and machine), with no example
database, no deadline and few examples, so that the module runs in well under a minute.
"""

from __future__ import annotations

import math
import re
from dataclasses import fields
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from js10_env.arm import PlantEffects
from js10_env.baselines.thesis import BASELINES, BaselineVariant
from js10_env.config import EnvConfig
from js10_env.control.osc import ForceTarget, MotionTarget, OSCConfig
from js10_env.env import JS10Env
from js10_env.errors import ConfigError, InputError
from js10_env.observation import OBSERVATION_EXTRAS
from js10_env.randomization import OOD_PLANTS

settings.register_profile("js10-inputs", derandomize=True, database=None, deadline=None, print_blob=True, suppress_health_check=[HealthCheck.too_slow])
PROFILE = settings.get_profile("js10-inputs")
TASKS = ("FreeMotion", "SingularApproach", "ObstacleCircling", "Polishing")
ENV_FIELDS = {f.name for f in fields(EnvConfig)}

# --------------------------------------------------------------------------- strategies

NOT_A_NUMBER = st.sampled_from([math.nan, math.inf, -math.inf, True, False, None, "1.0", "abc", [1.0], (1.0,), {}, b"1"])
"""Values that are no finite real number at all (for every numeric argument)."""
NOT_A_BOOL = st.sampled_from(["no", "yes", "False", "", 0, 1, 0.0, None, [True]])
NOT_A_NAME = st.one_of(st.text(min_size=0, max_size=12), st.sampled_from([None, 3, 1.5, True, ["auto"], b"auto"]))
IDENTIFIER = st.from_regex(r"[a-z][a-z0-9_]{0,11}", fullmatch=True)
"""A name that could be an option's, a term's or a gain's (messages quote it as written)."""


class Num:
    """A real-number argument: ``lo`` (<) <= x (<) <= ``hi``; good values are drawn from
    [``good_lo``, ``good_hi``] (log-uniform where both are > 0 and far apart)."""

    def __init__(self, lo: float, hi: float = math.inf, open_lo: bool = False, open_hi: bool = False, good: tuple[float, float] | None = None) -> None:
        self.lo, self.hi, self.open_lo, self.open_hi = lo, hi, open_lo, open_hi
        self.good_range = good or (lo, hi)

    def good(self) -> st.SearchStrategy[float]:
        glo, ghi = self.good_range
        if glo > 0 and ghi / glo > 100:
            return st.floats(math.log(glo), math.log(ghi)).map(math.exp).filter(self.ok)
        return st.floats(glo, ghi, exclude_min=self.open_lo and glo == self.lo, exclude_max=self.open_hi and ghi == self.hi).filter(self.ok)

    def ok(self, x: float) -> bool:
        return (x > self.lo if self.open_lo else x >= self.lo) and (x < self.hi if self.open_hi else x <= self.hi)

    def bad(self) -> st.SearchStrategy[Any]:
        out = [NOT_A_NUMBER]
        if math.isfinite(self.lo):
            out.append(st.floats(max_value=self.lo, exclude_max=not self.open_lo, allow_nan=False, allow_infinity=False))
        if math.isfinite(self.hi):
            out.append(st.floats(min_value=self.hi, exclude_min=not self.open_hi, allow_nan=False, allow_infinity=False))
        return st.one_of(*out)


class Int:
    """An int argument in [lo, hi] (a float, even 20.0, is refused)."""

    def __init__(self, lo: int, hi: int, good: tuple[int, int] | None = None) -> None:
        self.lo, self.hi = lo, hi
        self.good_range = good or (lo, hi)

    def good(self) -> st.SearchStrategy[int]:
        return st.integers(*self.good_range)

    def bad(self) -> st.SearchStrategy[Any]:
        return st.one_of(
            NOT_A_NUMBER, st.integers(max_value=self.lo - 1), st.integers(min_value=self.hi + 1),
            st.integers(self.lo, self.hi).map(float), st.floats(self.lo + 0.01, self.hi - 0.01),
        )  # fmt: skip


class Range:
    """A (min, max) argument: lo (<) <= min < max <= hi."""

    def __init__(self, lo: float, hi: float, open_lo: bool = False, good: tuple[float, float] | None = None) -> None:
        self.lo, self.hi, self.open_lo = lo, hi, open_lo
        self.good_range = good or (lo, hi)

    def good(self) -> st.SearchStrategy[tuple[float, float]]:
        glo, ghi = self.good_range
        first = st.floats(glo, ghi, exclude_min=self.open_lo and glo == self.lo, exclude_max=True)
        return first.flatmap(lambda lo: st.floats(lo, ghi, exclude_min=True).map(lambda hi: (lo, hi)))

    def bad(self) -> st.SearchStrategy[Any]:
        valid = self.good()
        below = st.floats(max_value=self.lo, exclude_max=not self.open_lo, allow_nan=False, allow_infinity=False)
        return st.one_of(
            valid.map(lambda p: (p[1], p[0])),  # inverted
            valid.map(lambda p: (p[0], p[0])),  # empty
            valid.map(lambda p: (p[0], math.nan)), valid.map(lambda p: (math.inf, p[1])),
            valid.map(lambda p: (p[0],)), valid.map(lambda p: (p[0], p[1], p[1])),  # not a pair
            st.tuples(below, st.just(self.hi)), st.tuples(st.just(self.lo + 1e-9), st.floats(min_value=self.hi, exclude_min=True, allow_nan=False)),
            valid.map(lambda p: (True, p[1])), valid.map(lambda p: (str(p[0]), p[1])),
            NOT_A_NUMBER,
        )  # fmt: skip


# The numeric options of EnvConfig and what each allows (config.py's docstrings). An entry
# whose field EnvConfig does not have (renamed or not yet committed) is skipped; a numeric
# field missing here fails test_every_numeric_option_has_a_spec.
ENV_NUMERIC: dict[str, Num | Int | Range] = {
    "frame_skip": Int(1, 1000, good=(1, 100)),
    "width": Int(16, 8192),
    "height": Int(16, 8192),
    "d1": Num(0.2, 1.0),
    "max_position_offset": Num(0.0, open_lo=True, good=(1e-4, 1.0)),
    "max_rotation_offset": Num(0.0, open_lo=True, good=(1e-4, 3.0)),
    "kd_max": Num(0.0, open_lo=True, good=(1e-3, 1e4)),
    "max_force_offset": Num(0.0, open_lo=True, good=(1e-3, 100.0)),
    "force_safety_limit": Num(0.0, open_lo=True, good=(1.0, 1e6)),
    "impact_detect_force": Num(0.0, open_lo=True, good=(0.1, 1e4)),
    "obstacle_gain": Num(0.0, open_lo=True, good=(1e-6, 1.0)),
    "obstacle_influence": Num(0.0, 2.0, open_lo=True, good=(1e-3, 1.0)),  # times obstacle_influence_factor (2) <= 2 m
    "joint_limit_gain": Num(0.0, good=(0.0, 1e4)),
    "joint_limit_margin": Num(0.0, math.pi, open_lo=True, good=(0.01, math.pi)),
    "obstacle_gain_factor": Num(1.0, 1000.0, open_lo=True),
    "obstacle_influence_factor": Num(1.0, 10.0, open_lo=True),
    "joint_limit_gain_factor": Num(1.0, 1000.0, open_lo=True),
    "joint_limit_gain_reference": Num(0.0, open_lo=True, good=(1e-3, 1e4)),
    "max_posture_offset": Num(0.0, math.pi, open_lo=True, good=(1e-3, math.pi)),
    "posture_gain_max": Num(0.0, 1e4, open_lo=True, good=(1e-3, 1e4)),
    "stiffness_range": Range(0.0, 1e5, open_lo=True, good=(1.0, 1e5)),
    "damping_ratio_range": Range(0.0, 10.0),
    "approach_threshold_range": Range(0.0, 1.0, open_lo=True, good=(0.0, 0.1)),  # see _good_env_value: it holds approach_threshold
    "approach_threshold": Num(0.0, open_lo=True, good=(0.005, 0.2)),  # within approach_threshold_range (default 0.005..0.2)
    "residual_scale": Num(0.0, 2.0),
    "task_dof": Int(3, 6),  # 3, or 6 for FreeMotion; 4 and 5 are refused too
    "error_integral_timeconst": Num(0.02, 60.0),
    "offset_ramp_time": Num(0.02, 60.0),
    "offset_servo_gain": Num(0.0, 200.0, good=(0.0, 60.0)),  # > 0 needs incremental offsets and the measured-time reference: set below
    "force_servo_gain": Num(0.0, 100.0, good=(0.0, 40.0)),  # > 0 needs Polishing: dropped below for the other tasks
}
ENV_BOOLS = (
    "thesis_setting", "exact_plant", "plant_randomization", "obstacle_avoidance", "terminate_on_collision", "record_trace", "null_space_actions",
    "thesis_literal",
)  # fmt: skip
ENV_NAMES = {"task": TASKS, "action_mode": ("variable_impedance", "fixed_gains"), "physics_loop": ("auto", "per_step", "compiled")}
ENV_NAMES |= {"model_dynamics": ("auto", "compiled", "pinocchio"), "render_mode": ("rgb_array", "human")}
ENV_NAMES |= {"offset_mode": ("absolute", "incremental"), "observation_reference_time": ("step_end", "measurement")}
ENV_LAWS = {
    "approach_damping_axes": ("normal", "all"), "approach_damping_profile": ("linear", "quadratic", "parabolic"),
    "obstacle_points": ("segments", "thesis"), "obstacle_inertia": ("point", "tool"),
}  # fmt: skip
"""The env's printed-law choices (docs/fidelity.md)."""
ENV_NAMES |= ENV_LAWS
ENV_OTHER = {"plant_effects", "plant_ranges", "plant", "osc", "circling_setting", "residual_base", "reward_weights", "observation_extras"}
ENV_OTHER |= {"clearance_reward_distance"}  # a number or None, ObstacleCircling only
"""Options that are no plain number, bool or name (objects, dicts), or only for one task: tested by hand below."""

OSC_NUMBERS = {
    "inverse_floor": Num(0.0, open_lo=True, good=(1e-6, 1.0)),  # > 0 with the robust inverse (the default)
    "null_space_dissipation": Num(0.0, good=(0.0, 100.0)),
    "singularity_gain": Num(0.0, good=(0.0, 1e3)),
    "singularity_threshold": Num(0.0, 1.0, open_lo=True),
    "force_kp": Num(0.0, good=(0.0, 10.0)),
    "force_ki": Num(0.0, good=(0.0, 100.0)),
    "force_kv": Num(0.0, good=(0.0, 100.0)),
    "force_integral_limit": Num(0.0, good=(0.0, 100.0)),
    "contact_threshold": Num(0.0, good=(0.0, 50.0)),
}
OSC_PER_AXIS = {"kp": Num(0.0, 1e5, good=(0.0, 1e4)), "damping_ratio": Num(0.0, 10.0, good=(0.0, 3.0))}
OSC_BOOLS = ("compensate_coriolis", "compensate_null_space_bias")
OSC_NAMES = {"inertia_inverse": ("robust", "plain"), "orientation_error": ("axis_angle", "euler_zxz")}
OSC_NAMES |= {"force_law": ("servo", "printed"), "singularity_potential": ("one_sided", "two_sided")}
PLANT_EFFECTS_NUMBERS = ("payload_error", "ft_force_noise", "ft_torque_noise")
PLANT_EFFECTS_JOINTS = ("joint_damping", "joint_friction")
GAINS = ("kp", "damping_ratio", "kd_approach", "kd_contact", "approach_threshold")


def _raises_naming(error: type[Exception], name: str) -> Any:
    return pytest.raises(error, match=re.escape(name))


def _short_episode(env: JS10Env, seed: int, steps: int = 3) -> None:
    """``steps`` random actions from ``reset(seed)``: every observation finite."""
    obs, _ = env.reset(seed=seed)
    assert np.isfinite(obs).all()
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, env.action_space.shape))
        assert np.isfinite(obs).all() and math.isfinite(reward)
        if terminated or truncated:
            break


# --------------------------------------------------------------------------- EnvConfig


def test_every_numeric_option_has_a_spec() -> None:
    numeric = set()
    for f in fields(EnvConfig):
        default = f.default
        scalar = isinstance(default, (int, float)) and not isinstance(default, bool)
        pair = isinstance(default, tuple) and default and all(isinstance(v, (int, float)) for v in default)
        if scalar or pair:
            numeric.add(f.name)
    assert numeric <= set(ENV_NUMERIC), f"numeric EnvConfig options without a spec here: {sorted(numeric - set(ENV_NUMERIC))}"
    covered = numeric | set(ENV_BOOLS) | set(ENV_NAMES) | ENV_OTHER
    assert covered >= ENV_FIELDS, f"EnvConfig options not tested here: {sorted(ENV_FIELDS - covered)}"


@pytest.mark.parametrize("name", [n for n in ENV_NUMERIC if n in ENV_FIELDS])
@settings(PROFILE, max_examples=12)
@given(data=st.data())
def test_bad_numeric_option_is_refused_naming_it(name: str, data: st.DataObject) -> None:
    value = data.draw(ENV_NUMERIC[name].bad(), label=name)
    with _raises_naming(ConfigError, name):
        JS10Env(**{name: value})


@pytest.mark.parametrize("name", [n for n in ENV_BOOLS if n in ENV_FIELDS])
@settings(PROFILE, max_examples=5)
@given(data=st.data())
def test_bad_bool_option_is_refused_naming_it(name: str, data: st.DataObject) -> None:
    value = data.draw(NOT_A_BOOL, label=name)
    with _raises_naming(ConfigError, name):
        JS10Env(**{name: value})


@pytest.mark.parametrize("name", list(ENV_NAMES))
@settings(PROFILE, max_examples=8)
@given(data=st.data())
def test_unknown_name_is_refused_naming_the_option(name: str, data: st.DataObject) -> None:
    allowed = ENV_NAMES[name]
    value = data.draw(NOT_A_NAME.filter(lambda v: v not in allowed and not (name == "render_mode" and v is None)), label=name)
    with _raises_naming(ConfigError, name):
        JS10Env(**{name: value})


@settings(PROFILE, max_examples=12)
@given(data=st.data())
def test_bad_dict_options_are_refused_naming_them(data: st.DataObject) -> None:
    weight = data.draw(NOT_A_NUMBER.filter(lambda v: not isinstance(v, float) or not math.isfinite(v)), label="weight")
    with _raises_naming(ConfigError, "reward_weights"):
        JS10Env(reward_weights={"instability": weight})
    term = data.draw(IDENTIFIER.filter(lambda t: t not in ("tracking", "effort", "termination", "instability")), label="term")
    with _raises_naming(ConfigError, term):
        JS10Env(reward_weights={term: 1.0})
    with _raises_naming(ConfigError, "kp"):
        JS10Env(residual_base={"kp": data.draw(NOT_A_NUMBER, label="kp")})
    with _raises_naming(ConfigError, "osc"):
        JS10Env(osc={data.draw(IDENTIFIER.filter(lambda t: t not in {f.name for f in fields(OSCConfig)}), label="field"): 1.0})
    with _raises_naming(ConfigError, "plant"):
        JS10Env(plant=data.draw(NOT_A_NAME.filter(lambda v: v is not None and not (isinstance(v, str) and (v == "nominal" or v in OOD_PLANTS))), label="plant"))


@settings(PROFILE, max_examples=12)
@given(data=st.data())
def test_clearance_reward_distance_is_a_number_in_its_range_for_obstacle_circling_only(data: st.DataObject) -> None:
    spec = Num(0.03, 1.0, open_lo=True)
    bad = data.draw(spec.bad().filter(lambda v: v is not None), label="bad")  # None is the default: no term
    with _raises_naming(ConfigError, "clearance_reward_distance"):
        JS10Env(task="ObstacleCircling", clearance_reward_distance=bad)
    good = data.draw(spec.good(), label="good")
    other = data.draw(st.sampled_from([t for t in TASKS if t != "ObstacleCircling"]), label="task")
    with _raises_naming(ConfigError, "clearance_reward_distance"):
        JS10Env(task=other, clearance_reward_distance=good)
    env = JS10Env(task="ObstacleCircling", clearance_reward_distance=good, reward_weights={"clearance_margin": 2.0})
    _short_episode(env, seed=data.draw(st.integers(0, 2**31 - 1), label="seed"))


@pytest.mark.parametrize(
    ("base", "match"),
    [
        ({"kp": 400.0, "stiffness": 1.0}, "unknown ['stiffness']"),
        ({1: 400.0}, "unknown [1]"),
        ({"damping_ratio": 1.0}, "must give 'kp'"),
        ({"kp": -1.0}, "kp must be within"),
        ({"kp": float("nan")}, "kp must be within"),
        ({"kp": 400.0, "damping_ratio": 9.0}, "damping_ratio must be within"),
    ],
)
def test_bad_residual_base_is_refused_naming_it(base: dict, match: str) -> None:
    """An unknown key, a missing kp or a bad value of residual_base raises ConfigError naming
    residual_base (not action_for's TypeError)."""
    with pytest.raises(ConfigError, match=re.escape("residual_base")) as raised:
        JS10Env(residual_base=base)
    assert match in str(raised.value)
    JS10Env(residual_base={"kp": 400.0, "damping_ratio": 1.0}).close()  # a good one still builds


def _good_env_value(name: str, options: dict[str, Any], data: st.DataObject) -> Any:
    if name == "task_dof":
        return data.draw(st.sampled_from((3, 6)) if options["task"] == "FreeMotion" else st.just(3), label=name)
    if name == "approach_threshold_range":  # around the default approach_threshold 0.1, unless drawn
        lo = data.draw(st.floats(1e-3, 0.1), label="threshold range min")
        return (lo, data.draw(st.floats(0.1, 1.0).filter(lambda hi: hi > lo), label="threshold range max"))
    return data.draw(ENV_NUMERIC[name].good(), label=name)


@settings(PROFILE, max_examples=50)
@given(data=st.data())
def test_good_options_run_an_episode(data: st.DataObject) -> None:
    task = data.draw(st.sampled_from(TASKS), label="task")
    options: dict[str, Any] = {"task": task}
    names = [n for n in ENV_NUMERIC if n in ENV_FIELDS and n != "approach_threshold"]
    for name in data.draw(st.lists(st.sampled_from(names), max_size=6, unique=True), label="options"):
        options[name] = _good_env_value(name, options, data)
    if options.get("offset_servo_gain", 0.0) > 0.0:
        options |= {"offset_mode": "incremental", "observation_reference_time": "measurement"}
    elif "offset_ramp_time" in options or data.draw(st.booleans(), label="incremental"):
        options["offset_mode"] = "incremental"
    if task != "Polishing":
        options.pop("force_servo_gain", None)
    if task == "ObstacleCircling" and "null_space_actions" in ENV_FIELDS:
        options["null_space_actions"] = data.draw(st.booleans(), label="null_space_actions")
    if "residual_scale" in options:  # a thesis action inside the drawn ranges (the defaults' when not drawn)
        k_lo, k_hi = options.get("stiffness_range", (25.0, 2500.0))
        z_lo, z_hi = options.get("damping_ratio_range", (0.3, 2.0))
        options["residual_base"] = {"kp": math.sqrt(k_lo * k_hi), "damping_ratio": 0.5 * (z_lo + z_hi)}
    options["action_mode"] = data.draw(st.sampled_from(("variable_impedance", "fixed_gains")), label="action_mode")
    if options["action_mode"] == "fixed_gains":
        options.pop("residual_scale", None), options.pop("residual_base", None)
    if "obstacle_influence" in options and "obstacle_influence_factor" in options:
        options["obstacle_influence"] = min(options["obstacle_influence"], 2.0 / options["obstacle_influence_factor"])
    extras = [n for n in OBSERVATION_EXTRAS if task == "Polishing" or n != "force_error_integral"]
    options["observation_extras"] = tuple(data.draw(st.lists(st.sampled_from(extras), max_size=4, unique=True), label="observation_extras"))
    if data.draw(st.booleans(), label="thesis_literal"):
        options["thesis_literal"] = True  # sets the printed laws itself
    else:
        for name in data.draw(st.lists(st.sampled_from(list(ENV_LAWS)), max_size=3, unique=True), label="laws"):
            options[name] = data.draw(st.sampled_from(ENV_LAWS[name]), label=name)
    _short_episode(JS10Env(**options), seed=data.draw(st.integers(0, 2**31 - 1), label="seed"))


# --------------------------------------------------------------------------- OSCConfig


def test_every_osc_field_is_tested() -> None:
    tested = set(OSC_NUMBERS) | set(OSC_PER_AXIS) | set(OSC_BOOLS) | set(OSC_NAMES) | {"task_axes"}
    assert {f.name for f in fields(OSCConfig)} == tested


@pytest.mark.parametrize("name", [*OSC_NUMBERS, *OSC_PER_AXIS])
@settings(PROFILE, max_examples=12)
@given(data=st.data())
def test_bad_osc_number_is_refused_naming_it(name: str, data: st.DataObject) -> None:
    spec = OSC_NUMBERS.get(name) or OSC_PER_AXIS[name]
    bad = spec.bad()
    if name in OSC_PER_AXIS:  # also six values with one bad one, or the wrong count
        good = spec.good()
        bad = st.one_of(
            bad, st.tuples(st.lists(good, min_size=5, max_size=5), bad).map(lambda p: [*p[0], p[1]]),
            st.lists(good, min_size=1, max_size=5), st.lists(good, min_size=7, max_size=8),
            st.lists(good, min_size=5, max_size=5).map(lambda v: [*v, True]),
        )  # fmt: skip
    value = data.draw(bad, label=name)
    with _raises_naming(ConfigError, name):
        OSCConfig(**{name: value})
    with _raises_naming(ConfigError, name):  # the same through the env's osc option
        JS10Env(osc={name: value})


@settings(PROFILE, max_examples=20)
@given(data=st.data())
def test_bad_osc_flags_names_and_axes_are_refused_naming_them(data: st.DataObject) -> None:
    for name in OSC_BOOLS:
        with _raises_naming(ConfigError, name):
            OSCConfig(**{name: data.draw(NOT_A_BOOL, label=name)})
    for name, allowed in OSC_NAMES.items():
        with _raises_naming(ConfigError, name):
            OSCConfig(**{name: data.draw(NOT_A_NAME.filter(lambda v, a=allowed: v not in a), label=name)})
    axes = data.draw(
        st.one_of(
            st.just(()), st.lists(st.integers(0, 5), min_size=2, max_size=6).filter(lambda a: len(set(a)) < len(a)).map(tuple),  # repeated
            st.lists(st.integers(), min_size=1, max_size=3).filter(lambda a: any(not 0 <= x <= 5 for x in a)).map(tuple),
            st.sampled_from([(True, 1), (0.0, 1.0, 2.0), ("0", "1", "2"), 3, None, "012", (None,)]),
        ),
        label="task_axes",
    )  # fmt: skip
    with _raises_naming(ConfigError, "task_axes"):
        OSCConfig(task_axes=axes)
    with _raises_naming(ConfigError, "inverse_floor"):  # > 0 with the robust inverse
        OSCConfig(inertia_inverse="robust", inverse_floor=0.0)


@settings(PROFILE, max_examples=30)
@given(data=st.data())
def test_good_osc_configs_run_an_episode(data: st.DataObject) -> None:
    osc: dict[str, Any] = {}
    for name in data.draw(st.lists(st.sampled_from([*OSC_NUMBERS, *OSC_PER_AXIS, *OSC_BOOLS, *OSC_NAMES]), max_size=6, unique=True), label="fields"):
        if name in OSC_BOOLS:
            osc[name] = data.draw(st.booleans(), label=name)
        elif name in OSC_NAMES:
            osc[name] = data.draw(st.sampled_from(OSC_NAMES[name]), label=name)
        elif name in OSC_PER_AXIS:
            good = OSC_PER_AXIS[name].good()
            osc[name] = data.draw(st.one_of(good, st.lists(good, min_size=6, max_size=6).map(tuple)), label=name)
        else:
            osc[name] = data.draw(OSC_NUMBERS[name].good(), label=name)
    if osc.get("inertia_inverse") == "plain":
        osc.pop("inverse_floor", None)
    OSCConfig(**osc)
    task = data.draw(st.sampled_from(TASKS), label="task")
    action_mode = data.draw(st.sampled_from(("variable_impedance", "fixed_gains")), label="action_mode")  # fixed gains: the OSC's kp acts
    _short_episode(JS10Env(task=task, osc=osc, action_mode=action_mode), seed=data.draw(st.integers(0, 2**31 - 1), label="seed"))


# --------------------------------------------------------------------------- PlantEffects, targets, baselines


@settings(PROFILE, max_examples=25)
@given(data=st.data())
def test_bad_plant_effects_are_refused_naming_them(data: st.DataObject) -> None:
    spec = Num(0.0, good=(0.0, 10.0))
    for name in PLANT_EFFECTS_NUMBERS:
        with _raises_naming(ConfigError, name):
            PlantEffects(**{name: data.draw(spec.bad(), label=name)})
    good = spec.good()
    for name in PLANT_EFFECTS_JOINTS:
        value = data.draw(
            st.one_of(
                spec.bad(), st.tuples(st.lists(good, min_size=5, max_size=5), spec.bad()).map(lambda p: (*p[0], p[1])),
                st.lists(good, max_size=5).map(tuple), st.lists(good, min_size=7, max_size=8).map(tuple), st.just("abcdef"),
                st.lists(good, min_size=5, max_size=5).map(lambda v: (*v, True)),
            ),
            label=name,
        )  # fmt: skip
        with _raises_naming(ConfigError, name):
            PlantEffects(**{name: value})


@settings(PROFILE, max_examples=8)
@given(data=st.data())
def test_good_plant_effects_run_an_episode(data: st.DataObject) -> None:
    joint = st.lists(st.floats(0.0, 5.0), min_size=6, max_size=6).map(tuple)
    effects = PlantEffects(
        data.draw(joint, label="joint_damping"), data.draw(joint, label="joint_friction"), data.draw(st.floats(0.0, 1.0), label="payload_error"),
        data.draw(st.floats(0.0, 1.0), label="ft_force_noise"), data.draw(st.floats(0.0, 0.05), label="ft_torque_noise"),
    )  # fmt: skip
    _short_episode(JS10Env(task=data.draw(st.sampled_from(TASKS), label="task"), plant_effects=effects), seed=data.draw(st.integers(0, 1000)))


def _bad_array(shape: tuple[int, ...]) -> st.SearchStrategy[Any]:
    n = int(np.prod(shape))
    good = st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n).map(lambda v: np.array(v).reshape(shape))
    return st.one_of(
        good.map(lambda a: a.reshape(-1)[:-1]),  # a wrong shape
        st.tuples(good, st.sampled_from([math.nan, math.inf, -math.inf])).map(lambda p: np.where(np.arange(n).reshape(shape) == 0, p[1], p[0])),
        good.map(lambda a: a > 0), good.map(lambda a: a.astype(str)), st.sampled_from([None, "abc", 1.0]),
    )  # fmt: skip


@settings(PROFILE, max_examples=20)
@given(data=st.data())
def test_bad_targets_are_refused_naming_the_field(data: st.DataObject) -> None:
    for name, shape in (("position", (3,)), ("velocity", (6,)), ("acceleration", (6,))):
        kwargs = {"position": np.zeros(3), name: data.draw(_bad_array(shape), label=name)}
        with _raises_naming(InputError, f"MotionTarget.{name}"):
            MotionTarget(**kwargs)
    rotation = data.draw(st.one_of(_bad_array((3, 3)), st.sampled_from([np.diag([1.0, 1.0, -1.0]), 2.0 * np.eye(3), np.zeros((3, 3))])), label="rotation")
    with _raises_naming(InputError, "MotionTarget.rotation"):
        MotionTarget(np.zeros(3), rotation)
    with _raises_naming(InputError, "ForceTarget.task_rotation"):
        ForceTarget(rotation, (False, False, True), np.zeros(6))
    with _raises_naming(InputError, "ForceTarget.wrench"):
        ForceTarget(np.eye(3), (False, False, True), data.draw(_bad_array((6,)), label="wrench"))
    axes = data.draw(st.sampled_from([(0, 0, 1), (False, True), "xyz", None, (False, False, "yes"), (False, False, True, False)]), label="axes")
    for name in ("force_axes", "moment_axes"):
        with _raises_naming(InputError, f"ForceTarget.{name}"):
            ForceTarget(np.eye(3), **{"force_axes": (False, False, True), "wrench": np.zeros(6), name: axes})


def test_good_targets_keep_the_arrays_given() -> None:
    position, rotation = np.array([0.1, 0.2, 0.3]), np.eye(3)
    target = MotionTarget(position, rotation)
    assert target.position is position and target.rotation is rotation
    assert MotionTarget([1, 2, 3]).position.dtype == np.float64  # ints become floats
    wrench = np.zeros(6)
    assert ForceTarget(rotation, (False, False, True), wrench).wrench is wrench


@settings(PROFILE, max_examples=15)
@given(data=st.data())
def test_bad_baseline_variants_are_refused_naming_the_field(data: st.DataObject) -> None:
    good = BASELINES["freemotion-3dof"]
    args = {"name": good.name, "env_id": good.env_id, "env_kwargs": good.env_kwargs, "description": good.description, "thesis_figure": good.thesis_figure}
    with _raises_naming(ConfigError, "gains"):
        BaselineVariant(**args, gains={"kp": data.draw(Num(0.0).bad(), label="kp")})
    with _raises_naming(ConfigError, "gains"):
        BaselineVariant(
            **args,
            gains={data.draw(IDENTIFIER.filter(lambda t: t not in GAINS), label="gain"): 1.0},
        )
    with _raises_naming(ConfigError, "env_kwargs"):
        BaselineVariant(**{**args, "env_kwargs": {data.draw(IDENTIFIER.filter(lambda t: t not in ENV_FIELDS), label="option"): 1}})
    field = data.draw(st.sampled_from(("name", "env_id", "description", "thesis_figure")), label="field")
    with _raises_naming(ConfigError, field):
        BaselineVariant(**{**args, field: data.draw(st.sampled_from(["", None, 3, b"x"]), label="value")})
