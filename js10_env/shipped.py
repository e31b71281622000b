"""The learned policies shipped with the package, by name.

A shipped policy is named ``shipped:<Task>-v<N>/<stem>``: ``<Task>-v<N>`` is the env id it was
trained on without the ``JS10/`` namespace (from the ``env_id`` of its ``<stem>.json``), ``<stem>``
its file name without ``.zip``, e.g. ``shipped:Polishing-v0/ppo_seed0``. A policy trained on a
later version of a task (``JS10/Polishing-v1``) is ``shipped:Polishing-v1/<stem>``, next to the
``-v0`` ones. The name is accepted wherever a policy is: ``js10 eval --policy NAME`` (``--env`` may
then be left out), :func:`js10_env.evaluation.evaluate`, ``js10 bench --only``; ``js10 list`` prints
them all.

The files are ``agents/policies/<folder>/<stem>.zip`` in the repo (installed as
``js10_env/agents/policies``), each with a ``<stem>.json`` beside it (written by
:mod:`js10_env.agents.ship`: env id, algorithm, training command, the env kwargs it was trained
with). ``<folder>`` is the task's name for ``-v0`` policies (``Polishing/``) and ``<Task>-v<N>``
for later versions; a zip without a ``.json`` takes its env id from the folder.

    >>> from js10_env.shipped import list_policies, load_policy
    >>> list_policies("JS10/Polishing-v0")[0]
    'shipped:Polishing-v0/ppo_seed0'
    >>> p = load_policy("shipped:Polishing-v0/ppo_seed0")  # p.model, p.env_id, p.env_kwargs
    >>> env = p.make_env()  # gym.make(p.env_id, **p.env_kwargs)
"""

from __future__ import annotations

import copy
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from js10_env.errors import ConfigError

PREFIX = "shipped:"
"""The spec prefix of a shipped policy's name."""


def policies_dir() -> Path:
    """The folder of the shipped policies: ``policies/`` of the installed :mod:`js10_env.agents`."""
    import js10_env.agents

    return Path(js10_env.agents.__file__).resolve().parent / "policies"


@dataclass(frozen=True)
class ShippedPolicy:
    """One shipped policy file: its name, the env id it was trained on, its path and metadata."""

    name: str
    """``<Task>-v<N>/<stem>``, without the ``shipped:`` prefix."""
    env_id: str
    path: Path
    metadata: dict[str, Any] = field(default_factory=dict, repr=False)
    """The ``<stem>.json`` beside the zip ({} if there is none)."""

    @property
    def spec(self) -> str:
        """``shipped:<Task>-v<N>/<stem>``: the policy spec for ``evaluate`` and ``js10 eval``."""
        return PREFIX + self.name

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The env kwargs it was trained with (a copy)."""
        return copy.deepcopy(dict(self.metadata.get("env_kwargs") or {}))

    @property
    def algo(self) -> str | None:
        return self.metadata.get("algo")


@dataclass
class LoadedPolicy:
    """A loaded shipped policy: the SB3 model, the env id and env kwargs it was trained with."""

    name: str
    model: Any
    env_id: str
    env_kwargs: dict[str, Any]
    path: Path

    def make_env(self, **overrides: Any) -> Any:
        """``gym.make(env_id, **env_kwargs)``, ``overrides`` taking precedence over env_kwargs."""
        import gymnasium as gym

        import js10_env  # noqa: F401 - registers the ids

        return gym.make(self.env_id, **{**copy.deepcopy(self.env_kwargs), **overrides})


def _strip(name: str) -> str:
    return name[len(PREFIX) :] if name.startswith(PREFIX) else name


def shipped_policies(root: str | Path | None = None) -> dict[str, ShippedPolicy]:
    """Every ``<root>/<folder>/<stem>.zip`` (default :func:`policies_dir`) by name, ordered as
    the env ids, then by name. A zip whose env id is neither in its ``.json`` nor its folder's
    name is skipped with a warning; two files of one name raise ConfigError."""
    from js10_env.evaluation import env_id_for_policy_dir, model_metadata
    from js10_env.registration import ENV_IDS

    base = Path(root) if root is not None else policies_dir()
    found: dict[str, ShippedPolicy] = {}
    for path in sorted(base.glob("*/*.zip")):
        meta = model_metadata(path)
        env_id = meta.get("env_id") or env_id_for_policy_dir(path)
        if not env_id:
            warnings.warn(f"skipping {path}: no env_id in {path.with_suffix('.json').name} and folder {path.parent.name!r} is no env id", stacklevel=2)
            continue
        name = f"{str(env_id).split('/')[-1]}/{path.stem}"
        if name in found:
            raise ConfigError(f"two shipped policies are both named {PREFIX}{name}: {found[name].path} and {path}")
        found[name] = ShippedPolicy(name, str(env_id), path, meta)
    order = {e: i for i, e in enumerate(ENV_IDS)}
    return dict(sorted(found.items(), key=lambda kv: (order.get(kv[1].env_id, len(order)), kv[1].env_id, kv[0])))


def list_policies(env_id: str | None = None) -> list[str]:
    """The names (``shipped:<Task>-v<N>/<stem>``) of the shipped policies, of ``env_id`` only if given."""
    return [p.spec for p in shipped_policies().values() if env_id is None or p.env_id == env_id]


def get_policy(name: str) -> ShippedPolicy:
    """The shipped policy called ``name`` (with or without the ``shipped:`` prefix); ConfigError
    naming the known policies if there is none."""
    if not isinstance(name, str):
        raise ConfigError(f"shipped policy name must be a string, got {name!r}")
    policies = shipped_policies()
    found = policies.get(_strip(name))
    if found is None:
        known = ", ".join(p.spec for p in policies.values()) or "none (no policies are installed)"
        raise ConfigError(f"shipped policy {name!r} is unknown; known: {known}")
    return found


def load_policy(name: str) -> LoadedPolicy:
    """Load the shipped policy ``name``: its SB3 model (on the CPU), the env id and the env kwargs
    it was trained with. Unknown names raise ConfigError naming the known ones."""
    from js10_env.evaluation import load_sb3_model

    p = get_policy(name)
    return LoadedPolicy(p.spec, load_sb3_model(p.path, p.metadata), p.env_id, p.env_kwargs, p.path)


__all__ = ["PREFIX", "LoadedPolicy", "ShippedPolicy", "get_policy", "list_policies", "load_policy", "policies_dir", "shipped_policies"]
