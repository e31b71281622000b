"""Eq. 4.6 read two ways: whose inertia is Lambda(X) in Gamma_o = sum_i J_i^T Lambda(X) F*_psp_i?

``obstacle_inertia="point"`` (the default) gives each point subjected to the potential (PSP) its own
translational inertia (J_i A^-1 J_i^T)^-1, so F*_psp is that point's acceleration (Khatib 1986);
``"tool"`` gives every PSP the tool's, the printed symbol read as in eq. 3.31 (the end effector's
Lambda(X)). This runs the ObstacleCircling baselines with the potential (``obstacle-on``: the
segment PSPs; ``obstacle-on-thesis-psps``: the thesis's PSPs with its tuned potential) both ways:
the thesis setting on the exact and the realistic plant (one episode each), then ``--episodes``
randomized episodes (seeds 1 000 000..): tracking RMSE (mm), smallest clearance (mm), episodes that
ended early (a collision or a joint limit) and the RMS of Gamma_o over the policy steps (N m).

Then, for ``obstacle-on`` on ``--trace-episodes`` randomized episodes each way, why: the size of the
inertia of each PSP within the potential's influence against the tool's (spectral norms, at every
policy step), and how far the null space swings (per joint, the largest |q - q_start| of an
episode, averaged over the episodes).

Run: python benchmarks/obstacle_inertia_reading.py [--episodes 10] [--trace-episodes 40]
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any

import gymnasium as gym
import numpy as np

import js10_env  # noqa: F401 - registers the ids
from js10_env.control.osc import task_inertia
from js10_env.evaluation import DEFAULT_SEED, episode_steps, evaluate, resolve_policy

VARIANTS = ("obstacle-on", "obstacle-on-thesis-psps")
ENV_ID = "JS10/ObstacleCircling-v0"


def potential_torque_rms(variant: str, env_kwargs: dict[str, Any], episodes: int) -> float:
    """RMS over the policy steps of |Gamma_o| (eq. 4.6, before the N^T projection), from the
    env's potential at each step's state (zero where no PSP is within the influence)."""
    resolved = resolve_policy(f"baseline:{variant}", ENV_ID)
    env = gym.make(ENV_ID, **{**resolved.env_kwargs, **env_kwargs})
    agent = resolved.factory(env)
    u: Any = env.unwrapped
    total, steps = 0.0, 0
    for i in range(episodes):
        for _ in episode_steps(env, agent, DEFAULT_SEED + i):
            torque = u.obstacle_potential.torque(u.physics.state)
            total, steps = total + float(torque @ torque), steps + 1
    env.close()
    return (total / steps) ** 0.5


def row(variant: str, inertia: str, label: str, env_kwargs: dict[str, Any], episodes: int) -> str:
    kwargs = {**env_kwargs, "obstacle_inertia": inertia}
    m = evaluate(ENV_ID, f"baseline:{variant}", episodes=episodes, env_kwargs=kwargs).metrics
    ended = m["terminated"]["mean"] * episodes
    torque = potential_torque_rms(variant, kwargs, episodes)
    return (
        f"{variant:24s} {inertia:6s} {label:22s} {m['position_rmse_mm']['mean']:9.3f} {m['min_clearance_mm']['mean']:13.1f} "
        f"{ended:5.0f} of {episodes:<3d} {torque:12.3f}"
    )


def inertia_trace(inertia: str, episodes: int) -> str:
    """``obstacle-on`` with ``obstacle_inertia=inertia``: the episodes' ends, the PSP/tool inertia
    ratios of the PSPs within the influence, and the mean largest joint excursions (rad)."""
    resolved = resolve_policy("baseline:obstacle-on", ENV_ID)
    env = gym.make(ENV_ID, **{**resolved.env_kwargs, "obstacle_inertia": inertia})
    agent = resolved.factory(env)
    u: Any = env.unwrapped
    ratios: list[float] = []
    excursions, ends = [], {}
    for i in range(episodes):
        largest = np.zeros(6)
        for _ in episode_steps(env, agent, DEFAULT_SEED + i):
            s, potential = u.physics.state, u.obstacle_potential
            tool = np.linalg.norm(task_inertia(s.jacobian[:3], s.mass_matrix_inv, "robust", 1e-3)[0], 2)
            for jac in potential.points(s, within=potential.influence)[1]:
                ratios.append(float(np.linalg.norm(task_inertia(jac, s.mass_matrix_inv, "robust", 1e-3)[0], 2)) / tool)
            largest = np.maximum(largest, np.abs(s.q - u.q_start))
        if u.terminated_reason:  # the episode ended early
            ends[u.terminated_reason] = ends.get(u.terminated_reason, 0) + 1
        excursions.append(largest)
    env.close()
    r = np.array(ratios)
    swing = " ".join(f"{v:.2f}" for v in np.mean(excursions, axis=0))
    return (
        f"{inertia:6s} ended early {sum(ends.values())} of {episodes} {ends}; |Lambda_i| / |Lambda_tool| median {np.median(r):.2f}, "
        f"90th percentile {np.percentile(r, 90):.2f}, largest {r.max():.1f} ({r.size} PSP-steps); joint swing (rad) {swing}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--trace-episodes", type=int, default=40)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    print(f"{'baseline':24s} {'Lambda':6s} {'setting':22s} {'RMSE mm':>9s} {'clearance mm':>13s} {'ended early':>11s} {'|Gamma_o| N m':>12s}")
    for variant in VARIANTS:
        for inertia in ("point", "tool"):
            for label, kwargs, n in (
                ("thesis setting, exact", {"thesis_setting": True, "exact_plant": True}, 1),
                ("thesis setting, real", {"thesis_setting": True}, 1),
                (f"randomized ({args.episodes})", {}, args.episodes),
            ):
                print(row(variant, inertia, label, kwargs, n))
    print(f"\nobstacle-on, {args.trace_episodes} randomized episodes each way:")
    for inertia in ("point", "tool"):
        print(inertia_trace(inertia, args.trace_episodes))


if __name__ == "__main__":
    main()
