"""Would one MjModel for all the arms of a native vector env make it faster? An experiment, not a
feature: a ``-v0`` vector env (no plant randomization, so no arm writes into its model) is built
once with one model per arm, as the package does, and once with ``MjModel.from_xml_string``
patched to hand every arm the same model (the arms' XML is the same). Each variant runs in its own
process, the variants in turn; a run's figure is the median over ``--rounds`` rounds of an env
step's time (``4 x num_envs`` env steps, uniform random actions drawn before the timing) over a raw
``mj_step``'s, timed back to back on a copy of arm 0's data.

Run: python benchmarks/shared_model_cost.py [--env JS10/ObstacleCircling-v0] [--num-envs 16] [--runs 2] [--rounds 40]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time


def worker(env_id: str, num_envs: int, rounds: int, share: bool) -> float:
    """This process's cost (raw mj_steps per env step) of the vector env, one model or one per arm."""
    import gymnasium as gym
    import mujoco
    import numpy as np

    import js10_env  # noqa: F401 - registers the ids

    original = mujoco.MjModel.from_xml_string
    models: dict[str, mujoco.MjModel] = {}

    def shared(xml: str, *args: object, **kwargs: object) -> mujoco.MjModel:
        if xml not in models:
            models[xml] = original(xml, *args, **kwargs)
        return models[xml]

    if share:
        mujoco.MjModel.from_xml_string = shared
    try:
        envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    finally:
        mujoco.MjModel.from_xml_string = original
    arms = envs.unwrapped.envs
    distinct = len({id(env.plant.model) for env in arms})
    if distinct != (1 if share else num_envs):
        raise RuntimeError(f"expected {'one model' if share else 'one model per arm'}, got {distinct} distinct models")
    envs.reset(seed=0)
    model = arms[0].plant.model
    raw = mujoco.MjData(model)
    mujoco.mj_copyData(raw, model, arms[0].plant.data)
    rng = np.random.default_rng(0)
    costs = []
    for _ in range(rounds):
        actions = rng.uniform(-1.0, 1.0, (4, *envs.action_space.shape))
        t = time.perf_counter()
        for batch in actions:
            envs.step(batch)
        per_env_step = (time.perf_counter() - t) / (len(actions) * num_envs)
        t = time.perf_counter()
        for _ in range(1000):
            mujoco.mj_step(model, raw)
        costs.append(per_env_step / ((time.perf_counter() - t) / 1000))
    envs.close()
    return statistics.median(costs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--env", default="JS10/ObstacleCircling-v0", help="a -v0 id (its arms must not write into their models)")
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=40)
    parser.add_argument("--worker", choices=["own", "shared"], help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(worker(args.env, args.num_envs, args.rounds, args.worker == "shared"))
        return
    if not args.env.endswith("-v0"):
        parser.error(f"--env must be a -v0 id (a -v1 arm draws its plant into its own model), got {args.env!r}")
    results: dict[str, list[float]] = {"own": [], "shared": []}
    for _ in range(args.runs):
        for variant in results:
            cmd = [sys.executable, "-W", "ignore", __file__, "--worker", variant, "--env", args.env]
            cmd += ["--num-envs", str(args.num_envs), "--rounds", str(args.rounds)]
            env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
            out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env).stdout
            results[variant].append(float(out.strip().splitlines()[-1]))
    print(f"{args.env}, {args.num_envs} arms: cost of an env step in raw mj_steps, {args.runs} runs each, interleaved")
    for variant, values in results.items():
        label = "one model per arm" if variant == "own" else "one model for all"
        print(f"  {label:18s} {' '.join(f'{v:.1f}' for v in values)}  (median {statistics.median(values):.1f})")


if __name__ == "__main__":
    main()
