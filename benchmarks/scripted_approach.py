"""A scripted Polishing approach that beats the eq. 4.19 baseline on impact and time together:
Kd of eq. 4.19 at 0 until the tool is ``--switch`` m above the workpiece, then at ``--kd``; the
rest is the thesis action (k_p 2500). It shows that such a policy exists in the env's action
space (the learned agents are scored against the same baseline).

Run: python benchmarks/scripted_approach.py [--episodes 3] [--switch 0.02] [--kd 100]
"""

from __future__ import annotations

import argparse

import numpy as np

from js10_env.env import OBS_LAYOUT, JS10Env


def run(kd_far: float, kd_near: float, switch: float, episodes: int) -> np.ndarray:
    gap_index = OBS_LAYOUT["task_distance_dm"][0]
    out = []
    for i in range(episodes):
        env = JS10Env(task="Polishing")
        obs, _ = env.reset(seed=1_000_000 + i)
        while True:
            gap = obs[gap_index] / 10.0
            action = env.action_for(2500.0, 1.0, kd_near if gap < switch else kd_far)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        m = info["episode_metrics"]
        out.append((m["impact_peak_N"], m["time_to_contact_s"], m["force_rmse_N"]))
    return np.array(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--switch", type=float, default=0.02)
    parser.add_argument("--kd", type=float, default=100.0)
    args = parser.parse_args()
    cases = (("baseline eq. 4.19, Kd 60", 60.0, 60.0, 1.0), (f"scripted: Kd 0, then {args.kd:g} below {args.switch:g} m", 0.0, args.kd, args.switch))
    for label, far, near, switch in cases:
        r = run(far, near, switch, args.episodes)
        print(f"{label:40s} impact {r[:, 0].mean():6.1f} N   contact at {r[:, 1].mean():.2f} s   force RMSE {r[:, 2].mean():.2f} N")


if __name__ == "__main__":
    main()
