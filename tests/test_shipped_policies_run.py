"""Every shipped policy (agents/policies/**) passes the policy-file check, loads and runs a short
episode on the env it was trained on, with the env kwargs it was trained with."""

from __future__ import annotations

import numpy as np
import pytest

from js10_env.policy_files import check_policy_file
from js10_env.shipped import load_policy, shipped_policies

POLICIES = shipped_policies()
STEPS = 40
"""Policy steps of the short episode (a time limit through gym.make)."""


def test_policies_are_shipped() -> None:
    assert len(POLICIES) >= 12
    assert {p.env_id for p in POLICIES.values()} >= {"JS10/FreeMotion-v0", "JS10/SingularApproach-v0", "JS10/ObstacleCircling-v0", "JS10/Polishing-v0"}


@pytest.mark.filterwarnings("ignore:.*is out of date.*")
@pytest.mark.parametrize("name", list(POLICIES))
def test_shipped_policy_runs_a_short_episode(name: str) -> None:
    shipped = POLICIES[name]
    info = check_policy_file(shipped.path, shipped.env_id)
    assert info.env_id == shipped.env_id and info.num_timesteps == shipped.metadata.get("timesteps", info.num_timesteps)
    loaded = load_policy(shipped.spec)
    env = loaded.make_env(max_episode_steps=STEPS)
    assert loaded.model.observation_space.shape == env.observation_space.shape
    assert loaded.model.action_space.shape == env.action_space.shape
    obs, _ = env.reset(seed=1_000_000)
    for _ in range(STEPS):
        action, _ = loaded.model.predict(obs, deterministic=True)
        assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0 + 1e-6)
        obs, reward, terminated, truncated, info_step = env.step(action)
        assert np.isfinite(obs).all() and np.isfinite(reward)
        if terminated or truncated:
            break
    assert terminated or truncated, "the time limit of the short episode did not end it"
    assert info_step.get("termination") != "unstable_simulation"
    env.close()
