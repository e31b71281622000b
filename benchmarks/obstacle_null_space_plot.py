"""What a policy does with the redundancy on ObstacleCircling-v1: one episode of each given policy
(default: the scripted ``obstacle-on-thesis-literal`` (the best thesis variant) and ``obstacle-on-joint-limits``, and every
shipped ObstacleCircling-v1 policy)
on the same seed, with the clearance to the sphere, the tool's tracking error and the null-space
commands the policy held at each policy step (k_o and f(X_o) of eq. 4.7, the joint-limit gain,
the posture gain and the largest posture offset), drawn into one figure.

Run: python benchmarks/obstacle_null_space_plot.py [--policy SPEC ...] [--seed 1000000] [--out results/obstacle_null_space.png]
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
ENV_ID = "JS10/ObstacleCircling-v1"


def episode(spec: str, seed: int) -> dict[str, np.ndarray]:
    """Per policy step: time, clearance (mm), tracking error (mm) and the held null-space commands."""
    import gymnasium as gym

    from js10_env.evaluation import resolve_policy

    resolved = resolve_policy(spec, ENV_ID)
    env = gym.make(ENV_ID, **resolved.env_kwargs)
    policy = resolved.factory(env)
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    rows: list[list[float]] = []
    while True:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        c = u.command
        # the measured state is the last control step's, one physics step before the policy step's end
        error = float(np.linalg.norm(u.state.position - u.task.reference(u.time - u.physics_dt)[0]))
        offsets = np.abs(np.asarray(c.posture_offsets))
        held = [c.obstacle_gain, c.obstacle_influence, c.joint_limit_gain, c.posture_gain, float(offsets.max())]
        rows.append([u.time, 1e3 * u.last_clearance, 1e3 * error, *held])
        if terminated or truncated:
            break
    env.close()
    names = ("time", "clearance_mm", "error_mm", "obstacle_gain", "obstacle_influence", "joint_limit_gain", "posture_gain", "max_posture_offset")
    data = np.array(rows)
    return {n: data[:, i] for i, n in enumerate(names)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--policy", action="append", default=None, help="policy spec (repeatable)")
    parser.add_argument("--seed", type=int, default=1_000_000)
    parser.add_argument("--out", type=Path, default=Path("results/obstacle_null_space.png"))
    args = parser.parse_args()
    from js10_env.shipped import list_policies

    specs = args.policy or ["baseline:obstacle-on-thesis-literal", "baseline:obstacle-on-joint-limits", *list_policies(ENV_ID)]
    runs = {spec: episode(spec, args.seed) for spec in specs}
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("clearance_mm", "clearance to the sphere (mm)"), ("error_mm", "tool error (mm)"), ("obstacle_gain", "k_o (eq. 4.7)"),
              ("obstacle_influence", "f(X_o) (m)"), ("posture_gain", "posture gain (1/s²)"), ("max_posture_offset", "max |posture offset| (rad)"))  # fmt: skip
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for ax, (key, label) in zip(axes.ravel(), panels, strict=True):
        for spec, run in runs.items():
            ax.plot(run["time"], run[key], label=spec.removeprefix("baseline:").removeprefix("shipped:"), lw=1.2)
        ax.set_ylabel(label)
        if key == "obstacle_gain":
            ax.set_yscale("log")  # the variants' k_o span three decades
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{ENV_ID}, seed {args.seed}: what the null-space actions do")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    for spec, run in runs.items():
        print(f"{spec:45s} min clearance {run['clearance_mm'].min():6.1f} mm, tracking RMSE {math.sqrt(float(np.mean(run['error_mm'] ** 2))):.3f} mm")
        gain, on = run["posture_gain"], run["posture_gain"] > 0.0
        print(
            f"{'':45s} k_o {run['obstacle_gain'].min():.3g}..{run['obstacle_gain'].max():.3g}, "
            f"f(X_o) {run['obstacle_influence'].min():.3g}..{run['obstacle_influence'].max():.3g} m, posture gain on "
            f"{100 * on.mean():.0f} % of the steps (at most {gain.max():.3g} 1/s²), posture offsets under {run['max_posture_offset'].max():.2f} rad"
        )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
