"""A short demo: the thesis controller (zero offsets, nominal gains) for one episode of every
task, thesis setting, realistic plant; prints each episode's metrics."""

from __future__ import annotations

import math

import numpy as np

from js10_env.env import JS10Env

NOMINAL_KP = 400.0


def nominal_action(env: JS10Env, kd_approach: float = 0.0, kd_contact: float = 0.0) -> np.ndarray:
    """Zero offsets, k_p = 400 1/s^2, zeta = 1 and the given Kd values, as an env action."""
    a = np.zeros(env.action_space.shape, dtype=np.float32)
    if env.action_mode == "fixed_gains":
        return a
    k = env.n_offsets
    lo, hi = env.log_k
    a[k : 2 * k] = 2.0 * (math.log(NOMINAL_KP) - lo) / (hi - lo) - 1.0
    zlo, zhi = env.zeta_range
    a[2 * k] = 2.0 * (1.0 - zlo) / (zhi - zlo) - 1.0
    if env.is_polishing:
        a[2 * k + 2] = 2.0 * kd_approach / env.kd_max - 1.0
        a[2 * k + 3] = 2.0 * kd_contact / env.kd_max - 1.0
    return a


def main() -> None:
    cases = [
        ("FreeMotion", {"task_dof": 3}, {}),
        ("FreeMotion", {"task_dof": 6}, {}),
        ("SingularApproach", {}, {}),
        ("ObstacleCircling", {}, {}),
        ("Polishing", {}, {"kd_approach": 50.0}),
    ]
    for task, kwargs, kd in cases:
        env = JS10Env(task=task, thesis_setting=True, **kwargs)
        env.reset(seed=0)
        action = nominal_action(env, **kd)
        while True:
            _, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        metrics = ", ".join(f"{k}={v:.3g}" for k, v in info["episode_metrics"].items())
        label = task + (f"(task_dof={kwargs['task_dof']})" if kwargs else "")
        print(f"{label:28s} {info.get('termination', 'completed'):12s} {metrics}")


if __name__ == "__main__":
    main()
