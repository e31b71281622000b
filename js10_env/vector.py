"""A native vector env: N JS10 arms stepped in one process, with Gymnasium 1.x vector semantics.

:func:`make_vector_env` is every id's ``vector_entry_point``, so ::

    envs = gym.make_vec("JS10/Polishing-v1", num_envs=16)  # vectorization_mode="vector_entry_point"

builds a :class:`JS10VectorEnv` (with ``workers=M``, the same arms in M processes:
:class:`~js10_env.vector_process.JS10ProcessVectorEnv`): N :class:`~js10_env.env.JS10Env` (each with its own MuJoCo model
and data, since a ``-v1`` plant is drawn into the model per episode) stepped one after another,
with no per-env Gymnasium wrappers, batched observations, rewards and flags in preallocated arrays,
and Gymnasium's batched ``infos`` (a key per info entry with its ``_key`` mask; ``episode_metrics``
for the envs whose episode ended). Env i's episodes are exactly a single env's (to the bit) with
the seeds ``seed + i`` and the same actions: the vector env adds no randomness of its own.

Autoreset (https://farama.org/Vector-Autoreset-Mode): ``next_step`` (Gymnasium's default: the step
after an episode's end resets that env and ignores its action), ``same_step`` (the reset happens in
the step that ended the episode; its observation and info are in ``infos["final_obs"]`` and
``infos["final_info"]``) or ``disabled`` (reset ended envs with ``reset(options={"reset_mask": m})``).

:func:`sb3_vec_env` makes it a Stable-Baselines3 ``VecEnv`` (``js10 train --vec native``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from js10_env.errors import ConfigError, InputError

AUTORESET_MODES: dict[str, AutoresetMode] = {m.name.lower(): m for m in AutoresetMode} | {m.value: m for m in AutoresetMode}
"""``next_step``, ``same_step``, ``disabled`` (or Gymnasium's ``NextStep``, ... or the enum)."""


def _autoreset_mode(value: object) -> AutoresetMode:
    if isinstance(value, AutoresetMode):
        return value
    if isinstance(value, str) and value in AUTORESET_MODES:
        return AUTORESET_MODES[value]
    raise ConfigError(f"autoreset_mode must be one of {list(AUTORESET_MODES)} or a gymnasium AutoresetMode, got {value!r}")


class ArmAttributes:
    """Gymnasium's ``SyncVectorEnv`` API for the arms' attributes, over a class's ``call_each``,
    ``get_attr_each`` and ``set_attr_values`` (here and in the worker processes alike)."""

    num_envs: int

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Per arm: its method ``name`` called with the arguments, or its attribute ``name`` if that is
        not callable (as ``SyncVectorEnv.call``)."""
        return tuple(self.call_each(name, range(self.num_envs), *args, **kwargs))  # type: ignore[attr-defined]

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every arm."""
        return tuple(self.get_attr_each(name, range(self.num_envs)))  # type: ignore[attr-defined]

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every arm: ``values[i]`` for arm i if ``values`` is a list or tuple
        (of ``num_envs`` values), else ``values`` for every arm (as ``SyncVectorEnv.set_attr``)."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise InputError(f"set_attr's values must be one value, or a list or tuple of {self.num_envs} (one per env), got {len(values)}")
        self.set_attr_values(name, list(values), range(self.num_envs))  # type: ignore[attr-defined]

    @property
    def np_random_seed(self) -> tuple[Any, ...]:
        """Each arm's ``np_random_seed`` (the seed of its last seeded reset; as ``SyncVectorEnv``)."""
        return self.get_attr("np_random_seed")

    def render(self) -> tuple[Any, ...]:
        """Each arm's frame (``render_mode="rgb_array"``; None per arm without a render mode)."""
        return self.call("render")


class JS10VectorEnv(ArmAttributes, VectorEnv):
    """``num_envs`` JS10 envs of one configuration in this process (see the module docstring).

    Args:
        num_envs: the number of arms, 1..4096.
        autoreset_mode: ``next_step`` (default), ``same_step`` or ``disabled``.
        max_episode_steps: the registered episode length, which ``gym.make_vec`` passes on; it must
            equal the task's own (the env truncates itself there), or be None.
        **env_kwargs: :class:`~js10_env.env.JS10Env` options (``task`` and the id's version options
            come from the registration).
    """

    def __init__(
        self, num_envs: int = 1, *, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP, max_episode_steps: int | None = None,
        **env_kwargs: Any,
    ) -> None:  # fmt: skip
        from js10_env.env import JS10Env

        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or not 1 <= num_envs <= 4096:
            raise ConfigError(f"num_envs must be an int in [1, 4096], got {num_envs!r}")
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.envs: list[JS10Env] = [JS10Env(**env_kwargs) for _ in range(num_envs)]
        first = self.envs[0]
        check_episode_length(max_episode_steps, first.max_steps)
        init_batch(self, num_envs, first.observation_space, first.action_space, first.metadata, first.render_mode)

    # ------------------------------------------------------------------ the Gymnasium vector API
    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env (or those of ``options["reset_mask"]``): env i from ``seed + i`` for an
        int seed, ``seed[i]`` for a list, a fresh stream for None."""
        parts = self.reset_parts(self._seeds(seed), self._reset_mask(options))
        return self._obs.copy(), batch_infos(self, parts)

    def reset_parts(self, seeds: Sequence[int | None], mask: np.ndarray | None) -> list[list[dict[str, Any]]]:
        """:meth:`reset` with the seeds and mask checked, and the infos not batched: env i's
        reset info as ``[info]`` (``[]`` for an env the mask leaves alone)."""
        parts: list[list[dict[str, Any]]] = []
        for i, env in enumerate(self.envs):
            if mask is not None and not mask[i]:
                parts.append([])
                continue
            self._obs[i], info = env.reset(seed=seeds[i])
            parts.append([info])
        reset = np.ones(self.num_envs, dtype=np.bool_) if mask is None else mask
        self._terminated[reset] = self._truncated[reset] = self._ended[reset] = False
        return parts

    def reset_each(self, seed: int | Sequence[int | None] | None = None) -> list[dict[str, Any]]:
        """A reset of every env that keeps the infos apart (for :func:`sb3_vec_env`): env i's reset
        info at i; the batch array holds the observations."""
        return [info for (info,) in self.reset_parts(self._seeds(seed), None)]

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One policy step of every env; ended episodes reset per the autoreset mode."""
        parts = self.step_parts(actions)
        return self._obs.copy(), self._rewards.copy(), self._terminated.copy(), self._truncated.copy(), batch_infos(self, parts)

    def step_parts(self, actions: np.ndarray) -> list[list[dict[str, Any]]]:
        """:meth:`step` with the infos not batched: env i's info dicts (same_step: the ended
        episode's final obs and info, then the reset's info). The batch arrays hold the rest."""
        actions = self._prepare(actions)
        return [self._step_one(i, actions[i]) for i in range(self.num_envs)]

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ the per-env step
    def _step_one(self, i: int, action: np.ndarray) -> list[dict[str, Any]]:
        """Env i's part of a step, into the batch arrays; the info dicts to batch (same_step: the
        ended episode's final obs and info, then the reset's info)."""
        env, mode = self.envs[i], self.autoreset_mode
        if mode == AutoresetMode.NEXT_STEP and self._ended[i]:
            self._obs[i], info = env.reset()
            self._rewards[i], self._terminated[i], self._truncated[i], self._ended[i] = 0.0, False, False, False
            return [info]
        obs, reward, terminated, truncated, info = env.step_prepared(action)
        self._rewards[i], self._terminated[i], self._truncated[i] = reward, terminated, truncated
        self._ended[i] = terminated or truncated
        if mode == AutoresetMode.SAME_STEP and self._ended[i]:
            final = {"final_obs": obs, "final_info": info}
            self._obs[i], reset_info = env.reset()
            self._ended[i] = False
            return [final, reset_info]
        self._obs[i] = obs
        return [info]

    def step_each(self, actions: np.ndarray) -> list[tuple[np.ndarray | None, dict[str, Any], dict[str, Any] | None]]:
        """A ``same_step`` step that keeps the per-env infos apart (for :func:`sb3_vec_env`): per env,
        (the ended episode's final observation or None, the step's info, the reset's info or None).
        The batch arrays hold the observations after any reset."""
        check_same_step(self)
        return [final_and_info(parts) for parts in self.step_parts(actions)]

    # ------------------------------------------------------------------ the arms' attributes
    def get_attr_each(self, name: str, indices: Sequence[int]) -> list[Any]:
        """Attribute ``name`` of each env in ``indices``."""
        return [getattr(self.envs[i], name) for i in indices]

    def set_attr_each(self, name: str, value: Any, indices: Sequence[int]) -> None:
        """Set attribute ``name`` of each env in ``indices`` to ``value``."""
        self.set_attr_values(name, [value] * len(indices), indices)

    def set_attr_values(self, name: str, values: Sequence[Any], indices: Sequence[int]) -> None:
        """Set attribute ``name`` of env ``indices[j]`` to ``values[j]``."""
        for i, value in zip(indices, values, strict=True):
            setattr(self.envs[i], name, value)

    def call_each(self, name: str, indices: Sequence[int], *args: Any, **kwargs: Any) -> list[Any]:
        """Method ``name`` of each env in ``indices`` called with the arguments (its attribute
        ``name`` where that is not callable, as Gymnasium's ``SyncVectorEnv.call``)."""
        return [call_or_get(self.envs[i], name, args, kwargs) for i in indices]

    # ------------------------------------------------------------------ checks
    def _prepare(self, actions: np.ndarray) -> np.ndarray:
        """The batch checked (:meth:`_check_actions`) and clipped as each env's ``step`` would
        clip its row (``ActionCodec.prepare_batch``), for the envs' ``step_prepared``."""
        return self.envs[0].actions.prepare_batch(self._check_actions(actions))

    def _seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if _is_seed(seed):
            return [int(seed) + i for i in range(self.num_envs)]
        if isinstance(seed, (list, tuple)) and len(seed) == self.num_envs and all(s is None or _is_seed(s) for s in seed):
            return [None if s is None else int(s) for s in seed]
        raise ConfigError(f"seed must be None, an int >= 0 or a list of {self.num_envs} such seeds (or None), got {seed!r}")

    def _reset_mask(self, options: dict[str, Any] | None) -> np.ndarray | None:
        if not options:
            return None
        unknown = sorted(set(options) - {"reset_mask"})
        if unknown:
            raise ConfigError(f"reset options must be only 'reset_mask', got {unknown}")
        mask = options["reset_mask"]
        if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (self.num_envs,) and mask.any()):
            raise ConfigError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) with a True entry, got {mask!r}")
        return mask

    def _check_actions(self, actions: np.ndarray) -> np.ndarray:
        """The batch of actions as float64, checked whole before any env steps (and, with autoreset
        disabled, that no env's episode has ended): a bad row would otherwise stop the step after the
        envs before it had stepped, and leave the arms out of step."""
        try:
            arr = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(f"actions must be numbers: {_non_numeric_rows(actions)} (no env was stepped)") from None
        if arr.shape != self.action_space.shape:
            raise InputError(f"actions must have shape {self.action_space.shape} (num_envs, action dims), got {arr.shape}")
        bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
        if bad.size:
            raise InputError(f"actions must be finite: env {', '.join(map(str, bad))} got {arr[bad[0]]} (no env was stepped)")
        if self.autoreset_mode == AutoresetMode.DISABLED and self._ended.any():
            ended = ", ".join(map(str, np.flatnonzero(self._ended)))
            raise InputError(f"env {ended}'s episode ended: reset it (reset(options={{'reset_mask': mask}})) before stepping it again (no env was stepped)")
        return arr


def init_batch(vector_env: VectorEnv, num_envs: int, single_obs: Any, single_act: Any, metadata: dict[str, Any], render_mode: str | None) -> None:
    """The vector env's spaces, metadata, render mode (the arms') and preallocated batch arrays
    (observations, rewards, flags, and ``_ended``: the envs whose episode ended in the last step)
    for ``num_envs`` arms."""
    vec: Any = vector_env
    vec.num_envs = num_envs
    vec.metadata = {**metadata, "autoreset_mode": vec.autoreset_mode}
    vec.render_mode = render_mode
    vec.single_observation_space, vec.single_action_space = single_obs, single_act
    vec.observation_space = batch_space(single_obs, num_envs)
    vec.action_space = batch_space(single_act, num_envs)
    vec._obs = np.zeros((num_envs, *single_obs.shape), dtype=single_obs.dtype)
    vec._rewards = np.zeros(num_envs, dtype=np.float64)
    vec._terminated = np.zeros(num_envs, dtype=np.bool_)
    vec._truncated = np.zeros(num_envs, dtype=np.bool_)
    vec._ended = np.zeros(num_envs, dtype=np.bool_)


def check_episode_length(max_episode_steps: int | None, max_steps: int) -> None:
    """``gym.make_vec``'s ``max_episode_steps`` must be the task's own episode length (or None)."""
    if max_episode_steps is not None and max_episode_steps != max_steps:
        raise ConfigError(f"max_episode_steps must be the task's episode length {max_steps} (or None), got {max_episode_steps!r}")


def check_same_step(vector_env: Any) -> None:
    """``step_each`` (the SB3 adapter's step) needs same_step autoreset."""
    if vector_env.autoreset_mode != AutoresetMode.SAME_STEP:
        raise ConfigError(f"step_each needs autoreset_mode='same_step', got {vector_env.autoreset_mode.name.lower()!r}")


def final_and_info(parts: list[dict[str, Any]]) -> tuple[np.ndarray | None, dict[str, Any], dict[str, Any] | None]:
    """One env's same_step info dicts as (the ended episode's final observation or None, its info,
    the reset's info or None)."""
    return (parts[0]["final_obs"], parts[0]["final_info"], parts[1]) if len(parts) == 2 else (None, parts[0], None)


def call_or_get(env: Any, name: str, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
    """``env``'s method ``name`` called with the arguments, or its attribute ``name`` if that is not
    callable (Gymnasium's ``SyncVectorEnv.call`` rule)."""
    value = getattr(env, name)
    return value(*args, **kwargs) if callable(value) else value


def batch_infos(vector_env: VectorEnv, parts: list[list[dict[str, Any]]]) -> dict[str, Any]:
    """Gymnasium's batched infos of the envs' info dicts (``parts[i]``: env i's, in order), as
    ``VectorEnv._add_info`` builds them one env at a time. In the common step, where every env
    has one info with the same keys and plain numbers or bools, each key's array is built at
    once, with the dtype ``_add_info`` takes from env 0's value: the same arrays, in the same
    key order, for a third of the cost (15 against 50 µs for 16 envs)."""
    first = parts[0][0] if len(parts[0]) == 1 else None
    if first is not None and all(type(v) in _SCALAR_INFO_TYPES for v in first.values()):
        keys = list(first)
        if all(len(p) == 1 and list(p[0]) == keys for p in parts):
            infos: dict[str, Any] = {}
            for key in keys:
                infos[key] = np.array([p[0][key] for p in parts], dtype=type(first[key]))
                infos[f"_{key}"] = np.ones(len(parts), dtype=np.bool_)
            return infos
    infos = {}
    for i, env_infos in enumerate(parts):
        for info in env_infos:
            infos = vector_env._add_info(infos, info, i)
    return infos


_SCALAR_INFO_TYPES = (float, bool, int, np.float64)
"""Info value types that ``VectorEnv._add_info`` batches into an array of that type (not ``np.bool_``: it is
no ``np.number``, and ``_add_info`` gives it an object array)."""


def _is_seed(value: object) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 0


def _non_numeric_rows(actions: Any) -> str:
    """Which rows of ``actions`` are not numbers, for the error message."""
    rows = []
    for i, row in enumerate(actions):
        try:
            np.asarray(row, dtype=np.float64)
        except (TypeError, ValueError):
            rows.append(i)
    return f"env {', '.join(map(str, rows))} got {actions[rows[0]]!r}" if rows else f"got {actions!r}"


def make_vector_env(num_envs: int = 1, *, workers: int = 1, **kwargs: Any) -> VectorEnv:
    """Every id's ``vector_entry_point`` (``gym.make_vec``): a :class:`JS10VectorEnv` of ``num_envs``
    arms in this process (``workers=1``, the default), or a
    :class:`~js10_env.vector_process.JS10ProcessVectorEnv` of them in ``workers`` processes, whose
    envs' episodes are the same to the bit. ``kwargs``: either class's options."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers must be an int >= 1 (1: every arm in this process), got {workers!r}")
    if workers == 1:
        return JS10VectorEnv(num_envs, **kwargs)
    from js10_env.vector_process import JS10ProcessVectorEnv

    return JS10ProcessVectorEnv(num_envs, workers=workers, **kwargs)


def sb3_vec_env(vector_env: Any) -> Any:
    """``vector_env`` (a :class:`JS10VectorEnv` or
    :class:`~js10_env.vector_process.JS10ProcessVectorEnv`, ``same_step`` autoreset) as a
    Stable-Baselines3 ``VecEnv``: :class:`~js10_env.vector_sb3.SB3VecEnv`, whose docstring gives
    SB3's conventions it follows."""
    from js10_env.vector_sb3 import SB3VecEnv

    return SB3VecEnv(vector_env)
