"""``js10 sweep``: a grid of ``js10 train`` runs as Ray Tune trials; also the Ray side of
``js10 bench --ray``. Both need the ``ray`` extra (``pip install -e ".[ray]"``).

The grid is env ids x algorithms x training seeds x named hyperparameter sets. Each trial calls
:func:`js10_env.agents.train.train`, the function ``js10 train`` runs, and writes the usual run
folder ``<run-root>/<set>/<Task>-v<N>/<algo>_seed<S>_<time>/`` (config.yml, command.txt,
checkpoints, TensorBoard, final_model.zip) plus a ``sweep.yml`` naming its sweep and set. A
failed trial is retried up to ``--max-failures`` times; what still fails is reported. When every
trial has ended, the final models are scored by :func:`js10_env.evaluation.evaluate` (as Ray
tasks, on the evaluation seeds of ``js10 bench``) and the primary-metric tables are printed as
``js10 bench`` prints them, one row per trial and one pooled row per config over its seeds. A
sweep ships nothing. Ray runs locally on 127.0.0.1 by default; ``--address`` joins a cluster
(js10_env installed on every node, ``--run-root`` a folder every node sees).

Named hyperparameter sets live in ``agents/hyperparams/sets.yml`` (or ``--sets-file FILE``),
keyed by algorithm, then env id (``"*"``: every env id), then set name::

    ppo:
      "*":
        small-lr: {learning_rate: 1.0e-4}
      JS10/Polishing-v0:
        long: {n_timesteps: 600000, gamma: 0.995}

A set's keys override those of the env id's entry in ``<algo>.yml``, as ``js10 train
--hyperparams`` does (``env_kwargs`` replaces the entry's whole mapping). An env id's own set wins
over a ``"*"`` set of the same name. The set ``default`` is the YAML entry as it is. Examples::

    js10 sweep --env JS10/FreeMotion-v0 JS10/Polishing-v0 --algo ppo --seeds 0 1 2
    js10 sweep --env JS10/FreeMotion-v0 --algo ppo --sets default small-lr --address 10.0.0.5:6379
    js10 sweep --env JS10/FreeMotion-v0 --algo ppo --timesteps 2048 --episodes 2 --num-cpus 2
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import re
import shlex
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import yaml

from js10_env.errors import ConfigError, Js10Error
from js10_env.evaluation import DEFAULT_SEED, EvalResult, check_first_seed

SETS_FILE = "sets.yml"
DEFAULT_SET = "default"
_SET_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
RAY_MISSING = "Ray is not installed: pip install -e '.[ray]' (docs/agents.md, Sweeps on Ray)"

SetsTable = dict[str, dict[str, dict[str, dict[str, Any]]]]
"""``{algo: {env id or "*": {set name: overrides}}}``."""


# ---------------------------------------------------------------------------- Ray
def import_ray(flag: str | None = None, tune: bool = False) -> Any:
    """The ``ray`` module (with ``tune``: and Ray Tune, which a plain ``pip install ray`` lacks);
    ConfigError (naming ``flag``, if given) if it is not installed."""
    try:
        import ray

        if tune:
            import ray.tune  # noqa: F401
    except ImportError:
        raise ConfigError(f"{flag}: {RAY_MISSING}" if flag else RAY_MISSING) from None
    return ray


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None, flag: str = "--address", cpus_flag: str = "--num-cpus") -> Iterator[Any]:
    """Ray, connected: this process's running instance if it has one (left running), else the
    cluster at ``address``, else a new local instance on 127.0.0.1 with ``num_cpus`` CPUs (None:
    all cores). What it started, it shuts down on exit. ConfigErrors name ``flag`` / ``cpus_flag``."""
    ray = import_ray(flag)
    if num_cpus is not None and not (isinstance(num_cpus, int) and num_cpus >= 1):
        raise ConfigError(f"{cpus_flag}: must be an int >= 1, got {num_cpus!r}")
    if address is not None and num_cpus is not None:
        raise ConfigError(f"{cpus_flag}: a cluster ({flag} {address}) has its own CPUs; give one or the other")
    if ray.is_initialized():
        yield ray
        return
    if address is not None:
        try:
            ray.init(address=address)
        except ConnectionError as exc:
            raise ConfigError(f"{flag} {address}: cannot connect to a Ray cluster there: {exc}") from None
    else:
        ray.init(address="local", num_cpus=num_cpus, include_dashboard=False, _node_ip_address="127.0.0.1")
    try:
        yield ray
    finally:
        ray.shutdown()


def ray_map(fn: Callable[..., Any], calls: Sequence[tuple[Any, ...]], on_done: Callable[[int, Any], None]) -> None:
    """Run ``fn(*args)`` for every ``args`` of ``calls`` as Ray tasks (one CPU each) on the
    connected Ray; ``on_done(i, result)`` as each ends, in the order they end. A task that raised
    gives its exception (the original one, not Ray's wrapper) as the result."""
    import ray

    remote = ray.remote(num_cpus=1)(fn)
    index = {remote.remote(*args): i for i, args in enumerate(calls)}
    pending = list(index)
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        for ref in ready:
            try:
                result = ray.get(ref)
            except ray.exceptions.RayTaskError as exc:
                cause = getattr(exc, "cause", None)
                result = cause if isinstance(cause, Exception) else exc
            except ray.exceptions.RayError as exc:  # the worker died, the task was cancelled
                result = exc
            on_done(index[ref], result)


# ---------------------------------------------------------------------------- the grid
@dataclass(frozen=True)
class SweepTrial:
    """One training run of the grid."""

    env_id: str
    algo: str
    seed: int
    set_name: str = DEFAULT_SET
    overrides: dict[str, Any] = field(default_factory=dict)
    """The set's hyperparameter overrides of the YAML entry ({} for ``default``)."""

    @property
    def label(self) -> str:
        """The score table's row name; ``_seed<S>`` last, so that js10 bench's pooling joins the seeds."""
        return f"{self.algo}/{self.set_name}_seed{self.seed}"

    @property
    def tag(self) -> str:
        """Tune's trial name: ``<Task>-v<N>_<algo>_<set>_seed<S>``."""
        return f"{self.env_id.split('/')[-1]}_{self.algo}_{self.set_name}_seed{self.seed}"


def load_sets(path: str | Path | None = None) -> SetsTable:
    """The named hyperparameter sets of ``path`` (default ``agents/hyperparams/sets.yml``, {} if
    that file does not exist); ConfigError naming ``--sets-file`` on a missing file or a bad layout."""
    from js10_env.agents.train import HYPERPARAMS_DIR

    file = Path(path) if path is not None else HYPERPARAMS_DIR / SETS_FILE
    if not file.is_file():
        if path is not None:
            raise ConfigError(f"--sets-file {str(file)!r}: no such file")
        return {}
    try:
        table = yaml.safe_load(file.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"--sets-file {str(file)!r}: not valid YAML: {exc}") from None
    _check_sets(file, table)
    return table


def _check_sets(file: Path, table: Any) -> None:
    """ConfigError unless ``table`` is ``{algo: {env id or "*": {set name: {key: value}}}}``."""
    from js10_env.agents.train import ALGO_NAMES
    from js10_env.registration import ENV_IDS

    where = f"--sets-file {str(file)!r}"
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a mapping of algorithms ({', '.join(ALGO_NAMES)}) to env ids to named sets")
    for algo, per_env in table.items():
        if algo not in ALGO_NAMES:
            raise ConfigError(f"{where}: unknown algorithm {algo!r}; choose from {', '.join(ALGO_NAMES)}")
        if not isinstance(per_env, dict):
            raise ConfigError(f"{where}: {algo}: expected a mapping of env ids (or '*') to named sets")
        for env_id, named in per_env.items():
            if env_id != "*" and env_id not in ENV_IDS:
                raise ConfigError(f"{where}: {algo}: unknown env id {env_id!r}; known: '*', {', '.join(ENV_IDS)}")
            if not isinstance(named, dict):
                raise ConfigError(f"{where}: {algo}: {env_id}: expected a mapping of set names to hyperparameters")
            for name, overrides in named.items():
                if not isinstance(name, str) or not _SET_NAME.fullmatch(name) or name == DEFAULT_SET:
                    raise ConfigError(f"{where}: {algo}: {env_id}: bad set name {name!r} (letters, digits, _ . -; not {DEFAULT_SET!r})")
                if not isinstance(overrides, dict) or not all(isinstance(k, str) for k in overrides):
                    raise ConfigError(f"{where}: {algo}: {env_id}: {name}: expected a mapping of hyperparameters")


def resolve_set(sets: SetsTable, algo: str, env_id: str, name: str) -> dict[str, Any]:
    """The overrides of set ``name`` for ``algo`` on ``env_id`` (``default``: {}); ConfigError naming ``--sets``."""
    from js10_env.agents.train import _fix_value

    if name == DEFAULT_SET:
        return {}
    per_env = sets.get(algo, {})
    named = {**per_env.get("*", {}), **per_env.get(env_id, {})}
    if name not in named:
        known = ", ".join([DEFAULT_SET, *sorted(named)])
        raise ConfigError(f"--sets: no set {name!r} for {algo} on {env_id} (agents/hyperparams/{SETS_FILE} or --sets-file); known: {known}")
    return {k: _fix_value(v) for k, v in named[name].items()}


def _check_overrides(trial: SweepTrial) -> None:
    """The trial's resolved hyperparameters build (every key known to the algorithm), before Ray starts."""
    from js10_env.agents.train import TrainConfigError, build_model_kwargs, load_hyperparams

    try:
        build_model_kwargs(trial.algo, {**load_hyperparams(trial.env_id, trial.algo), **trial.overrides}, n_actions=1)
    except TrainConfigError as exc:
        raise ConfigError(f"--sets {trial.set_name} ({trial.algo} on {trial.env_id}): {exc}") from None


def _unique(flag: str, values: Sequence[Any]) -> None:
    twice = sorted({str(v) for v in values if list(values).count(v) > 1})
    if twice:
        raise ConfigError(f"{flag}: given more than once: {', '.join(twice)}")


def build_grid(env_ids: Sequence[str], algos: Sequence[str], seeds: Sequence[int], set_names: Sequence[str], sets: SetsTable) -> list[SweepTrial]:
    """Every (env id, algo, set, seed), in that nesting (a config's seeds next to each other);
    every argument checked, ConfigError naming its flag."""
    from js10_env.agents.train import ALGO_NAMES, EVAL_SEED_OFFSET
    from js10_env.registration import ENV_IDS

    for flag, values in (("--env", env_ids), ("--algo", algos), ("--seeds", seeds), ("--sets", set_names)):
        if not values:
            raise ConfigError(f"{flag}: give at least one")
        _unique(flag, values)
    unknown = [e for e in env_ids if e not in ENV_IDS]
    if unknown:
        raise ConfigError(f"--env: unknown env id(s) {unknown}; known: {', '.join(ENV_IDS)}")
    bad_algos = [a for a in algos if a not in ALGO_NAMES]
    if bad_algos:
        raise ConfigError(f"--algo: unknown algorithm(s) {bad_algos}; choose from {', '.join(ALGO_NAMES)}")
    bad_seeds = [s for s in seeds if not (isinstance(s, int) and 0 <= s < EVAL_SEED_OFFSET)]
    if bad_seeds:
        raise ConfigError(f"--seeds: training seeds must be ints in [0, {EVAL_SEED_OFFSET}), got {bad_seeds}")
    trials = []
    for env_id in env_ids:
        for algo in algos:
            for name in set_names:
                overrides = resolve_set(sets, algo, env_id, name)
                for seed in seeds:
                    trials.append(SweepTrial(env_id, algo, seed, name, overrides))
    for trial in {(t.env_id, t.algo, t.set_name): t for t in trials}.values():
        _check_overrides(trial)
    return trials


# ---------------------------------------------------------------------------- Tune
@dataclass
class TrialOutcome:
    """How a trial ended: its run folder (None if it failed), the error, how often Tune retried it."""

    trial: SweepTrial
    run_dir: Path | None = None
    error: str | None = None
    retries: int = 0


def _report(metrics: dict[str, Any]) -> None:
    """Tune's report of a function trainable (``ray.tune.report``; ``ray.train.report`` before Ray 2.41)."""
    from ray import tune

    report = getattr(tune, "report", None)
    if report is None:  # pragma: no cover - older Ray
        from ray import train as ray_train

        report = ray_train.report
    report(metrics)


def train_trial(config: Mapping[str, Any]) -> None:
    """One Tune trial: :func:`js10_env.agents.train.train` with ``config["train"]`` as its keyword
    arguments, a ``sweep.yml`` in the run folder, and a report of the run folder to Tune."""
    from js10_env.agents.train import train

    trial = config["trial"]
    cwd = trial.get("cwd")
    if cwd and Path(cwd).is_dir():  # Tune starts a trial in its own folder; relative paths stay the sweep's
        os.chdir(cwd)
    run_dir = train(**trial["train"])
    note = {k: trial[k] for k in ("sweep", "tag", "set", "overrides", "tune_experiment")}
    (run_dir / "sweep.yml").write_text(yaml.safe_dump(note, sort_keys=False))
    _report({"run_dir": str(run_dir)})


def _trial_config(t: SweepTrial, run_root: Path, sweep: str, experiment: Path, train_kwargs: Mapping[str, Any], command: str) -> dict[str, Any]:
    """The plain-data config of one Tune trial (see :func:`train_trial`)."""
    kwargs = {
        "env_id": t.env_id,
        "algo": t.algo,
        "seed": t.seed,
        "hyperparams": dict(t.overrides),
        "run_root": str(run_root / t.set_name),
        "progress": False,
        "verbose": 0,
        "command": f"{command}  # trial {t.tag}",
        **train_kwargs,
    }
    return {
        "tag": t.tag,
        "set": t.set_name,
        "overrides": dict(t.overrides),
        "sweep": sweep,
        "tune_experiment": str(experiment),
        "cwd": os.getcwd(),
        "train": kwargs,
    }


def _tune_class(name: str) -> Any:
    """``ray.tune.<name>`` (RunConfig, FailureConfig), ``ray.train.<name>`` before Ray 2.41."""
    from ray import tune

    if hasattr(tune, name):
        return getattr(tune, name)
    from ray import train as ray_train  # pragma: no cover - older Ray

    return getattr(ray_train, name)


def _tracker() -> Any:
    """A Tune callback counting each trial's retries by tag (``retries``), in the driver."""
    from ray.tune import Callback

    class Tracker(Callback):
        def __init__(self) -> None:
            self.retries: dict[str, int] = {}

        def on_trial_recover(self, iteration: int, trials: list, trial: Any, **info: Any) -> None:
            tag = trial.config["trial"]["tag"]
            self.retries[tag] = self.retries.get(tag, 0) + 1
            print(f"js10 sweep: trial {tag} failed; retry {self.retries[tag]}", file=sys.stderr, flush=True)

    return Tracker()


def _trial_name(trial: Any) -> str:
    return str(trial.config["trial"]["tag"])


def run_trials(
    trials: Sequence[SweepTrial],
    run_root: Path,
    name: str,
    train_kwargs: Mapping[str, Any],
    max_failures: int = 1,
    cpus_per_trial: float = 1.0,
    command: str = "js10 sweep",
    trial_fn: Callable[[Mapping[str, Any]], None] | None = None,
) -> list[TrialOutcome]:
    """Run ``trials`` as one Ray Tune experiment (``<run_root>/_tune/<name>``) on the connected
    Ray; ``trial_fn`` (default :func:`train_trial`) runs each. Returns the outcomes in grid order."""
    from ray import tune

    experiment = run_root / "_tune" / name
    configs = [_trial_config(t, run_root, name, experiment, train_kwargs, command) for t in trials]
    tracker = _tracker()
    run_config = _tune_class("RunConfig")(
        name=name, storage_path=str(run_root / "_tune"), failure_config=_tune_class("FailureConfig")(max_failures=max_failures), callbacks=[tracker], verbose=0
    )
    tuner = tune.Tuner(
        tune.with_resources(trial_fn or train_trial, {"cpu": cpus_per_trial}),
        param_space={"trial": tune.grid_search(configs)},
        tune_config=tune.TuneConfig(trial_name_creator=_trial_name, trial_dirname_creator=_trial_name),
        run_config=run_config,
    )
    grid = tuner.fit()
    outcomes = {t.tag: TrialOutcome(t, retries=0) for t in trials}
    for result in grid:
        outcome = outcomes[result.config["trial"]["tag"]]
        if result.error is not None:
            error = getattr(result.error, "cause", None) or result.error  # the trial's own exception, not Ray's wrapper
            outcome.error = f"{type(error).__name__}: {error}".strip()
        elif "run_dir" in (result.metrics or {}):
            outcome.run_dir = Path(result.metrics["run_dir"])
        else:
            outcome.error = "the trial reported no run folder"
    for tag, outcome in outcomes.items():
        outcome.retries = tracker.retries.get(tag, 0)
    return [outcomes[t.tag] for t in trials]


# ---------------------------------------------------------------------------- scoring
def score_final_models(outcomes: Sequence[TrialOutcome], episodes: int, seed: int) -> tuple[list[EvalResult], list[str]]:
    """Each finished trial's ``final_model.zip`` scored as a Ray task by ``js10 bench``'s per-job
    function (env kwargs from its config.yml), rows named :attr:`SweepTrial.label`, one pooled row
    per config over its seeds (:func:`js10_env.bench.pool_seeds`); also the failures' messages."""
    from js10_env.bench import BenchJob, _worker, pool_seeds

    jobs: list[tuple[SweepTrial, BenchJob]] = []
    for o in outcomes:
        if o.run_dir is None:
            continue
        config = yaml.safe_load((o.run_dir / "config.yml").read_text()) or {}
        spec = str(o.run_dir / "final_model.zip")
        jobs.append((o.trial, BenchJob(o.trial.env_id, spec, o.trial.label, env_kwargs=dict(config.get("env_kwargs") or {}))))
    results: dict[int, EvalResult] = {}
    failures: list[str] = []

    def done(i: int, r: Any) -> None:
        if isinstance(r, BaseException):
            failures.append(f"{jobs[i][0].tag}: scoring {jobs[i][1].spec} failed: {type(r).__name__}: {r}")
        else:
            results[i] = r

    ray_map(_worker, [("eval", job, episodes, seed) for _, job in jobs], done)
    records = [dataclasses.replace(results[i], policy=jobs[i][0].label) for i in sorted(results)]
    return pool_seeds(records), failures


# ---------------------------------------------------------------------------- the command
@dataclass
class SweepResult:
    """A finished sweep: every trial's outcome, the final models' records, the scoring failures."""

    outcomes: list[TrialOutcome]
    records: list[EvalResult]
    scoring_failures: list[str]

    @property
    def failed(self) -> list[TrialOutcome]:
        return [o for o in self.outcomes if o.run_dir is None]


def run_sweep(
    env_ids: Sequence[str],
    algos: Sequence[str] = ("ppo",),
    seeds: Sequence[int] = (0,),
    set_names: Sequence[str] = (DEFAULT_SET,),
    sets_file: str | Path | None = None,
    run_root: str | Path = "runs/sweep",
    train_kwargs: Mapping[str, Any] | None = None,
    episodes: int = 10,
    eval_seed: int = DEFAULT_SEED,
    address: str | None = None,
    num_cpus: int | None = None,
    cpus_per_trial: float = 1.0,
    max_failures: int = 1,
    name: str | None = None,
    command: str = "js10 sweep",
    trial_fn: Callable[[Mapping[str, Any]], None] | None = None,
) -> SweepResult:
    """Run the grid as Tune trials and score the final models (see the module docstring).
    ``train_kwargs`` go to every :func:`~js10_env.agents.train.train` call (timesteps, n_envs, vec,
    eval_freq, eval_episodes, checkpoint_freq). Every argument is checked before Ray starts."""
    import_ray(tune=True)
    if not (isinstance(episodes, int) and episodes >= 1):
        raise ConfigError(f"--episodes: must be an int >= 1, got {episodes!r}")
    check_first_seed("--eval-seed:", eval_seed)  # the colon: this module's style of message
    if not (isinstance(max_failures, int) and max_failures >= 0):
        raise ConfigError(f"--max-failures: must be an int >= 0, got {max_failures!r}")
    if not cpus_per_trial > 0:
        raise ConfigError(f"--cpus-per-trial: must be > 0, got {cpus_per_trial!r}")
    name = name or datetime.now().strftime("sweep-%Y%m%d-%H%M%S")
    if not _SET_NAME.fullmatch(name):
        raise ConfigError(f"--name: {name!r}: letters, digits, _ . - only")
    _check_train_kwargs(dict(train_kwargs or {}))
    trials = build_grid(env_ids, algos, seeds, set_names, load_sets(sets_file))
    root = Path(run_root).resolve()
    if (root / "_tune" / name).exists():
        raise ConfigError(f"--name: a sweep named {name!r} exists in {root / '_tune'}; give another name (or another --run-root)")
    with ray_session(address, num_cpus) as ray:
        _check_cpus_per_trial(ray, cpus_per_trial)
        outcomes = run_trials(trials, root, name, dict(train_kwargs or {}), max_failures, cpus_per_trial, command, trial_fn)
        records, scoring_failures = score_final_models(outcomes, episodes, eval_seed)
    return SweepResult(outcomes, records, scoring_failures)


def _check_cpus_per_trial(ray: Any, cpus_per_trial: float) -> None:
    """A trial must fit the connected Ray's CPUs, or Tune would wait for it for ever."""
    cpus = float(ray.cluster_resources().get("CPU", 0.0))
    if cpus_per_trial > cpus:
        raise ConfigError(f"--cpus-per-trial: {cpus_per_trial:g} is more than the {cpus:g} CPUs of the Ray instance: no trial could start")


def _check_train_kwargs(kwargs: Mapping[str, Any]) -> None:
    """The per-trial training flags, checked before Ray starts (as :func:`~js10_env.agents.train.train` would)."""
    for flag, key, low in (("--timesteps", "timesteps", 1), ("--n-envs", "n_envs", 1), ("--eval-episodes", "eval_episodes", 1)):
        value = kwargs.get(key)
        if value is not None and not (isinstance(value, int) and value >= low):
            raise ConfigError(f"{flag}: must be an int >= {low}, got {value!r}")
    from js10_env.agents.train import VEC_KINDS

    if kwargs.get("vec") is not None and kwargs["vec"] not in VEC_KINDS:
        raise ConfigError(f"--vec: must be one of {', '.join(VEC_KINDS)}, got {kwargs['vec']!r}")
    for flag, key in (("--eval-freq", "eval_freq"), ("--checkpoint-freq", "checkpoint_freq")):
        value = kwargs.get(key)
        if value is not None and not (isinstance(value, int) and value >= 0):
            raise ConfigError(f"{flag}: must be an int >= 0, got {value!r}")


def print_outcome(result: SweepResult, console: Any = None) -> None:
    """One line per trial (run folder or error, retries), the score tables (stdout), the failures."""
    from rich.console import Console

    from js10_env.evaluation import print_tables

    console = console or Console(stderr=True, soft_wrap=True)
    for o in result.outcomes:
        retried = f" after {o.retries} retr{'y' if o.retries == 1 else 'ies'}" if o.retries else ""
        if o.run_dir is not None:
            console.print(f"{o.trial.tag}: done{retried}: {o.run_dir}", highlight=False, markup=False)
        else:
            console.print(f"{o.trial.tag}: FAILED{retried}: {o.error}", style="red", highlight=False, markup=False)
    if result.records:
        print_tables(result.records, which="primary", console=Console())
    for line in result.scoring_failures:
        console.print(line, style="red", highlight=False, markup=False)


def add_sweep_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``js10 sweep``."""
    from js10_env.agents.train import ALGO_NAMES, DEFAULT_CHECKPOINT_FREQ, DEFAULT_EVAL_EPISODES, DEFAULT_EVAL_FREQ, VEC_KINDS

    p.add_argument("--env", nargs="+", required=True, metavar="ID", help="env ids, e.g. JS10/FreeMotion-v0 JS10/Polishing-v0")
    p.add_argument("--algo", nargs="+", default=["ppo"], type=str.lower, metavar="ALGO", help=f"algorithms ({', '.join(ALGO_NAMES)}; default ppo)")
    p.add_argument("--seeds", nargs="+", type=int, default=[0], metavar="S", help="training seeds (default 0)")
    p.add_argument("--sets", nargs="+", default=[DEFAULT_SET], metavar="NAME", help=f"named hyperparameter sets (default {DEFAULT_SET}: the YAML entry)")
    p.add_argument("--sets-file", type=Path, default=None, metavar="FILE", help=f"the named sets (default agents/hyperparams/{SETS_FILE})")
    p.add_argument("--timesteps", type=int, default=None, metavar="N", help="total env steps of every run (default: the YAML's / set's n_timesteps)")
    p.add_argument("--n-envs", type=int, default=None, metavar="K", help="parallel envs per run (default: the YAML's)")
    p.add_argument("--vec", default=None, choices=VEC_KINDS, help="how each run's training envs run, as js10 train --vec (default auto)")
    p.add_argument("--run-root", type=Path, default=Path("runs/sweep"), metavar="DIR", help="root of the run folders (default runs/sweep)")
    p.add_argument("--eval-freq", type=int, default=DEFAULT_EVAL_FREQ, metavar="N", help=f"as js10 train (default {DEFAULT_EVAL_FREQ})")
    p.add_argument("--eval-episodes", type=int, default=DEFAULT_EVAL_EPISODES, metavar="N", help=f"as js10 train (default {DEFAULT_EVAL_EPISODES})")
    p.add_argument("--checkpoint-freq", type=int, default=DEFAULT_CHECKPOINT_FREQ, metavar="N", help=f"as js10 train (default {DEFAULT_CHECKPOINT_FREQ})")
    p.add_argument("--episodes", type=int, default=10, help="episodes per final model in the score table (default 10)")
    p.add_argument("--eval-seed", type=int, default=DEFAULT_SEED, help=f"first scoring seed (default {DEFAULT_SEED}, as js10 bench)")
    p.add_argument("--address", default=None, metavar="ADDR", help="a Ray cluster's address (HOST:PORT or auto; default: a local Ray on 127.0.0.1)")
    p.add_argument("--num-cpus", type=int, default=None, metavar="N", help="CPUs of the local Ray (default all cores; not with --address)")
    p.add_argument("--cpus-per-trial", type=float, default=1.0, metavar="C", help="CPUs Tune reserves per trial (default 1)")
    p.add_argument("--max-failures", type=int, default=1, metavar="N", help="retries of a failed trial (default 1)")
    p.add_argument("--name", default=None, help="the Tune experiment's name (default sweep-<time>)")
    p.add_argument("--json", type=Path, default=None, metavar="FILE", help="also write the score records here")
    p.set_defaults(handler=sweep_main)


def _command(args: argparse.Namespace) -> str:
    """The ``js10 sweep`` command line of ``args`` (recorded in each run's command.txt)."""
    parts = ["js10", "sweep", "--env", *args.env, "--algo", *args.algo, "--seeds", *map(str, args.seeds), "--sets", *args.sets]
    optional = (("--sets-file", args.sets_file), ("--timesteps", args.timesteps), ("--n-envs", args.n_envs), ("--vec", args.vec))
    for flag, value in (*optional, ("--run-root", args.run_root), ("--eval-freq", args.eval_freq), ("--eval-episodes", args.eval_episodes)):
        if value is not None:
            parts += [flag, str(value)]
    parts += ["--checkpoint-freq", str(args.checkpoint_freq)]
    return shlex.join(parts)


def sweep_main(args: argparse.Namespace) -> int:
    """``js10 sweep``: 0 if every trial and score finished, 1 if some failed, 2 on a bad argument."""
    from js10_env.evaluation import to_json

    keys = ("timesteps", "n_envs", "vec", "eval_freq", "eval_episodes", "checkpoint_freq")
    train_kwargs = {k: getattr(args, k) for k in keys if getattr(args, k) is not None}
    if args.json is not None and args.json.is_dir():
        print(f"js10 sweep: error: --json {args.json}: is a folder; give a file name", file=sys.stderr)
        return 2
    try:
        result = run_sweep(
            args.env, args.algo, args.seeds, args.sets, args.sets_file, args.run_root, train_kwargs, args.episodes, args.eval_seed,
            args.address, args.num_cpus, args.cpus_per_trial, args.max_failures, args.name, _command(args),
        )  # fmt: skip
    except (Js10Error, FileNotFoundError) as exc:
        print(f"js10 sweep: error: {exc}", file=sys.stderr)
        return 2
    print_outcome(result)
    if args.json is not None:
        to_json(result.records, args.json)
    if result.failed or result.scoring_failures:
        print(f"js10 sweep: error: {len(result.failed)} trial(s) and {len(result.scoring_failures)} scoring run(s) failed", file=sys.stderr)
        return 1
    return 0
