"""The env's compiled physics loop (js10_env.sim_loop): MuJoCo's struct layout as checked, and
episodes identical to the bit to the step-by-step path, also where the loop hands steps back
to Python (instability, collisions, force limit, contact buffers too small)."""

import ctypes
import math
from typing import Any

import numpy as np
import pytest

from js10_env.control import kernels
from js10_env.env import JS10Env
from js10_env.errors import ConfigError
from js10_env.sim_loop import mujoco_layout

pytestmark = pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="the compiled loop needs numba")


def _episode(env: JS10Env, seed: int, actions: str, max_steps: int = 10_000, before: Any = None) -> dict[str, Any]:
    obs, _ = env.reset(seed=seed)
    if before is not None:
        before(env)
    rng = np.random.default_rng(seed)
    observations, rewards, infos = [obs], [], []
    for _ in range(max_steps):
        action = rng.uniform(-1.0, 1.0, env.action_space.shape) if actions == "random" else env.action_for(2500.0, 1.0)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    d = env.plant.data
    return {
        "obs": np.array(observations), "rewards": rewards, "infos": infos, "qpos": d.qpos.copy(), "qvel": d.qvel.copy(),
        "xfrc": d.xfrc_applied.copy(), "steps": env.physics_step_count, "time": d.time,
    }  # fmt: skip


def _same(x: Any, y: Any) -> bool:
    if isinstance(x, dict):
        return isinstance(y, dict) and x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, float) and math.isnan(x):
        return isinstance(y, float) and math.isnan(y)
    return type(x) is type(y) and x == y


def _assert_same(a: dict[str, Any], b: dict[str, Any]) -> None:
    np.testing.assert_array_equal(a["obs"], b["obs"])
    assert a["rewards"] == b["rewards"]
    assert len(a["infos"]) == len(b["infos"])
    for x, y in zip(a["infos"], b["infos"], strict=True):
        assert _same(x, y), (x, y)
    for key in ("qpos", "qvel", "xfrc"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert a["steps"] == b["steps"] and a["time"] == b["time"]


def _both(kwargs: dict[str, Any], seed: int, actions: str, **episode: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    fast, slow = JS10Env(physics_loop="compiled", **kwargs), JS10Env(physics_loop="per_step", **kwargs)
    assert fast.physics_loop == "compiled" and slow.physics_loop == "per_step"
    return _episode(fast, seed, actions, **episode), _episode(slow, seed, actions, **episode)


def test_mujoco_layout_reads_what_the_bindings_read() -> None:
    layout = mujoco_layout()
    assert layout is not None
    env = JS10Env(task="Polishing", physics_loop="compiled")
    env.reset(seed=0)
    d = env.plant.data
    ints = np.frombuffer((ctypes.c_int32 * (layout.nl // 4 + 1)).from_address(d._address), dtype=np.int32)
    for _ in range(400):  # into contact with the workpiece
        env.step(env.action_for(2500.0, 1.0, 100.0, 20.0))
        assert ints[layout.ncon // 4] == d.ncon and ints[layout.nl // 4] == d.nl
    assert d.ncon >= 1


@pytest.mark.parametrize(
    ("kwargs", "actions"),
    [
        ({"task": "FreeMotion"}, "random"),
        ({"task": "FreeMotion", "task_dof": 6}, "thesis"),
        ({"task": "SingularApproach"}, "random"),
        ({"task": "ObstacleCircling"}, "random"),  # the obstacle's potential inside the loop
        ({"task": "ObstacleCircling", "thesis_setting": True}, "thesis"),
        ({"task": "ObstacleCircling", "obstacle_gain": 1e-2, "joint_limit_gain": 200.0}, "random"),  # the trained policies' setting
        ({"task": "SingularApproach", "joint_limit_gain": 200.0, "joint_limit_margin": 1.5}, "random"),  # the potential acting
        ({"task": "Polishing"}, "random"),  # contact, friction, F/T noise, the impact latch
        ({"task": "Polishing", "thesis_setting": True}, "thesis"),
        ({"task": "ObstacleCircling", "obstacle_inertia": "tool"}, "random"),  # eq. 4.6 with the tool's Lambda(X)
        ({"task": "Polishing", "approach_damping_profile": "parabolic"}, "random"),  # eq. 4.19's other reading
    ],
)
def test_compiled_loop_gives_the_step_by_step_episode_to_the_bit(kwargs: dict[str, Any], actions: str) -> None:
    fast, slow = _both(kwargs, seed=5, actions=actions)
    _assert_same(fast, slow)
    assert len(fast["rewards"]) > 50


def test_handed_back_steps_terminate_as_on_the_step_by_step_path() -> None:
    def blow_up(env: JS10Env) -> None:
        env.plant.data.qvel[:] = 1e6

    fast, slow = _both({"task": "FreeMotion"}, seed=1, actions="thesis", before=blow_up)
    _assert_same(fast, slow)
    assert fast["infos"][-1]["termination"] == "unstable_simulation" and len(fast["rewards"]) == 1

    fast, slow = _both({"task": "Polishing", "force_safety_limit": 8.0}, seed=2, actions="thesis")  # the impact is larger
    _assert_same(fast, slow)
    assert fast["infos"][-1]["termination"] == "force_limit"

    fast, slow = _both({"task": "ObstacleCircling", "obstacle_avoidance": False}, seed=3, actions="thesis")
    _assert_same(fast, slow)
    assert fast["infos"][-1]["termination"].startswith("collision_with")


def test_too_small_contact_buffers_hand_the_step_to_python() -> None:
    def shrink(env: JS10Env) -> None:  # the plant grows them when it scans the contacts itself
        env.plant._surface_index = np.zeros(0, dtype=np.int64)
        env.plant._surface_force = np.zeros(0)

    env = JS10Env(task="Polishing", physics_loop="compiled")
    fast = _episode(env, 4, "thesis", before=shrink)
    _assert_same(fast, _episode(JS10Env(task="Polishing", physics_loop="per_step"), 4, "thesis", before=shrink))
    assert fast["infos"][-1]["episode_metrics"]["impact_peak_N"] > 5.0
    assert env.plant._surface_index.size > 0  # grown by the plant on a handed-back step


def test_physics_loop_argument_is_checked() -> None:
    with pytest.raises(ConfigError, match="physics_loop must be"):
        JS10Env(physics_loop="gpu")
    with pytest.raises(ConfigError, match="physics_loop='compiled' needs the compiled dynamics"):
        JS10Env(physics_loop="compiled", model_dynamics="pinocchio")
    assert JS10Env(model_dynamics="pinocchio").physics_loop == "per_step"
    assert JS10Env(record_trace=True).physics_loop == "compiled"  # built, but a trace is recorded step by step


def test_a_wrong_layout_does_not_pass_the_check(monkeypatch: pytest.MonkeyPatch) -> None:
    """A layout that reads the wrong fields fails mujoco_layout's check (the env then runs step by step)."""
    import js10_env.sim_loop as sim_loop

    real = sim_loop._ctypes_struct

    def shifted(name: str, structs: Any, ast: Any, made: dict[str, Any]) -> Any:
        cls = real(name, structs, ast, made)
        if name != "mjData":
            return cls
        fields = list(cls._fields_)
        fields.insert([f[0] for f in fields].index("ncon"), ("extra", ctypes.c_int))  # one int too many before ncon
        return type("mjData", (ctypes.Structure,), {"_fields_": fields})

    sim_loop.mujoco_layout.cache_clear()
    monkeypatch.setattr(sim_loop, "_ctypes_struct", shifted)
    assert sim_loop.mujoco_layout() is None
    monkeypatch.undo()
    sim_loop.mujoco_layout.cache_clear()
    assert sim_loop.mujoco_layout() is not None
