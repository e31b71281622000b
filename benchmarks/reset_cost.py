"""What an env's reset costs, per registered id: the median over ``--resets`` resets (each a new
episode's draw, plant, IK and reference table) and that time spread over the episode's steps.

Run: python benchmarks/reset_cost.py [--resets 50] [--env ID ...]
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import gymnasium as gym

import js10_env  # noqa: F401 - registers the ids
from js10_env.registration import ENV_IDS


def reset_cost(env_id: str, resets: int) -> tuple[float, int]:
    """(median reset time in µs, the episode's policy steps)."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)  # the first reset compiles and warms up: not timed
    times = []
    for _ in range(resets):
        start = time.perf_counter()
        env.reset()
        times.append(time.perf_counter() - start)
    env.close()
    return statistics.median(times) * 1e6, env.max_steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--resets", type=int, default=50)
    parser.add_argument("--env", action="append", choices=ENV_IDS, help="only this id (repeatable)")
    args = parser.parse_args()
    warnings.filterwarnings("ignore", message=".*is out of date.*")
    print("| env id | reset (µs, median) | episode steps | reset per env step (µs) |")
    print("|---|---:|---:|---:|")
    for env_id in args.env or ENV_IDS:
        us, steps = reset_cost(env_id, args.resets)
        print(f"| {env_id} | {us:.0f} | {steps} | {us / steps:.1f} |")


if __name__ == "__main__":
    main()
