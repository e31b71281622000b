"""Train a Stable-Baselines3 agent (SAC, PPO or TD3) on a JS10 env id: ``js10 train``.

Usage::

    js10 train --env JS10/FreeMotion-v0 --algo sac [--seed 0] [--timesteps 100000] [--n-envs 1]
               [--hyperparams learning_starts=5000 "policy_kwargs=dict(net_arch=[64, 64])"]
               [--env-kwargs task_dof=6] [--run-root runs] [--eval-freq 10000] [--eval-episodes 5]
               [--checkpoint-freq 25000] [--resume runs/.../checkpoints/sac_50000_steps.zip]
               [--no-progress] [--device cpu]

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (installed as
``js10_env/agents/hyperparams``; rl-baselines3-zoo layout: top-level keys are env ids), then
``--hyperparams key=value`` overrides (values parsed with ``yaml.safe_load``), then
``--timesteps`` / ``--n-envs``. TD3, or an env id missing from the file, falls back to built-in
defaults. No VecNormalize: observations are already scaled to order 1,
and a saved model is used bare.

Every run writes ``<run-root>/<EnvName>/<algo>_seed<S>_<YYYYmmdd-HHMMSS>/`` (EnvName is the id
without its namespace, e.g. ``FreeMotion-v0``) holding ``config.yml`` (fully resolved, with
package versions and, at the end, an ``outcome`` block), ``command.txt``, ``checkpoints/``
(``<algo>_<N>_steps.zip``; off-policy algorithms also the replay buffer of the latest
checkpoint), TensorBoard logs and ``progress.csv`` in ``tb/``, ``evaluations.npz`` and
``eval_curve.csv`` (timesteps, mean/std reward, episode length, success rate and the mean of every
``info["episode_metrics"]`` entry), ``best_model.zip`` and ``final_model.zip``.
``eval_freq`` and ``checkpoint_freq`` count env steps over all parallel envs.

Resume (``--resume X.zip``) loads the model, and the replay buffer saved next to it if any,
and trains on with ``reset_num_timesteps=False`` up to the total timesteps; the hyperparameters
are the checkpoint's, and env kwargs and totals default to the original run's config.yml (the
same ``--seed`` replays the original run's first episodes; pass another for fresh ones). A
checkpoint of a run folder (``interrupted_model.zip``, ``final_model.zip`` or
``checkpoints/*.zip`` with the run's config.yml) continues in that same run folder
(``--run-root`` is not used): config.yml gets the new totals, ``resumed_from`` and one entry per
resume in ``resumes`` (checkpoint, timesteps it started at, seed, the outcome before it), and
its ``outcome.wall_time_s`` counts every segment; command.txt gets the resume's command line;
the evaluations (``evaluations.npz``, ``eval_curve.csv``, the best mean reward that decides
``best_model.zip``) go on from the run's own, those after the checkpoint dropped; TensorBoard
events go on in ``tb/`` and the resumed segment's CSV log is ``tb/progress_from_<N>_steps.csv``.
A checkpoint outside any run folder starts a new one, whose config.yml records ``resumed_from``.

Warm start (``--init-from MODEL.zip``): a new run, with the YAML's hyperparameters, whose model
starts from the weights (and optimizer state) of a saved model of the same algorithm, network and
observation and action shapes, trained on any env id: a ``-v0`` policy, say, fine-tuned on the
``-v1`` plants. config.yml records ``initialized_from`` and the file's ``initialized_from_sha256``; the equivalent
command has the flag.
A source without observation extras also starts a run with them: the extras' input weights
start at zero, so the new policy acts as the source did until training moves them
(config.yml's ``initialized_observation_added`` says how many values were added).
The checkpoint is checked first (:func:`js10_env.policy_files.check_policy_file`: intact, an SB3
model, trained on ``--env``).

Ctrl-C saves ``interrupted_model.zip`` (and ``interrupted_replay_buffer.pkl``) in the run folder
and exits with code 130; ``js10 train --env ID --algo A --resume <run>/interrupted_model.zip``
then continues the run to its total. A Ctrl-C while a model or replay buffer is being written
(a checkpoint, the best model) is held until the file is complete. Every zip the run saves also
holds :data:`js10_env.policy_files.IDENTITY_ENTRY` (env id and kwargs, observation and action
layouts), which ``js10 eval`` checks against the env it runs the policy on.

With ``n_envs > 1`` the envs run in SubprocVecEnv workers (forkserver start method) by default
(``vec="subproc"``; ``vec="native"``, ``--vec native``, runs them in this process instead, as one
:class:`~js10_env.vector.JS10VectorEnv` behind SB3's ``VecEnv`` interface; ``native-workers`` runs
that native env's arms in one worker process per core, up to one per env, with the same episodes
to the bit: :class:`~js10_env.vector_process.JS10ProcessVectorEnv`), which re-import the
main module: a script calling :func:`train` needs the ``if __name__ == "__main__":``
guard (the ``js10`` entry point has it). The workers ignore Ctrl-C; the main process handles it.

Seeds: the training envs get ``seed .. seed + n_envs - 1`` (``make_vec_env``), the model
``seed``, the EvalCallback env ``seed + 500_000``. The project's scoring harness evaluates on
seeds from ``1_000_000`` up, which training must never touch: ``seed + n_envs - 1`` must stay
below ``500_000``, so every seed used here is below ``1_000_000``.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib.metadata
import json
import multiprocessing
import os
import platform
import re
import shlex
import signal
import subprocess
import sys
import time
import warnings
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

if TYPE_CHECKING:
    import gymnasium as gym
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv

__all__ = [
    "ALGOS",  # noqa: F822 - built lazily by __getattr__
    "ALGO_NAMES",
    "EVAL_SEED_OFFSET",
    "SCORING_SEED_START",
    "TrainConfigError",
    "TrainingInterrupted",
    "add_train_arguments",
    "find_replay_buffer",
    "load_hyperparams",
    "load_model",
    "train",
    "train_from_args",
]

ALGO_NAMES: tuple[str, ...] = ("sac", "ppo", "td3")
OFF_POLICY: frozenset[str] = frozenset({"sac", "td3"})
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
#: The EvalCallback env is seeded with ``seed + EVAL_SEED_OFFSET``.
EVAL_SEED_OFFSET = 500_000
#: The scoring harness's evaluation seeds start here; training never uses a seed this large.
SCORING_SEED_START = 1_000_000
INTERRUPT_EXIT_CODE = 130

DEFAULT_EVAL_FREQ = 10_000
DEFAULT_EVAL_EPISODES = 5
DEFAULT_CHECKPOINT_FREQ = 25_000

#: Keys of a hyperparameter entry that js10_env.agents.train consumes itself (not constructor arguments).
SPECIAL_KEYS: frozenset[str] = frozenset({"n_timesteps", "policy", "n_envs", "env_kwargs", "noise_type", "noise_std"})
#: Constructor arguments train() sets itself.
_RESERVED = frozenset({"self", "env", "seed", "device", "tensorboard_log", "verbose", "_init_setup_model", "policy"})
#: Keys that may be given with --hyperparams on --resume (everything else is the checkpoint's).
_RESUME_KEYS = frozenset({"n_timesteps", "n_envs"})

#: Used when the algorithm has no YAML file or the file has no entry for the env id.
FALLBACK_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "sac": {
        "n_timesteps": 100_000,
        "policy": "MlpPolicy",
        "n_envs": 1,
        "learning_rate": 3.0e-4,
        "buffer_size": 200_000,
        "batch_size": 256,
        "learning_starts": 1000,
        "gamma": 0.98,
        "tau": 0.005,
        "train_freq": 1,
        "gradient_steps": 1,
        "policy_kwargs": "dict(net_arch=[256, 256])",
    },
    "ppo": {
        "n_timesteps": 400_000,
        "policy": "MlpPolicy",
        "n_envs": 2,
        "n_steps": 1024,
        "batch_size": 128,
        "n_epochs": 10,
        "learning_rate": 3.0e-4,
        "gamma": 0.98,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "ent_coef": 0.0,
        "policy_kwargs": "dict(log_std_init=-1.0, ortho_init=False, activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[256, 256]))",
    },
}


FALLBACK_HYPERPARAMS["td3"] = {**FALLBACK_HYPERPARAMS["sac"], "learning_rate": 1.0e-3, "noise_type": "normal", "noise_std": 0.1}


class TrainConfigError(ValueError):
    """A bad training argument (env id, algorithm, hyperparameter, env kwarg, seed, resume file)."""


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C during training; the model (and replay buffer) were saved to ``model_path`` first."""

    def __init__(self, run_dir: Path, model_path: Path, num_timesteps: int) -> None:
        super().__init__(f"training interrupted at {num_timesteps} timesteps; model saved to {model_path}")
        self.run_dir = run_dir
        self.model_path = model_path
        self.num_timesteps = num_timesteps


# ---------------------------------------------------------------------------- algorithms
@functools.cache
def _algos() -> dict[str, type[BaseAlgorithm]]:
    from stable_baselines3 import PPO, SAC, TD3

    return {"sac": SAC, "ppo": PPO, "td3": TD3}


def __getattr__(name: str) -> Any:
    """``ALGOS`` (name -> SB3 class) is built on first use, so that ``js10 --help`` stays light."""
    if name == "ALGOS":
        return _algos()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _algo_class(algo: str) -> type[BaseAlgorithm]:
    algo = algo.lower()
    if algo not in ALGO_NAMES:
        raise TrainConfigError(f"--algo: unknown algorithm {algo!r}; choose from {', '.join(ALGO_NAMES)}")
    return _algos()[algo]


# ---------------------------------------------------------------------------- hyperparameters
_SCI_FLOAT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _fix_value(value: Any) -> Any:
    """YAML 1.1 reads ``3e-4`` as a string; make it the float it means."""
    if isinstance(value, str) and _SCI_FLOAT.fullmatch(value.strip()):
        return float(value)
    return value


def parse_key_value(text: str) -> tuple[str, Any]:
    """``"key=value"`` -> ``(key, yaml.safe_load(value))``; raises ``argparse.ArgumentTypeError``."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or not key.isidentifier():
        raise argparse.ArgumentTypeError(f"expected key=value with an identifier key, got {text!r}")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise argparse.ArgumentTypeError(f"value of {key!r} is not valid YAML: {raw!r} ({exc.__class__.__name__})") from None
    return key, _fix_value(value)


def load_hyperparams(env_id: str, algo: str, path: str | Path | None = None) -> dict[str, Any]:
    """The YAML entry of ``env_id`` in ``agents/hyperparams/<algo>.yml`` (or ``path``), else the fallback."""
    algo = algo.lower()
    file = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if file.exists():
        with open(file) as fh:
            table = yaml.safe_load(fh) or {}
        if not isinstance(table, dict):
            raise TrainConfigError(f"{file}: expected a mapping of env ids to hyperparameters")
        if env_id in table:
            entry = table[env_id] or {}
            if not isinstance(entry, dict):
                raise TrainConfigError(f"{file}: entry {env_id!r} is not a mapping")
            return {k: _fix_value(v) for k, v in entry.items()}
    if algo not in FALLBACK_HYPERPARAMS:
        raise TrainConfigError(f"--algo: no hyperparameters for {algo!r}")
    return dict(FALLBACK_HYPERPARAMS[algo])


def _hyperparams_origin(env_id: str, algo: str) -> str:
    file = HYPERPARAMS_DIR / f"{algo}.yml"
    if file.exists():
        with open(file) as fh:
            if env_id in (yaml.safe_load(fh) or {}):
                return f"{file} [{env_id}]"
    return f"js10_env.agents.train.FALLBACK_HYPERPARAMS[{algo!r}]"


def _eval_policy_kwargs(value: Any) -> dict[str, Any]:
    """Zoo-style ``policy_kwargs``: a ``"dict(...)"`` string (names ``nn``, ``th``) or a mapping."""
    import torch as th
    from torch import nn

    if value is None:
        return {}
    if isinstance(value, str):
        namespace = {"dict": dict, "list": list, "tuple": tuple, "nn": nn, "th": th, "torch": th, "True": True, "False": False, "None": None}
        try:
            value = eval(value, {"__builtins__": {}}, namespace)  # noqa: S307 - zoo convention, trusted config
        except Exception as exc:
            raise TrainConfigError(f"--hyperparams: policy_kwargs {value!r} cannot be evaluated: {exc}") from None
    if not isinstance(value, Mapping):
        raise TrainConfigError(f"--hyperparams: policy_kwargs must be a mapping or a 'dict(...)' string, got {value!r}")
    out = dict(value)
    act = out.get("activation_fn")
    if isinstance(act, str):
        name = act.split(".")[-1]
        if not isinstance(getattr(nn, name, None), type):
            raise TrainConfigError(f"--hyperparams: policy_kwargs activation_fn {act!r} is not a torch.nn class")
        out["activation_fn"] = getattr(nn, name)
    return out


def _schedule(value: Any, key: str) -> Any:
    """``"lin_<x>"`` -> linear decay from x to 0 over the run; numbers pass through."""
    from stable_baselines3.common.utils import LinearSchedule

    if isinstance(value, str):
        if value.startswith("lin_"):
            try:
                start = float(value[4:])
            except ValueError:
                raise TrainConfigError(f"--hyperparams: {key}={value!r}: expected lin_<number>") from None
            return LinearSchedule(start, 0.0, 1.0)
        raise TrainConfigError(f"--hyperparams: {key}={value!r}: expected a number or lin_<number>")
    return value


def build_model_kwargs(algo: str, hyperparams: Mapping[str, Any], n_actions: int | None = None) -> dict[str, Any]:
    """Constructor kwargs (less env/seed/device/verbose) from resolved hyperparameters; checks every key."""
    import numpy as np

    cls = _algo_class(algo)
    import inspect

    allowed = set(inspect.signature(cls.__init__).parameters) - _RESERVED
    unknown = sorted(k for k in hyperparams if k not in allowed and k not in SPECIAL_KEYS)
    if unknown:
        hint = " (VecNormalize is not used: observations are already scaled)" if "normalize" in unknown else ""
        names = ", ".join(map(repr, unknown))
        raise TrainConfigError(f"--hyperparams: unknown hyperparameter(s) {names} for {algo}{hint}; valid: {', '.join(sorted(allowed | SPECIAL_KEYS))}")
    kwargs: dict[str, Any] = {k: v for k, v in hyperparams.items() if k not in SPECIAL_KEYS}
    if "policy_kwargs" in kwargs:
        kwargs["policy_kwargs"] = _eval_policy_kwargs(kwargs["policy_kwargs"])
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if key in kwargs and kwargs[key] is not None:
            kwargs[key] = _schedule(kwargs[key], key)
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    noise_type = hyperparams.get("noise_type")
    if noise_type is not None:
        if algo not in OFF_POLICY:
            raise TrainConfigError(f"--hyperparams: noise_type applies to off-policy algorithms only, not {algo}")
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        if n_actions is None:
            raise TrainConfigError("noise_type needs the action dimension")
        std = float(hyperparams.get("noise_std", 0.1))
        noise_classes = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
        if noise_type not in noise_classes:
            raise TrainConfigError(f"--hyperparams: noise_type {noise_type!r}: expected one of {', '.join(noise_classes)}")
        kwargs["action_noise"] = noise_classes[noise_type](mean=np.zeros(n_actions), sigma=std * np.ones(n_actions))
    return kwargs


# ---------------------------------------------------------------------------- environments
def _check_env_id(env_id: str) -> None:
    import gymnasium as gym

    import js10_env  # noqa: F401  (registers the JS10 ids)

    try:
        gym.spec(env_id)
    except gym.error.Error as exc:
        known = ", ".join(js10_env.ENV_IDS)
        raise TrainConfigError(f"--env: unknown env id {env_id!r} ({exc}); the JS10 ids are {known}") from None


def _ignore_sigint_in_worker(env: gym.Env) -> gym.Env:
    """make_vec_env ``wrapper_class``: a SubprocVecEnv worker ignores Ctrl-C, so that only the main
    process handles it and can still talk to its workers while it saves the model."""
    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return env


def _make_env(env_id: str, **kwargs: Any) -> gym.Env:
    """``gym.make`` after importing js10_env, so that the ids exist in a fresh SubprocVecEnv worker
    (Gymnasium 1.x loads no plugin entry points)."""
    import gymnasium as gym

    import js10_env  # noqa: F401

    return gym.make(env_id, **kwargs)


VEC_KINDS: tuple[str, ...] = ("auto", "subproc", "dummy", "native", "native-workers")
"""How ``js10 train`` runs its training envs (``--vec``): ``auto`` is subproc for n_envs > 1, else dummy."""


def native_workers(n_envs: int) -> int:
    """The worker processes of ``--vec native-workers``: one per core this process may run on, at
    most one per env (1: the native env in this process)."""
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(n_envs, cores))


def make_envs(env_id: str, n_envs: int, seed: int, env_kwargs: Mapping[str, Any] | None = None, vec: str = "auto") -> VecEnv:
    """``n_envs`` envs seeded ``seed .. seed + n_envs - 1``: Monitor-wrapped gym.make envs in a
    SubprocVecEnv (``subproc``; ``auto`` for n_envs > 1) or a DummyVecEnv (``dummy``; ``auto`` for
    1), or the native vector env of ``gym.make_vec`` in this process (``native``) or in
    :func:`native_workers` processes (``native-workers``), whose episodes are the same."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if vec not in VEC_KINDS:
        raise TrainConfigError(f"--vec: must be one of {list(VEC_KINDS)}, got {vec!r}")
    if vec in ("native", "native-workers"):
        import gymnasium as gym

        from js10_env.vector import sb3_vec_env

        workers = native_workers(n_envs) if vec == "native-workers" else 1
        kwargs = {"autoreset_mode": "same_step", "workers": workers, **dict(env_kwargs or {})}
        vector = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **kwargs)
        venv = sb3_vec_env(vector.unwrapped)
        venv.seed(seed)
        return venv
    subproc = n_envs > 1 if vec == "auto" else vec == "subproc"
    return make_vec_env(
        functools.partial(_make_env, env_id),
        n_envs=n_envs,
        seed=seed,
        env_kwargs=dict(env_kwargs or {}),
        vec_env_cls=SubprocVecEnv if subproc else DummyVecEnv,
        wrapper_class=_ignore_sigint_in_worker if subproc else None,
    )


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT inside the block (main thread only; elsewhere a no-op)."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold Ctrl-C inside the block (writing a file) and raise KeyboardInterrupt after it, so that
    no checkpoint is left half-written; a no-op where SIGINT is ignored already or off the main
    thread."""
    caught: list[int] = []
    try:
        if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
            previous = None
        else:
            previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    except ValueError:  # not the main thread
        previous = None
    if previous is None:
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt


def _stamp(path: str | Path, record: Mapping[str, Any] | None) -> None:
    """Write the identity entry into the saved model zip ``path`` (SB3 adds ``.zip`` to a bare name)."""
    if record is None:
        return
    from js10_env.policy_files import write_identity

    target = Path(path)
    write_identity(target if target.suffix else target.with_suffix(".zip"), dict(record))


def _save_model(model: BaseAlgorithm, path: Path, record: Mapping[str, Any] | None) -> None:
    """``model.save(path)`` with the identity entry, Ctrl-C held until the file is complete."""
    with _sigint_deferred():
        model.save(path)
        _stamp(path, record)


def _identity_record(env_id: str, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`js10_env.policy_files.identity` of ``env_id`` made with ``env_kwargs`` here."""
    from js10_env.policy_files import identity

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is out of date.*")
        probe = _make_env(env_id, **env_kwargs)
    try:
        return identity(probe, env_id, dict(env_kwargs))
    finally:
        probe.close()


def _close(env: VecEnv | None) -> None:
    if env is None:
        return
    with contextlib.suppress(EOFError, BrokenPipeError, ConnectionResetError, OSError):
        env.close()


# ---------------------------------------------------------------------------- callbacks
@functools.cache
def _callback_classes() -> dict[str, type]:
    """The callback classes (:mod:`js10_env.agents.callbacks`, imported here: they subclass SB3's)."""
    from js10_env.agents.callbacks import CurveEvalCallback, EpisodeMetricsCallback, LatestBufferCheckpointCallback

    return {"metrics": EpisodeMetricsCallback, "eval": CurveEvalCallback, "checkpoint": LatestBufferCheckpointCallback}


# ---------------------------------------------------------------------------- files
def _plain(obj: Any) -> Any:
    """Something yaml.safe_dump can write."""
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    if isinstance(obj, type):
        return f"{obj.__module__}.{obj.__qualname__}"
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
    except ImportError:  # pragma: no cover
        pass
    return repr(obj)


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for dist in ("js10-env", "stable-baselines3", "torch", "gymnasium", "numpy", "mujoco", "pin", "pyyaml"):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            continue
    return out


def _sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes (which weights a run started from, after the file is replaced)."""
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _git(args: list[str], repo: Path | None = None) -> str | None:
    """The output of the read-only ``git <args>`` in ``repo`` (default: the repository holding this
    file); None without git or outside a repository."""
    try:
        res = subprocess.run(["git", *args], cwd=Path(__file__).parent if repo is None else repo, capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return res.stdout if res.returncode == 0 else None


def _git_commit() -> str | None:
    """HEAD of the repository holding this file (``git rev-parse``), if any."""
    out = _git(["rev-parse", "HEAD"])
    return (out or "").strip() or None


def _git_uncommitted(repo: Path | None = None) -> list[str] | None:
    """The tracked files of ``repo`` (default: the one holding this file) that differ from HEAD when
    the run starts (``git status --porcelain``, untracked files left out): empty when the run's code
    is ``git_commit``'s; None without git."""
    out = _git(["status", "--porcelain", "--untracked-files=no"], repo)
    return None if out is None else sorted(line[3:] for line in out.splitlines() if line.strip())


def _write_yaml(path: Path, data: Mapping[str, Any]) -> None:
    with open(path, "w") as fh:
        yaml.safe_dump(_plain(data), fh, sort_keys=False, default_flow_style=False, width=160)


def _inline(value: Any) -> str:
    text = yaml.safe_dump(_plain(value), default_flow_style=True, width=10_000)
    return text.removesuffix("\n").removesuffix("\n...").strip()


def _new_run_dir(run_root: Path, env_id: str, algo: str, seed: int) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    parent = run_root / env_id.split("/")[-1]
    parent.mkdir(parents=True, exist_ok=True)
    for i in range(1000):
        path = parent / (f"{algo}_seed{seed}_{stamp}" + (f"_{i}" if i else ""))
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise RuntimeError(f"cannot create a run folder under {parent}")


def _source_config_path(model_path: Path) -> Path | None:
    """config.yml of the run that wrote ``model_path`` (next to it, or one level up for checkpoints/)."""
    for folder in (model_path.parent, model_path.parent.parent):
        cfg = folder / "config.yml"
        if cfg.is_file():
            return cfg
    return None


def _source_config(model_path: Path) -> dict[str, Any] | None:
    """The parsed :func:`_source_config_path` (None if absent or not a mapping)."""
    cfg = _source_config_path(model_path)
    if cfg is None:
        return None
    with open(cfg) as fh:
        data = yaml.safe_load(fh)
    return data if isinstance(data, dict) else None


def find_replay_buffer(model_path: str | Path) -> Path | None:
    """The replay buffer saved with a model: ``<p>_replay_buffer_<N>_steps.pkl`` for ``<p>_<N>_steps.zip``,
    ``<name>_replay_buffer.pkl`` for ``<name>_model.zip`` (or ``<name>.zip``); None if there is none."""
    path = Path(model_path)
    folder, stem = path.parent, path.stem
    candidates: list[Path] = []
    m = re.fullmatch(r"(.*)_(\d+)_steps", stem)
    if m:
        candidates.append(folder / f"{m[1]}_replay_buffer_{m[2]}_steps.pkl")
        candidates.extend(sorted(folder.glob(f"*_replay_buffer_{m[2]}_steps.pkl")))
    candidates.append(folder / f"{stem.removesuffix('_model')}_replay_buffer.pkl")
    return next((c for c in candidates if c.is_file()), None)


def _zip_data(path: Path) -> dict[str, Any]:
    """The JSON ``data`` entry of an SB3 zip ({} if unreadable)."""
    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return {}
    return data if isinstance(data, dict) else {}


def _zip_algo(path: Path) -> str | None:
    """The algorithm of an SB3 zip, from the module of its pickled policy class or its saved attributes."""
    data = _zip_data(path)
    module = str((data.get("policy_class") or {}).get("__module__", ""))
    m = re.match(r"stable_baselines3\.(\w+)\.", module)
    if m and m[1] in ALGO_NAMES:
        return m[1]
    # PPO's policies live in stable_baselines3.common.policies: tell the algorithms by their saved attributes.
    for algo, key in (("td3", "policy_delay"), ("sac", "target_entropy"), ("ppo", "n_epochs")):
        if key in data:
            return algo
    return None


def check_init_from(path: str | Path, algo: str) -> Path:
    """The model ``--init-from`` names, checked: an intact SB3 zip of ``algo``; the spaces are
    checked against the new run's env when its weights are loaded (:func:`_load_initial_weights`)."""
    from js10_env.policy_files import PolicyFileError, check_policy_file

    init_path = Path(path).resolve()
    if not init_path.is_file():
        raise TrainConfigError(f"--init-from: no model at {init_path}")
    try:
        check_policy_file(init_path, None)
    except PolicyFileError as exc:
        raise TrainConfigError(f"--init-from: {exc}") from None
    saved_algo = detect_algo(init_path)
    if saved_algo is not None and saved_algo != algo:
        raise TrainConfigError(f"--init-from: {init_path.name} was trained with {saved_algo}, not --algo {algo}")
    return init_path


def _load_initial_weights(model: Any, init_path: Path, device: str) -> int:
    """Copy the policy (and its optimizer state) of ``init_path`` into the fresh ``model``: the
    same observation and action shapes and network, or TrainConfigError saying what differs.

    One mismatch is bridged: a source observed the 53 values without extras and the new env
    appends observation extras after them (``js10_env.observation``). The layers that read the
    observation get zero weights for the extras (:func:`_widened_state_dict`), so the new policy
    starts as the source's to the bit; the optimizer starts fresh. Returns how many observation
    values were added (0 for an exact fit)."""
    from js10_env.observation import OBS_SIZE
    from js10_env.policy_files import _space_shape

    data = _zip_data(init_path)
    added = 0
    for key, space in (("observation_space", model.observation_space), ("action_space", model.action_space)):
        shape = _space_shape(data.get(key))
        if shape is None or tuple(shape) == tuple(space.shape):
            continue
        if key == "observation_space" and tuple(shape) == (OBS_SIZE,) and len(space.shape) == 1 and space.shape[0] > OBS_SIZE:
            added = int(space.shape[0]) - OBS_SIZE
            continue
        raise TrainConfigError(f"--init-from: {init_path.name} has an {key.split('_')[0]} shape {tuple(shape)}, the env {tuple(space.shape)}")
    try:
        if added:
            model.policy.load_state_dict(_widened_state_dict(init_path, model.policy.state_dict(), OBS_SIZE))
        else:
            model.set_parameters(str(init_path), exact_match=True, device=device)
    except (RuntimeError, ValueError, KeyError) as exc:
        raise TrainConfigError(f"--init-from: {init_path.name}'s network does not fit this run's policy (policy_kwargs differ?): {exc}") from None
    return added


def _widened_state_dict(init_path: Path, target: dict[str, Any], source_obs: int) -> dict[str, Any]:
    """The source's policy tensors in the shapes of ``target`` (the new policy's state dict): a
    weight that reads ``source_obs`` inputs where the target reads more gets zero columns for the
    extra inputs, which come last; every other tensor must fit as it is (else ValueError)."""
    import torch
    from stable_baselines3.common.save_util import load_from_zip_file

    _, params, _ = load_from_zip_file(str(init_path), device="cpu", load_data=False)
    source = params["policy"]
    if source.keys() != target.keys():
        raise ValueError(f"the policy tensors differ: {sorted(set(source) ^ set(target))}")
    widened: dict[str, Any] = {}
    for name, want in target.items():
        have = source[name]
        if have.shape == want.shape:
            widened[name] = have.clone()
        elif have.dim() == 2 and want.dim() == 2 and have.shape[0] == want.shape[0] and have.shape[1] == source_obs < want.shape[1]:
            padded = torch.zeros(want.shape, dtype=have.dtype)
            padded[:, :source_obs] = have
            widened[name] = padded
        else:
            raise ValueError(f"{name}: shape {tuple(have.shape)} against {tuple(want.shape)}")
    return widened


def detect_algo(path: str | Path) -> str | None:
    """``algo`` from the run's config.yml, else from the zip's policy class; None if unknown."""
    path = Path(path)
    cfg = _source_config(path)
    if cfg and str(cfg.get("algo", "")).lower() in ALGO_NAMES:
        return str(cfg["algo"]).lower()
    return _zip_algo(path)


def load_model(path: str | Path, device: str = "cpu", env: gym.Env | VecEnv | None = None, **kwargs: Any) -> BaseAlgorithm:
    """Load a saved SB3 zip (a run folder means its ``final_model.zip``), detecting the algorithm."""
    path = Path(path)
    if path.is_dir():
        path = path / "final_model.zip"
    if not path.is_file() and path.with_suffix(".zip").is_file():
        path = path.with_suffix(".zip")
    if not path.is_file():
        raise FileNotFoundError(f"no saved model at {path}")
    algo = detect_algo(path)
    if algo is not None:
        return _algos()[algo].load(path, env=env, device=device, **kwargs)
    errors = []
    for name, cls in _algos().items():
        try:
            return cls.load(path, env=env, device=device, **kwargs)
        except Exception as exc:  # noqa: BLE001 - try the next class
            errors.append(f"{name}: {exc.__class__.__name__}: {exc}")
    raise ValueError(f"{path}: not loadable by any of {', '.join(ALGO_NAMES)} ({'; '.join(errors)})")


# ---------------------------------------------------------------------------- training
@dataclass(frozen=True)
class _Request:
    """What ``train`` was asked for, checked (the arguments of :func:`train`)."""

    env_id: str
    algo: str
    seed: int
    overrides: dict[str, Any]
    env_kwargs_cli: dict[str, Any]
    run_root: Path
    eval_freq: int
    eval_episodes: int
    checkpoint_freq: int
    device: str
    torch_threads: int | None
    vec: str
    init_path: Path | None
    resume_path: Path | None
    source: dict[str, Any] | None
    """The resumed run's config.yml (None for a new run or a checkpoint without one)."""


@dataclass(frozen=True)
class _Plan:
    """The resolved hyperparameters of a run: YAML entry (or the resumed run's) <- overrides <- arguments."""

    hyperparams: dict[str, Any]
    hyperparams_from: str
    total: int
    n_envs: int
    env_kwargs: dict[str, Any]
    policy: str


def _equivalent_command(request: _Request, total: int, n_envs: int) -> str:
    """The ``js10 train`` command line that repeats the run."""
    r = request
    parts = ["js10", "train", "--env", r.env_id, "--algo", r.algo, "--seed", str(r.seed), "--timesteps", str(total), "--n-envs", str(n_envs)]
    if r.vec != "auto":
        parts += ["--vec", r.vec]
    if r.overrides:
        parts += ["--hyperparams", *(f"{k}={_inline(v)}" for k, v in r.overrides.items())]
    if r.env_kwargs_cli:
        parts += ["--env-kwargs", *(f"{k}={_inline(v)}" for k, v in r.env_kwargs_cli.items())]
    parts += ["--run-root", str(r.run_root), "--eval-freq", str(r.eval_freq), "--eval-episodes", str(r.eval_episodes)]
    parts += ["--checkpoint-freq", str(r.checkpoint_freq)]
    if r.resume_path is not None:
        parts += ["--resume", str(r.resume_path)]
    if r.init_path is not None:
        parts += ["--init-from", str(r.init_path)]
    parts += ["--device", r.device]
    if r.torch_threads != 1:
        parts += ["--torch-threads", str(r.torch_threads or 0)]
    return shlex.join(parts)


def _check_resume(resume: str | Path, env_id: str, algo: str, overrides: Mapping[str, Any]) -> tuple[Path, dict[str, Any] | None]:
    """The checkpoint to resume from, checked, and its run's config.yml (None without one)."""
    resume_path = Path(resume).resolve()
    if not resume_path.is_file():
        raise TrainConfigError(f"--resume: no checkpoint at {resume_path}")
    from js10_env.policy_files import PolicyFileError, check_policy_file

    try:  # intact, an SB3 model, trained on env_id (its identity entry, .json, config.yml)
        check_policy_file(resume_path, env_id)  # spaces against the env made with the kwargs it was trained with
    except PolicyFileError as exc:
        raise TrainConfigError(f"--resume: {exc}") from None
    saved_algo = detect_algo(resume_path)
    if saved_algo is not None and saved_algo != algo:
        raise TrainConfigError(f"--resume: {resume_path.name} was trained with {saved_algo}, not --algo {algo}")
    if not _zip_data(resume_path):
        raise TrainConfigError(f"--resume: {resume_path} is not an SB3 model zip")
    source = _source_config(resume_path)
    if source is not None and source.get("env_id") not in (None, env_id):
        raise TrainConfigError(f"--resume: {resume_path.name} was trained on {source['env_id']}, not --env {env_id}")
    extra = sorted(set(overrides) - _RESUME_KEYS)
    if extra:
        raise TrainConfigError(f"--hyperparams: {', '.join(extra)} cannot be changed on --resume (the model keeps its checkpoint's hyperparameters)")
    return resume_path, source


def _request(
    env_id: str, algo: str, seed: int, hyperparams: Mapping[str, Any] | None, env_kwargs: Mapping[str, Any] | None, run_root: str | Path,
    resume: str | Path | None, eval_freq: int, eval_episodes: int, checkpoint_freq: int, device: str, torch_threads: int | None, vec: str,
    init_from: str | Path | None,
) -> _Request:  # fmt: skip
    """The arguments of :func:`train`, checked; raises :class:`TrainConfigError` naming the bad one."""
    _check_env_id(env_id)
    for name, value in (("--eval-freq", eval_freq), ("--checkpoint-freq", checkpoint_freq)):
        if value < 0:
            raise TrainConfigError(f"{name}: must be >= 0, got {value}")
    if eval_episodes < 1:
        raise TrainConfigError(f"--eval-episodes: must be >= 1, got {eval_episodes}")
    if vec not in VEC_KINDS:
        raise TrainConfigError(f"--vec: must be one of {list(VEC_KINDS)}, got {vec!r}")
    init_path = check_init_from(init_from, algo) if init_from is not None else None
    if init_path is not None and resume is not None:
        raise TrainConfigError("--init-from: not with --resume (a resume goes on from its checkpoint's weights)")
    overrides = dict(hyperparams or {})
    resume_path, source = _check_resume(resume, env_id, algo, overrides) if resume is not None else (None, None)
    return _Request(
        env_id, algo, seed, overrides, dict(env_kwargs or {}), Path(run_root), eval_freq, eval_episodes, checkpoint_freq, device,
        torch_threads, vec, init_path, resume_path, source,
    )  # fmt: skip


def _plan(request: _Request, timesteps: int | None, n_envs: int | None) -> _Plan:
    """Resolve the hyperparameters (YAML entry or the resumed run's <- overrides <- explicit
    arguments) and check the run's size and seeds."""
    source, resume_path = request.source, request.resume_path
    if source is not None and isinstance(source.get("hyperparams"), dict):
        resolved = dict(source["hyperparams"])
        resolved.setdefault("n_timesteps", source.get("total_timesteps"))
        resolved.setdefault("n_envs", source.get("n_envs"))
        resolved.setdefault("env_kwargs", source.get("env_kwargs") or {})
        hyperparams_from = f"{_source_config_path(resume_path)} (the resumed run; the model keeps its checkpoint's values)"  # type: ignore[arg-type]
    else:
        resolved = load_hyperparams(request.env_id, request.algo)
        hyperparams_from = _hyperparams_origin(request.env_id, request.algo)
        if resume_path is not None:
            hyperparams_from = f"checkpoint {resume_path} (no config.yml next to it; hyperparams below are the YAML's and may differ)"
    resolved.update(request.overrides)
    fallback = FALLBACK_HYPERPARAMS[request.algo]["n_timesteps"]
    total = int(_given(timesteps, resolved.pop("n_timesteps", None), fallback))  # an n_timesteps of 0 is refused below, not replaced
    n_envs = int(_given(n_envs, resolved.pop("n_envs", None), 1))
    yaml_env_kwargs = resolved.pop("env_kwargs", None) or {}
    if not isinstance(yaml_env_kwargs, Mapping):
        raise TrainConfigError(f"env_kwargs must be a mapping, got {yaml_env_kwargs!r}")
    policy = resolved.setdefault("policy", "MlpPolicy")
    if total < 1:
        raise TrainConfigError(f"--timesteps (or the YAML's n_timesteps): must be >= 1, got {total}")
    if n_envs < 1:
        raise TrainConfigError(f"--n-envs (or the YAML's n_envs): must be >= 1, got {n_envs}")
    if resume_path is not None and int(_zip_data(resume_path).get("num_timesteps", 0)) >= total:
        raise TrainConfigError(f"--timesteps: {resume_path.name} is already at {_zip_data(resume_path)['num_timesteps']} >= {total} timesteps")
    seed = request.seed
    if seed < 0 or seed + n_envs - 1 >= EVAL_SEED_OFFSET:
        raise TrainConfigError(
            f"--seed: training seeds {seed}..{seed + n_envs - 1} must lie in [0, {EVAL_SEED_OFFSET}) "
            f"(evaluation uses seed + {EVAL_SEED_OFFSET}; the scoring harness's seeds start at {SCORING_SEED_START})"
        )
    return _Plan(resolved, hyperparams_from, total, n_envs, {**yaml_env_kwargs, **request.env_kwargs_cli}, policy)


def _build_model(request: _Request, plan: _Plan, train_env: VecEnv, model_kwargs: dict[str, Any], verbose: int) -> tuple[Any, Path | None, int]:
    """A new model (from ``--init-from``'s weights if given) or the resumed checkpoint; returns
    (model, the replay buffer loaded on resume or None, observation entries added by a widening)."""
    cls, algo, seed = _algo_class(request.algo), request.algo, request.seed
    if request.resume_path is None:
        try:
            model = cls(plan.policy, train_env, seed=seed, device=request.device, verbose=verbose, **model_kwargs)
        except (TypeError, ValueError, AssertionError, KeyError) as exc:
            raise TrainConfigError(f"--hyperparams: {algo} rejects the resolved hyperparameters {plan.hyperparams}: {exc!r}") from None
        widened = _load_initial_weights(model, request.init_path, request.device) if request.init_path is not None else 0
        return model, None, widened
    model = cls.load(request.resume_path, env=train_env, device=request.device)
    model.set_random_seed(seed)
    model.verbose = verbose
    replay_buffer = None
    if algo in OFF_POLICY:
        replay_buffer = find_replay_buffer(request.resume_path)
        if replay_buffer is not None:
            model.load_replay_buffer(replay_buffer)
        else:
            warnings.warn(f"--resume: no replay buffer next to {request.resume_path}; {algo} continues with an empty buffer", stacklevel=3)
    return model, replay_buffer, 0


def _run_config(request: _Request, plan: _Plan, run_dir: Path, widened: int, torch_threads: int) -> dict[str, Any]:
    """config.yml of a new run (or of this segment of a resumed one, before :func:`_continued_config`)."""
    r = request
    return {
        "env_id": r.env_id,
        "algo": r.algo,
        "seed": r.seed,
        "total_timesteps": plan.total,
        "n_envs": plan.n_envs,
        "vec": r.vec,
        "device": r.device,
        "hyperparams": plan.hyperparams,
        "hyperparams_overrides": r.overrides,
        "hyperparams_from": plan.hyperparams_from,
        "env_kwargs": plan.env_kwargs,
        "training_env_seeds": [r.seed, r.seed + plan.n_envs - 1],
        "eval": {"freq": r.eval_freq, "episodes": r.eval_episodes, "seed": r.seed + EVAL_SEED_OFFSET, "deterministic": True} if r.eval_freq else None,
        "checkpoint_freq": r.checkpoint_freq,
        "resumed_from": str(r.resume_path) if r.resume_path is not None else None,
        "initialized_from": str(r.init_path) if r.init_path is not None else None,
        "initialized_from_sha256": _sha256(r.init_path) if r.init_path is not None else None,
        "initialized_observation_added": widened,
        "run_dir": str(run_dir),
        "started_at": datetime.now().isoformat(timespec="seconds"),
        "host": platform.node(),
        "torch_threads": torch_threads,
        "git_commit": _git_commit(),
        "git_uncommitted": _git_uncommitted(),
        "versions": _versions(),
    }


def _continued_config(config: dict[str, Any], source: dict[str, Any], resume_path: Path, start_steps: int) -> tuple[dict[str, Any], float]:
    """A resumed run's config.yml: the run's own entries kept, this segment added to ``resumes``;
    and the wall time of the earlier segments."""
    previous_outcome = source.get("outcome") or {}
    resumes = list(source.get("resumes") or [])
    resumes.append({
        "from": str(resume_path), "at_timesteps": start_steps, "total_timesteps": config["total_timesteps"], "seed": config["seed"],
        "n_envs": config["n_envs"], "started_at": config["started_at"], "previous_outcome": previous_outcome or None,
    })  # fmt: skip
    kept = {k: source[k] for k in ("seed", "hyperparams", "hyperparams_overrides", "hyperparams_from", "started_at") if k in source}
    merged = {**source, **config, **kept, "resumes": resumes}
    merged.pop("outcome", None)
    return merged, float(previous_outcome.get("wall_time_s") or 0.0)


def _write_command(run_dir: Path, request: _Request, plan: _Plan, command: str | None, in_place: bool, start_steps: int, started_at: str) -> None:
    """command.txt: the working folder, the command line and the equivalent ``js10 train`` command
    (appended to the run's file on an in-place resume)."""
    argv = command if command is not None else shlex.join([sys.executable, *sys.argv])
    equivalent = _equivalent_command(request, plan.total, plan.n_envs)
    record = f"# cwd\ncd {shlex.quote(os.getcwd())}\n# command line\n{argv}\n# equivalent js10 command\n{equivalent}\n"
    if in_place:
        with open(run_dir / "command.txt", "a") as fh:
            fh.write(f"# resumed from {request.resume_path} at {start_steps} timesteps ({started_at})\n{record}")
    else:
        (run_dir / "command.txt").write_text(record)


def _set_logger(model: Any, tb_dir: Path, verbose: int, in_place: bool, start_steps: int) -> None:
    """stdout (with ``verbose``), CSV and TensorBoard output in ``tb/``; an in-place resume keeps the
    earlier segments' progress.csv and writes its own ``progress_from_<steps>_steps.csv``."""
    from stable_baselines3.common.logger import CSVOutputFormat, Logger, configure, make_output_format

    formats = ["stdout", "csv", "tensorboard"] if verbose else ["csv", "tensorboard"]
    if in_place:
        tb_dir.mkdir(exist_ok=True)
        outputs = [make_output_format(f, str(tb_dir)) for f in formats if f != "csv"]
        outputs.append(CSVOutputFormat(str(tb_dir / f"progress_from_{start_steps}_steps.csv")))
        model.set_logger(Logger(str(tb_dir), outputs))
    else:
        model.set_logger(configure(str(tb_dir), formats))


def _callbacks(
    request: _Request, n_envs: int, run_dir: Path, eval_env: VecEnv | None, identity: dict[str, Any], in_place: bool, start_steps: int,
    verbose: int, extra: Sequence[BaseCallback] | None,
) -> list[BaseCallback]:  # fmt: skip
    """The run's callbacks: episode metrics, checkpoints, the evaluation curve, then ``extra``."""
    classes = _callback_classes()
    algo, ckpt_dir = request.algo, run_dir / "checkpoints"
    callbacks: list[BaseCallback] = [classes["metrics"]()]
    if request.checkpoint_freq:
        checkpoints = classes["checkpoint"](
            save_freq=max(request.checkpoint_freq // n_envs, 1), save_path=str(ckpt_dir), name_prefix=algo, save_replay_buffer=algo in OFF_POLICY
        )
        checkpoints.identity = identity
        callbacks.append(checkpoints)
    else:
        ckpt_dir.mkdir(exist_ok=True)
    if eval_env is not None:
        evaluator = classes["eval"](
            eval_env, csv_path=run_dir / "eval_curve.csv", n_eval_episodes=request.eval_episodes, eval_freq=max(request.eval_freq // n_envs, 1),
            log_path=str(run_dir), best_model_save_path=str(run_dir), deterministic=True, verbose=verbose, identity=identity,
        )  # fmt: skip
        if in_place:
            evaluator.restore(run_dir, start_steps)
        callbacks.append(evaluator)
    callbacks.extend(extra or ())
    return callbacks


def _outcome(status: str, model: Any, model_file: Path, run_dir: Path, algo: str, wall: float, previous_wall: float, start_steps: int,
             replay_buffer: Path | None) -> dict[str, Any]:  # fmt: skip
    """config.yml's ``outcome`` entry for a run that ended with ``status`` after ``wall`` seconds."""
    return {
        "status": status,
        "num_timesteps": int(model.num_timesteps),
        "wall_time_s": round(previous_wall + wall, 1),  # every segment of the run
        "env_steps_per_s": round((model.num_timesteps - start_steps) / wall, 1) if wall > 0 else None,
        "model": str(model_file),
        "replay_buffer": str(run_dir / "interrupted_replay_buffer.pkl") if status == "interrupted" and algo in OFF_POLICY else None,
        "resumed_replay_buffer": str(replay_buffer) if replay_buffer else None,
        "best_model": str(run_dir / "best_model.zip") if (run_dir / "best_model.zip").exists() else None,
        "finished_at": datetime.now().isoformat(timespec="seconds"),
    }


def _learn(model: Any, request: _Request, plan: _Plan, run_dir: Path, config: dict[str, Any], callbacks: list[BaseCallback], progress: bool,
           identity: dict[str, Any], previous_wall: float, replay_buffer: Path | None) -> None:  # fmt: skip
    """``model.learn`` to the run's total, then final_model.zip and the outcome in config.yml; on
    Ctrl-C interrupted_model.zip (and the replay buffer) before :class:`TrainingInterrupted`."""
    algo, start_steps, t0 = request.algo, int(model.num_timesteps), time.perf_counter()

    def finish(status: str, model_file: Path) -> None:
        config["outcome"] = _outcome(status, model, model_file, run_dir, algo, time.perf_counter() - t0, previous_wall, start_steps, replay_buffer)
        _write_yaml(run_dir / "config.yml", config)

    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Training and eval env are not of the same type")
            reset = request.resume_path is None
            model.learn(total_timesteps=plan.total - model.num_timesteps, callback=callbacks, progress_bar=progress, reset_num_timesteps=reset)
    except KeyboardInterrupt:
        model_file = run_dir / "interrupted_model.zip"
        with _sigint_ignored():  # a second Ctrl-C must not leave half-written files
            _save_model(model, model_file, identity)
            if algo in OFF_POLICY:
                model.save_replay_buffer(run_dir / "interrupted_replay_buffer.pkl")
            finish("interrupted", model_file)
        raise TrainingInterrupted(run_dir, model_file, int(model.num_timesteps)) from None
    model_file = run_dir / "final_model.zip"
    _save_model(model, model_file, identity)
    finish("completed", model_file)


def train(
    env_id: str,
    algo: str,
    seed: int = 0,
    timesteps: int | None = None,
    n_envs: int | None = None,
    hyperparams: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    run_root: str | Path = "runs",
    resume: str | Path | None = None,
    eval_freq: int = DEFAULT_EVAL_FREQ,
    eval_episodes: int = DEFAULT_EVAL_EPISODES,
    checkpoint_freq: int = DEFAULT_CHECKPOINT_FREQ,
    progress: bool = True,
    device: str = "cpu",
    verbose: int = 1,
    callbacks: Sequence[BaseCallback] | None = None,
    command: str | None = None,
    torch_threads: int | None = 1,
    vec: str = "auto",
    init_from: str | Path | None = None,
) -> Path:
    """Train ``algo`` on ``env_id`` in a new run folder and return it (see the module docstring).

    ``hyperparams`` are overrides of the YAML entry; ``eval_freq`` and ``checkpoint_freq`` are in
    env steps (0 disables); ``callbacks`` are extra SB3 callbacks; ``command`` is the command line
    recorded in command.txt; ``torch_threads`` goes to ``torch.set_num_threads`` (None/0: torch's
    default); ``vec`` how the training envs run (:data:`VEC_KINDS`, :func:`make_envs`);
    ``init_from`` a saved model (same algorithm, same observation and action shapes, any env id)
    whose weights the new model starts from (:func:`check_init_from`; not with ``resume``). Raises
    :class:`TrainConfigError` (a ValueError) on a bad argument, before any run
    folder is made, and :class:`TrainingInterrupted` on Ctrl-C, after saving ``interrupted_model.zip``.
    """
    algo = algo.lower()
    _algo_class(algo)
    request = _request(
        env_id, algo, seed, hyperparams, env_kwargs, run_root, resume, eval_freq, eval_episodes, checkpoint_freq, device, torch_threads, vec, init_from
    )
    plan = _plan(request, timesteps, n_envs)
    import torch as th

    if torch_threads:
        th.set_num_threads(torch_threads)  # one thread: on 2 cores a second one makes SAC updates ~2x slower
    eval_env = train_env = None
    try:
        eval_env, model_kwargs = _eval_env_and_model_kwargs(request, plan)
        train_env = make_envs(env_id, plan.n_envs, seed, plan.env_kwargs, vec)
        model, replay_buffer, widened = _build_model(request, plan, train_env, model_kwargs, verbose)
        identity = _identity_record(env_id, plan.env_kwargs)
        resume_path, source = request.resume_path, request.source
        source_cfg = _source_config_path(resume_path) if resume_path is not None and source is not None else None
        in_place = source_cfg is not None  # a checkpoint of a run folder: the run goes on there
        run_dir = source_cfg.parent if source_cfg is not None else _new_run_dir(request.run_root, env_id, algo, seed)
        start_steps = int(model.num_timesteps)
        config, previous_wall = _run_config(request, plan, run_dir, widened, th.get_num_threads()), 0.0
        if in_place:
            config, previous_wall = _continued_config(config, source, resume_path, start_steps)  # type: ignore[arg-type]
        _write_yaml(run_dir / "config.yml", config)
        _write_command(run_dir, request, plan, command, in_place, start_steps, config["started_at"])
        _set_logger(model, run_dir / "tb", verbose, in_place, start_steps)
        cb_list = _callbacks(request, plan.n_envs, run_dir, eval_env, identity, in_place, start_steps, verbose, callbacks)
        _learn(model, request, plan, run_dir, config, cb_list, progress, identity, previous_wall, replay_buffer)
        return run_dir
    finally:
        _close(train_env)
        _close(eval_env)


def _given(flag: Any, yaml_value: Any, default: Any) -> Any:
    """The flag's value, else the YAML's (or the set's), else the default: None alone means not given."""
    if flag is not None:
        return flag
    return default if yaml_value is None else yaml_value


def _eval_env_and_model_kwargs(request: _Request, plan: _Plan) -> tuple[VecEnv | None, dict[str, Any]]:
    """The evaluation env (None with ``eval_freq=0``), made first, in this process, so that bad env
    kwargs fail with a clear message; and the new model's keyword arguments (none on resume)."""
    try:
        eval_env = make_envs(request.env_id, 1, request.seed + EVAL_SEED_OFFSET, plan.env_kwargs)
    except (TypeError, ValueError) as exc:
        raise TrainConfigError(f"--env-kwargs: {request.env_id} cannot be made with {plan.env_kwargs}: {exc}") from None
    n_actions = int(eval_env.action_space.shape[0]) if eval_env.action_space.shape else None
    try:
        model_kwargs = build_model_kwargs(request.algo, plan.hyperparams, n_actions) if request.resume_path is None else {}
    except BaseException:
        _close(eval_env)
        raise
    if request.eval_freq == 0:
        _close(eval_env)
        return None, model_kwargs
    return eval_env, model_kwargs


# ---------------------------------------------------------------------------- command line
def _key_values(items: Sequence[tuple[str, Any]] | None) -> dict[str, Any]:
    return dict(items or ())


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``js10 train`` arguments to ``parser`` and set its handler to :func:`train_from_args`."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--env", required=True, metavar="ID", help="env id, e.g. JS10/FreeMotion-v0")
    parser.add_argument("--algo", required=True, type=str.lower, choices=ALGO_NAMES, help="algorithm")
    parser.add_argument("--seed", type=int, default=0, help="training env seeds are seed..seed+n_envs-1 (default 0)")
    parser.add_argument("--timesteps", type=int, default=None, metavar="N", help="total env steps (default: n_timesteps of the YAML)")
    parser.add_argument("--n-envs", type=int, default=None, metavar="K", help="parallel envs, SubprocVecEnv when K > 1 (default: YAML)")
    parser.add_argument(
        "--vec",
        default="auto",
        choices=VEC_KINDS,
        help=(
            "how the training envs run: auto (subproc for K > 1), subproc, dummy, native (one process), "
            "native-workers (the native env's arms in one process per core)"
        ),
    )
    parser.add_argument(
        "--hyperparams", nargs="+", type=parse_key_value, default=None, metavar="KEY=VALUE", help="override hyperparameters, values parsed as YAML"
    )
    parser.add_argument("--env-kwargs", nargs="+", type=parse_key_value, default=None, metavar="KEY=VALUE", help="keyword arguments for gym.make")
    parser.add_argument("--run-root", default="runs", metavar="DIR", help="root of the run folders (default runs/)")
    parser.add_argument(
        "--resume", default=None, metavar="CHECKPOINT.zip", help="continue a saved model up to --timesteps in its run folder (a new one if it has none)"
    )
    parser.add_argument(
        "--init-from",
        default=None,
        metavar="MODEL.zip",
        help="start a new run from this saved model's weights (same algorithm and spaces, any env id: e.g. a -v0 policy for -v1)",
    )
    parser.add_argument(
        "--eval-freq", type=int, default=DEFAULT_EVAL_FREQ, metavar="N", help=f"evaluate every N env steps, 0 disables (default {DEFAULT_EVAL_FREQ})"
    )
    parser.add_argument(
        "--eval-episodes", type=int, default=DEFAULT_EVAL_EPISODES, metavar="N", help=f"episodes per evaluation (default {DEFAULT_EVAL_EPISODES})"
    )
    parser.add_argument(
        "--checkpoint-freq",
        type=int,
        default=DEFAULT_CHECKPOINT_FREQ,
        metavar="N",
        help=f"checkpoint every N env steps, 0 disables (default {DEFAULT_CHECKPOINT_FREQ})",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--device", default="cpu", help="torch device (default cpu)")
    parser.add_argument("--torch-threads", type=int, default=1, metavar="N", help="torch CPU threads, 0 = torch's default (default 1)")
    parser.add_argument("--verbose", type=int, default=1, choices=(0, 1, 2), help="SB3 verbosity (default 1)")
    parser.set_defaults(handler=train_from_args)


def train_from_args(args: argparse.Namespace) -> int:
    """Run :func:`train` from parsed arguments; returns 0, 2 on a bad argument, 130 on Ctrl-C."""
    try:
        run_dir = train(
            args.env,
            args.algo,
            seed=args.seed,
            timesteps=args.timesteps,
            n_envs=args.n_envs,
            hyperparams=_key_values(args.hyperparams),
            env_kwargs=_key_values(args.env_kwargs),
            run_root=args.run_root,
            resume=args.resume,
            eval_freq=args.eval_freq,
            eval_episodes=args.eval_episodes,
            checkpoint_freq=args.checkpoint_freq,
            progress=not args.no_progress,
            device=args.device,
            verbose=args.verbose,
            torch_threads=args.torch_threads,
            vec=args.vec,
            init_from=args.init_from,
            command=shlex.join(sys.argv),
        )
    except TrainingInterrupted as exc:
        print(f"\nInterrupted at {exc.num_timesteps} timesteps; saved {exc.model_path}", file=sys.stderr)
        print(f"resume with: js10 train --env {shlex.quote(args.env)} --algo {args.algo} --resume {shlex.quote(str(exc.model_path))}", file=sys.stderr)
        return INTERRUPT_EXIT_CODE
    except KeyboardInterrupt:
        print("\nInterrupted before training started; nothing to save", file=sys.stderr)
        return INTERRUPT_EXIT_CODE
    except TrainConfigError as exc:
        print(f"js10 train: error: {exc}", file=sys.stderr)
        return 2
    print(f"run folder: {run_dir}")
    return 0
