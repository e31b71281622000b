"""Where an env step's time goes, per task: the compiled physics loop
(``sim_loop.run_physics_steps``) per physics step against ``mj_step`` alone on a copy of the
same state, and the per-policy-step Python around the loop (the env's methods, each timed by a
wrapper: action decoding, observation, F/T reading, the task's metric records, ...).

Random actions, ``--episodes`` whole episodes per task from seeds 0, 1, ... (resets and one
warm-up step not timed).
Timings drift with the machine (see ``bench_env.py``); the split between the parts is what this
is for. Run: python benchmarks/env_step_profile.py [--episodes 4] [--task Polishing ...]
"""

from __future__ import annotations

import argparse
import collections
import time
from typing import Any

import mujoco
import numpy as np

import js10_env.physics as env_module
from js10_env.env import JS10Env
from js10_env.tasks import TASKS

#: (part of the env, method, label): the Python around the compiled loop, by part
WRAPPED = (
    ("actions", "prepare", "actions.prepare"),
    ("actions", "decode", "actions.decode"),
    ("references", "physics", "references.physics"),
    ("physics", "run", "_physics_steps"),
    ("env", "_observation", "_observation"),
    ("physics", "read_ft", "physics.read_ft"),
    ("physics", "clearance", "physics.clearance"),
    ("obstacle_potential", "near", "obstacle.near"),
)


def profile(task: str, episodes: int) -> None:
    """Split ``episodes`` random-action episodes of ``task`` into its parts, and print the split."""
    env = JS10Env(task=task)
    if env.physics_loop != "compiled":
        print(f"{task}: the compiled loop is not available here ({env.physics_loop}); nothing to split")
        return
    env.reset(seed=episodes)  # warm-up, not timed: loads the compiled kernels
    env.step(env.action_space.sample())
    spent: dict[str, float] = collections.defaultdict(float)
    physics_steps = [0]
    _instrument(env, spent)
    loop = env_module.run_physics_steps
    env_module.run_physics_steps = timed = _timed_loop(loop, spent, physics_steps)
    try:
        steps, total, raw = _run_episodes(env, episodes)
    finally:
        env_module.run_physics_steps = loop
    _report(task, steps, total, raw, spent, physics_steps[0])
    print(f"  the compiled loop's call with no physics step: {_call_overhead(loop, timed.last_args) * 1e6:.1f} us (its dispatch)")


def _wrap(obj: Any, name: str, label: str, spent: dict[str, float]) -> None:
    """Replace method ``name`` of ``obj`` by a wrapper that adds its time to ``spent[label]``."""
    inner = getattr(obj, name)

    def timed(*args: Any, **kwargs: Any) -> Any:
        t = time.perf_counter()
        result = inner(*args, **kwargs)
        spent[label] += time.perf_counter() - t
        return result

    setattr(obj, name, timed)


def _instrument(env: JS10Env, spent: dict[str, float]) -> None:
    """Time the env's parts of :data:`WRAPPED` and the task's record, reward and policy update."""
    for part, name, label in WRAPPED:
        obj = env if part == "env" else getattr(env, part)
        if obj is not None:
            _wrap(obj, name, label, spent)
    for name in ("record", "reward_terms", "policy_update"):
        if hasattr(env.task, name):
            _wrap(env.task, name, f"task.{name}", spent)


def _timed_loop(loop: Any, spent: dict[str, float], physics_steps: list[int]) -> Any:
    """The compiled loop, timed, counting the physics steps it runs into ``physics_steps[0]``."""

    def timed_loop(*args: Any) -> Any:
        t = time.perf_counter()
        result = loop(*args)
        spent["run_physics_steps"] += time.perf_counter() - t
        physics_steps[0] += result[0] - args[2] + (1 if result[1] != 0 else 0)
        timed_loop.last_args = args  # type: ignore[attr-defined]
        return result

    return timed_loop


def _call_overhead(loop: Any, args: tuple[Any, ...], calls: int = 2000) -> float:
    """The compiled loop's cost per call with no physics step to run (start = stop): numba's dispatch
    of its arguments, which is all one compiled call for N arms could save per arm (s)."""
    empty = list(args)
    empty[2] = empty[3]
    t = time.perf_counter()
    for _ in range(calls):
        loop(*empty)
    return (time.perf_counter() - t) / calls


def _run_episodes(env: JS10Env, episodes: int) -> tuple[int, float, list[float]]:
    """(env steps, their total time in s, raw ``mj_step`` times on copies of the state every 25 steps)."""
    rng = np.random.default_rng(0)
    steps, total, raw = 0, 0.0, []
    for episode in range(episodes):
        env.reset(seed=episode)
        while True:
            action = rng.uniform(-1.0, 1.0, env.action_space.shape)
            t = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(action)
            total += time.perf_counter() - t
            steps += 1
            if steps % 25 == 0:  # mj_step alone on a copy of this state, 200 steps
                m = env.plant.model
                copy = mujoco.MjData(m)
                mujoco.mj_copyData(copy, m, env.plant.data)
                t = time.perf_counter()
                for _ in range(200):
                    mujoco.mj_step(m, copy)
                raw.append((time.perf_counter() - t) / 200)
            if terminated or truncated:
                break
    return steps, total, raw


def _report(task: str, steps: int, total: float, raw: list[float], spent: dict[str, float], physics_steps: int) -> None:
    us = 1e6 / steps
    per_physics = spent["run_physics_steps"] / max(physics_steps, 1) * 1e6
    outside = total * us - spent["run_physics_steps"] * us
    print(f"{task}: {steps} env steps, {total * us:.0f} us each ({1e6 / (total * us):.0f} env steps/s)")
    alone = np.median(raw) * 1e6
    print(f"  compiled loop {spent['run_physics_steps'] * us:.0f} us: {per_physics:.2f} us per physics step; mj_step alone {alone:.2f} us (median)")
    print(f"  outside the loop {outside:.0f} us, of which:")
    for name, seconds in sorted(spent.items(), key=lambda item: -item[1]):
        if name not in ("run_physics_steps", "_physics_steps"):
            print(f"    {name:22s} {seconds * us:6.1f} us")
    print(f"    {'_physics_steps, rest':22s} {(spent['_physics_steps'] - spent['run_physics_steps']) * us:6.1f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--task", action="append", choices=sorted(TASKS), help="only this task (repeatable)")
    args = parser.parse_args()
    for task in args.task or ["FreeMotion", "SingularApproach", "ObstacleCircling", "Polishing"]:
        profile(task, args.episodes)


if __name__ == "__main__":
    main()
