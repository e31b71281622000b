"""Why F/T noise makes the Polishing baseline touch sooner and harder: the force integrator's
contact gate.

The OSC's force integrator (eq. 4.16-4.18, ``OSCConfig.force_ki``) runs only "in contact", which it
judges by the measured normal force: |F| > ``OSCConfig.contact_threshold`` (1 N by default). On the
``noisy_ft`` OOD plant the F/T reading carries 1 N rms of noise at every physics step, so the gate
opens on noise alone in free flight, and the integrator winds toward the downward set-point
(-5 N) before the tool has touched anything: the tool comes down faster and hits harder.

This runs the tuned eq. 4.19 baseline and a shipped Polishing-v1 policy on the nominal plant and
on ``noisy_ft``, with the default gate (1 N) and with a gate above the noise (5 N), and reports
impact peak, time to contact, force and path RMSE (``js10 eval``'s harness, seeds 1 000 000..),
and the z force integral at the first policy step in contact (a direct rollout, same seeds).

Run: python benchmarks/noisy_ft_contact_gate.py [--episodes 10] [--gates 1 5]
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any

import gymnasium as gym
import numpy as np

import js10_env  # noqa: F401 - registers the ids
from js10_env.evaluation import DEFAULT_SEED, episode_steps, evaluate, resolve_policy, split_rows

ENV_ID = "JS10/Polishing-v1"
POLICIES = ("baseline:polishing-eq4.19", "shipped:Polishing-v1/ppo_seed0")
PLANTS = {"nominal": split_rows("nominal", "Polishing")[0][1], "noisy_ft": split_rows("ood", "Polishing", "noisy_ft")[0][1]}
"""The env kwargs of the bench's rows: the nominal split and the ``noisy_ft`` OOD plant."""


def integral_at_contact(policy: str, env_kwargs: dict[str, Any], episodes: int) -> float:
    """Mean over the episodes of the force integrator's z value (N) at the first policy step
    whose physics steps touched the workpiece (the integrator's push at the impact)."""
    resolved = resolve_policy(policy, ENV_ID)
    env = gym.make(ENV_ID, **{**resolved.env_kwargs, **env_kwargs})
    agent = resolved.factory(env)
    u: Any = env.unwrapped
    values = []
    for i in range(episodes):
        value = float("nan")  # no contact in the episode
        for _ in episode_steps(env, agent, DEFAULT_SEED + i):
            if u.step_force_peak > 0.0:
                value = float(u.physics.controller.force_integral[2])
                break
        values.append(value)
    env.close()
    return float(np.nanmean(values))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--gates", type=float, nargs="+", default=[1.0, 5.0], help="contact_threshold values (N)")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    print(f"{'policy':34s} {'plant':9s} {'gate N':>6s} {'impact N':>9s} {'contact s':>9s} {'force RMSE N':>12s} {'path mm':>8s} {'integral at contact N':>22s}")
    for policy in POLICIES:
        for plant_name, plant in PLANTS.items():
            for gate in args.gates:
                kwargs = {**plant, "osc": {"contact_threshold": gate}}
                m = evaluate(ENV_ID, policy, episodes=args.episodes, env_kwargs=kwargs).metrics
                integral = integral_at_contact(policy, kwargs, args.episodes)
                print(
                    f"{policy:34s} {plant_name:9s} {gate:6.1f} {m['impact_peak_N']['mean']:9.1f} {m['time_to_contact_s']['mean']:9.3f} "
                    f"{m['force_rmse_N']['mean']:12.3f} {m['path_rmse_mm']['mean']:8.3f} {integral:22.2f}"
                )


if __name__ == "__main__":
    main()
