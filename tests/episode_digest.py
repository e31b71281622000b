"""Whole-episode digests: a SHA-256 over every observation, reward, termination flag and episode
metric of one episode, so that a change anywhere in the plant, the model, the controller, the
task or the env's bookkeeping shows as a changed digest.

Bit-exact digests hold on one CPU's numerics only: NumPy's OpenBLAS picks its kernels by CPU
(``OPENBLAS_CORETYPE=Prescott`` against the default Haswell kernels changes every digest on the
same machine), and the per-step model and controller use it. So the stored data are two:

- ``tests/data/v0_episode_digests.json``: the digests per *numerics fingerprint*
  (:func:`numerics_fingerprint`: a hash of BLAS, LAPACK and ufunc results on fixed inputs); a
  machine whose fingerprint is stored must reproduce its digests to the bit;
- ``tests/data/v0_episodes.npz``: every observation, reward and end flag and the metrics of each
  episode, which every machine must reproduce to :data:`EPISODE_ATOL` (a last-bit difference in a
  BLAS kernel stays below 1e-9 here; any change of a definition moves them far more).

``python tests/episode_digest.py`` prints this machine's fingerprint and digests (to compare, never
to overwrite silently: a v0 episode may change only with a stated reason);
``python tests/episode_digest.py --store`` adds them and, if absent, the episode arrays.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

DIGEST_FILE = Path(__file__).parent / "data" / "v0_episode_digests.json"

#: name -> (gym id, env kwargs, action mode); fixed: the thesis gains as an action; random: uniform in the box.
EPISODES: dict[str, tuple[str, dict[str, Any], str]] = {
    "FreeMotion/fixed": ("JS10/FreeMotion-v0", {}, "fixed"),
    "FreeMotion/random": ("JS10/FreeMotion-v0", {}, "random"),
    "FreeMotion-6dof/random": ("JS10/FreeMotion-v0", {"task_dof": 6}, "random"),
    "SingularApproach/fixed": ("JS10/SingularApproach-v0", {}, "fixed"),
    "SingularApproach/random": ("JS10/SingularApproach-v0", {}, "random"),
    "ObstacleCircling/fixed": ("JS10/ObstacleCircling-v0", {}, "fixed"),
    "ObstacleCircling-jl/random": ("JS10/ObstacleCircling-v0", {"joint_limit_gain": 10.0}, "random"),
    "Polishing/fixed": ("JS10/Polishing-v0", {}, "fixed"),
    "Polishing/random": ("JS10/Polishing-v0", {}, "random"),
    "Polishing-thesis/fixed": ("JS10/Polishing-v0", {"thesis_setting": True}, "fixed"),
}
SEED = 11
EPISODE_FILE = Path(__file__).parent / "data" / "v0_episodes.npz"
EPISODE_ATOL = 1e-9
"""Absolute tolerance on every stored observation, reward and metric across machines."""


def episode_record(env_id: str, kwargs: dict[str, Any], mode: str, seed: int = SEED) -> dict[str, Any]:
    """One episode of ``env_id`` with ``kwargs`` under ``mode`` actions: ``observations`` (T+1, n),
    ``rewards`` (T), ``ends`` (T, 2: terminated, truncated), ``metrics`` (name -> value) and
    ``termination`` (the reason, or "")."""
    import gymnasium as gym

    import js10_env  # noqa: F401  (registers the ids)

    env = gym.make(env_id, **kwargs).unwrapped
    obs, _ = env.reset(seed=seed)
    observations, rewards, ends = [np.array(obs, dtype=np.float64)], [], []
    rng = np.random.default_rng(seed)
    fixed = env.action_for(2500.0, 1.0, kd_approach=30.0) if mode == "fixed" else None
    while True:
        action = fixed if fixed is not None else rng.uniform(-1.0, 1.0, env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(np.array(obs, dtype=np.float64))
        rewards.append(float(reward))
        ends.append((terminated, truncated))
        if terminated or truncated:
            break
    env.close()
    metrics = {k: float(v) for k, v in sorted(info["episode_metrics"].items())}
    return {"observations": np.array(observations), "rewards": np.array(rewards), "ends": np.array(ends, dtype=bool),
            "metrics": metrics, "termination": str(info.get("termination", ""))}  # fmt: skip


def digest_of(record: dict[str, Any]) -> str:
    """The SHA-256 of an :func:`episode_record` (observations, rewards, end flags in step order,
    then the metrics and the termination reason)."""
    h = hashlib.sha256()
    obs = record["observations"]
    h.update(np.ascontiguousarray(obs[0]).tobytes())
    for k in range(len(record["rewards"])):
        h.update(np.ascontiguousarray(obs[k + 1]).tobytes())
        h.update(np.float64(record["rewards"][k]).tobytes())
        h.update(bytes([bool(record["ends"][k][0]), bool(record["ends"][k][1])]))
    h.update(json.dumps(record["metrics"], sort_keys=True).encode())
    h.update(record["termination"].encode())
    return h.hexdigest()


def episode_digest(env_id: str, kwargs: dict[str, Any], mode: str, seed: int = SEED) -> str:
    """The digest of one episode of ``env_id`` with ``kwargs`` under ``mode`` actions."""
    return digest_of(episode_record(env_id, kwargs, mode, seed))


def numerics_fingerprint() -> str:
    """A short hash of this machine's floating-point results where they depend on the CPU: a
    BLAS matrix product, a LAPACK solve and NumPy's exp, sin and cos on fixed inputs."""
    rng = np.random.default_rng(12345)
    a, b = rng.standard_normal((6, 6)), rng.standard_normal((6, 7))
    x = rng.uniform(-5.0, 5.0, 4096)
    h = hashlib.sha256()
    for value in (a @ b, a @ b[:, 0], np.linalg.solve(a @ a.T + np.eye(6), b), np.linalg.inv(a), np.exp(x), np.sin(x), np.cos(x)):
        h.update(np.ascontiguousarray(value).tobytes())
    return h.hexdigest()[:16]


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def load_digests() -> dict[str, dict[str, str]]:
    """fingerprint -> {episode name -> digest}, with the label ``"machine"`` describing it."""
    return json.loads(DIGEST_FILE.read_text())


def store(records: dict[str, dict[str, Any]], label: str) -> None:
    """Add this machine's digests under its fingerprint, and the episode arrays if none are stored."""
    stored = load_digests() if DIGEST_FILE.is_file() else {}
    stored[numerics_fingerprint()] = {"machine": label, **{name: digest_of(r) for name, r in records.items()}}
    DIGEST_FILE.write_text(json.dumps(stored, indent=2, sort_keys=True) + "\n")
    if not EPISODE_FILE.is_file():
        arrays: dict[str, Any] = {}
        for name, r in records.items():
            for key in ("observations", "rewards", "ends"):
                arrays[f"{name}|{key}"] = r[key]
            arrays[f"{name}|metrics"] = np.array(json.dumps(r["metrics"], sort_keys=True))
            arrays[f"{name}|termination"] = np.array(r["termination"])
        np.savez_compressed(EPISODE_FILE, **arrays)


def load_episode(name: str) -> dict[str, Any]:
    """The stored arrays of episode ``name`` (as :func:`episode_record` returns them)."""
    with np.load(EPISODE_FILE) as data:
        out = {key: data[f"{name}|{key}"] for key in ("observations", "rewards", "ends")}
        out["metrics"] = json.loads(str(data[f"{name}|metrics"]))
        out["termination"] = str(data[f"{name}|termination"])
    return out


if __name__ == "__main__":
    import platform

    records = {name: episode_record(*spec) for name, spec in EPISODES.items()}
    if "--store" in sys.argv:
        store(records, f"{platform.processor() or platform.machine()} {_cpu_name()}")
    json.dump({numerics_fingerprint(): {name: digest_of(r) for name, r in records.items()}}, sys.stdout, indent=2)
    print()
