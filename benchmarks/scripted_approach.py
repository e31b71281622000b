"""A scripted Polishing approach that beats the tuned eq. 4.19 baseline on impact and time together:
eq. 4.19 with Kd 100 and a short threshold (``--threshold``, default 0.02 m) for a fast approach,
or the baseline's threshold with the force set-point pushed ``--push`` N harder until ``--near``;
and a force set-point eased by ``--ease`` N (default 2) from ``--near`` m above the workpiece until
``--hold`` policy steps after the detected impact; the rest is the thesis action (k_p 2500). It
shows that such a policy exists in the env's action space (the learned agents are scored against
the same baseline, ``baseline:polishing-eq4.19``: Kd 100, eps_th 0.05 m).

Run: python benchmarks/scripted_approach.py [--episodes 5] [--threshold 0.02] [--push 0] [--ease 2] [--near 0.003] [--hold 5]
(``--threshold 0.05 --push 4``: the baseline's eq. 4.19 with the push-then-ease force offset alone.)
"""

from __future__ import annotations

import argparse

import numpy as np

from js10_env.baselines import get_variant
from js10_env.env import JS10Env


def _metrics(info: dict) -> tuple[float, float, float, float]:
    m = info["episode_metrics"]
    return m["impact_peak_N"], m["time_to_contact_s"], m["force_rmse_N"], m["path_rmse_mm"]


def run(threshold: float, ease: float, near: float, hold: int, episodes: int, push: float = 0.0) -> np.ndarray:
    out = []
    for i in range(episodes):
        env = JS10Env(task="Polishing")
        obs, _ = env.reset(seed=1_000_000 + i)
        base = env.action_for(2500.0, 1.0, 100.0, 0.0, threshold)
        contact_step, step = None, 0
        while True:
            gap = env.task.task_distance(env)
            if contact_step is None and env.contact_latched:
                contact_step = step
            easing = (contact_step is None and gap < near) or (contact_step is not None and step - contact_step < hold)
            offset = ease if easing else (-push if contact_step is None else 0.0)  # + eases, - pushes harder
            action = base.copy()
            action[2 * env.n_offsets + 1] = offset / env.max_force_offset
            obs, _, terminated, truncated, info = env.step(action)
            step += 1
            if terminated or truncated:
                break
        out.append(_metrics(info))
    return np.array(out)


def baseline(episodes: int) -> np.ndarray:
    variant = get_variant("polishing-eq4.19")
    out = []
    for i in range(episodes):
        env = JS10Env(task="Polishing", **variant.env_kwargs)
        policy = variant.make_policy(env)
        obs, _ = env.reset(seed=1_000_000 + i)
        while True:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            if terminated or truncated:
                break
        out.append(_metrics(info))
    return np.array(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--threshold", type=float, default=0.02)
    parser.add_argument("--push", type=float, default=0.0)
    parser.add_argument("--ease", type=float, default=2.0)
    parser.add_argument("--near", type=float, default=0.003)
    parser.add_argument("--hold", type=int, default=5)
    args = parser.parse_args()
    rows = (
        ("baseline eq. 4.19 (Kd 100, eps_th 0.05 m)", baseline(args.episodes)),
        (
            f"scripted: eps_th {args.threshold:g} m, push {args.push:g} N, ease {args.ease:g} N",
            run(args.threshold, args.ease, args.near, args.hold, args.episodes, args.push),
        ),
    )
    for label, r in rows:
        print(
            f"{label:42s} impact {r[:, 0].mean():6.1f} N   contact at {r[:, 1].mean():.2f} s   "
            f"force RMSE {r[:, 2].mean():.3f} N   path RMSE {r[:, 3].mean():.3f} mm"
        )


if __name__ == "__main__":
    main()
