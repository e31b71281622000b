"""Where ObstacleCircling's minimum clearance comes from, per policy: its mean, RMSE, the clearance at
reset (before any action; the metric takes the clearance after each policy step, so it leaves this out),
the share of episodes whose minimum falls at the first policy step and the share that never come closer
than at reset, and (on -v1 and -v2) the same policy with its ten
null-space action entries held at 0 (its residual's null-space part off, so the base's null space acts).

Validation seeds (default 2 000 000.., which the bench does not use), nominal and (-v1, -v2) randomized plants.
Default policies: every shipped seed of the id and, on -v1 and -v2, ``baseline:obstacle-servo`` (the servo
tier: the same base with a zero residual), on -v0 ``baseline:obstacle-on-thesis-literal``. A training
run folder is a policy too.

Run: python benchmarks/obstacle_clearance_sources.py [--env JS10/ObstacleCircling-v1] [--policy SPEC ...]
     [--episodes 20] [--seed 2000000] [--markdown]
"""

from __future__ import annotations

import argparse
import os
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
NULL_SPACE_ACTIONS = slice(7, 17)
"""The null-space entries of the 17-value action (js10_env/actions.py): log k_o, log f(X_o), the
joint-limit gain, six posture offsets, the posture gain."""


class NullSpaceOff:
    """A policy whose null-space action entries are 0 (the residual base's null-space commands)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        action, state = self.inner.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)
        action = np.array(action, dtype=np.float64)
        action[..., NULL_SPACE_ACTIONS] = 0.0
        return action, state


def run(policy: Any, env: Any, seed: int, episodes: int) -> dict[str, float]:
    """Means of the min clearance, the clearance at reset (mm) and the RMSE (mm); the shares of minima at
    the first policy step and of episodes never closer than at reset."""
    from js10_env.evaluation import episode_steps

    u = env.unwrapped
    clearances, at_reset, rmses, at_first, never_closer = [], [], [], 0, 0
    for i in range(episodes):
        env.reset(seed=seed + i)  # the reset state, which episode_steps' own reset of the same seed repeats
        at_reset.append(1e3 * u.last_clearance)
        per_step = [u.last_clearance for _ in episode_steps(env, policy, seed + i)]
        metrics = u.task.metrics(u)
        clearances.append(metrics["min_clearance_mm"])
        rmses.append(metrics["position_rmse_mm"])
        at_first += int(np.argmin(per_step) == 0)
        never_closer += int(metrics["min_clearance_mm"] >= at_reset[-1])
    return {
        "min_clearance_mm": float(np.mean(clearances)), "reset_clearance_mm": float(np.mean(at_reset)), "position_rmse_mm": float(np.mean(rmses)),
        "minimum_at_first_step": at_first / episodes, "never_closer_than_at_reset": never_closer / episodes,
    }  # fmt: skip


def main() -> None:
    import gymnasium as gym

    from js10_env.evaluation import resolve_policy
    from js10_env.shipped import shipped_policies

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="JS10/ObstacleCircling-v1", choices=["JS10/ObstacleCircling-v0", "JS10/ObstacleCircling-v1", "JS10/ObstacleCircling-v2"])
    p.add_argument("--policy", nargs="+", default=None, help="policy specs (default: the id's shipped seeds and a baseline)")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=2_000_000)
    p.add_argument("--markdown", action="store_true")
    args = p.parse_args()
    null_space = not args.env.endswith("-v0")  # -v1 and -v2: the null-space actions and a new plant per episode
    stem = args.env.split("/")[1]
    baseline = "baseline:obstacle-servo" if null_space else "baseline:obstacle-on-thesis-literal"
    specs = args.policy or [f"shipped:{n}" for n in sorted(shipped_policies()) if n.startswith(f"{stem}/")] + [baseline]
    rows = []
    for plant, randomized in (("nominal", False), ("randomized", True))[: 2 if null_space else 1]:  # -v0 has one plant
        for spec in specs:
            resolved = resolve_policy(spec, args.env)
            env = gym.make(args.env, **{**resolved.env_kwargs, "plant_randomization": randomized})
            policy = resolved.factory(env)
            masked = null_space and not spec.startswith("baseline:")
            variants = [("as trained", policy)] + ([("null space off", NullSpaceOff(policy))] if masked else [])
            for label, pol in variants:
                r = run(pol, env, args.seed, args.episodes)
                rows.append((plant, spec, label, r))
                print(f"{plant:10s} {spec:45s} {label:15s} clearance {r['min_clearance_mm']:.2f} mm (at reset {r['reset_clearance_mm']:.2f})  "
                      f"rmse {r['position_rmse_mm']:.4f} mm  minimum at the first step {100 * r['minimum_at_first_step']:.0f} %  "
                      f"never closer than at reset {100 * r['never_closer_than_at_reset']:.0f} %", flush=True)  # fmt: skip
    if args.markdown:
        print("\n| plant | policy | null space | min clearance (mm) | at reset (mm) | RMSE (mm) | minimum at the first step | never closer than at reset |")
        print("|---|---|---|---:|---:|---:|---:|---:|")
        for plant, spec, label, r in rows:
            cells = f"{r['min_clearance_mm']:.2f} | {r['reset_clearance_mm']:.2f} | {r['position_rmse_mm']:.4f}"
            print(f"| {plant} | `{spec}` | {label} | {cells} | {100 * r['minimum_at_first_step']:.0f} % | {100 * r['never_closer_than_at_reset']:.0f} % |")


if __name__ == "__main__":
    main()
