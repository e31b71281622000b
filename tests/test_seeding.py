"""Seeding: successive unseeded resets give different episodes, ``reset(seed=s)`` then ``reset()``
continues one stream, two envs with the same seed agree to the bit, and an unseeded first reset
draws a fresh seed (Gymnasium's contract, on the randomized settings of the four tasks)."""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401  (registers the ids)
from js10_env.env import JS10Env

STEPS = 5


def episode(env: JS10Env, seed: int | None = None, steps: int = STEPS) -> tuple[str, str]:
    """Digests of a reset (with ``seed``) and ``steps`` steps of fixed random actions: of the
    episode's drawn setting (the reset's observation and start configuration), and of the whole
    (the setting, then every observation and reward, F/T noise included), to the bit."""
    h = hashlib.sha256()
    obs, _ = env.reset(seed=seed)
    h.update(np.ascontiguousarray(obs, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(env.q_start, dtype=np.float64).tobytes())
    setting = h.copy().hexdigest()
    actions = np.random.default_rng(12345).uniform(-1.0, 1.0, (steps, *env.action_space.shape))
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        h.update(np.ascontiguousarray(obs, dtype=np.float64).tobytes())
        h.update(np.float64(reward).tobytes())
        if terminated or truncated:
            break
    return setting, h.hexdigest()


def distinct(episodes: list[tuple[str, str]]) -> bool:
    """Whether the episodes differ pairwise, in their drawn settings too (not only by noise)."""
    return len({e[0] for e in episodes}) == len({e[1] for e in episodes}) == len(episodes)


@pytest.mark.parametrize("task", ["FreeMotion", "SingularApproach", "ObstacleCircling", "Polishing"])
def test_two_envs_with_the_same_seed_agree_to_the_bit(task: str) -> None:
    a, b = JS10Env(task=task), JS10Env(task=task)
    assert episode(a, seed=7) == episode(b, seed=7)
    assert episode(a) == episode(b)  # and so do their unseeded continuations
    assert distinct([episode(a, seed=7), episode(a, seed=8)])


def test_successive_unseeded_resets_give_different_episodes() -> None:
    env = JS10Env(task="FreeMotion")
    assert distinct([episode(env, seed=3)] + [episode(env) for _ in range(3)])
    fresh = JS10Env(task="FreeMotion")
    assert distinct([episode(fresh) for _ in range(3)])


def test_a_seeded_reset_then_unseeded_resets_continue_one_stream() -> None:
    a = JS10Env(task="Polishing")
    first, second, third = episode(a, seed=5), episode(a), episode(a)
    b = JS10Env(task="Polishing")
    assert [episode(b, seed=5), episode(b), episode(b)] == [first, second, third]
    assert distinct([first, second, third])
    # reseeding restarts the stream whatever came before
    assert episode(a, seed=5) == first
    assert episode(a) == second


def test_an_unseeded_first_reset_does_not_reuse_a_fixed_seed() -> None:
    assert distinct([episode(JS10Env(task="FreeMotion"), steps=1) for _ in range(3)])
    unseeded = episode(JS10Env(task="FreeMotion"), steps=1)
    assert all(distinct([unseeded, episode(JS10Env(task="FreeMotion"), seed=s, steps=1)]) for s in (0, 1, 42))


def test_the_registered_ids_pass_the_seed_through() -> None:
    a, b = gym.make("JS10/FreeMotion-v0"), gym.make("JS10/FreeMotion-v0")
    obs_a, _ = a.reset(seed=11)
    obs_b, _ = b.reset(seed=11)
    np.testing.assert_array_equal(obs_a, obs_b)
    again_a, _ = a.reset()
    again_b, _ = b.reset()
    np.testing.assert_array_equal(again_a, again_b)
    assert not np.array_equal(obs_a, again_a)
    c, d = gym.make("JS10/FreeMotion-v0"), gym.make("JS10/FreeMotion-v0")
    assert not np.array_equal(c.reset()[0], d.reset()[0])
    for env in (a, b, c, d):
        env.close()
