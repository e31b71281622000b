"""Registration of the JS10/<Task>-v0, -v1 (and ObstacleCircling-v2) ids with Gymnasium (on import and via entry point).

- ``-v0``: one fixed plant (``PlantEffects()``), frozen: the same episodes to the bit as when
  the v0 scores were published (``tests/test_episode_digests.py``).
- ``-v1``: a new plant per episode from :class:`~js10_env.randomization.PlantRanges`
  (``plant_randomization=True``); ObstacleCircling-v1 also has the null-space actions
  (``null_space_actions=True``) and the feasible randomized setting (``circling_setting="v1"``,
  docs/obstacle.md); everything else as v0.
- ``-v2`` (ObstacleCircling only): ``-v1`` with the tool starting at -60..-30 deg on the circle
  (``circling_setting="v2"``), so that the minimum clearance measures the sweep past the sphere,
  where on ``-v1`` it mostly measured the start (docs/obstacle.md). The other tasks stay at ``-v1``.
"""

from __future__ import annotations

import gymnasium as gym

from js10_env.tasks import TASKS

V0_IDS: tuple[str, ...] = tuple(f"JS10/{name}-v0" for name in TASKS)
V1_IDS: tuple[str, ...] = tuple(f"JS10/{name}-v1" for name in TASKS)
V2_IDS: tuple[str, ...] = ("JS10/ObstacleCircling-v2",)
ENV_IDS: tuple[str, ...] = V0_IDS + V1_IDS + V2_IDS
"""Every registered id: the v0 ids, the v1 ids, then the v2 id."""
RANDOMIZED_IDS: tuple[str, ...] = V1_IDS + V2_IDS
"""The ids with a new plant per episode (scored on the evaluation splits)."""
VERSION_KWARGS: dict[str, dict[str, object]] = {"v0": {}, "v1": {"plant_randomization": True}, "v2": {"plant_randomization": True}}
"""The env kwargs that make each version, for every task that has it."""
TASK_VERSION_KWARGS: dict[tuple[str, str], dict[str, object]] = {
    ("ObstacleCircling", "v1"): {"null_space_actions": True, "circling_setting": "v1"},
    ("ObstacleCircling", "v2"): {"null_space_actions": True, "circling_setting": "v2"},
}
"""Further env kwargs of one task's version (over :data:`VERSION_KWARGS`)."""


def task_versions(task: str) -> tuple[str, ...]:
    """The versions ``task`` is registered in: v0, v1, and v2 where a ``-v2`` id exists."""
    return tuple(v for v in VERSION_KWARGS if f"JS10/{task}-{v}" in ENV_IDS)


def version_kwargs(task: str, version: str) -> dict[str, object]:
    """The env kwargs that make ``JS10/<task>-<version>`` (besides ``task``)."""
    return {**VERSION_KWARGS[version], **TASK_VERSION_KWARGS.get((task, version), {})}


def register_envs() -> None:
    """Register every task and version once; max_episode_steps equals the task duration. The
    vector entry point is :func:`~js10_env.vector.make_vector_env` (``gym.make_vec``): a
    :class:`~js10_env.vector.JS10VectorEnv`, or with ``workers=M`` a
    :class:`~js10_env.vector_process.JS10ProcessVectorEnv`."""
    from js10_env.env import JS10Env

    for name, task_cls in TASKS.items():
        steps = int(round(task_cls.duration / (0.001 * 20)))
        for version in task_versions(name):
            env_id = f"JS10/{name}-{version}"
            if env_id not in gym.registry:
                gym.register(
                    id=env_id, entry_point=JS10Env, vector_entry_point="js10_env.vector:make_vector_env",
                    kwargs={"task": name, **version_kwargs(name, version)}, max_episode_steps=steps,
                )  # fmt: skip
