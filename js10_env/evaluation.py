"""One evaluation harness for every policy (thesis baselines and learned agents alike).

``evaluate(env_id, policy, episodes, seed)`` runs ``episodes`` episodes on the fixed evaluation
seeds ``seed, seed + 1, ...`` and aggregates each of the env's ``info["episode_metrics"]`` as mean,
std (ddof = 1) and a 95 % Student-t confidence interval of the mean. NaN episode values (e.g.
force_rmse_N without contact) are left out of that metric, and its record says how many were used
(``n``). ``policy`` is an object with SB3's ``predict`` or a spec string:

* ``baseline:<variant>``: a thesis baseline of :mod:`js10_env.baselines`, or a variant of its
  servo tier (its env_kwargs are used, under explicit ones);
* ``shipped:<Task>-v<N>/<stem>``: a learned policy shipped with the package
  (:mod:`js10_env.shipped`; ``js10 list`` names them), with the env kwargs it was trained with;
* the path of a saved SB3 model (``.zip``) or of a ``js10 train`` run folder (its
  ``final_model.zip``), run with the env kwargs it was trained with: those of a ``<name>.json``
  next to it, else those ``js10 train`` wrote into the file, else its run's ``config.yml``.

Baseline variants and shipped policies know their env id, so ``env_id`` / ``--env`` may be left
out for them. Command line::

    js10 eval --env JS10/FreeMotion-v0 --policy baseline:freemotion-3dof --episodes 10 --json out.json
    js10 eval --policy shipped:Polishing-v0/ppo_seed0 --env-kwargs thesis_setting=true
    js10 eval --env JS10/Polishing-v0 --policy runs/Polishing-v0/sac_seed0_20250101-120000/final_model.zip
    js10 eval --env JS10/FreeMotion-v1 --policy baseline:freemotion-3dof --split ood --plant heavy_payload

``--split`` scores on an evaluation split of plants (nominal, randomized, ood; see
:func:`split_rows`), one record per row.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import math
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from js10_env.errors import ConfigError, Js10Error, ModelFileError

#: The metrics that matter most per task (shown first in tables and plotted as bars).
_PRIMARY_BY_TASK: dict[str, tuple[str, ...]] = {
    "FreeMotion": ("position_rmse_mm",),
    "SingularApproach": ("settled", "settling_time_s", "peak_torque_Nm"),
    "ObstacleCircling": ("position_rmse_mm", "min_clearance_mm", "collision_count"),
    "Polishing": ("impact_peak_N", "time_to_contact_s", "force_rmse_N", "path_rmse_mm"),
}
PRIMARY_METRICS: dict[str, tuple[str, ...]] = {f"JS10/{task}-{v}": m for v in ("v0", "v1") for task, m in _PRIMARY_BY_TASK.items()}

DEFAULT_SEED = 1_000_000
"""First evaluation seed; far from the seeds training uses."""

# t_{0.975, df} for df = 1..30 (standard tables, 6 decimals).
_T975 = (
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157, 2.228139,
    2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922, 2.093024, 2.085963,
    2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831, 2.048407, 2.045230, 2.042272,
)  # fmt: skip
_Z975 = 1.959963984540054


def t_quantile_975(df: float) -> float:
    """Student's t quantile t_{0.975, df}: table for integer df <= 30 (interpolated in 1/df
    between entries), Cornish-Fisher expansion beyond (Abramowitz & Stegun 26.7.5; error < 1e-6
    for df > 30). ``df`` must be >= 1."""
    if not (isinstance(df, int | float) and math.isfinite(df) and df >= 1):
        raise ConfigError(f"df must be a finite number >= 1, got {df!r}")
    if df <= 30:
        lo = int(math.floor(df))
        if lo == df or lo == 30:
            return _T975[lo - 1]
        # between table entries: linear in 1/df (exact to ~1e-4 here)
        w = (1 / lo - 1 / df) / (1 / lo - 1 / (lo + 1))
        return (1 - w) * _T975[lo - 1] + w * _T975[lo]
    z = _Z975
    g1 = (z**3 + z) / 4
    g2 = (5 * z**5 + 16 * z**3 + 3 * z) / 96
    g3 = (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384
    g4 = (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / 92160
    return z + g1 / df + g2 / df**2 + g3 / df**3 + g4 / df**4


def aggregate(values: Sequence[float]) -> dict[str, float]:
    """Mean, std (ddof = 1), 95 % t confidence interval of the mean and n over the values, NaN
    left out. n = 1 (or an infinite value) gives std and CI NaN; n = 0 gives all NaN."""
    arr = np.asarray([float(v) for v in values], dtype=float)
    arr = arr[~np.isnan(arr)]
    n = int(arr.size)
    if n == 0:
        return {"mean": math.nan, "std": math.nan, "ci95_low": math.nan, "ci95_high": math.nan, "n": 0}
    with np.errstate(invalid="ignore"):
        mean = float(np.mean(arr))
    if n == 1 or not np.all(np.isfinite(arr)):  # one value, or an infinite one: no spread
        return {"mean": mean, "std": math.nan, "ci95_low": math.nan, "ci95_high": math.nan, "n": 1}
    std = float(np.std(arr, ddof=1))
    half = t_quantile_975(n - 1) * std / math.sqrt(n)
    return {"mean": mean, "std": std, "ci95_low": mean - half, "ci95_high": mean + half, "n": n}


class Policy(Protocol):
    """Anything with Stable-Baselines3's ``predict``."""

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[Any, Any]: ...


@dataclass
class EvalResult:
    """One evaluation record: aggregated metrics, per-episode values, optional traces."""

    env_id: str
    policy: str
    episodes: int
    seed: int
    env_kwargs: dict[str, Any]
    metrics: dict[str, dict[str, float]]
    per_episode: dict[str, list[float]]
    success_rate: float
    wall_time_s: float
    traces: list[dict[str, np.ndarray]] = field(default_factory=list, repr=False)
    """One trace dict per episode when run with ``record_trace=True`` (not serialised)."""
    split: str = ""
    """The evaluation split (``nominal``, ``randomized``, ``ood``) or "" (the env as given)."""
    plant: str = ""
    """The named plant of an ``ood`` row, else ""."""
    plants: list[dict[str, Any]] = field(default_factory=list, repr=False)
    """Each episode's plant (``info["plant"]`` at reset)."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON record (NaN and inf written as null / strings by :func:`to_json`)."""
        return {
            "env_id": self.env_id,
            "policy": self.policy,
            "episodes": self.episodes,
            "seed": self.seed,
            "metrics": self.metrics,
            "success_rate": self.success_rate,
            "env_kwargs": jsonable(self.env_kwargs),
            "per_episode": self.per_episode,
            "wall_time_s": self.wall_time_s,
            "split": self.split,
            "plant": self.plant,
            "plants": self.plants,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> EvalResult:
        """Inverse of :meth:`to_dict` (after :func:`from_json`)."""
        return cls(
            env_id=d["env_id"],
            policy=d["policy"],
            episodes=int(d["episodes"]),
            seed=int(d["seed"]),
            env_kwargs=dict(d.get("env_kwargs", {})),
            metrics={k: dict(v) for k, v in d["metrics"].items()},
            per_episode={k: list(v) for k, v in d.get("per_episode", {}).items()},
            success_rate=float(d.get("success_rate", math.nan)),
            wall_time_s=float(d.get("wall_time_s", math.nan)),
            split=str(d.get("split", "")),
            plant=str(d.get("plant", "")),
            plants=list(d.get("plants", [])),
        )


# ---------------------------------------------------------------------------- JSON helpers
def jsonable(obj: Any) -> Any:
    """A JSON-friendly copy: dataclasses as dicts, tuples and arrays as lists, else repr."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return jsonable(dataclasses.asdict(obj))
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    return repr(obj)


def _encode_floats(obj: Any) -> Any:
    if isinstance(obj, float):
        if math.isnan(obj):
            return None
        if math.isinf(obj):
            return "inf" if obj > 0 else "-inf"
        return obj
    if isinstance(obj, Mapping):
        return {k: _encode_floats(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_encode_floats(v) for v in obj]
    return obj


def _decode_floats(obj: Any, numeric: bool = False) -> Any:
    if isinstance(obj, dict):
        return {k: _decode_floats(v, numeric=k in ("metrics", "per_episode") or numeric) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode_floats(v, numeric) for v in obj]
    if numeric and obj is None:
        return math.nan
    if numeric and obj in ("inf", "-inf"):
        return math.inf if obj == "inf" else -math.inf
    return obj


def to_json(records: EvalResult | Sequence[EvalResult], path: str | Path | None = None) -> str:
    """Strict JSON of one record or a list (NaN as null, inf as "inf"); written to ``path`` if given."""
    data = records.to_dict() if isinstance(records, EvalResult) else [r.to_dict() for r in records]
    text = json.dumps(_encode_floats(data), indent=2, allow_nan=False) + "\n"
    if path is not None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return text


def load_records(path: str | Path) -> list[EvalResult]:
    """Records from a JSON file written by :func:`to_json` (one record or a list)."""
    p = Path(path)
    if not p.is_file():
        raise ModelFileError(f"results file {str(p)!r} does not exist")
    data = _decode_floats(json.loads(p.read_text()))
    items = data if isinstance(data, list) else [data]
    return [EvalResult.from_dict(d) for d in items]


# ---------------------------------------------------------------------------- policy specs
@dataclass
class ResolvedPolicy:
    """What a policy spec resolves to: a factory (env -> policy), its env kwargs and a label."""

    label: str
    env_kwargs: dict[str, Any]
    factory: Callable[[Any], Policy]
    env_id: str = ""
    """The env id it was resolved for."""


def _check_env_id(env_id: str) -> None:
    from js10_env.registration import ENV_IDS

    if env_id not in ENV_IDS:
        raise ConfigError(f"env (env_id) must be one of {list(ENV_IDS)}, got {env_id!r}")


def env_id_for_policy_dir(path: Path) -> str | None:
    """``<dir>/<Task>/x.zip`` -> ``JS10/<Task>-v0``, ``<dir>/<Task>-v<N>/x.zip`` -> ``JS10/<Task>-v<N>``,
    if that id exists."""
    import re

    from js10_env.registration import ENV_IDS

    folder = Path(path).parent.name
    guess = f"JS10/{folder}" if re.fullmatch(r".+-v\d+", folder) else f"JS10/{folder}-v0"
    return guess if guess in ENV_IDS else None


def model_metadata(path: str | Path) -> dict[str, Any]:
    """The ``<name>.json`` next to a saved model, or {} if there is none."""
    meta = Path(path).with_suffix(".json")
    if not meta.is_file():
        return {}
    try:
        data = json.loads(meta.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(f"policy metadata {str(meta)!r} is not valid JSON: {exc}") from exc
    return data if isinstance(data, dict) else {}


def load_sb3_model(path: str | Path, meta: Mapping[str, Any] | None = None) -> Policy:
    """A saved SB3 model on the CPU (algorithm from ``meta["algo"]`` or the file); ConfigError if
    it cannot be loaded."""
    path = Path(path)
    meta = meta or {}
    from js10_env.policy_files import check_policy_file

    check_policy_file(path, meta.get("env_id"))  # missing, truncated, corrupt, another env id or layout: a clear error
    try:
        from js10_env.agents.train import load_model
    except ImportError:  # js10_env.agents not importable: detect the algorithm ourselves
        load_model = None
    if load_model is not None:
        try:
            return load_model(str(path))
        except (ValueError, KeyError, OSError) as exc:
            raise ConfigError(f"policy {str(path)!r} could not be loaded as an SB3 model: {exc}") from exc
    import stable_baselines3 as sb3

    names = [str(meta["algo"]).upper()] if meta.get("algo") else ["PPO", "SAC", "TD3", "A2C", "DDPG"]
    errors = []
    for name in names:
        cls = getattr(sb3, name, None)
        if cls is None:
            continue
        try:
            return cls.load(str(path), device="cpu")
        except Exception as exc:  # noqa: BLE001 - try the next algorithm
            errors.append(f"{name}: {exc}")
    raise ConfigError(f"policy {str(path)!r} could not be loaded as an SB3 model ({'; '.join(errors) or 'unknown algo'})")


_SPEC_FORMS = "'baseline:<variant>', 'shipped:<Task>-v<N>/<stem>' (see js10 list) or the path of a saved SB3 model"


def _model_path(spec: str) -> Path:
    path = Path(spec)
    if path.is_dir() and (path / "final_model.zip").is_file():  # a training run folder
        path = path / "final_model.zip"
    if not path.is_file():
        hint = ""
        if not path.suffix and path.with_suffix(".zip").is_file():
            hint = f" (did you mean {str(path.with_suffix('.zip'))!r}?)"
        else:
            from js10_env.shipped import PREFIX, shipped_policies

            if spec.removesuffix(".zip") in shipped_policies():
                hint = f" (did you mean {PREFIX + spec.removesuffix('.zip')!r}?)"
        raise ModelFileError(f"policy {spec!r}: no such model file, and not {_SPEC_FORMS}{hint}")
    return path


def policy_env_id(spec: str) -> str | None:
    """The env id a policy spec runs on: a baseline variant's, a shipped policy's, or the
    ``env_id`` of a model's ``.json`` (else its folder's, else None). Unknown names raise
    ConfigError, missing files ModelFileError."""
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"policy must be {_SPEC_FORMS}, got {spec!r}")
    if spec.startswith("baseline:"):
        from js10_env.baselines import get_variant

        try:
            return get_variant(spec.split(":", 1)[1]).env_id
        except ConfigError as exc:
            raise ConfigError(f"policy {spec!r}: {exc}") from exc
    from js10_env.shipped import PREFIX, get_policy

    if spec.startswith(PREFIX):
        return get_policy(spec).env_id
    from js10_env.policy_files import recorded_training

    path = _model_path(spec)
    return recorded_training(path)[0] or env_id_for_policy_dir(path)


def resolve_policy(spec: str, env_id: str | None) -> ResolvedPolicy:
    """Resolve a policy spec (``baseline:<variant>``, ``shipped:<Task>-v<N>/<stem>`` or a saved SB3
    model path) for ``env_id`` (None: the one the spec names, see :func:`policy_env_id`).

    Raises ConfigError (unknown variant or shipped name, env id mismatch) or ModelFileError
    (missing file), each naming the ``policy`` argument."""
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"policy must be {_SPEC_FORMS}, got {spec!r}")
    if env_id is None:
        env_id = policy_env_id(spec)
        if env_id is None:
            raise ConfigError(f"policy {spec!r} does not say which env it runs on (no .json with env_id): give env (--env)")
    _check_env_id(env_id)
    if spec.startswith("baseline:"):
        name = spec.split(":", 1)[1]
        from js10_env.baselines import BASELINES

        if name not in BASELINES:
            raise ConfigError(f"policy {spec!r}: unknown baseline variant {name!r}; known: {sorted(BASELINES)}")
        variant = BASELINES[name]
        if variant.env_id.rsplit("-", 1)[0] != env_id.rsplit("-", 1)[0]:  # a variant runs on every version of its task
            raise ConfigError(f"policy {spec!r} runs on {variant.env_id} (any version), but env is {env_id}")
        return ResolvedPolicy(spec, copy.deepcopy(dict(variant.env_kwargs)), variant.make_policy, env_id)
    from js10_env.shipped import PREFIX, get_policy

    if spec.startswith(PREFIX):
        shipped = get_policy(spec)
        if shipped.env_id != env_id:
            raise ConfigError(f"policy {spec!r} was trained on {shipped.env_id}, but env is {env_id}")
        model = load_sb3_model(shipped.path, shipped.metadata)
        return ResolvedPolicy(shipped.spec, shipped.env_kwargs, lambda env: model, env_id)
    from js10_env.policy_files import recorded_training

    path = _model_path(spec)
    meta = model_metadata(path)
    recorded_env, recorded_kwargs = recorded_training(path)  # beside it, in it, or in its run folder's config.yml
    if recorded_env is not None and recorded_env != env_id:
        raise ConfigError(f"policy {spec!r} was trained on {recorded_env}, but env is {env_id}")
    model = load_sb3_model(path, meta)
    return ResolvedPolicy(spec, copy.deepcopy(dict(recorded_kwargs)), lambda env: model, env_id)


# ---------------------------------------------------------------------------- evaluation
ProgressFn = Callable[[int, int, dict[str, float]], None]
"""progress(episode_index, episodes, that episode's metrics plus success/return/steps)."""


def episode_steps(
    env: Any, policy: Policy, seed: int, deterministic: bool = True, plants: list[dict[str, Any]] | None = None
) -> Iterator[tuple[Any, float, bool, bool, dict[str, Any]]]:
    """The steps of one episode from ``env.reset(seed=seed)`` under ``policy``: (obs, reward,
    terminated, truncated, info) after each, the last one ending the episode; the episode's plant
    (``info["plant"]`` at reset) is appended to ``plants`` if given."""
    obs, reset_info = env.reset(seed=seed)
    if plants is not None and "plant" in reset_info:
        plants.append(reset_info["plant"])
    state = None
    start = np.array([True])
    while True:
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=deterministic)
        start = np.array([False])
        obs, reward, terminated, truncated, info = env.step(action)
        yield obs, reward, terminated, truncated, info
        if terminated or truncated:
            return


def run_episode(
    env: Any, policy: Policy, seed: int, deterministic: bool = True, record_trace: bool = False, plants: list[dict[str, Any]] | None = None
) -> tuple[dict[str, float], bool, float, int, dict[str, np.ndarray] | None]:
    """One episode from ``env.reset(seed=seed)`` (:func:`episode_steps`): (episode metrics,
    success, return, steps, and a copy of ``env.unwrapped.trace`` if ``record_trace``, else
    None); the episode's plant is appended to ``plants`` if given."""
    ret, steps = 0.0, 0
    for step in episode_steps(env, policy, seed, deterministic, plants):
        ret += float(step[1])
        steps += 1
    _, _, terminated, _, info = step  # the episode's last step
    u = env.unwrapped
    metrics = info.get("episode_metrics")
    if metrics is None:  # a time limit shorter than the task's: take the task's metrics now
        metrics = dict(u.task.metrics(u)) if hasattr(u, "task") else {}
        metrics["terminated"] = float(terminated)
    trace = None
    if record_trace:
        trace = {k: np.array(v, copy=True) for k, v in u.trace.items()}
    return {k: float(v) for k, v in metrics.items()}, bool(info.get("is_success", False)), ret, steps, trace


PLANT_OPTIONS = ("plant", "plant_effects", "exact_plant", "plant_randomization")
"""The env options that choose the plant: where ``env_kwargs`` sets one (an evaluation split's row
does), a policy's own plant options are dropped, so that the row's plant is the one that runs
(``plant_effects`` kept under ``plant_randomization=True`` would run a fixed plant)."""


def check_first_seed(name: str, seed: object) -> None:
    """An evaluation's first seed (episode i runs ``reset(seed=seed + i)``): an int >= 0, else a
    ConfigError naming ``name`` (the argument or flag)."""
    if not isinstance(seed, int | np.integer) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f"{name} must be an int >= 0 (episode i runs reset(seed=first + i)), got {seed!r}")


def _policy_factory(policy: Policy | str, env_id: str, env_kwargs: Mapping[str, Any] | None) -> tuple[Callable[[Any], Any], str, dict[str, Any]]:
    """(a function of the env that gives the policy, its label, the env kwargs with a spec's own
    kwargs under ``env_kwargs``, its plant options dropped where ``env_kwargs`` chooses the plant,
    :data:`PLANT_OPTIONS`) for a spec string or an object with ``predict``."""
    if isinstance(policy, str):
        resolved = resolve_policy(policy, env_id)
        given = dict(env_kwargs or {})
        own = dict(resolved.env_kwargs)
        if any(k in given for k in PLANT_OPTIONS):
            own = {k: v for k, v in own.items() if k not in PLANT_OPTIONS}
        return resolved.factory, resolved.label, {**own, **given}
    if hasattr(policy, "predict"):
        return (lambda env: policy), getattr(policy, "name", type(policy).__name__), dict(env_kwargs or {})
    raise ConfigError(f"policy must have predict() or be a spec string, got {type(policy).__name__}")


def _run_episodes(
    env: Any, policy: Any, episodes: int, seed: int, deterministic: bool, record_trace: bool, progress: ProgressFn | None
) -> tuple[dict[str, list[float]], list[bool], list[dict[str, np.ndarray]], list[dict[str, Any]]]:
    """Episodes ``seed``, ``seed + 1``, ...: per metric its value per episode (NaN where an
    episode lacks it), the successes, the traces (with ``record_trace``) and the plants."""
    per_episode: dict[str, list[float]] = {}
    successes: list[bool] = []
    traces: list[dict[str, np.ndarray]] = []
    plants: list[dict[str, Any]] = []
    for i in range(episodes):
        metrics, success, ret, steps, trace = run_episode(env, policy, seed + i, deterministic, record_trace, plants)
        metrics["episode_return"] = ret
        metrics["episode_steps"] = float(steps)
        for name in [*metrics, *(k for k in per_episode if k not in metrics)]:
            per_episode.setdefault(name, [math.nan] * i).append(metrics.get(name, math.nan))
        successes.append(success)
        if trace is not None:
            traces.append(trace)
        if progress is not None:
            progress(i, episodes, {**metrics, "is_success": float(success)})
    return per_episode, successes, traces, plants


def evaluate(
    env_id: str | None,
    policy: Policy | str,
    episodes: int = 10,
    seed: int = DEFAULT_SEED,
    env_kwargs: Mapping[str, Any] | None = None,
    deterministic: bool = True,
    record_trace: bool = False,
    progress: ProgressFn | None = None,
    policy_name: str | None = None,
) -> EvalResult:
    """Run ``episodes`` episodes of ``policy`` on ``env_id`` (episode i from ``reset(seed=seed + i)``).

    ``policy`` is an object with ``predict`` or a spec string (see the module docstring); a
    spec's env kwargs are merged under ``env_kwargs``. ``env_id`` may be None for a spec that
    names its env (``baseline:``, ``shipped:``, a model with its ``.json``). The record also holds
    each episode's return (``episode_return``) and length (``episode_steps``) as metrics."""
    import gymnasium as gym

    import js10_env  # noqa: F401 - registers the ids

    if env_id is None and isinstance(policy, str):
        env_id = policy_env_id(policy)
        if env_id is None:
            raise ConfigError(f"policy {policy!r} does not say which env it runs on (no .json with env_id): give env_id")
    _check_env_id(env_id)
    if not (isinstance(episodes, int) and episodes >= 1):
        raise ConfigError(f"episodes must be an int >= 1, got {episodes!r}")
    check_first_seed("seed", seed)
    factory, label, kwargs = _policy_factory(policy, env_id, env_kwargs)
    label = policy_name or label
    make_kwargs = dict(kwargs)
    if record_trace:
        make_kwargs["record_trace"] = True
    t0 = time.perf_counter()
    with warnings.catch_warnings():  # gymnasium's note that a v0 id "is out of date" once a v1 exists: scoring v0 is the point
        warnings.filterwarnings("ignore", message=".*is out of date.*")
        env = gym.make(env_id, **copy.deepcopy(make_kwargs))
    try:
        per_episode, successes, traces, plants = _run_episodes(env, factory(env), episodes, int(seed), deterministic, record_trace, progress)
    finally:
        env.close()
    return EvalResult(
        env_id=env_id,
        policy=label,
        episodes=episodes,
        seed=int(seed),
        env_kwargs=kwargs,
        metrics={name: aggregate(vals) for name, vals in per_episode.items()},
        per_episode=per_episode,
        success_rate=float(np.mean(successes)),
        wall_time_s=time.perf_counter() - t0,
        traces=traces,
        plants=jsonable(plants),
    )


def split_rows(split: str, task: str, plant: str | None = None) -> list[tuple[str, dict[str, Any]]]:
    """The rows of an evaluation split on ``task``: (plant name or "", env kwargs that make it).

    ``nominal``: the fixed default plant (v0's ``PlantEffects()``); ``randomized``: a plant per
    episode from the v1 distribution (:class:`~js10_env.randomization.PlantRanges`); ``ood``: one
    row per fixed plant outside it (:func:`~js10_env.randomization.ood_plants`), or only ``plant``."""
    from js10_env.randomization import SPLITS, ood_plants

    if split not in SPLITS:
        raise ConfigError(f"split must be one of {list(SPLITS)}, got {split!r}")
    if plant is not None and split != "ood":
        raise ConfigError(f"plant names an OOD plant: it needs split 'ood', got split {split!r}")
    if split == "nominal":
        return [("", {"plant_randomization": False})]
    if split == "randomized":
        return [("", {"plant_randomization": True})]
    plants = ood_plants(task)
    if plant is not None:
        if plant not in plants:
            raise ConfigError(f"plant must be one of {sorted(plants)} for {task}, got {plant!r}")
        return [(plant, {"plant": plant})]
    return [(name, {"plant": name}) for name in plants]


def evaluate_split(
    env_id: str | None,
    policy: Policy | str,
    split: str,
    plant: str | None = None,
    episodes: int = 10,
    seed: int = DEFAULT_SEED,
    env_kwargs: Mapping[str, Any] | None = None,
    deterministic: bool = True,
    progress: ProgressFn | None = None,
    policy_name: str | None = None,
) -> list[EvalResult]:
    """:func:`evaluate` on each row of ``split`` (:func:`split_rows`): one record per row, with
    its ``split`` and ``plant`` set; the split's kwargs override the policy's and ``env_kwargs``'
    plant options."""
    if env_id is None and isinstance(policy, str):
        env_id = policy_env_id(policy)
    if env_id is None:
        raise ConfigError(f"policy {policy!r} does not say which env it runs on: give env_id")
    task = env_id.split("/", 1)[-1].rsplit("-", 1)[0]
    out = []
    for name, row_kwargs in split_rows(split, task, plant):
        kwargs = {k: v for k, v in dict(env_kwargs or {}).items() if k not in PLANT_OPTIONS}
        record = evaluate(env_id, policy, episodes, seed, {**kwargs, **row_kwargs}, deterministic, progress=progress, policy_name=policy_name)
        record.split, record.plant = split, name
        out.append(record)
    return out


# ---------------------------------------------------------------------------- tables
def format_number(x: float, ref: float | None = None) -> str:
    """``x`` with 3 significant digits of ``ref`` (default ``x``): 1234 -> 1234, 3.7213 -> 3.72, 0.01234 -> 0.0123."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    r = abs(ref if ref is not None and math.isfinite(ref) else x)
    decimals = 0 if r == 0 else min(max(2 - math.floor(math.log10(r)), 0), 6)
    s = f"{x:.{decimals}f}"
    return "0" if s in ("-0", "-0." + "0" * decimals) else s


def format_metric(m: Mapping[str, float], episodes: int | None = None) -> str:
    """``mean [lo, hi]`` (CI95), with ``(n=k)`` when NaN episodes were left out."""
    mean = m.get("mean", math.nan)
    n = int(m.get("n", 0))
    if n == 0 or mean is None or math.isnan(mean):
        return "—"
    lo, hi = m.get("ci95_low", math.nan), m.get("ci95_high", math.nan)
    ref = max((abs(v) for v in (mean, lo, hi) if v is not None and math.isfinite(v)), default=0.0)
    text = format_number(mean, ref)
    if lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi) and not lo == hi == mean:
        text += f" [{format_number(lo, ref)}, {format_number(hi, ref)}]"
    if episodes is not None and n < episodes:
        text += f" (n={n})"
    return text


def metric_columns(env_id: str, records: Sequence[EvalResult], which: str = "all") -> list[str]:
    """Columns of one env's table: the primary metrics first, then (``which="all"``) the others
    in the order the env reports them; ``terminated`` and the episode return last (the episode
    length stays in the JSON only)."""
    if which not in ("all", "primary"):
        raise ConfigError(f"which must be 'all' or 'primary', got {which!r}")
    primary = list(PRIMARY_METRICS.get(env_id, ()))
    if which == "primary":
        return primary
    seen: list[str] = []
    for r in records:
        for name in r.metrics:
            if name not in seen and name != "episode_steps":
                seen.append(name)
    tail = [n for n in ("terminated", "episode_return") if n in seen]
    rest = [n for n in seen if n not in primary and n not in tail]
    return primary + rest + tail


def _group(records: Sequence[EvalResult]) -> dict[str, list[EvalResult]]:
    from js10_env.registration import ENV_IDS

    groups: dict[str, list[EvalResult]] = {}
    order = {e: i for i, e in enumerate(ENV_IDS)}
    for r in sorted(records, key=lambda r: order.get(r.env_id, len(order))):
        groups.setdefault(r.env_id, []).append(r)
    return groups


def table_rows(env_id: str, records: Sequence[EvalResult], which: str = "all") -> tuple[list[str], list[list[str]]]:
    """Header and rows (strings) of one env's score table."""
    cols = metric_columns(env_id, records, which)
    header = ["policy", "success", *cols]
    rows = []
    for r in records:
        cells = [r.policy, format_number(100.0 * r.success_rate, 100.0) + " %"]
        cells += [format_metric(r.metrics[c], r.episodes) if c in r.metrics else "—" for c in cols]
        rows.append(cells)
    return header, rows


def markdown_table(records: Sequence[EvalResult], which: str = "all", heading_level: int = 3, title_suffix: str = "", notes: bool = True) -> str:
    """Markdown: one table per env id, rows = policies, columns = that task's metrics as
    ``mean [CI95 low, high]`` (primary metrics first)."""
    out: list[str] = []
    for env_id, recs in _group(records).items():
        eps = sorted({r.episodes for r in recs})
        seeds = sorted({r.seed for r in recs})
        out.append(f"{'#' * heading_level} {env_id}{title_suffix}")
        out.append("")
        if notes:
            out.append(
                f"{'/'.join(map(str, eps))} episodes per policy, seeds from {'/'.join(map(str, seeds))}; mean [95 % CI]; "
                f"primary metrics: {', '.join(PRIMARY_METRICS.get(env_id, ())) or '—'}."
            )
            out.append("")
        header, rows = table_rows(env_id, recs, which)
        out.append("| " + " | ".join(header) + " |")
        out.append("|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|")
        for row in rows:
            out.append("| " + " | ".join([f"`{row[0]}`", *row[1:]]) + " |")
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def print_tables(records: Sequence[EvalResult], which: str = "all", console: Any = None) -> None:
    """The score tables on the terminal (rich)."""
    from rich.console import Console
    from rich.table import Table

    console = console or Console()
    for env_id, recs in _group(records).items():
        header, rows = table_rows(env_id, recs, which)
        table = Table(title=f"{env_id}  (mean [95 % CI])", title_justify="left")
        primary = set(PRIMARY_METRICS.get(env_id, ()))
        for i, h in enumerate(header):
            table.add_column(h, justify="left" if i == 0 else "right", style="bold" if h in primary else None, overflow="fold")
        for row in rows:
            table.add_row(*row)
        console.print(table)


def print_record(result: EvalResult, console: Any = None) -> None:
    """One record on the terminal (rich), one metric per row, primary metrics first."""
    from rich.console import Console
    from rich.table import Table

    console = console or Console()
    table = Table(title=f"{result.policy} on {result.env_id}: {result.episodes} episodes from seed {result.seed}", title_justify="left")
    for h in ("metric", "mean [95 % CI]", "std", "n"):
        table.add_column(h, justify="left" if h == "metric" else "right")
    primary = set(PRIMARY_METRICS.get(result.env_id, ()))
    for name in metric_columns(result.env_id, [result]):
        m = result.metrics.get(name)
        if m is None:
            continue
        table.add_row(name, format_metric(m), format_number(m["std"]), str(m["n"]), style="bold" if name in primary else None)
    table.add_row("success rate", format_number(100.0 * result.success_rate, 100.0) + " %", "", str(result.episodes))
    console.print(table)


# ---------------------------------------------------------------------------- CLI
def parse_env_kwargs(items: Sequence[str] | None) -> dict[str, Any]:
    """``["task_dof=6", "thesis_setting=true", "osc.kp=900"]`` -> kwargs (values parsed as YAML;
    dotted keys build nested dicts)."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or ():
        if "=" not in item:
            raise ConfigError(f"--env-kwargs items must be key=value, got {item!r}")
        key, raw = item.split("=", 1)
        if not key:
            raise ConfigError(f"--env-kwargs item has an empty key: {item!r}")
        try:
            value = yaml.safe_load(raw) if raw else ""
        except yaml.YAMLError as exc:
            raise ConfigError(f"--env-kwargs value of {key!r} cannot be parsed: {exc}") from exc
        target = out
        *parents, leaf = key.split(".")
        for p in parents:
            target = target.setdefault(p, {})
            if not isinstance(target, dict):
                raise ConfigError(f"--env-kwargs key {key!r} conflicts with a non-dict value")
        target[leaf] = value
    return out


def episode_line(label: str, i: int, n: int, m: Mapping[str, float], env_id: str) -> str:
    """One progress line: the episode's primary metrics and success."""
    keys = PRIMARY_METRICS.get(env_id, ())
    vals = " ".join(f"{k}={format_number(m.get(k, math.nan))}" for k in keys)
    return f"{label} ep {i + 1}/{n}: {vals} success={bool(m.get('is_success'))}"


def add_eval_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``js10 eval``."""
    p.add_argument("--env", default=None, help="env id, e.g. JS10/FreeMotion-v0 (default: the one the policy names; see js10 list)")
    p.add_argument("--policy", required=True, help="baseline:<variant>, shipped:<Task>-v<N>/<stem> or the path of a saved SB3 model (.zip)")
    p.add_argument("--episodes", type=int, default=10, help="episodes (default 10)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"first evaluation seed; episode i uses seed + i (default {DEFAULT_SEED})")
    p.add_argument("--json", type=Path, default=None, help="write the JSON record here ('-' for stdout)")
    p.add_argument("--markdown", type=Path, default=None, help="also write the markdown table here")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V", help="env kwargs (YAML values, dotted keys nest: osc.kp=900)")
    p.add_argument("--split", default=None, choices=["nominal", "randomized", "ood"], help="score on an evaluation split of plants (docs/randomization.md)")
    p.add_argument("--plant", default=None, metavar="NAME", help="with --split ood (implied): only this OOD plant (js10 list plant)")
    p.add_argument("--stochastic", action="store_true", help="sample actions (deterministic=False)")
    p.add_argument("--quiet", action="store_true", help="no per-episode lines")
    p.set_defaults(handler=eval_main)


def eval_main(args: argparse.Namespace) -> int:
    """``js10 eval``: evaluate, print the table, write the JSON record."""
    from rich.console import Console

    console = Console(stderr=True, soft_wrap=True)
    try:
        kwargs = parse_env_kwargs(args.env_kwargs)
        label = args.policy
        env_id = args.env if args.env is not None else policy_env_id(args.policy)
        if env_id is None:
            raise ConfigError(f"--policy {args.policy!r} does not say which env it runs on (no .json with env_id): give --env")

        def progress(i: int, n: int, m: dict[str, float]) -> None:
            if not args.quiet:
                console.print(episode_line(label, i, n, m, env_id), highlight=False)

        split = args.split or ("ood" if args.plant is not None else None)
        if split is None:
            results = [evaluate(env_id, args.policy, args.episodes, args.seed, kwargs, not args.stochastic, progress=progress)]
        else:
            results = evaluate_split(env_id, args.policy, split, args.plant, args.episodes, args.seed, kwargs, not args.stochastic, progress=progress)
    except (Js10Error, FileNotFoundError) as exc:
        print(f"js10 eval: error: {exc}", file=sys.stderr)
        return 2
    for result in results:
        if result.split:
            Console().print(f"split {result.split}" + (f", plant {result.plant}" if result.plant else ""), highlight=False)
        print_record(result, console=Console())
    record: EvalResult | list[EvalResult] = results[0] if split is None else results
    if args.json is not None:
        if str(args.json) == "-":
            sys.stdout.write(to_json(record))
        else:
            to_json(record, args.json)
            console.print(f"wrote {args.json}", highlight=False)
    if args.markdown is not None:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(markdown_table(results))
    return 0
