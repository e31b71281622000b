"""What a Polishing policy does with the force set-point offset once it holds the contact.

For each policy and plant, runs episodes on the evaluation seeds and prints, over the policy steps
in contact after the first ``--skip`` of them (the impact's transient): the mean and standard
deviation of the measured normal force (the step's mean, N) and of the decoded force set-point
offset (N), and the episode's ``force_rmse_N``. A memorised offset shows as a mean force off the
set-point (5 N); a learned force feedback as an offset that moves from step to step with the force.
The last two columns are the share of the offset's and of the force's variance below 2 Hz (from
each episode's spectrum, pooled): a slow drift has most of it there, a chatter between the policy
and the force loop (which a low-pass filter on the action would remove) little.

Run: python benchmarks/polishing_force_offset.py [--policies shipped:Polishing-v1/ppo_seed0 baseline:polishing-eq4.19]
     [--plants exact nominal] [--episodes 3]
"""

from __future__ import annotations

import argparse
import warnings

import gymnasium as gym
import numpy as np

import js10_env  # noqa: F401  (registers the ids)
from js10_env.evaluation import DEFAULT_SEED, resolve_policy

ENV_ID = "JS10/Polishing-v1"


def contact_steps(spec: str, plant: str, seed: int) -> tuple[np.ndarray, float]:
    """(rows of (step mean normal force, force offset) in contact, the episode's force RMSE) for one episode."""
    resolved = resolve_policy(spec, ENV_ID)
    env = gym.make(ENV_ID, **{**resolved.env_kwargs, "plant": plant})
    policy = resolved.factory(env)
    obs, _ = env.reset(seed=seed)
    core = env.unwrapped
    rows: list[tuple[float, float]] = []
    done = False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        rows.append((core.step_force_mean, core.command.force_offset))
    env.close()
    steps = np.array(rows)
    threshold = core.task.contact_force_threshold
    return steps[steps[:, 0] > threshold], float(info["episode_metrics"]["force_rmse_N"])


def slow_share(signals: list[np.ndarray], dt: float = 0.02, cutoff_hz: float = 2.0) -> float:
    """The share of the signals' variance (pooled power spectra, each signal's mean removed) below ``cutoff_hz``."""
    slow = total = 0.0
    for x in signals:
        power = np.abs(np.fft.rfft(x - x.mean())) ** 2
        freq = np.fft.rfftfreq(len(x), dt)
        slow += float(power[freq < cutoff_hz].sum())
        total += float(power.sum())
    return slow / total if total > 0 else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policies", nargs="+", default=["shipped:Polishing-v1/ppo_seed0", "baseline:polishing-eq4.19"])
    parser.add_argument("--plants", nargs="+", default=["exact", "nominal"])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--skip", type=int, default=25, help="contact steps left out after first contact (default 25: 0.5 s)")
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    print("| policy | plant | force RMSE (N) | mean force (N) | force std (N) | mean offset (N) | offset std (N) | offset < 2 Hz | force < 2 Hz |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for spec in args.policies:
        for plant in args.plants:
            held, rmses = [], []
            for i in range(args.episodes):
                rows, rmse = contact_steps(spec, plant, DEFAULT_SEED + i)
                held.append(rows[args.skip :])
                rmses.append(rmse)
            steps = np.concatenate(held)
            force, offset = steps[:, 0], steps[:, 1]
            slow = f"{slow_share([h[:, 1] for h in held]):.2f} | {slow_share([h[:, 0] for h in held]):.2f}"
            stats = f"{force.mean():.3f} | {force.std():.3f} | {offset.mean():+.3f} | {offset.std():.3f}"
            print(f"| `{spec}` | {plant} | {np.mean(rmses):.3f} | {stats} | {slow} |")


if __name__ == "__main__":
    main()
