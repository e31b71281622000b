"""Env steps/s of the native vector env in worker processes against one process, side by side.

For each env id, interleaved over ``--repeats`` rounds (a drift of the machine's speed hits every
variant alike), with uniform random actions drawn before the timing:

* ``single``: one ``gym.make`` env, reset at each episode's end;
* ``native N``: :class:`js10_env.vector.JS10VectorEnv` in this process (``gym.make_vec``);
* ``native N, M workers``: :class:`js10_env.vector_process.JS10ProcessVectorEnv`
  (``gym.make_vec(..., workers=M)``), N arms in M processes, for each M of ``--workers``;
* ``subproc M``: SB3's ``SubprocVecEnv`` of M Monitor-wrapped envs, one per process
  (``js10 train``'s default for ``--n-envs M``), for the first M.

The vector envs are made once and stepped on (next-step autoreset); only the steps are timed. For
the worker variants it also prints this process's CPU time per vector step. Last,
the round trip between processes: SB3's ``SubprocVecEnv`` of M Pendulum-v1 envs, whose own step is
tiny, against one Pendulum-v1 in this process.
Run: python benchmarks/bench_vector_workers.py [--env ID ...] [--num-envs 16] [--workers 2 [3 ...]]
[--steps 3200] [--repeats 3] [--markdown]  (``--steps``: env steps per variant and round)
"""

from __future__ import annotations

import argparse
import functools
import statistics
import time
import warnings

import gymnasium as gym
import numpy as np
from machine_info import machine  # benchmarks/ (the script's folder is on sys.path)

import js10_env  # noqa: F401 - registers the ids (also in SubprocVecEnv's workers, which import this module)


def _single_rate(env: gym.Env, steps: int, rng: np.random.Generator) -> float:
    actions = rng.uniform(-1.0, 1.0, (steps, *env.action_space.shape))
    t = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t)


PARENT_CPU_US: dict[str, list[float]] = {}
"""This process's CPU time per vector step (µs) of each worker variant, per round (``time.process_time``)."""


def _vector_rate(envs: object, num_envs: int, steps: int, rng: np.random.Generator, dtype: type = np.float64, cpu_key: str | None = None) -> float:
    """Env steps/s of a Gymnasium or SB3 vector env stepped ``steps // num_envs`` times (and, with
    ``cpu_key``, this process's CPU time per step into :data:`PARENT_CPU_US`)."""
    shape = envs.action_space.shape  # type: ignore[attr-defined]
    batch = shape if len(shape) == 2 else (num_envs, *shape)  # SB3's action_space is one env's
    actions = rng.uniform(-1.0, 1.0, (max(1, steps // num_envs), *batch)).astype(dtype)
    cpu, t = time.process_time(), time.perf_counter()
    for action in actions:
        envs.step(action)  # type: ignore[attr-defined]
    wall = time.perf_counter() - t
    if cpu_key is not None:
        PARENT_CPU_US.setdefault(cpu_key, []).append((time.process_time() - cpu) / len(actions) * 1e6)
    return len(actions) * num_envs / wall


def measure(env_id: str, num_envs: int, workers: list[int], steps: int, repeats: int) -> dict[str, float]:
    """Median env steps/s of each variant over ``repeats`` interleaved rounds (a worker-process
    variant per entry of ``workers``; SB3's SubprocVecEnv with the first)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    rng = np.random.default_rng(0)
    single = gym.make(env_id)
    native = gym.make_vec(env_id, num_envs=num_envs)
    procs = {m: gym.make_vec(env_id, num_envs=num_envs, workers=m) for m in workers}
    subproc = make_vec_env(env_id, n_envs=workers[0], seed=0, vec_env_cls=SubprocVecEnv)
    subproc.reset()
    for envs in (single, native, *procs.values()):
        envs.reset(seed=0)
    variants = {
        "single": lambda: _single_rate(single, steps, rng),
        f"native {num_envs}": lambda: _vector_rate(native, num_envs, steps, rng),
        **{
            f"native {num_envs}, {m} workers": functools.partial(_vector_rate, envs, num_envs, steps, rng, cpu_key=f"{env_id}, {m} workers")
            for m, envs in procs.items()
        },
        f"subproc {workers[0]}": lambda: _vector_rate(subproc, workers[0], steps, rng, np.float32),
    }
    for run in variants.values():  # warm-up
        run()
    rates: dict[str, list[float]] = {name: [] for name in variants}
    for _ in range(repeats):
        for name, run in variants.items():
            rates[name].append(run())
    for envs in (single, native, *procs.values(), subproc):
        envs.close()
    return {name: statistics.median(values) for name, values in rates.items()}


def round_trip_us(workers: int, steps: int = 3000) -> tuple[float, float]:
    """(µs per step of SB3's SubprocVecEnv of ``workers`` Pendulum-v1 envs, µs per step of one
    Pendulum-v1 in this process): the cost of a round trip between processes, nearly all of the
    first figure, since Pendulum's own step is tiny."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    rng = np.random.default_rng(0)
    venv = make_vec_env("Pendulum-v1", n_envs=workers, seed=0, vec_env_cls=SubprocVecEnv)
    venv.reset()
    actions = rng.uniform(-1.0, 1.0, (steps, workers, 1)).astype(np.float32)
    t = time.perf_counter()
    for action in actions:
        venv.step(action)
    vector = (time.perf_counter() - t) / steps * 1e6
    venv.close()
    env = gym.make("Pendulum-v1")
    env.reset(seed=0)
    t = time.perf_counter()
    for action in actions[:, 0]:
        env.step(action)
    return vector, (time.perf_counter() - t) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--env", action="append", default=None)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--workers", type=int, nargs="+", default=[2], help="worker processes (one variant per value)")
    parser.add_argument("--steps", type=int, default=3200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    warnings.filterwarnings("ignore", message=".*is out of date.*")
    env_ids = args.env or ["JS10/FreeMotion-v1", "JS10/SingularApproach-v1", "JS10/ObstacleCircling-v1", "JS10/Polishing-v1"]
    rows = [(env_id, measure(env_id, args.num_envs, args.workers, args.steps, args.repeats)) for env_id in env_ids]
    names = list(rows[0][1])
    header = ["env id", *(f"{n} (env steps/s)" for n in names), *(f"{n} / single" for n in names[1:])]
    lines = []
    for env_id, rates in rows:
        lines.append([env_id, *(f"{rates[n]:.0f}" for n in names), *(f"{rates[n] / rates['single']:.2f}" for n in names[1:])])
    if args.markdown:
        print(f"Machine: {machine()}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")
        print("| " + " | ".join(header) + " |")
        print("|---|" + "---:|" * (len(header) - 1))
        for line in lines:
            print("| " + " | ".join(line) + " |")
    else:
        for line in [header, *lines]:
            print("  ".join(line))
    print("\nthis process's CPU time per vector step (median over the rounds, warm-up included):")
    for key, values in PARENT_CPU_US.items():
        print(f"  {key}: {statistics.median(values):.0f} us")
    vector, single = round_trip_us(args.workers[0])
    print(f"\nSB3 SubprocVecEnv of {args.workers[0]} Pendulum-v1 envs: {vector:.0f} us per step; one Pendulum-v1 in this process: {single:.0f} us per step")


if __name__ == "__main__":
    main()
