"""Env speed per task with random actions: env steps/s in one process and with two envs in SB3's
SubprocVecEnv, the controlled physics steps/s that makes (x frame_skip = 20: model update, OSC,
mj_step and bookkeeping at 1 kHz), and its ratio to raw mj_step of the same plant, in one run.

The machine's speed drifts by up to +-30 % within minutes, so a third measurement interleaves
the two: rounds of 60 env steps and 1000 raw mj_steps (on a copy of the env's MjData) back to
back (the actions drawn before each round's timing); the median over the rounds of (time of an env step) / (time of a raw mj_step) is the env
step's cost in raw mj_steps, which a drift changes much less than either rate ("cost" below), and
"env/s at raw" = the best raw mj_step rate / that cost.

Run: python benchmarks/bench_env.py [--steps 1000] [--repeats 3] [--rounds 25] (best of the
repeats) [--env ID ...] [--env-kwargs JSON] (e.g. '{"physics_loop": "per_step"}' for the
one-compiled-call-per-physics-step path, or another task setting) [--markdown] (also print the
results as a Markdown table, with the machine, the date and the command line, for docs/speed.md).
"""

from __future__ import annotations

import argparse
import datetime
import json
import shlex
import statistics
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np
from machine_info import machine  # benchmarks/ (the script's folder is on sys.path)

import js10_env

ENV_KWARGS: dict = {}
"""Keyword arguments for every env made here (``--env-kwargs``)."""


def _sampled_actions(env: gym.Env, steps: int, seed: int | None = 0) -> list[np.ndarray]:
    """``steps`` actions from the env's own sampler, drawn before any timing: Gymnasium's
    ``Box.sample`` takes about 35 us, some 8 % of an env step (measured 2026-12-22)."""
    if seed is not None:
        env.action_space.seed(seed)
    return [env.action_space.sample() for _ in range(steps)]


def _single(env_id: str, steps: int) -> float:
    env = gym.make(env_id, **ENV_KWARGS)
    env.reset(seed=0)
    actions = _sampled_actions(env, steps)
    t = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - t)
    env.close()
    return rate


def _subproc(env_id: str, steps: int) -> float:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(env_id, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv, env_kwargs=ENV_KWARGS)
    venv.reset()
    rng = np.random.default_rng(0)
    shape = (2, *venv.action_space.shape)
    t = time.perf_counter()
    for _ in range(steps // 2):
        venv.step(rng.uniform(-1.0, 1.0, shape).astype(np.float32))
    rate = 2 * (steps // 2) / (time.perf_counter() - t)
    venv.close()
    return rate


def _raw_mj_step(env_id: str, steps: int) -> float:
    env = gym.make(env_id, **ENV_KWARGS)
    env.reset(seed=0)
    m, d = env.unwrapped.plant.model, env.unwrapped.plant.data
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    rate = steps / (time.perf_counter() - t)
    env.close()
    return rate


def _interleaved(env_id: str, rounds: int, env_steps: int = 60, raw_steps: int = 1000) -> float:
    """Median over ``rounds`` of (seconds per env step) / (seconds per raw mj_step), measured
    back to back (module docstring)."""
    env = gym.make(env_id, **ENV_KWARGS)
    env.reset(seed=0)
    env.action_space.seed(0)
    m = env.unwrapped.plant.model
    raw_data = mujoco.MjData(m)
    mujoco.mj_copyData(raw_data, m, env.unwrapped.plant.data)
    costs = []
    for _ in range(rounds):
        actions = _sampled_actions(env, env_steps, seed=None)
        t = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        per_env_step = (time.perf_counter() - t) / env_steps
        t = time.perf_counter()
        for _ in range(raw_steps):
            mujoco.mj_step(m, raw_data)
        costs.append(per_env_step / ((time.perf_counter() - t) / raw_steps))
    env.close()
    return statistics.median(costs)


def markdown_table(rows: list[tuple], env_kwargs: dict) -> str:
    """The results as a Markdown table, headed by the command, the machine and the date."""
    command = "python benchmarks/bench_env.py " + shlex.join(sys.argv[1:])
    lines = [
        f"`{command.strip()}`",
        "",
        f"Machine: {machine()}; {datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}"
        + (f"; env kwargs `{json.dumps(env_kwargs)}`" if env_kwargs else "")
        + ".",
        "",
        "| env id | env steps/s, 1 process | 2 x SubprocVecEnv | physics steps/s | raw mj_step/s | ratio | cost (raw mj_steps) | env/s at raw |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for env_id, single, sub, physics, raw, cost in rows:
        lines.append(f"| {env_id} | {single:.0f} | {sub:.0f} | {physics:.0f} | {raw:.0f} | {physics / raw:.2f} | {cost:.1f} | {raw / cost:.0f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=25, help="rounds of the interleaved measurement")
    parser.add_argument("--env", action="append", choices=list(js10_env.ENV_IDS), help="only this env id (repeatable)")
    parser.add_argument("--env-kwargs", default="{}", help='JSON of env kwargs, e.g. \'{"physics_loop": "per_step"}\'')
    parser.add_argument("--markdown", action="store_true", help="also print a Markdown table with the machine and the date")
    args = parser.parse_args()
    ENV_KWARGS.update(json.loads(args.env_kwargs))
    header = f"{'env id':28s} {'env/s 1 proc':>12s} {'env/s 2 Subproc':>15s} {'physics/s':>10s} {'raw mj_step/s':>14s} {'ratio':>6s}"
    print(f"{header} {'cost (mj_steps)':>15s} {'env/s at raw':>12s}")
    rows = []
    for env_id in args.env or js10_env.ENV_IDS:
        single = max(_single(env_id, args.steps) for _ in range(args.repeats))
        sub = max(_subproc(env_id, args.steps) for _ in range(args.repeats))
        raw = max(_raw_mj_step(env_id, 20 * args.steps) for _ in range(args.repeats))
        cost = _interleaved(env_id, args.rounds)
        physics = 20 * single
        row = f"{env_id:28s} {single:12.0f} {sub:15.0f} {physics:10.0f} {raw:14.0f} {physics / raw:6.2f}"
        print(f"{row} {cost:15.1f} {raw / cost:12.0f}", flush=True)
        rows.append((env_id, single, sub, physics, raw, cost))
    if args.markdown:
        print()
        print(markdown_table(rows, ENV_KWARGS))


if __name__ == "__main__":
    main()
