"""Simulator failures end the episode as ``unstable_simulation`` on both physics paths.

Every MuJoCo warning raised during a policy step (bad controls, qpos, qvel or qacc, a full
contact or constraint arena, a singular inertia) and every non-finite torque of the controller
ends the episode with ``info["termination"] == "unstable_simulation"``, the last finite
observation and the reward's instability term, the same episode on the compiled loop
(js10_env.sim_loop) and step by step (js10_env.physics).

How each failure is provoked:

- a non-finite torque: the controller's stiffness set to NaN after each action
  (``set_gains`` wrapped), so that the OSC's torque is NaN; caught before MuJoCo gets it;
- BADQPOS / BADQVEL: a joint position or speed of 1e11 (beyond MuJoCo's 1e10) before a step;
- BADQACC: joint speeds of 1e5 rad/s, which give accelerations beyond 1e10; MuJoCo resets the
  data, so the speeds are small afterwards and only the warning tells;
- BADCTRL: a NaN control value written into ``mjData.ctrl`` just before one ``mj_step`` (the
  motors are ``ctrllimited``, so MuJoCo clamps huge or infinite controls and only a NaN is
  bad; the controller's NaN torques are caught before they get there);
- CNSTRFULL: the plant built with a tiny arena (``<size memory=...>``) and the obstacle moved
  onto the arm, so that MuJoCo has no room for the contacts' constraints;
- every warning counter, CONTACTFULL and INERTIA included: the counter raised right after one
  ``mj_step`` as MuJoCo's ``mj_warning`` does. This plant gives no arena size at which contacts
  overflow without MuJoCo's fatal stack error first, so CONTACTFULL is only emulated.

``mj_step`` is wrapped on the compiled loop by pointing the loop at a ctypes callback instead
of libmujoco's ``mj_step`` (the loop calls it through its address), and step by step by
patching ``mujoco.mj_step``.
"""

from __future__ import annotations

import ctypes
import itertools
import math
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np
import pytest

import js10_env.plant as plant_module
from js10_env import sim_loop
from js10_env.control import kernels
from js10_env.env import INSTABILITY_PENALTY, JS10Env

pytestmark = pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="the compiled loop needs numba")

PATHS = ("compiled", "per_step")
WARNINGS = {name: int(w) for name, w in mujoco.mjtWarning.__members__.items() if name != "mjNWARNING"}
_FATAL = getattr(mujoco, "FatalError", ValueError)  # mju_error in the bindings (a ValueError in older ones)
_STEP_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)
Hook = Callable[[int, Any, Any, Callable[[Any, Any], None]], None]


def _wrap_mj_step(env: JS10Env, hook: Hook, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every ``mj_step`` of the env's plant becomes ``hook(call, model, data, mj_step)``."""
    model, data, real = env.plant.model, env.plant.data, mujoco.mj_step
    calls = itertools.count()

    def step(*_: Any) -> None:
        hook(next(calls), model, data, real)

    loop = env.physics._loop
    if loop is not None:
        callback = _STEP_FN(step)
        loop["ints"][sim_loop.I_STEP_FN] = ctypes.cast(callback, ctypes.c_void_p).value
        env._test_mj_step = callback  # type: ignore[attr-defined]  # alive as long as the env
    else:
        monkeypatch.setattr(mujoco, "mj_step", lambda m, d: step() if d is data else real(m, d))


def _episode(
    loop: str, kwargs: dict[str, Any], monkeypatch: pytest.MonkeyPatch, before: Callable[[JS10Env], None] | None = None,
    hook: Hook | None = None, steps: int = 6, seed: int = 3,
) -> dict[str, Any]:  # fmt: skip
    env = JS10Env(physics_loop=loop, **kwargs)
    assert env.physics_loop == loop
    obs, _ = env.reset(seed=seed)
    if before is not None:
        before(env)
    if hook is not None:
        _wrap_mj_step(env, hook, monkeypatch)
    observations, rewards, infos = [obs], [], []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_for(2500.0, 1.0))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    d = env.plant.data
    warnings = {name: int(d.warning.number[k]) for name, k in WARNINGS.items()}
    return {
        "obs": np.array(observations), "rewards": rewards, "infos": infos, "qpos": d.qpos.copy(), "qvel": d.qvel.copy(),
        "steps": env.physics_step_count, "warnings": warnings,
    }  # fmt: skip


def _same(x: Any, y: Any) -> bool:
    if isinstance(x, dict):
        return isinstance(y, dict) and x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, float) and math.isnan(x):
        return isinstance(y, float) and math.isnan(y)
    return type(x) is type(y) and x == y


def _both(kwargs: dict[str, Any], monkeypatch: pytest.MonkeyPatch, **episode: Any) -> dict[str, Any]:
    """The episode on both paths, checked equal; the compiled one."""
    fast = _episode("compiled", kwargs, monkeypatch, **episode)
    slow = _episode("per_step", kwargs, monkeypatch, **episode)
    np.testing.assert_array_equal(fast["obs"], slow["obs"])
    assert fast["rewards"] == slow["rewards"]
    assert len(fast["infos"]) == len(slow["infos"]) and all(_same(x, y) for x, y in zip(fast["infos"], slow["infos"], strict=True))
    np.testing.assert_array_equal(fast["qpos"], slow["qpos"])
    np.testing.assert_array_equal(fast["qvel"], slow["qvel"])
    assert fast["steps"] == slow["steps"] and fast["warnings"] == slow["warnings"]
    return fast


def _assert_unstable(run: dict[str, Any], warning: str | None = None, policy_step: int = 0) -> None:
    """The episode ended unstable at ``policy_step`` with a finite observation (the one before)
    and the instability term as the whole reward; ``warning`` (if given) was raised."""
    info = run["infos"][-1]
    assert len(run["infos"]) == policy_step + 1
    assert info["termination"] == "unstable_simulation"
    obs = run["obs"]
    assert np.isfinite(obs).all()
    np.testing.assert_array_equal(obs[-1], obs[-2])  # the last finite observation, kept
    assert run["rewards"][-1] == INSTABILITY_PENALTY == info["reward_instability"]
    assert info["is_success"] is False and info["episode_metrics"]["terminated"] == 1.0
    if warning is not None:
        assert run["warnings"][warning] >= 1, run["warnings"]


# --------------------------------------------------------------------------- the controller


def _nan_stiffness(env: JS10Env) -> None:
    controller, set_gains = env.controller, env.controller.set_gains

    def nan_gains(*args: Any, **kwargs: Any) -> None:
        set_gains(*args, **kwargs)
        controller.kp = controller.kp.copy()  # the general law's gains, and the lean law's below
        controller.kp[0] = controller._kp_k[0] = math.nan

    controller.set_gains = nan_gains  # type: ignore[method-assign]


@pytest.mark.parametrize("kwargs", [{"task": "FreeMotion"}, {"task": "Polishing"}, {"task": "ObstacleCircling"}])
def test_a_nonfinite_torque_ends_the_episode_before_mujoco_steps_with_it(kwargs: dict[str, Any], monkeypatch: pytest.MonkeyPatch) -> None:
    run = _both(kwargs, monkeypatch, before=_nan_stiffness)
    _assert_unstable(run)
    assert run["steps"] == 0  # no mj_step ran with it
    assert not any(run["warnings"].values())  # MuJoCo never saw it (no BADCTRL)


def test_a_nonfinite_torque_of_the_numpy_controller_ends_the_episode(monkeypatch: pytest.MonkeyPatch) -> None:
    kwargs = {"task": "FreeMotion", "osc": {"orientation_error": "euler_zxz"}}  # not the compiled law: numpy OSC per step
    env = JS10Env(**kwargs)
    assert not env.controller.compiled and env.physics_loop == "per_step"
    run = _episode("per_step", kwargs, monkeypatch, before=_nan_stiffness)
    _assert_unstable(run)
    assert run["steps"] == 0 and not any(run["warnings"].values())


def test_torques_finite() -> None:
    assert sim_loop.torques_finite(np.array([1.0, -2.0, 1e300]))
    for bad in (math.nan, math.inf, -math.inf):
        assert not sim_loop.torques_finite(np.array([0.0, bad, 0.0]))


# --------------------------------------------------------------------------- MuJoCo's own warnings


def _set(field: str, value: float, index: Any = 0) -> Callable[[JS10Env], None]:
    def before(env: JS10Env) -> None:
        getattr(env.plant.data, field)[index] = value

    return before


@pytest.mark.parametrize(
    ("before", "warning"),
    [
        (_set("qpos", 1e11), "mjWARN_BADQPOS"),
        (_set("qvel", 1e11), "mjWARN_BADQVEL"),
        (_set("qvel", 1e5, slice(None)), "mjWARN_BADQACC"),
    ],
    ids=["BADQPOS", "BADQVEL", "BADQACC"],
)
def test_a_bad_state_ends_the_episode(before: Callable[[JS10Env], None], warning: str, monkeypatch: pytest.MonkeyPatch) -> None:
    run = _both({"task": "FreeMotion"}, monkeypatch, before=before)
    _assert_unstable(run, warning)
    assert {k for k, v in run["warnings"].items() if v} == {warning}
    assert run["steps"] == 1
    if warning == "mjWARN_BADQACC":  # MuJoCo reset the data: the speeds look fine, only the warning tells
        assert np.abs(run["qvel"]).max() < 1.0


def test_a_nan_control_ends_the_episode(monkeypatch: pytest.MonkeyPatch) -> None:
    def nan_control(call: int, model: Any, data: Any, mj_step: Callable[[Any, Any], None]) -> None:
        if call == 47:  # the 3rd policy step's 8th physics step
            data.ctrl[2] = math.nan
        mj_step(model, data)

    run = _both({"task": "FreeMotion"}, monkeypatch, hook=nan_control)
    _assert_unstable(run, "mjWARN_BADCTRL", policy_step=2)
    assert run["steps"] == 48


@pytest.mark.parametrize("warning", list(WARNINGS))
def test_every_warning_counter_ends_the_episode(warning: str, monkeypatch: pytest.MonkeyPatch) -> None:
    def raise_warning(call: int, model: Any, data: Any, mj_step: Callable[[Any, Any], None]) -> None:
        mj_step(model, data)
        if call == 47:
            data.warning.number[WARNINGS[warning]] += 1  # as mj_warning does

    run = _both({"task": "FreeMotion"}, monkeypatch, hook=raise_warning)
    _assert_unstable(run, warning, policy_step=2)
    assert run["steps"] == 48


def _small_arena(monkeypatch: pytest.MonkeyPatch, nbytes: int) -> None:
    build = plant_module.build_mjcf

    def with_arena(*args: Any, **kwargs: Any) -> str:
        xml = build(*args, **kwargs)
        head = '<mujoco model="js10">'
        assert head in xml
        return xml.replace(head, f'{head}<size memory="{nbytes}"/>', 1)

    monkeypatch.setattr(plant_module, "build_mjcf", with_arena)


def _obstacle_on_the_wrist(env: JS10Env) -> None:
    d = env.plant.data
    d.mocap_pos[env._mocap_obstacle] = d.site_xpos[env.plant.model.site("ft_sensor").id]
    env.plant.forward()


def test_a_full_constraint_arena_ends_the_episode(monkeypatch: pytest.MonkeyPatch) -> None:
    kwargs = {"task": "ObstacleCircling", "exact_plant": True}
    # An arena that holds the contacts but not their constraints: found step by step, where
    # MuJoCo's fatal "stack overflow" (too small an arena for its own scratch) is a Python
    # exception; the compiled loop then runs the same steps in the same memory.
    for nbytes in range(1600, 6000, 100):
        with monkeypatch.context() as patch:
            _small_arena(patch, nbytes)
            try:
                slow = _episode("per_step", kwargs, patch, before=_obstacle_on_the_wrist)
            except (_FATAL, ValueError) as error:
                assert "stack" in str(error)
                continue
        if slow["warnings"]["mjWARN_CNSTRFULL"]:
            break
    else:
        pytest.skip("no arena size between 1600 and 6000 bytes gives MuJoCo's CNSTRFULL without a stack overflow")
    with monkeypatch.context() as patch:
        _small_arena(patch, nbytes)
        run = _both(kwargs, patch, before=_obstacle_on_the_wrist)
    _assert_unstable(run, "mjWARN_CNSTRFULL")
    assert run["steps"] == 1


def test_warnings_before_the_policy_step_do_not_end_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """Only a change during the policy step counts (the snapshot is taken at its start)."""

    def earlier_warning(env: JS10Env) -> None:
        env.plant.data.warning.number[WARNINGS["mjWARN_CONTACTFULL"]] += 3

    run = _both({"task": "FreeMotion"}, monkeypatch, before=earlier_warning, steps=3)
    assert "termination" not in run["infos"][-1] and len(run["infos"]) == 3
