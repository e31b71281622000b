"""The -v0 episodes are frozen (tests/episode_digest.py).

On every machine each episode reproduces the stored observations, rewards, end flags and metrics
to ``EPISODE_ATOL``; on a machine whose numerics fingerprint has stored digests, to the bit too,
on the compiled physics loop and on the step-by-step one.
"""

from __future__ import annotations

import numpy as np
import pytest
from episode_digest import EPISODE_ATOL, EPISODES, digest_of, episode_record, load_digests, load_episode, numerics_fingerprint

DIGESTS = load_digests()
HERE = DIGESTS.get(numerics_fingerprint())


def test_every_episode_is_stored() -> None:
    for table in DIGESTS.values():
        assert sorted(k for k in table if k != "machine") == sorted(EPISODES)
    for name in EPISODES:
        assert load_episode(name)["observations"].ndim == 2


def _matches_stored(name: str, record: dict) -> None:
    stored = load_episode(name)
    assert record["termination"] == stored["termination"], f"{name}: ends otherwise"
    assert np.array_equal(record["ends"], stored["ends"]), f"{name}: the episode's length or end changed"
    np.testing.assert_allclose(record["observations"], stored["observations"], rtol=0, atol=EPISODE_ATOL, err_msg=f"{name}: observations")
    np.testing.assert_allclose(record["rewards"], stored["rewards"], rtol=0, atol=EPISODE_ATOL, err_msg=f"{name}: rewards")
    assert record["metrics"].keys() == stored["metrics"].keys()
    for key, value in stored["metrics"].items():
        assert record["metrics"][key] == pytest.approx(value, rel=1e-9, abs=EPISODE_ATOL), f"{name}: metric {key}"


@pytest.mark.parametrize("name", sorted(EPISODES))
def test_v0_episode_unchanged(name: str) -> None:
    record = episode_record(*EPISODES[name])
    _matches_stored(name, record)
    if HERE is not None:
        assert digest_of(record) == HERE[name], f"{name}: the v0 episode changed in its last bits on a machine with stored digests"


@pytest.mark.parametrize("name", ["ObstacleCircling/fixed", "Polishing/random"])
def test_v0_episode_unchanged_step_by_step(name: str) -> None:
    env_id, kwargs, mode = EPISODES[name]
    record = episode_record(env_id, {**kwargs, "physics_loop": "per_step"}, mode)
    _matches_stored(name, record)
    if HERE is not None:
        assert digest_of(record) == HERE[name]


def test_stored_episodes_are_sensitive() -> None:
    """The tolerance is far below what a change moves: the base 0.1 mm higher,
    and the same episode on another seed, both miss the stored arrays."""
    env_id, kwargs, mode = EPISODES["FreeMotion/fixed"]
    with pytest.raises(AssertionError):
        _matches_stored("FreeMotion/fixed", episode_record(env_id, kwargs, mode, seed=12))
    with pytest.raises(AssertionError):
        _matches_stored("FreeMotion/fixed", episode_record(env_id, {**kwargs, "d1": 0.4901}, mode))
