"""Checks of a saved policy file before it is loaded: :func:`check_policy_file`.

A policy file is a Stable-Baselines3 zip (``data``, ``policy.pth`` and more). Before ``js10 eval``
loads one, :func:`check_policy_file` tells, each with a :class:`PolicyFileError` (a
:class:`~js10_env.errors.ConfigError`) that names the file and what is wrong:

- it is missing, not a zip, truncated, or its contents fail their CRC (a corrupt download or a
  copy cut short; a zip cut short can still open as the zip of its last member, ``policy.pth``
  being one itself, and then lacks the entries below);
- it is no SB3 model (no ``data`` or ``policy.pth``; ``data`` no JSON);
- it was trained on another env id: the id recorded beside it (``<stem>.json``, written by
  :mod:`js10_env.agents.ship`), in its training run's ``config.yml``, or in the file itself
  (:data:`IDENTITY_ENTRY`, written by ``js10 train``) differs from the one asked for;
- it was trained with another observation or action layout: the layouts recorded in the file
  differ from this package's, or its observation or action space has another shape than the
  env's (made with the env kwargs it was trained with).

``js10 train`` writes :data:`IDENTITY_ENTRY` into every zip it saves (the final, interrupted,
best and checkpoint models); SB3 ignores the extra entry when it loads the zip. Files without
it (older ones, other tools') are checked by their spaces and the records beside them.
"""

from __future__ import annotations

import ast
import json
import warnings
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from js10_env.errors import ConfigError

IDENTITY_ENTRY = "js10_env.json"
"""The zip entry ``js10 train`` writes into each saved model: what it was trained on (see
:func:`identity`)."""
REQUIRED_ENTRIES: tuple[str, ...] = ("data", "policy.pth")
"""The entries every SB3 model zip has."""


class PolicyFileError(ConfigError):
    """A policy file is missing, corrupt or truncated, no SB3 model, or was trained on another
    env id or observation (or action) layout."""


@dataclass(frozen=True)
class PolicyFileInfo:
    """What :func:`check_policy_file` read from a policy file."""

    path: Path
    env_id: str | None
    """The env id the file records (its identity entry, ``.json`` or run ``config.yml``), if any."""
    observation_shape: tuple[int, ...] | None
    action_shape: tuple[int, ...] | None
    num_timesteps: int | None
    identity: dict[str, Any] = field(default_factory=dict, repr=False)
    """The file's :data:`IDENTITY_ENTRY` ({} if it has none)."""
    sources: dict[str, str] = field(default_factory=dict)
    """Where each recorded env id came from: ``{"identity" | "json" | "config.yml": env_id}``."""


def identity(env: Any, env_id: str, env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """The record :data:`IDENTITY_ENTRY` holds for a model trained on ``env`` (made as
    ``gym.make(env_id, **env_kwargs)``): env id and kwargs, observation and action layouts and
    shapes, the js10_env version."""
    import js10_env
    from js10_env.observation import OBS_LAYOUT

    u = getattr(env, "unwrapped", env)
    actions = getattr(u, "actions", None)
    layout = getattr(actions, "layout", None)
    obs_layout = getattr(u, "observation_layout", OBS_LAYOUT)
    return {
        "env_id": env_id,
        "env_kwargs": _plain(env_kwargs or {}),
        "observation_size": max(stop for _, stop in obs_layout.values()),
        "observation_layout": {k: list(v) for k, v in obs_layout.items()},
        "observation_shape": list(env.observation_space.shape),
        "action_layout": {k: list(v) for k, v in layout.items()} if isinstance(layout, dict) else None,
        "action_shape": list(env.action_space.shape),
        "js10_env": js10_env.__version__,
    }


def write_identity(path: str | Path, record: dict[str, Any]) -> None:
    """Add (or replace) :data:`IDENTITY_ENTRY` in the SB3 zip at ``path``."""
    path = Path(path)
    payload = json.dumps(record, indent=1, sort_keys=True)
    with zipfile.ZipFile(path) as zf:
        has = IDENTITY_ENTRY in zf.namelist()
    if not has:
        with zipfile.ZipFile(path, "a", compression=zipfile.ZIP_DEFLATED) as zf:
            zf.writestr(IDENTITY_ENTRY, payload)
        return
    tmp = path.with_name(path.name + ".tmp")
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            if item.filename != IDENTITY_ENTRY:
                dst.writestr(item, src.read(item.filename))
        dst.writestr(IDENTITY_ENTRY, payload)
    tmp.replace(path)


def check_policy_file(path: str | Path, env_id: str | None, env_kwargs: dict[str, Any] | None = None) -> PolicyFileInfo:
    """Check the SB3 policy zip at ``path`` for use on ``env_id`` (see the module docstring);
    returns what it read, or raises :class:`PolicyFileError`. ``env_id`` None checks the file on
    its own (intact, an SB3 model, spaces matching the env it records, if any). ``env_kwargs``
    (default: those recorded with the file) make the env whose spaces the file's must match."""
    path = Path(path)
    name = str(path)
    if not path.is_file():
        raise PolicyFileError(f"policy file {name!r} does not exist" + (" (it is a folder)" if path.is_dir() else ""))
    size = path.stat().st_size
    try:
        with zipfile.ZipFile(path) as zf:
            names = zf.namelist()
            bad = zf.testzip()
            data_text = zf.read("data") if "data" in names else None
            raw_identity = zf.read(IDENTITY_ENTRY) if IDENTITY_ENTRY in names else None
    except (zipfile.BadZipFile, EOFError, OSError, RuntimeError, ValueError) as exc:
        raise PolicyFileError(f"policy file {name!r} ({size} bytes) is corrupt or truncated: not a readable zip ({exc})") from None
    if bad is not None:
        raise PolicyFileError(f"policy file {name!r} is corrupt: entry {bad!r} fails its CRC check")
    missing = [e for e in REQUIRED_ENTRIES if e not in names]
    if missing:
        raise PolicyFileError(f"policy file {name!r} ({size} bytes) is truncated or no Stable-Baselines3 model: it lacks {missing} (has {names[:8]})")
    try:
        data = json.loads(data_text)  # type: ignore[arg-type]
        ident = json.loads(raw_identity) if raw_identity is not None else {}
    except (ValueError, UnicodeDecodeError) as exc:
        raise PolicyFileError(f"policy file {name!r} is corrupt: its data is no JSON ({exc})") from None
    if not isinstance(data, dict) or not isinstance(ident, dict):
        raise PolicyFileError(f"policy file {name!r} is corrupt: its data is no JSON object")

    sources = _recorded_env_ids(path, ident)
    for where, recorded in sources.items():
        if env_id is not None and recorded != env_id:
            raise PolicyFileError(f"policy file {name!r} was trained on {recorded} (per its {where}), not on {env_id}")
    recorded_env = env_id or next(iter(sources.values()), None)
    _check_layouts(name, ident)
    obs_shape, act_shape = _space_shape(data.get("observation_space")), _space_shape(data.get("action_space"))
    if recorded_env is not None:
        kwargs = env_kwargs if env_kwargs is not None else _recorded_env_kwargs(path, ident)
        _check_spaces(name, recorded_env, kwargs, obs_shape, act_shape, ident.get("action_layout"), ident.get("observation_layout"))
    steps = data.get("num_timesteps")
    return PolicyFileInfo(path, recorded_env, obs_shape, act_shape, int(steps) if isinstance(steps, int) else None, ident, sources)


def recorded_training(path: str | Path) -> tuple[str | None, dict[str, Any]]:
    """The env id and env kwargs a policy file was trained with, as recorded beside it
    (``<stem>.json``), in the file (:data:`IDENTITY_ENTRY`) or in its run folder's ``config.yml``:
    (None, {}) where nothing is recorded. The file is not checked here (:func:`check_policy_file`)."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            ident = json.loads(zf.read(IDENTITY_ENTRY)) if IDENTITY_ENTRY in zf.namelist() else {}
    except (zipfile.BadZipFile, EOFError, OSError, RuntimeError, ValueError, KeyError):
        ident = {}
    ident = ident if isinstance(ident, dict) else {}
    return next(iter(_recorded_env_ids(path, ident).values()), None), _recorded_env_kwargs(path, ident)


def _recorded_env_ids(path: Path, ident: dict[str, Any]) -> dict[str, str]:
    """The env ids recorded for ``path``: in the file, in ``<stem>.json``, in the run's config.yml."""
    out: dict[str, str] = {}
    if isinstance(ident.get("env_id"), str):
        out["identity entry"] = ident["env_id"]
    meta = _json_beside(path)
    if isinstance(meta.get("env_id"), str):
        out[path.with_suffix(".json").name] = meta["env_id"]
    config = _run_config(path)
    if isinstance(config.get("env_id"), str):
        out["run's config.yml"] = config["env_id"]
    return out


def _recorded_env_kwargs(path: Path, ident: dict[str, Any]) -> dict[str, Any]:
    for source in (_json_beside(path), ident, _run_config(path)):
        kwargs = source.get("env_kwargs")
        if isinstance(kwargs, dict):
            return kwargs
    return {}


def _json_beside(path: Path) -> dict[str, Any]:
    meta = path.with_suffix(".json")
    if not meta.is_file():
        return {}
    try:
        data = json.loads(meta.read_text())
    except (ValueError, OSError) as exc:
        raise PolicyFileError(f"policy metadata {str(meta)!r} is not valid JSON: {exc}") from None
    return data if isinstance(data, dict) else {}


def _run_config(path: Path) -> dict[str, Any]:
    """The ``config.yml`` of the ``js10 train`` run folder holding ``path`` (beside it, or one up
    for ``checkpoints/``), or {}."""
    import yaml

    for folder in (path.parent, path.parent.parent):
        cfg = folder / "config.yml"
        if cfg.is_file():
            try:
                data = yaml.safe_load(cfg.read_text())
            except (yaml.YAMLError, OSError):
                return {}
            return data if isinstance(data, dict) else {}
    return {}


def _check_layouts(name: str, ident: dict[str, Any]) -> None:
    """The recorded observation layout's first 53 entries against this version's
    :data:`OBS_LAYOUT`; what follows must be known extras (the env built from the recorded
    kwargs then checks their places, :func:`_check_spaces`)."""
    from js10_env.observation import OBS_LAYOUT, OBS_SIZE, OBSERVATION_EXTRAS

    layout = ident.get("observation_layout")
    if isinstance(layout, dict):
        ours = {k: list(v) for k, v in OBS_LAYOUT.items()}
        base = {k: v for k, v in layout.items() if k not in OBSERVATION_EXTRAS}
        size = max((v[1] for v in layout.values() if isinstance(v, list) and len(v) == 2), default=OBS_SIZE)
        if base != ours or ident.get("observation_size", OBS_SIZE) != size:
            changed = sorted(k for k in set(base) | set(ours) if base.get(k) != ours.get(k))
            raise PolicyFileError(
                f"policy file {name!r} was trained with another observation layout (js10_env {ident.get('js10_env', '?')}; "
                f"entries that differ: {changed}): it cannot run on this version's observations"
            )


def _space_shape(space: Any) -> tuple[int, ...] | None:
    """The shape SB3 wrote for a space in ``data`` (``_shape`` or ``shape``: a string like '[53]')."""
    if not isinstance(space, dict):
        return None
    for key in ("_shape", "shape"):
        value = space.get(key)
        if isinstance(value, str):
            try:
                value = ast.literal_eval(value.replace("(", "[").replace(")", "]"))
            except (ValueError, SyntaxError):
                return None
        if isinstance(value, (list, tuple)) and all(isinstance(v, int) for v in value):
            return tuple(value)
    return None


def _check_spaces(
    name: str,
    env_id: str,
    env_kwargs: dict[str, Any],
    obs_shape: tuple[int, ...] | None,
    act_shape: tuple[int, ...] | None,
    action_layout: Any,
    recorded_obs_layout: Any = None,
) -> None:
    import gymnasium as gym

    import js10_env  # noqa: F401 - registers the ids

    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*is out of date.*")  # gymnasium's note on the v0 ids
            env = gym.make(env_id, **env_kwargs)
    except gym.error.Error as exc:
        raise PolicyFileError(f"policy file {name!r}: env {env_id!r} cannot be made ({exc})") from None
    try:
        want_obs, want_act = tuple(env.observation_space.shape), tuple(env.action_space.shape)
        layout = getattr(getattr(env.unwrapped, "actions", None), "layout", None)
        obs_layout = getattr(env.unwrapped, "observation_layout", None)
    finally:
        env.close()
    if isinstance(recorded_obs_layout, dict) and isinstance(obs_layout, dict) and recorded_obs_layout != {k: list(v) for k, v in obs_layout.items()}:
        raise PolicyFileError(
            f"policy file {name!r} was trained with the observation layout {recorded_obs_layout}, but {env_id} with its kwargs gives {obs_layout}"
        )
    if isinstance(action_layout, dict) and isinstance(layout, dict) and action_layout != {k: list(v) for k, v in layout.items()}:
        raise PolicyFileError(f"policy file {name!r} was trained with the action layout {action_layout}, but {env_id} has {layout}")
    if obs_shape is not None and obs_shape != want_obs:
        raise PolicyFileError(f"policy file {name!r} takes observations of shape {obs_shape}, but {env_id} gives {want_obs}: another observation layout")
    if act_shape is not None and act_shape != want_act:
        raise PolicyFileError(
            f"policy file {name!r} gives actions of shape {act_shape}, but {env_id} (env kwargs {env_kwargs}) takes {want_act}: another env or action layout"
        )


def _plain(obj: Any) -> Any:
    """JSON-able copy (tuples as lists, numpy scalars as numbers, anything else as its repr)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    item = getattr(obj, "item", None)
    if callable(item):
        try:
            return item()
        except (TypeError, ValueError):
            pass
    return repr(obj)


__all__ = ["IDENTITY_ENTRY", "PolicyFileError", "PolicyFileInfo", "check_policy_file", "identity", "write_identity"]
