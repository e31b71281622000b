"""Env steps per second with random actions, per task, in one process and in SubprocVecEnv(2).

Run: python benchmarks/bench_env.py [--steps N]. Physics steps per env step: 20.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import js10_env


def _single(env_id: str, steps: int) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t)


def _subproc(env_id: str, steps: int) -> float:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(env_id, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    venv.reset()
    actions = np.zeros((2, *venv.action_space.shape), dtype=np.float32)
    t = time.perf_counter()
    for _ in range(steps // 2):
        venv.step(actions)
    rate = 2 * (steps // 2) / (time.perf_counter() - t)
    venv.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=1000)
    steps = parser.parse_args().steps
    print(f"{'env id':28s} {'1 process':>12s} {'2 x Subproc':>12s}  (env steps/s; x20 for physics steps/s)")
    for env_id in js10_env.ENV_IDS:
        print(f"{env_id:28s} {_single(env_id, steps):12.0f} {_subproc(env_id, steps):12.0f}")


if __name__ == "__main__":
    main()
