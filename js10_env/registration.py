"""Registration of the JS10/<Task>-v0 ids with Gymnasium (on import and via entry point)."""

from __future__ import annotations

import gymnasium as gym

from js10_env.tasks import TASKS

ENV_IDS: tuple[str, ...] = tuple(f"JS10/{name}-v0" for name in TASKS)


def register_envs() -> None:
    """Register every task once; the registered max_episode_steps equals the task duration."""
    from js10_env.env import JS10Env

    for name, task_cls in TASKS.items():
        env_id = f"JS10/{name}-v0"
        if env_id in gym.registry:
            continue
        steps = int(round(task_cls.duration / (0.001 * 20)))
        gym.register(id=env_id, entry_point=JS10Env, kwargs={"task": name}, max_episode_steps=steps)
