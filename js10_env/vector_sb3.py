"""The native vector envs as a Stable-Baselines3 ``VecEnv`` (:func:`js10_env.vector.sb3_vec_env`)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv

from js10_env.errors import ConfigError


class SB3VecEnv(VecEnv):
    """A :class:`~js10_env.vector.JS10VectorEnv` or :class:`~js10_env.vector_process.JS10ProcessVectorEnv`
    (``same_step`` autoreset) as an SB3 ``VecEnv``, with SB3's conventions: ``terminal_observation`` and
    ``TimeLimit.truncated`` in the info of an ended episode, the ``episode`` statistics that SB3's ``Monitor``
    would add, seeds from ``VecEnv.seed``, each env's reset info in ``reset_infos`` as ``DummyVecEnv`` keeps
    them, frames from ``get_images``. Since it writes Monitor's statistics itself, ``env_is_wrapped(Monitor)``
    is True, so that SB3's ``evaluate_policy`` counts episodes by them. Reset options are refused (the env
    takes none)."""

    def __init__(self, vec: Any) -> None:
        if vec.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ConfigError(f"the SB3 adapter needs autoreset_mode='same_step', got {vec.autoreset_mode.name.lower()!r}")
        self.vec = vec  # before VecEnv's __init__, which reads render_mode through get_attr
        super().__init__(vec.num_envs, vec.single_observation_space, vec.single_action_space)
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(vec.num_envs)
        self._lengths = np.zeros(vec.num_envs, dtype=np.int64)
        self._start = time.time()

    def reset(self) -> np.ndarray:
        if any(self._options):
            raise ConfigError(f"reset options are not supported by JS10 envs, got {self._options} (set_options)")
        self.reset_infos = self.vec.reset_each(seed=list(self._seeds) if any(s is not None for s in self._seeds) else None)
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return self.vec._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        parts = self.vec.step_each(self._actions)  # type: ignore[arg-type]
        vec = self.vec
        rewards = vec._rewards.astype(np.float32)
        dones = vec._terminated | vec._truncated
        self._returns += vec._rewards
        self._lengths += 1
        infos = []
        for i, (final_obs, info, reset_info) in enumerate(parts):
            info = dict(info)
            if final_obs is not None:
                info["terminal_observation"] = final_obs
                info["TimeLimit.truncated"] = bool(vec._truncated[i] and not vec._terminated[i])
                info["episode"] = {"r": round(float(self._returns[i]), 6), "l": int(self._lengths[i]), "t": round(time.time() - self._start, 6)}
                self._returns[i], self._lengths[i] = 0.0, 0
                self.reset_infos[i] = reset_info
            infos.append(info)
        return vec._obs.copy(), rewards, dones, infos

    def close(self) -> None:
        self.vec.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return self.vec.get_attr_each(attr_name, list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        self.vec.set_attr_each(attr_name, value, list(self._get_indices(indices)))

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
        return self.vec.call_each(method_name, list(self._get_indices(indices)), *method_args, **method_kwargs)

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [wrapper_class is Monitor for _ in self._get_indices(indices)]

    def get_images(self) -> list[Any]:
        return self.vec.call_each("render", range(self.num_envs))
