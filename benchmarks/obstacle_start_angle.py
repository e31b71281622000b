"""Where on the circle ObstacleCircling should start, for its minimum clearance to measure the sweep.

For each start angle (deg on the circle; -v1 starts at 0) and policy, ``--episodes`` randomized
episodes of the -v1 setting with the start moved there (``circling_setting`` = the -v1 ranges with
``start_angle`` fixed at that angle): the clearance at reset, the episode's minimum clearance (the
metric, which leaves the reset state out), the share of episodes that never come closer than at
reset, the median time of the minimum, the RMSE and the share that ended early. The -v2 start range
(-60..-30 deg, ``CIRCLING_V2``) was chosen from this table (docs/obstacle.md).

Validation seeds (default 2 000 000.., which the bench does not use).
Run: python benchmarks/obstacle_start_angle.py [--angles 0 90 180 225 270 315] [--policy SPEC ...]
     [--episodes 10] [--seed 2000000] [--markdown]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
DEFAULT_POLICIES = ("baseline:obstacle-servo", "baseline:obstacle-on-thesis-literal", "baseline:obstacle-off")


def run(spec: str, angle: float, seed: int, episodes: int) -> dict[str, float]:
    """The means over ``episodes`` episodes of ``spec`` with the start at ``angle`` deg."""
    import gymnasium as gym

    from js10_env.evaluation import episode_steps, resolve_policy
    from js10_env.tasks import CIRCLING_V1

    env_id = "JS10/ObstacleCircling-v1"
    resolved = resolve_policy(spec, env_id)
    setting = dataclasses.replace(CIRCLING_V1, start_angle=(angle, angle))
    env = gym.make(env_id, **{**resolved.env_kwargs, "circling_setting": setting})
    policy, u = resolved.factory(env), env.unwrapped
    rows = []
    for i in range(episodes):
        env.reset(seed=seed + i)  # the reset state, which episode_steps' own reset of the same seed repeats
        at_reset = 1e3 * u.last_clearance
        per_step, ended = [], False
        for _, _, terminated, _, _ in episode_steps(env, policy, seed + i):
            per_step.append(1e3 * u.last_clearance)
            ended = bool(terminated)
        rmse = u.task.metrics(u)["position_rmse_mm"]
        rows.append((at_reset, min(per_step), float(min(per_step) >= at_reset), (int(np.argmin(per_step)) + 1) * u.dt, rmse, float(ended)))
    a = np.array(rows)
    keys = ("reset_clearance_mm", "min_clearance_mm", "never_closer", "minimum_at_s", "position_rmse_mm", "ended_early")
    out = {k: float(a[:, j].mean()) for j, k in enumerate(keys)}
    out["minimum_at_s"] = float(np.median(a[:, 3]))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--angles", type=float, nargs="+", default=[0.0, 90.0, 180.0, 225.0, 270.0, 315.0])
    parser.add_argument("--policy", nargs="+", default=list(DEFAULT_POLICIES))
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=2_000_000)
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args(argv)
    rows: list[tuple[Any, ...]] = []
    for angle in args.angles:
        for spec in args.policy:
            r = run(spec, angle, args.seed, args.episodes)
            rows.append((angle, spec, r))
            if not args.markdown:
                print(f"{angle:6.1f} deg {spec:40s} " + " ".join(f"{k} {v:.4g}" for k, v in r.items()), flush=True)
    if args.markdown:
        print("| start (deg) | policy | at reset (mm) | min clearance (mm) | never closer than at reset | minimum at (s, median) | RMSE (mm) | ended early |")
        print("|---:|---|---:|---:|---:|---:|---:|---:|")
        for angle, spec, r in rows:
            print(
                f"| {angle:g} | `{spec}` | {r['reset_clearance_mm']:.1f} | {r['min_clearance_mm']:.2f} | {r['never_closer']:.0%} | "
                f"{r['minimum_at_s']:.2f} | {r['position_rmse_mm']:.3f} | {r['ended_early']:.0%} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
