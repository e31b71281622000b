"""The -v0 episodes are frozen: every stored whole-episode digest (tests/episode_digest.py) is
reproduced to the bit, on the compiled physics loop and on the step-by-step one."""

from __future__ import annotations

import json

import pytest
from episode_digest import DIGEST_FILE, EPISODES, episode_digest

STORED: dict[str, str] = json.loads(DIGEST_FILE.read_text())


def test_every_episode_has_a_stored_digest() -> None:
    assert sorted(STORED) == sorted(EPISODES)


@pytest.mark.parametrize("name", sorted(EPISODES))
def test_v0_episode_unchanged(name: str) -> None:
    env_id, kwargs, mode = EPISODES[name]
    assert episode_digest(env_id, kwargs, mode) == STORED[name], f"{name}: the v0 episode changed"


@pytest.mark.parametrize("name", ["ObstacleCircling/fixed", "Polishing/random"])
def test_v0_episode_unchanged_step_by_step(name: str) -> None:
    env_id, kwargs, mode = EPISODES[name]
    assert episode_digest(env_id, {**kwargs, "physics_loop": "per_step"}, mode) == STORED[name]
