"""The opt-in observation terms (``EnvConfig.observation_extras``, js10_env/observation.py).

Each extra is rebuilt here from the base observation's own entries (the position error in dm,
the F/T reading, the force set-point) and the actions sent, by the recurrences written out in
the test, not by the builder's code; the episode itself must not change.
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401 - registers the ids
from js10_env.env import JS10Env
from js10_env.errors import ConfigError
from js10_env.observation import OBS_LAYOUT, OBS_SIZE, OBSERVATION_EXTRAS
from js10_env.policy_files import PolicyFileError, check_policy_file, identity, write_identity

ALL_BUT_FORCE = ("position_error_mm", "position_error_integral", "previous_action")


def _episode(env: JS10Env, seed: int, steps: int) -> tuple[list[np.ndarray], list[np.ndarray], list[float]]:
    """Observations, actions and rewards of ``steps`` seeded random actions."""
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    observations, actions, rewards = [obs], [], []
    for _ in range(steps):
        a = rng.uniform(-1.2, 1.2, env.action_space.shape)  # some outside the box: the extra holds the clipped one
        obs, reward, terminated, truncated, _ = env.step(a)
        observations.append(obs)
        actions.append(a)
        rewards.append(reward)
        if terminated or truncated:
            break
    return observations, actions, rewards


@pytest.mark.parametrize("env_id", ["JS10/FreeMotion-v1", "JS10/Polishing-v0"])
def test_extras_leave_the_episode_and_the_first_53_entries_unchanged(env_id: str) -> None:
    extras = (*ALL_BUT_FORCE, "force_error_integral") if "Polishing" in env_id else ALL_BUT_FORCE
    plain = gym.make(env_id).unwrapped
    extended = gym.make(env_id, observation_extras=extras).unwrapped
    obs_a, _, rew_a = _episode(plain, 4, 12)
    obs_b, _, rew_b = _episode(extended, 4, 12)
    assert rew_a == rew_b
    for a, b in zip(obs_a, obs_b, strict=True):
        assert a.shape == (OBS_SIZE,) and np.array_equal(a, b[:OBS_SIZE])
    size = 3 + 3 + extended.action_space.shape[0] + (1 if "Polishing" in env_id else 0)
    assert extended.observation_space.shape == (OBS_SIZE + size,) and obs_b[0].shape == (OBS_SIZE + size,)
    assert list(extended.observation_layout)[: len(OBS_LAYOUT)] == list(OBS_LAYOUT)


def test_each_extra_follows_its_recurrence() -> None:
    """position_error_mm = clip(1e3 e); the integral I_k = exp(-dt/tau) I_(k-1) + dt e_k from 0 at
    reset; previous_action = the clipped action sent (no residual base here)."""
    tau = 0.3
    env = gym.make("JS10/FreeMotion-v1", observation_extras=ALL_BUT_FORCE, error_integral_timeconst=tau).unwrapped
    observations, actions, _ = _episode(env, 7, 25)
    layout = env.observation_layout
    e_sl, mm_sl, int_sl, act_sl = (slice(*layout[k]) for k in ("position_error_dm", "position_error_mm", "position_error_integral", "previous_action"))
    decay, dt = math.exp(-env.dt / tau), env.dt
    integral = np.zeros(3)
    assert np.array_equal(observations[0][int_sl], integral) and np.array_equal(observations[0][act_sl], np.zeros(7))
    for k, obs in enumerate(observations):
        error_m = obs[e_sl] / 10.0
        np.testing.assert_allclose(obs[mm_sl], np.clip(error_m * 1e3, -10, 10), rtol=1e-12, atol=1e-12)
        if k == 0:
            continue
        integral = decay * integral + dt * error_m
        np.testing.assert_allclose(obs[int_sl], np.clip(integral * 1e3, -10, 10), rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(obs[act_sl], np.clip(actions[k - 1], -1, 1))
    assert np.abs(observations[-1][int_sl]).max() > 1e-3  # the test saw a non-zero integral


def test_force_integral_and_reset_clear_the_memory() -> None:
    tau = 0.5
    env = gym.make("JS10/Polishing-v1", observation_extras=("force_error_integral", "previous_action"), error_integral_timeconst=tau).unwrapped
    observations, _, _ = _episode(env, 2, 30)
    layout = env.observation_layout
    f_sl, fset_sl, i_sl = slice(42, 43), slice(*layout["force_setpoint_over_10N"]), slice(*layout["force_error_integral"])
    assert layout["ft_force_over_10N_ft_torque_Nm"][0] == 42  # ft z is entry 44
    integral, decay = 0.0, math.exp(-env.dt / tau)
    for obs in observations[1:]:
        integral = decay * integral + env.dt * (10.0 * obs[44] - 10.0 * obs[fset_sl][0])
        assert obs[i_sl][0] == pytest.approx(min(max(integral, -10.0), 10.0), rel=1e-9, abs=1e-12)
    assert abs(observations[-1][i_sl][0]) > 0.1 and f_sl.start == 42
    obs, _ = env.reset(seed=3)
    assert obs[i_sl][0] == 0.0 and not obs[slice(*layout["previous_action"])].any()


def test_residual_policy_sees_the_applied_action() -> None:
    scale = [0.1, 0.1, 0.1, 0, 0, 0, 0.25]
    env = gym.make("JS10/FreeMotion-v0", residual_base={"kp": 2500.0}, residual_scale=scale, observation_extras=("previous_action",)).unwrapped
    base = env.action_for(kp=2500.0)
    env.reset(seed=0)
    residual = np.array([1.0, -1.0, 0.5, 1.0, 1.0, 1.0, -0.4])
    obs = env.step(residual)[0]
    np.testing.assert_allclose(obs[OBS_SIZE:], np.clip(base + np.array(scale) * residual, -1, 1), rtol=0, atol=1e-7)


def test_vector_env_gives_the_single_env_observations() -> None:
    kwargs = {"observation_extras": ALL_BUT_FORCE}
    vec = gym.make_vec("JS10/FreeMotion-v1", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    single = gym.make("JS10/FreeMotion-v1", **kwargs)
    obs_v, _ = vec.reset(seed=11)
    obs_s, _ = single.reset(seed=12)
    assert np.array_equal(obs_v[1], obs_s)
    rng = np.random.default_rng(0)
    for _ in range(5):
        actions = rng.uniform(-1, 1, vec.action_space.shape)
        obs_v = vec.step(actions)[0]
        obs_s = single.step(actions[1])[0]
        assert np.array_equal(obs_v[1], obs_s)
    vec.close()


@pytest.mark.parametrize(
    ("extras", "message"),
    [
        ("position_error_mm", "must be a tuple"),
        (("position_error",), "unknown term 'position_error'"),
        (("previous_action", "previous_action"), "names a term twice"),
        (("force_error_integral",), "force_error_integral is for Polishing only"),
        (None, "must be a tuple"),
    ],
)
def test_bad_extras_are_refused_naming_them(extras: object, message: str) -> None:
    with pytest.raises(ConfigError, match=f"observation_extras.*{message}|{message}"):
        JS10Env("FreeMotion", observation_extras=extras)


@pytest.mark.parametrize("tau", [0.0, 0.01, 61.0, math.nan, "1"])
def test_bad_timeconst_is_refused(tau: object) -> None:
    with pytest.raises(ConfigError, match="error_integral_timeconst"):
        JS10Env("FreeMotion", error_integral_timeconst=tau)


def test_every_extra_is_documented() -> None:
    text = (Path(__file__).parent.parent / "docs" / "environments.md").read_text()
    for name in OBSERVATION_EXTRAS:
        assert f"`{name}`" in text, name


def test_policy_file_records_and_checks_the_extended_layout(tmp_path: Path) -> None:
    """A model trained with extras records them; run on an env without them it is refused."""
    from stable_baselines3 import PPO

    kwargs = {"observation_extras": ["position_error_integral"]}
    env = gym.make("JS10/FreeMotion-v1", **kwargs)
    model = PPO("MlpPolicy", env, n_steps=8, batch_size=8, policy_kwargs={"net_arch": [8]}, device="cpu")
    path = tmp_path / "model.zip"
    model.save(path)
    write_identity(path, identity(env, "JS10/FreeMotion-v1", kwargs))
    info = check_policy_file(path, "JS10/FreeMotion-v1", env_kwargs=kwargs)
    assert info.identity["observation_size"] == OBS_SIZE + 3 and "position_error_integral" in info.identity["observation_layout"]
    with pytest.raises(PolicyFileError, match=r"observation"):
        check_policy_file(path, "JS10/FreeMotion-v1", env_kwargs={"observation_extras": ["position_error_mm"]})
    with pytest.raises(PolicyFileError, match=r"observation"):
        check_policy_file(path, "JS10/FreeMotion-v1", env_kwargs={})
