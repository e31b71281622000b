"""Env steps per core against a reference commit: the native vector env of this checkout, and its
single env, against the single env of another checkout (``--checkout DIR``), in raw ``mj_step``s.

The scale-out issue's ratio (native vector env / single env of the same commit) rewards leaving the
single env slow (docs/speed.md, "Many envs in one process"). This measures what its aim is about:
how many env steps one core runs now against a fixed reference, such as the commit the issue was
filed at (``git worktree add /tmp/ref fb5ec4b~1``: the last commit before the vector env).

Each side runs in its own process with its checkout first on ``sys.path`` (this file's worker
mode), the sides in turn (this, reference, this, ...). A worker times, in ``--rounds`` rounds back
to back: ``--env-steps`` steps of one ``gym.make`` env, the same number of env steps of the native
vector env at ``--num-envs`` (``gym.make_vec``, next-step autoreset; this checkout only), and 1000
raw ``mj_step``s on a copy of the first env's MjData. An env step's cost is its time over a raw
``mj_step``'s of the same round, the median over the rounds (as ``bench_env.py``), which the machine's
drift changes much less than a rate; a cost compares two commits only where the plant is the same
(the frozen ``-v0`` ids: ``compare_episodes.py --checkout`` shows whether their episodes are too).
Actions are uniform random, drawn before the timing; envs reset at an episode's end.

Run: python benchmarks/throughput_vs_reference.py --checkout DIR [--env ID ...] [--num-envs 16]
[--runs 3] [--rounds 20] [--env-steps 64] [--markdown]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
V0_IDS = ["JS10/FreeMotion-v0", "JS10/SingularApproach-v0", "JS10/ObstacleCircling-v0", "JS10/Polishing-v0"]


def _timed_single(env: object, actions: object) -> float:
    """Seconds per env step of ``actions`` (one per row) on a single env."""
    t = time.perf_counter()
    for action in actions:  # type: ignore[attr-defined]
        _, _, terminated, truncated, _ = env.step(action)  # type: ignore[attr-defined]
        if terminated or truncated:
            env.reset()  # type: ignore[attr-defined]
    return (time.perf_counter() - t) / len(actions)  # type: ignore[arg-type]


def _timed_vector(envs: object, actions: object, num_envs: int) -> float:
    """Seconds per env step of ``actions`` (one batch per row) on a vector env (autoreset)."""
    t = time.perf_counter()
    for batch in actions:  # type: ignore[attr-defined]
        envs.step(batch)  # type: ignore[attr-defined]
    return (time.perf_counter() - t) / (len(actions) * num_envs)  # type: ignore[arg-type]


def _timed_raw(mujoco: object, model: object, data: object, steps: int = 1000) -> float:
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)  # type: ignore[attr-defined]
    return (time.perf_counter() - t) / steps


def worker(env_id: str, num_envs: int, rounds: int, env_steps: int) -> dict[str, float]:
    """This process's costs (raw mj_steps per env step) for ``env_id``: ``single`` and, where
    ``num_envs`` > 0, ``native``."""
    import gymnasium as gym
    import mujoco
    import numpy as np

    import js10_env  # noqa: F401 - registers the ids

    rng = np.random.default_rng(0)
    env = gym.make(env_id)
    env.reset(seed=0)
    shape = env.action_space.shape
    model = env.unwrapped.plant.model
    raw_data = mujoco.MjData(model)
    mujoco.mj_copyData(raw_data, model, env.unwrapped.plant.data)
    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point") if num_envs else None
    if envs is not None:
        envs.reset(seed=0)
    vector_steps = max(1, env_steps // max(num_envs, 1))
    _timed_single(env, rng.uniform(-1.0, 1.0, (4, *shape)))  # warm-up (numba's cache, first allocations)
    costs: dict[str, list[float]] = {"single": [], "native": []}
    for _ in range(rounds):
        single = _timed_single(env, rng.uniform(-1.0, 1.0, (env_steps, *shape)))
        native = _timed_vector(envs, rng.uniform(-1.0, 1.0, (vector_steps, num_envs, *shape)), num_envs) if envs is not None else None
        raw = _timed_raw(mujoco, model, raw_data)
        costs["single"].append(single / raw)
        if native is not None:
            costs["native"].append(native / raw)
    env.close()
    if envs is not None:
        envs.close()
    return {name: statistics.median(values) for name, values in costs.items() if values}


def _run_side(checkout: Path, env_ids: list[str], num_envs: int, args: argparse.Namespace) -> dict[str, dict[str, float]]:
    """One worker process per env id with ``checkout`` first on ``sys.path``."""
    found = {}
    for env_id in env_ids:
        cmd = [sys.executable, "-W", "ignore", str(Path(__file__).resolve()), "--worker", env_id, "--num-envs", str(num_envs)]
        cmd += ["--rounds", str(args.rounds), "--env-steps", str(args.env_steps)]
        env = {**os.environ, "PYTHONPATH": str(checkout), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd="/tmp", env=env).stdout
        found[env_id] = json.loads(out.strip().splitlines()[-1])
    return found


def table(env_ids: list[str], this: list[dict], reference: list[dict], num_envs: int, markdown: bool) -> str:
    """Medians over the runs, and the ratios of throughput (a cost's inverse)."""
    header = ["env id", "reference single", "this single", f"this native {num_envs}", "single: this / reference",
              f"native {num_envs}: this / reference single", f"native {num_envs} / single (this)"]  # fmt: skip
    rows = []
    for env_id in env_ids:
        ref = statistics.median(r[env_id]["single"] for r in reference)
        single = statistics.median(r[env_id]["single"] for r in this)
        native = statistics.median(r[env_id]["native"] for r in this)
        rows.append([env_id, f"{ref:.1f}", f"{single:.1f}", f"{native:.1f}", f"{ref / single:.2f}x", f"{ref / native:.2f}x", f"{single / native:.2f}x"])
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|---|" + "---:|" * (len(header) - 1)]
        return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows, strict=True)]
    return "\n".join("  ".join(str(c).rjust(w) for c, w in zip(row, widths, strict=True)) for row in [header, *rows])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--checkout", type=Path, help="the reference checkout (e.g. a worktree of fb5ec4b~1)")
    parser.add_argument("--env", action="append", default=None, help=f"env id (repeatable; default: {', '.join(V0_IDS)})")
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--runs", type=int, default=3, help="worker runs per side, interleaved")
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--env-steps", type=int, default=64, help="env steps per variant and round")
    parser.add_argument("--markdown", action="store_true")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker, args.num_envs, args.rounds, args.env_steps)))
        return
    if args.checkout is None or not (args.checkout / "js10_env").is_dir():
        parser.error(f"--checkout must be a checkout of this repo (a folder with js10_env/), got {args.checkout}")
    if args.num_envs < 1:
        parser.error(f"--num-envs must be at least 1, got {args.num_envs}")
    env_ids = args.env or V0_IDS
    this: list[dict] = []
    reference: list[dict] = []
    for _ in range(args.runs):
        this.append(_run_side(HERE, env_ids, args.num_envs, args))
        reference.append(_run_side(args.checkout.resolve(), env_ids, 0, args))
    print(f"cost of an env step in raw mj_steps, medians of {args.runs} interleaved runs (this = {HERE}, reference = {args.checkout.resolve()})")
    print(table(env_ids, this, reference, args.num_envs, args.markdown))


if __name__ == "__main__":
    main()
