"""What a Polishing policy does with its approach actions: the force set-point offset it holds
far from the workpiece (gap > 20 mm), in the last 3 mm before the touch and in contact, its
after-impact Kd and its x, y offsets in contact, on one evaluation episode per policy.

Run: python benchmarks/polishing_policy_shape.py [POLICY ...] [--seed 1000000]
(default: the shipped agents/policies/Polishing/*.zip and baseline:polishing-eq4.19).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import js10_env  # noqa: F401  (registers the env ids)
from js10_env.evaluation import resolve_policy

ENV_ID = "JS10/Polishing-v0"


def shape(spec: str, seed: int) -> dict[str, float]:
    """Mean force offset (N) far / near / in contact, after-impact Kd (1/s) and x, y offsets (mm)
    in contact over one deterministic episode of ``spec`` from ``reset(seed=seed)``."""
    resolved = resolve_policy(spec, ENV_ID)
    env = gym.make(ENV_ID, **resolved.env_kwargs)
    policy = resolved.factory(env)
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    rows = []
    while True:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        rows.append((1e3 * u.task.task_distance(u), u.force_offset, u.kd_contact, 1e3 * u.offsets[0], 1e3 * u.offsets[1], u.contact_latched))
        if terminated or truncated:
            break
    env.close()
    r = np.array(rows)
    before, contact = r[r[:, 5] == 0], r[r[:, 5] == 1]
    far, near = before[before[:, 0] > 20.0], before[before[:, 0] <= 3.0]

    def mean(a: np.ndarray, col: int) -> float:
        return float(a[:, col].mean()) if len(a) else float("nan")

    return {
        "offset_far_N": mean(far, 1),
        "offset_last_3mm_N": mean(near, 1),
        "offset_contact_N": mean(contact, 1),
        "kd_contact": mean(contact, 2),
        "x_offset_contact_mm": mean(contact, 3),
        "y_offset_contact_mm": mean(contact, 4),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policies", nargs="*")
    parser.add_argument("--seed", type=int, default=1_000_000)
    args = parser.parse_args()
    shipped = sorted(str(p) for p in (Path(__file__).resolve().parent.parent / "agents/policies/Polishing").glob("*.zip"))
    specs = args.policies or ["baseline:polishing-eq4.19", *shipped]
    print(f"{'policy':44s} {'far':>7s} {'last 3mm':>8s} {'contact':>8s} {'Kd after':>8s} {'x mm':>7s} {'y mm':>7s}   (force offset N)")
    for spec in specs:
        s = shape(spec, args.seed)
        print(
            f"{Path(spec).name:44s} {s['offset_far_N']:+7.2f} {s['offset_last_3mm_N']:+8.2f} {s['offset_contact_N']:+8.2f}"
            f" {s['kd_contact']:8.1f} {s['x_offset_contact_mm']:+7.3f} {s['y_offset_contact_mm']:+7.3f}"
        )


if __name__ == "__main__":
    main()
