"""Whole-episode digests: a SHA-256 over every observation, reward, termination flag and episode
metric of one episode, so that a change anywhere in the plant, the model, the controller, the
task or the env's bookkeeping shows as a changed digest.

``tests/data/v0_episode_digests.json`` holds the digests of the frozen ``-v0`` episodes;
``python tests/episode_digest.py`` prints them anew (to compare, never to overwrite silently:
a v0 digest may change only with a stated reason).
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

DIGEST_FILE = Path(__file__).parent / "data" / "v0_episode_digests.json"

#: name -> (gym id, env kwargs, action mode); fixed: the thesis gains as an action; random: uniform in the box.
EPISODES: dict[str, tuple[str, dict[str, Any], str]] = {
    "FreeMotion/fixed": ("JS10/FreeMotion-v0", {}, "fixed"),
    "FreeMotion/random": ("JS10/FreeMotion-v0", {}, "random"),
    "FreeMotion-6dof/random": ("JS10/FreeMotion-v0", {"task_dof": 6}, "random"),
    "SingularApproach/fixed": ("JS10/SingularApproach-v0", {}, "fixed"),
    "SingularApproach/random": ("JS10/SingularApproach-v0", {}, "random"),
    "ObstacleCircling/fixed": ("JS10/ObstacleCircling-v0", {}, "fixed"),
    "ObstacleCircling-jl/random": ("JS10/ObstacleCircling-v0", {"joint_limit_gain": 10.0}, "random"),
    "Polishing/fixed": ("JS10/Polishing-v0", {}, "fixed"),
    "Polishing/random": ("JS10/Polishing-v0", {}, "random"),
    "Polishing-thesis/fixed": ("JS10/Polishing-v0", {"thesis_setting": True}, "fixed"),
}
SEED = 11


def episode_digest(env_id: str, kwargs: dict[str, Any], mode: str, seed: int = SEED) -> str:
    """The digest of one episode of ``env_id`` with ``kwargs`` under ``mode`` actions."""
    import gymnasium as gym

    import js10_env  # noqa: F401  (registers the ids)

    env = gym.make(env_id, **kwargs).unwrapped
    h = hashlib.sha256()
    obs, _ = env.reset(seed=seed)
    h.update(np.ascontiguousarray(obs, dtype=np.float64).tobytes())
    rng = np.random.default_rng(seed)
    fixed = env.action_for(2500.0, 1.0, kd_approach=30.0) if mode == "fixed" else None
    while True:
        action = fixed if fixed is not None else rng.uniform(-1.0, 1.0, env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(action)
        h.update(np.ascontiguousarray(obs, dtype=np.float64).tobytes())
        h.update(np.float64(reward).tobytes())
        h.update(bytes([terminated, truncated]))
        if terminated or truncated:
            break
    metrics = info["episode_metrics"]
    h.update(json.dumps({k: float(v) for k, v in sorted(metrics.items())}, sort_keys=True).encode())
    h.update(str(info.get("termination", "")).encode())
    env.close()
    return h.hexdigest()


def all_digests() -> dict[str, str]:
    return {name: episode_digest(*spec) for name, spec in EPISODES.items()}


if __name__ == "__main__":
    digests = all_digests()
    json.dump(digests, sys.stdout, indent=2)
    print()
