"""Are two versions' episodes the same? Runs every task with fixed (thesis-gain) and random actions
in this checkout and in another one (``--checkout DIR``, e.g. a worktree of an earlier commit),
each in its own process, and reports per episode whether the observations, rewards and
episode metrics are identical to the bit, and the largest differences.

For speed work that must not change the physics: ``git worktree add /tmp/old HEAD~1`` then
``python benchmarks/compare_episodes.py --checkout /tmp/old``. ``--kwargs`` / ``--other-kwargs``
(JSON) set env kwargs on either side, e.g. ``'{"model_dynamics": "pinocchio"}'``.
Run: python benchmarks/compare_episodes.py --checkout DIR [--seed 11] [--kwargs JSON] [--other-kwargs JSON]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

CHILD = r"""
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from js10_env.env import JS10Env
kwargs, seed, out = json.loads(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
arrays = {}
for task in ("FreeMotion", "SingularApproach", "ObstacleCircling", "Polishing"):
    for mode in ("fixed", "random"):
        env = JS10Env(task=task, **kwargs)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        observations, rewards = [obs], []
        while True:
            action = env.action_for(2500.0, 1.0) if mode == "fixed" else rng.uniform(-1.0, 1.0, env.action_space.shape)
            obs, reward, terminated, truncated, info = env.step(action)
            observations.append(obs)
            rewards.append(reward)
            if terminated or truncated:
                break
        metrics = info["episode_metrics"]
        names = sorted(metrics)
        key = f"{task}/{mode}"
        arrays[key + "/obs"] = np.array(observations)
        arrays[key + "/reward"] = np.array(rewards)
        arrays[key + "/metric_values"] = np.array([metrics[n] for n in names], dtype=float)
        arrays[key + "/metric_names"] = np.array(names)
np.savez(out, **arrays)
"""


def _episodes(checkout: str, kwargs: str, seed: int, out: Path) -> dict[str, np.ndarray]:
    subprocess.run([sys.executable, "-c", CHILD, checkout, kwargs, str(seed), str(out)], check=True, env=dict(os.environ))
    with np.load(out) as data:
        return {k: data[k] for k in data.files}


def _largest(a: np.ndarray, b: np.ndarray) -> float:
    if a.shape != b.shape:
        return math.inf
    both_nan = np.isnan(a) & np.isnan(b)
    diff = np.abs(np.where(both_nan, 0.0, a - b))
    return float(np.nanmax(diff, initial=0.0)) if diff.size else 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--checkout", required=True, help="the other checkout of the repository")
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--kwargs", default="{}", help="env kwargs (JSON) for this checkout")
    parser.add_argument("--other-kwargs", default="{}", help="env kwargs (JSON) for the other checkout")
    args = parser.parse_args()
    here = str(Path(__file__).resolve().parents[1])
    with tempfile.TemporaryDirectory() as tmp:
        mine = _episodes(here, args.kwargs, args.seed, Path(tmp) / "mine.npz")
        theirs = _episodes(args.checkout, args.other_kwargs, args.seed, Path(tmp) / "theirs.npz")
    episodes = sorted({k.rsplit("/", 1)[0] for k in mine})
    print(f"{'episode':28s} {'steps':>5s} {'obs':>9s} {'max |d obs|':>11s} {'rewards':>9s} {'max |d r|':>10s} {'metrics':>9s} {'max |d m|':>10s}")
    for ep in episodes:
        row = [f"{ep:28s}", f"{len(mine[ep + '/reward']):5d}"]
        for field in ("obs", "reward", "metric_values"):
            a, b = mine[f"{ep}/{field}"], theirs[f"{ep}/{field}"]
            same = a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))
            row += [f"{'same' if same else 'differ':>9s}", f"{_largest(a, b):10.2e}"]
        if not np.array_equal(mine[ep + "/metric_names"], theirs[ep + "/metric_names"]):
            row.append("(metric names differ)")
        print(" ".join(row))


if __name__ == "__main__":
    main()
