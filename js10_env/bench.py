"""The benchmark (main job): every thesis baseline variant (``baseline:<variant>``) and every
shipped learned policy (``shipped:<Task>-v<N>/<stem>``, :mod:`js10_env.shipped`) scored by
:func:`js10_env.evaluation.evaluate` on its task, then one traced episode per baseline variant in
the thesis's exact setting for the figures.

On plants they never saw (the ``-v1`` ids): the best thesis variant of each task and every
shipped ``-v1`` policy on the three evaluation splits (``nominal``, ``randomized``, one ``ood``
row per plant outside the training ranges; :func:`js10_env.evaluation.split_rows`), with a
verdict per split: beat it on nominal and randomized, no worse than it on every OOD plant.

Writes into ``--out`` (default ``results/``): ``results.json`` (a list of eval records, each with
its ``split`` and ``plant``), ``results.md`` (every metric), ``summary.md`` (the primary metrics
and the verdicts), ``thesis_setting.json`` (the traced runs' records), ``traces/<variant>.npz``
(redrawn by ``js10 plot``) and the figures (PNG). ``--readme README.md`` replaces the text
between ``<!-- js10-bench:start -->`` and ``<!-- js10-bench:end -->`` in that file with
summary.md, so the README's table is regenerated, never typed in::

    js10 bench                       # 10 episodes per policy, results/ and figures
    js10 bench --readme README.md    # and regenerate the README table
    js10 bench --only singular-escape --episodes 1 --no-plots
    js10 bench --only shipped:Polishing-v0/ppo_seed0 freemotion-3dof --episodes 2

``--only`` takes the names ``js10 list`` prints (with or without the ``baseline:`` / ``shipped:``
prefix), a learned policy's ``<folder>/<stem>`` or its path.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from js10_env.errors import ConfigError, Js10Error
from js10_env.evaluation import DEFAULT_SEED, EvalResult, check_first_seed, episode_line, evaluate, markdown_table, model_metadata, print_tables, to_json

README_START = "<!-- js10-bench:start -->"
README_END = "<!-- js10-bench:end -->"


class BenchError(Js10Error):
    """Some benchmark runs failed; ``failures`` names them, ``records`` holds the others."""

    def __init__(self, message: str, failures: Sequence[str], records: Sequence[EvalResult] = ()) -> None:
        super().__init__(message)
        self.failures = list(failures)
        self.records = list(records)


@dataclass(frozen=True)
class BenchJob:
    """One row of the benchmark: a policy spec on an env id, and its trace name (baselines only)."""

    env_id: str
    spec: str
    name: str
    trace: bool = False
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    aliases: tuple[str, ...] = ()
    """Other names ``--only`` knows it by."""
    split: str = ""
    """The evaluation split of a ``-v1`` row (``nominal``, ``randomized``, ``ood``), else ""."""
    plant: str = ""
    """The OOD plant of an ``ood`` row, else ""."""

    @property
    def key(self) -> tuple[str, str, str, str]:
        return (self.env_id, self.spec, self.split, self.plant)


def default_policies_dir() -> Path:
    """The shipped policies' folder (``policies/`` of the installed :mod:`js10_env.agents`)."""
    from js10_env.shipped import policies_dir

    return policies_dir()


def _display_path(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def discover_policies(policies_dir: Path | None = None) -> list[BenchJob]:
    """Learned policies ``<dir>/<folder>/<stem>.zip`` (env id from ``<stem>.json`` or the folder):
    the shipped ones (default dir) as ``shipped:<Task>-v<N>/<stem>``, those of another
    ``policies_dir`` by path; each job is named ``<folder>/<stem>``."""
    import warnings

    from js10_env.shipped import shipped_policies

    default = default_policies_dir()
    root = Path(policies_dir) if policies_dir is not None else default
    shipped = root.resolve() == default.resolve()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        found = shipped_policies(root)
    for w in caught:
        print(f"js10 bench: {w.message}", file=sys.stderr)
    jobs = []
    for p in found.values():
        shown = _display_path(p.path)
        spec = p.spec if shipped else shown
        aliases = (p.name, shown) if shipped else (p.name,)
        jobs.append(BenchJob(p.env_id, spec, f"{p.path.parent.name}/{p.path.stem}", aliases=aliases))
    return jobs


def bench_jobs(only: Sequence[str] | None = None, policies_dir: Path | None = None, learned: bool = True) -> list[BenchJob]:
    """Every baseline variant (traced) and shipped policy; ``only`` keeps the names given
    (variant names with or without ``baseline:``, ``shipped:<Task>-v<N>/<stem>`` with or without
    the prefix, ``<folder>/<stem>`` of a learned policy, or its path). Unknown names raise."""
    from js10_env.baselines import BASELINES, ServoVariant
    from js10_env.registration import ENV_IDS, RANDOMIZED_IDS, V0_IDS

    # the thesis variants on their v0 id, traced; the servo tier runs on the v1 splits only (split_jobs)
    jobs = [BenchJob(v.env_id, f"baseline:{v.name}", v.name, trace=True) for v in BASELINES.values() if not isinstance(v, ServoVariant)]
    found = discover_policies(policies_dir) if learned else []
    jobs += [j for j in found if j.env_id in V0_IDS]
    jobs += split_jobs([j for j in found if j.env_id in RANDOMIZED_IDS])
    order = {e: i for i, e in enumerate(ENV_IDS)}
    jobs.sort(key=lambda j: (order.get(j.env_id, len(order)), not j.spec.startswith("baseline:")))
    if only:
        keys = {a: j for j in jobs for a in j.aliases} | {j.name: j for j in jobs} | {j.spec: j for j in jobs}
        unknown = [o for o in only if o not in keys]
        if unknown:
            raise ConfigError(f"--only: unknown name(s) {unknown}; known: {', '.join(j.spec for j in jobs)}")
        wanted = {keys[o].spec for o in only}
        jobs = [j for j in jobs if j.spec in wanted]
    return jobs


def split_jobs(learned: Sequence[BenchJob]) -> list[BenchJob]:
    """The ``-v1`` rows: on every v1 id, the best thesis variant (and the scripted variant
    beyond the thesis that is also compared), the servo tier's variant where the task has one,
    and each learned ``-v1`` policy, on every row of the three evaluation splits
    (:func:`~js10_env.evaluation.split_rows`)."""
    from js10_env.evaluation import split_rows
    from js10_env.randomization import SPLITS
    from js10_env.registration import RANDOMIZED_IDS

    jobs = []
    for env_id in RANDOMIZED_IDS:
        v0 = _v0_id(env_id)
        task = env_id.split("/", 1)[1].rsplit("-", 1)[0]
        specs = [(BEAT_CRITERIA[v0][0], BEAT_CRITERIA[v0][0].split(":", 1)[1], ())]
        if v0 in ALSO_COMPARED:
            specs.append((ALSO_COMPARED[v0], ALSO_COMPARED[v0].split(":", 1)[1], ()))
        servo = _servo_spec(env_id)
        if servo is not None:
            specs.append((servo, servo.split(":", 1)[1], ()))
        specs += [(j.spec, j.name, j.aliases) for j in learned if j.env_id == env_id]
        for spec, name, aliases in specs:
            for split in SPLITS:
                for plant, kwargs in split_rows(split, task):
                    jobs.append(BenchJob(env_id, spec, name, env_kwargs=kwargs, aliases=aliases, split=split, plant=plant))
    return jobs


def _servo_spec(env_id: str) -> str | None:
    """``baseline:<name>`` of the servo tier's variant of ``env_id``'s task, or None."""
    from js10_env.baselines import servo_variant_for

    variant = servo_variant_for(env_id)
    return None if variant is None else f"baseline:{variant.name}"


def _v0_id(env_id: str) -> str:
    """The v0 id of ``env_id``'s task (the criteria and primary metrics are per task)."""
    return env_id.rsplit("-", 1)[0] + "-v0"


def replace_readme_section(readme: str | Path, content: str) -> None:
    """Replace the text between the bench markers in ``readme`` with ``content``; ConfigError
    (naming the file) if a marker is missing or they are out of order."""
    path = Path(readme)
    if not path.is_file():
        raise ConfigError(f"--readme {str(path)!r}: no such file")
    text = path.read_text()
    check_readme_markers(path, text)
    start = text.index(README_START) + len(README_START)
    end = text.index(README_END, start)
    path.write_text(text[:start] + "\n" + content.strip("\n") + "\n" + text[end:])


def check_readme_markers(readme: str | Path, text: str | None = None) -> None:
    """Raise ConfigError unless ``readme`` holds the start marker followed by the end marker."""
    path = Path(readme)
    if text is None:
        if not path.is_file():
            raise ConfigError(f"--readme {str(path)!r}: no such file")
        text = path.read_text()
    i, j = text.find(README_START), text.find(README_END)
    if i < 0 or j < 0 or j < i:
        missing = [m for m, k in ((README_START, i), (README_END, j)) if k < 0] or ["(end marker before start marker)"]
        raise ConfigError(
            f"--readme {str(path)!r}: the markers {README_START} and {README_END} must both be in the file, in that order; missing: {' '.join(missing)}"
        )


def _run_job(job: BenchJob, episodes: int, seed: int, log: Callable[[str], None] | None) -> EvalResult:
    def progress(i: int, n: int, m: dict[str, float]) -> None:
        if log is not None:
            log(episode_line(job.spec, i, n, m, job.env_id))

    record = evaluate(job.env_id, job.spec, episodes, seed, job.env_kwargs or None, progress=progress)
    record.split, record.plant = job.split, job.plant
    return record


def _run_trace(job: BenchJob, seed: int) -> EvalResult:
    return evaluate(job.env_id, job.spec, 1, seed, {**job.env_kwargs, "thesis_setting": True}, record_trace=True)


def _worker(kind: str, job: BenchJob, episodes: int, seed: int) -> EvalResult:
    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    return _run_job(job, episodes, seed, log) if kind == "eval" else _run_trace(job, seed)


def pool_seeds(records: Sequence[EvalResult]) -> list[EvalResult]:
    """Add, after the rows of each learned policy trained with several seeds (names ending in
    ``_seed<S>``), one pooled row (:func:`pooled_record`)."""
    import re

    out: list[EvalResult] = []
    groups: dict[tuple[str, str], list[EvalResult]] = {}
    for r in records:
        match = re.match(r"(.*)_seed\d+(\.zip)?$", r.policy)
        key = (r.env_id, match.group(1)) if match and not r.policy.startswith("baseline:") else None
        out.append(r)
        if key is None:
            continue
        groups.setdefault(key, []).append(r)
        members = groups[key]
        later = [x for x in records[records.index(r) + 1 :] if x.env_id == r.env_id and re.match(re.escape(key[1]) + r"_seed\d+(\.zip)?$", x.policy)]
        if later or len(members) < 2:
            continue
        out.append(pooled_record(f"{key[1]} ({len(members)} seeds pooled)", members))
    return out


def pooled_record(name: str, members: Sequence[EvalResult]) -> EvalResult:
    """One row for the training seeds ``members`` of a policy.

    Where they ran the same evaluation episodes (the same first seed and count: the same plants and
    task draws, as in the bench), those episodes are the independent units, and each seed's value
    of one episode is not: the seeds' values move together over the plants. So each episode's
    value is the mean over the seeds (undefined if any seed's is), and the interval is over the
    episodes (n = the episode count): a cluster-robust interval, with the plant as the cluster.
    Counting the seeds' values as independent episodes would narrow the interval by about the
    square root of the seed count without any new plant. Members that ran different episodes are
    independent, and their episodes are pooled as they are."""
    from js10_env.evaluation import aggregate

    names = sorted({n for m in members for n in m.per_episode})
    shared = len({(m.seed, m.episodes) for m in members}) == 1
    if shared:
        episodes = members[0].episodes
        per_episode = {n: _seed_means([m.per_episode.get(n, [math.nan] * episodes) for m in members]) for n in names}
    else:
        episodes = sum(m.episodes for m in members)
        per_episode = {n: [v for m in members for v in m.per_episode.get(n, [math.nan] * m.episodes)] for n in names}
    total = sum(m.episodes for m in members)
    return EvalResult(
        env_id=members[0].env_id,
        policy=name,
        episodes=episodes,
        seed=members[0].seed,
        env_kwargs=members[0].env_kwargs,
        metrics={n: aggregate(v) for n, v in per_episode.items()},
        per_episode=per_episode,
        success_rate=sum(m.success_rate * m.episodes for m in members) / total,
        wall_time_s=sum(m.wall_time_s for m in members),
    )


def _seed_means(values: Sequence[Sequence[float]]) -> list[float]:
    """Per episode, the mean of the seeds' values (in seed order); NaN if any seed's is NaN."""
    return [math.fsum(column) / len(column) if not any(math.isnan(v) for v in column) else math.nan for column in zip(*values, strict=True)]


def pool_by_row(records: Sequence[EvalResult]) -> list[EvalResult]:
    """:func:`pool_seeds` within each (split, plant) row group, order kept."""
    groups: dict[tuple[str, str], list[EvalResult]] = {}
    for r in records:
        groups.setdefault((r.split, r.plant), []).append(r)
    out: list[EvalResult] = []
    for (split, plant), members in groups.items():
        for r in pool_seeds(members):
            r.split, r.plant = split, plant
            out.append(r)
    return out


#: The best thesis variant each learned policy must beat, and the issue's criteria:
#: (metric, rule) with rule "lower" (95 % intervals do not overlap, learned below), "not_higher"
#: (learned mean within or below the baseline's interval), "no_later" (learned mean <= baseline
#: mean), "at_least" (learned mean >= baseline mean), "zero" (learned mean == 0).
BEAT_CRITERIA: dict[str, tuple[str, tuple[tuple[str, str], ...]]] = {
    "JS10/FreeMotion-v0": ("baseline:freemotion-3dof", (("position_rmse_mm", "lower"),)),
    "JS10/SingularApproach-v0": ("baseline:singular-escape", (("settled", "at_least"), ("settling_time_s", "lower"), ("peak_torque_Nm", "lower"))),
    "JS10/ObstacleCircling-v0": (
        "baseline:obstacle-on-thesis-literal",
        (("position_rmse_mm", "lower"), ("collision_count", "zero"), ("min_clearance_mm", "at_least")),
    ),
    "JS10/Polishing-v0": (
        "baseline:polishing-eq4.19",
        (("impact_peak_N", "lower"), ("time_to_contact_s", "no_later"), ("force_rmse_N", "lower"), ("path_rmse_mm", "not_higher")),
    ),
}


def _criterion_met(rule: str, learned: dict[str, float], base: dict[str, float]) -> bool:
    if rule == "lower":
        return learned["ci95_high"] < base["ci95_low"]
    if rule == "not_higher":
        return learned["mean"] <= base["ci95_high"]
    if rule == "no_later":
        return learned["mean"] <= base["mean"]
    if rule == "at_least":
        return learned["mean"] >= base["mean"]
    if rule == "zero":
        return learned["mean"] == 0.0
    raise ValueError(f"unknown rule {rule!r}")


#: Scripted variants that a learned policy is also compared with (information rows of the verdict
#: table; the variant above decides the verdict, as the issue asks): ObstacleCircling's beyond the
#: thesis, and Polishing's eq. 4.16 as printed, which holds the force 4-5x better than the
#: comparator but touches 0.2 s later (so neither is the better on every criterion).
ALSO_COMPARED: dict[str, str] = {
    "JS10/ObstacleCircling-v0": "baseline:obstacle-on-joint-limits",
    "JS10/Polishing-v0": "baseline:polishing-eq4.16-printed",
}


def verdict_markdown(records: Sequence[EvalResult]) -> str:
    """Per task: does the learned policy (pooled over its seeds when there are several) beat the
    best thesis variant on the issue's criteria? Computed from the records, never typed in."""
    lines: list[str] = []
    comparisons = [(env_id, spec, criteria, False) for env_id, (spec, criteria) in BEAT_CRITERIA.items()]
    comparisons += [(env_id, spec, BEAT_CRITERIA[env_id][1], True) for env_id, spec in ALSO_COMPARED.items()]
    for env_id, base_spec, criteria, extra in comparisons:
        base = next((r for r in records if r.env_id == env_id and r.policy == base_spec), None)
        learned = [r for r in records if r.env_id == env_id and not r.policy.startswith("baseline:")]
        pooled = [r for r in learned if r.policy.endswith("seeds pooled)")]
        candidates = pooled or learned
        if base is None or not candidates:
            continue
        for r in candidates:
            cells, status = _row_cells(r, base, criteria, ood=False)
            ok = status == "yes"
            outcome = f"**{'beats it' if ok else 'does not beat it'}**"
            if extra:  # another scripted variant: information, not the verdict
                outcome = f"(information) {'better' if ok else 'not better'}"
            lines.append(f"| {env_id} | `{r.policy}` vs `{base_spec}` | {'; '.join(cells)} | {outcome} |")
    if not lines:
        return ""
    head = "| task | learned vs best thesis variant | criteria (learned vs baseline mean) | verdict |\n|---|---|---|---|\n"
    return "#### Does the learned policy beat the thesis controller?\n\n" + head + "\n".join(lines) + "\n"


def _policy_file(spec: str) -> Path | None:
    """The model file of a learned policy's spec (shipped name or path), None for anything else."""
    from js10_env.shipped import PREFIX, shipped_policies

    if spec.startswith(PREFIX):
        found = shipped_policies().get(spec[len(PREFIX) :])
        return found.path if found is not None else None
    path = Path(spec)
    return path if path.suffix == ".zip" and path.is_file() else None


def learned_markdown(records: Sequence[EvalResult]) -> str:
    """How each shipped learned policy was made, from its ``.json`` (never typed in)."""
    rows = []
    for r in records:
        path = None if r.policy.startswith("baseline:") else _policy_file(r.policy)
        if path is None:
            continue
        meta = model_metadata(path)
        wall = meta.get("wall_time_s")
        rows.append(
            f"| `{r.policy}` | {meta.get('algo', '?')} | {meta.get('seed', '?')} | {meta.get('timesteps', '?')} | "
            f"{(wall / 60.0) if isinstance(wall, int | float) else float('nan'):.1f} | `{meta.get('command', '')}` |"
        )
    if not rows:
        return ""
    head = "| policy | algo | training seed | env steps | wall time (min) | command |\n|---|---|---|---|---|---|\n"
    return "#### How the learned policies were trained\n\n" + head + "\n".join(rows) + "\n"


def _no_worse(metric: str, rule: str, learned: dict[str, float], base: dict[str, float]) -> bool:
    """The OOD criterion: the learned mean no worse than the baseline's by more than the larger
    of 10 % of it and the metric's absolute tolerance (:data:`OOD_TOLERANCE`)."""
    tol = max(0.1 * abs(base["mean"]), next((t for suffix, t in OOD_TOLERANCE if metric.endswith(suffix)), 0.0))
    if rule == "at_least":  # higher is better
        return learned["mean"] >= base["mean"] - tol
    if rule == "zero":  # a count: no more than the baseline's
        return learned["mean"] <= base["mean"]
    return learned["mean"] <= base["mean"] + tol


#: Absolute tolerances of the OOD criterion by metric-name suffix (the issue's: 0.05 mm tracking,
#: 0.02 s time, 2 N impact, 0.1 N force RMSE, 10 N m torque).
OOD_TOLERANCE: tuple[tuple[str, float], ...] = (("_mm", 0.05), ("_s", 0.02), ("impact_peak_N", 2.0), ("force_rmse_N", 0.1), ("_Nm", 10.0))


NO_BASELINE_VALUE = "the baseline has none: undefined in all its episodes"
"""What an OOD cell says where the baseline's metric is undefined in every episode (Polishing on
``high_friction``: the thesis controller never touches the workpiece) and the learned policy's is not."""


def _row_cells(r: EvalResult, base: EvalResult, criteria: Sequence[tuple[str, str]], ood: bool) -> tuple[list[str], str]:
    """One verdict row's cells and its status: ``yes`` (every criterion holds), ``n/a`` (none
    fails, but some have no baseline value to compare with, :data:`NO_BASELINE_VALUE`) or ``no``."""
    cells, failed, incomparable = [], False, False
    for metric, rule in criteria:
        lm, bm = r.metrics.get(metric), base.metrics.get(metric)
        learned_everywhere = bool(lm) and int(lm.get("n", r.episodes)) == r.episodes  # defined in every episode
        if ood and learned_everywhere and bm and math.isnan(float(bm.get("mean", math.nan))):
            cells.append(f"{metric}: {lm['mean']:.4g} vs none ({NO_BASELINE_VALUE})")
            incomparable = True
            continue
        if not lm or not bm or any(math.isnan(float(lm.get(k, math.nan))) for k in ("mean", "ci95_low", "ci95_high")):
            cells.append(f"{metric}: n/a")
            failed = True
            continue
        defined = int(lm.get("n", r.episodes))
        if defined < r.episodes:  # e.g. no contact in some episodes: the criterion is not met
            cells.append(f"{metric}: defined in {defined} of {r.episodes} episodes NO")
            failed = True
            continue
        met = _no_worse(metric, rule, lm, bm) if ood else _criterion_met(rule, lm, bm)
        failed |= not met
        shown = "no worse" if ood else rule.replace("_", " ")
        cells.append(f"{metric} ({shown}): {lm['mean']:.4g} vs {bm['mean']:.4g} {'yes' if met else 'NO'}")
    if ood:
        ended, base_ended = r.metrics.get("terminated", {}).get("mean", 0.0), base.metrics.get("terminated", {}).get("mean", 0.0)
        early = ended > 0 and base_ended == 0
        failed |= early
        cells.append(f"ended early: {ended:.2g} vs {base_ended:.2g} {'NO' if early else 'yes'}")
    return cells, "no" if failed else "n/a" if incomparable else "yes"


AGAINST = ("thesis", "servo")
"""What the -v1 verdicts compare a learned policy with: the best thesis variant (the issue's
verdict) or the servo tier's variant of its task (what the learned residual adds)."""


def _comparator(env_id: str, against: str) -> str | None:
    if against not in AGAINST:
        raise ConfigError(f"against must be one of {list(AGAINST)}, got {against!r}")
    return BEAT_CRITERIA[_v0_id(env_id)][0] if against == "thesis" else _servo_spec(env_id)


def _has_rows(records: Sequence[EvalResult], env_id: str, against: str) -> bool:
    """Whether ``env_id`` gets rows in the -v1 verdict tables against ``against``: any of its
    records (thesis), its servo variant's (servo)."""
    base_spec = _comparator(env_id, against)
    return base_spec is not None and any(r.env_id == env_id and (against == "thesis" or r.policy == base_spec) for r in records)


def split_verdicts(records: Sequence[EvalResult], against: str = "thesis") -> list[tuple[str, str, str, str, str]]:
    """(env id, split, plant, row text, status) per v1 task and split row with a learned policy,
    against the best thesis variant or (``against="servo"``) the servo tier, on the same criteria;
    status as :func:`_row_cells`'s. A task with no comparator of that kind has no rows."""
    from js10_env.randomization import SPLITS
    from js10_env.registration import RANDOMIZED_IDS

    out = []
    for env_id in RANDOMIZED_IDS:
        base_spec, criteria = _comparator(env_id, against), BEAT_CRITERIA[_v0_id(env_id)][1]
        if base_spec is None:
            continue
        rows = [r for r in records if r.env_id == env_id]
        for split in SPLITS:
            for plant in dict.fromkeys(r.plant for r in rows if r.split == split):
                group = [r for r in rows if r.split == split and r.plant == plant]
                base = next((r for r in group if r.policy == base_spec), None)
                learned = [r for r in group if not r.policy.startswith("baseline:")]
                candidates = [r for r in learned if r.policy.endswith("seeds pooled)")] or learned
                for r in candidates if base is not None else []:
                    cells, status = _row_cells(r, base, criteria, split == "ood")
                    out.append((env_id, split, plant, f"`{r.policy}` vs `{base_spec}`: {'; '.join(cells)}", status))
    return out


def _verdict_word(ood: bool, status: str, bold_fail: bool) -> str:
    if status == "n/a":
        return "not comparable"
    if ood:
        return "no worse" if status == "yes" else "**worse**"
    return "**beats it**" if status == "yes" else ("**does not beat it**" if bold_fail else "does not beat it")


_MATRIX_TEXT = {
    "thesis": (
        "The -v1 and -v2 verdicts per split: the nominal plant, new randomized draws, plants outside the training ranges",
        "Learned -v1 and -v2 policies (pooled over their seeds as above) against the best thesis variant: on `nominal` and `randomized` the "
        "v0 criteria; on each OOD plant, no worse by more than max(10 %, 0.05 mm / 0.02 s / 2 N / 0.1 N / 10 N m) (a collision count: no more) and no "
        'early end where it finishes; "not comparable" where the baseline has no value to compare with (it never touches the '
        "workpiece) and nothing else fails. The criteria behind each cell and the score tables per split: `results/results.md`.",
    ),
    "servo": (
        "What the learning adds: the -v1 and -v2 policies against the servo alone",
        "The same criteria against the servo tier ({servos}): "
        "each task's shipped -v1 (-v2) settings, thesis gains and integral servo included, with the policy's residual at zero. "
        "Information beside the verdicts above, not a verdict of the issue.",
    ),
}


_VERDICT_TEXT = {
    "thesis": ("best thesis variant", "The -v1 and -v2 verdicts per split"),
    "servo": ("servo alone", "The -v1 and -v2 policies against the servo alone (information)"),
}
"""results.md's verdict table per comparator: (what the learned policy is compared with, title)."""


def split_matrix_markdown(records: Sequence[EvalResult], against: str = "thesis") -> str:
    """The -v1 verdicts in one table: a row per task, a column per split row (nominal,
    randomized, each OOD plant); every cell from :func:`split_verdicts` against ``against``
    (results.md has the criteria behind each cell and the score tables)."""
    from js10_env.randomization import OOD_PLANTS
    from js10_env.registration import RANDOMIZED_IDS

    verdicts = split_verdicts(records, against)
    if not any(r.split for r in records):
        return ""
    columns = [("nominal", ""), ("randomized", ""), *(("ood", p) for p in OOD_PLANTS)]
    head = "| task | " + " | ".join(p or s for s, p in columns) + " |\n|---|" + "---|" * len(columns) + "\n"
    lines = []
    for env_id in RANDOMIZED_IDS:
        if not _has_rows(records, env_id, against):
            continue
        cells = []
        for split, plant in columns:
            found = [status for e, s, p, _, status in verdicts if (e, s, p) == (env_id, split, plant)]
            cells.append("—" if not found else _verdict_word(split == "ood", found[0], bold_fail=split == "ood"))
        if not any(r.env_id == env_id and not r.policy.startswith("baseline:") for r in records):
            cells = ["no learned policy"] + [""] * (len(columns) - 1)
        lines.append(f"| {env_id} | " + " | ".join(cells) + " |")
    if not lines:
        return ""
    title, note = _MATRIX_TEXT[against]
    servos = ", ".join(f"`{spec}`" for spec in dict.fromkeys(_servo_spec(e) for e in RANDOMIZED_IDS) if spec is not None)
    return f"#### {title}\n\n" + note.format(servos=servos) + "\n\n" + head + "\n".join(lines) + "\n"


def split_verdict_markdown(records: Sequence[EvalResult], against: str = "thesis") -> str:
    """Per v1 task and split (and OOD plant): does the learned v1 policy (pooled over its seeds)
    beat the best thesis variant, or the servo tier (``against``) (nominal, randomized: the v0
    criteria) or stay no worse than it (ood)? The rows of :func:`split_verdicts`; a task without a
    learned v1 policy says so."""
    from js10_env.registration import RANDOMIZED_IDS

    verdicts = split_verdicts(records, against)
    lines: list[str] = []
    for env_id in RANDOMIZED_IDS:
        if not _has_rows(records, env_id, against):
            continue
        if not any(r.env_id == env_id and not r.policy.startswith("baseline:") for r in records):
            lines.append(f"| {env_id} | all | no learned policy shipped | **not shown** |")
            continue
        for e, split, plant, text, status in verdicts:
            if e != env_id:
                continue
            verdict = _verdict_word(split == "ood", status, bold_fail=True)
            where = f"{split}" + (f" `{plant}`" if plant else "")
            lines.append(f"| {env_id} | {where} | {text} | {verdict} |")
    if not lines:
        return ""
    versus, title = _VERDICT_TEXT[against]
    head = f"| task | split | learned vs {versus} (learned vs baseline mean) | verdict |\n|---|---|---|---|\n"
    return f"#### {title}\n\n" + head + "\n".join(lines) + "\n"


def splits_markdown(records: Sequence[EvalResult], which: str = "primary") -> str:
    """The -v1 score tables: one per split and task; the OOD table has a row per policy and plant."""
    from js10_env.randomization import SPLITS

    out: list[str] = []
    for split in SPLITS:
        recs = [r for r in records if r.split == split]
        if not recs:
            continue
        if split == "ood":
            recs = [dataclasses.replace(r, policy=f"{r.policy} @ {r.plant}") for r in recs]
        title = {"nominal": "the fixed default plant", "randomized": "a new plant per episode", "ood": "plants outside the training ranges"}[split]
        out.append(markdown_table(recs, which=which, heading_level=4, title_suffix=f", split `{split}` ({title})", notes=False).rstrip())
    return "\n\n".join(out) + "\n" if out else ""


def summary_markdown(records: Sequence[EvalResult], command: str, split_records: Sequence[EvalResult] = ()) -> str:
    """The README's score block: the primary metrics per task, the verdicts (v0 and per v1
    split), how the learned policies were trained; results.md has every metric."""
    lines = [
        f"Generated by `{command}` (do not edit by hand: rerun it); every metric in `results/results.md`. "
        "Cells are mean [95 % Student-t CI of the mean] over the same evaluation seeds; a pooled row's values are, per "
        "evaluation episode, its seeds' mean (the seeds ran the same plants, so the interval's n is the episode count).",
        "",
        markdown_table(records, which="primary", heading_level=4, notes=False).rstrip(),
    ]
    trained = [*records, *(r for r in split_records if r.split == "randomized")]
    parts = (verdict_markdown(records), split_matrix_markdown(split_records), split_matrix_markdown(split_records, "servo"), learned_markdown(trained))
    for part in parts:
        if part:
            lines += ["", part.rstrip()]
    return "\n".join(lines) + "\n"


def results_markdown(
    records: Sequence[EvalResult], command: str, figures: Sequence[Path] = (), thesis: Sequence[EvalResult] = (), split_records: Sequence[EvalResult] = ()
) -> str:
    """results.md: a note on how it was made, the score tables, the v1 splits, the thesis-setting runs, the figure list."""
    lines = [
        f"Generated by `{command}` (do not edit by hand: rerun it). Each policy runs on its own task's "
        "randomized setting on the same evaluation seeds; cells are mean [95 % Student-t CI of the mean]; a pooled row's "
        "values are, per evaluation episode, its seeds' mean (n: the episode count); "
        "`(n=k)` marks metrics that are undefined in some episodes (e.g. no contact). "
        "`success` is the env's `is_success` at the last step; `terminated` the fraction of episodes ended early.",
        "",
        markdown_table(records, heading_level=4).rstrip(),
    ]
    verdict = verdict_markdown(records)
    if verdict:
        lines += ["", verdict.rstrip()]
    learned = learned_markdown([*records, *(r for r in split_records if r.split == "randomized")])
    if learned:
        lines += ["", learned.rstrip()]
    for part in (splits_markdown(split_records, which="all"), split_verdict_markdown(split_records), split_verdict_markdown(split_records, "servo")):
        if part:
            lines += ["", part.rstrip()]
    if thesis:
        lines += [
            "",
            f"**The thesis's exact setting** (`thesis_setting=True`, one episode, seed {thesis[0].seed}; the runs the figures show):",
            "",
            markdown_table(thesis, which="primary", heading_level=4, title_suffix=", thesis setting", notes=False).rstrip(),
        ]
    if figures:
        lines += ["", "Figures (redraw with `js10 plot`): " + ", ".join(f"`{_display_path(Path(f))}`" for f in figures) + "."]
    return "\n".join(lines) + "\n"


def run_bench(
    episodes: int = 10,
    seed: int = DEFAULT_SEED,
    out: str | Path = "results",
    only: Sequence[str] | None = None,
    plots: bool = True,
    readme: str | Path | None = None,
    traces: bool = True,
    learned: bool = True,
    policies_dir: Path | None = None,
    workers: int = 1,
    command: str = "js10 bench",
    console: Any = None,
    use_ray: bool = False,
    ray_address: str | None = None,
) -> list[EvalResult]:
    """Run the benchmark and write its outputs (see the module docstring); returns the records.

    ``use_ray``: the jobs run as Ray tasks (:func:`js10_env.sweep.ray_map`) on the cluster at
    ``ray_address`` or a local Ray on 127.0.0.1 (``workers`` > 1: its CPUs), with the records
    of the serial run."""
    from rich.console import Console

    if not (isinstance(episodes, int) and episodes >= 1):
        raise ConfigError(f"--episodes must be an int >= 1, got {episodes!r}")
    if not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"--workers must be an int >= 1, got {workers!r}")
    check_first_seed("--seed", seed)
    if ray_address is not None and not use_ray:
        raise ConfigError(f"--address {ray_address}: needs --ray")
    if use_ray:
        from js10_env.sweep import import_ray

        import_ray("--ray")  # fail before minutes of simulation, not after
    if readme is not None:
        check_readme_markers(readme)  # fail before minutes of simulation, not after
    console = console or Console(stderr=True, soft_wrap=True)
    out = Path(out)
    jobs = bench_jobs(only, policies_dir, learned)
    if not jobs:
        raise ConfigError("nothing to benchmark: no baseline variants and no shipped policies")
    console.print(f"js10 bench: {len(jobs)} policies x {episodes} episodes (seeds {seed}..{seed + episodes - 1}), out {out}/", highlight=False)
    t0 = time.perf_counter()
    tasks: list[tuple[str, BenchJob]] = [("eval", j) for j in jobs] + [("trace", j) for j in jobs if j.trace and traces]
    results: dict[tuple[str, str], EvalResult] = {}
    failures: list[str] = []

    def done(kind: str, job: BenchJob, r: EvalResult | BaseException, k: int) -> None:
        what = f"{episodes} episodes" if kind == "eval" else "thesis-setting traced episode"
        if isinstance(r, BaseException):
            failures.append(f"{job.spec} ({what}): {type(r).__name__}: {r}")
            console.print(f"[{k}/{len(tasks)}] {job.spec}: {what} FAILED: {type(r).__name__}: {r}", style="red", highlight=False)
            return
        console.print(f"[{k}/{len(tasks)}] {job.spec}: {what} in {r.wall_time_s:.1f} s", highlight=False)
        results[(kind, job.key)] = r

    _dispatch(tasks, episodes, seed, workers, use_ray, ray_address, done, console)
    records = pool_by_row([results[("eval", j.key)] for j in jobs if ("eval", j.key) in results])
    if not records:
        raise BenchError("every policy failed:\n  " + "\n  ".join(failures), failures)
    traced = [(j, results[("trace", j.key)]) for j in jobs if ("trace", j.key) in results]
    figures = _write_outputs(out, records, traced, seed, plots, command, readme, console)
    print_tables([r for r in records if not r.split], which="primary", console=Console())
    if readme is not None:
        console.print(f"updated {readme} between {README_START} and {README_END}", highlight=False)
    wrote = f"{out}/results.json, results.md, summary.md" + (f", {len(figures)} figures" if figures else "")
    console.print(f"js10 bench: done in {time.perf_counter() - t0:.0f} s; wrote {wrote}", highlight=False)
    if failures:
        raise BenchError(f"{len(failures)} run(s) failed (the others' results were written):\n  " + "\n  ".join(failures), failures, records)
    return records


def _dispatch(
    tasks: Sequence[tuple[str, BenchJob]], episodes: int, seed: int, workers: int, use_ray: bool, ray_address: str | None,
    done: Callable[[str, BenchJob, Any, int], None], console: Any,
) -> None:  # fmt: skip
    """Run the bench's tasks in this process (``workers`` 1), a spawn process pool, or as Ray tasks;
    ``done(kind, job, record or exception, k)`` is called for each as it ends."""
    if use_ray:
        from js10_env.sweep import ray_map, ray_session

        ended = iter(range(1, len(tasks) + 1))
        with ray_session(ray_address, workers if workers > 1 else None, flag="--address", cpus_flag="--workers"):
            ray_map(_worker, [(kind, job, episodes, seed) for kind, job in tasks], lambda i, r: done(*tasks[i], r, next(ended)))
    elif workers == 1:
        for k, (kind, job) in enumerate(tasks, 1):
            try:
                r = _run_job(job, episodes, seed, lambda s: console.print("  " + s, highlight=False)) if kind == "eval" else _run_trace(job, seed)
            except Exception as exc:  # noqa: BLE001 - one broken policy must not lose the others' results
                r = exc
            done(kind, job, r, k)
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
            futures = {pool.submit(_worker, kind, job, episodes, seed): (kind, job) for kind, job in tasks}
            for k, fut in enumerate(as_completed(futures), 1):
                kind, job = futures[fut]
                exc = fut.exception()
                done(kind, job, exc if exc is not None else fut.result(), k)


def _write_outputs(
    out: Path, records: Sequence[EvalResult], traced: Sequence[tuple[BenchJob, EvalResult]], seed: int, plots: bool, command: str,
    readme: str | Path | None, console: Any,
) -> list[Path]:  # fmt: skip
    """results.json, thesis_setting.json and the traces, the figures, the Markdown; the figures written."""
    from js10_env.plots import make_all_figures, save_trace

    out.mkdir(parents=True, exist_ok=True)
    to_json(records, out / "results.json")
    if traced:
        to_json([r for _, r in traced], out / "thesis_setting.json")
        for job, r in traced:
            if r.traces:
                meta = {"variant": job.name, "env_id": job.env_id, "policy": job.spec, "env_kwargs": r.env_kwargs, "seed": seed}
                save_trace(out / "traces" / f"{job.name}.npz", r.traces[0], meta)
            else:
                console.print(f"  {job.spec}: the env returned no trace (record_trace unsupported?)", highlight=False)
    figures: list[Path] = []
    if plots:
        figures = make_all_figures(out, out, log=lambda s: console.print("  " + s, highlight=False))
    write_markdown(out, records, [r for _, r in traced], figures, command, readme)
    return figures


def write_markdown(
    out: Path, records: Sequence[EvalResult], thesis: Sequence[EvalResult], figures: Sequence[Path], command: str, readme: str | Path | None
) -> None:
    """results.md, summary.md and (``readme``) the README's block from the records."""
    plain, split_records = [r for r in records if not r.split], [r for r in records if r.split]
    (out / "results.md").write_text(results_markdown(plain, command, figures, thesis, split_records))
    summary = summary_markdown(plain, command, split_records)
    (out / "summary.md").write_text(summary)
    if readme is not None:
        replace_readme_section(readme, summary)


def rewrite_markdown(out: str | Path, command: str, readme: str | Path | None = None) -> None:
    """Write results.md, summary.md and the README block anew from ``out``'s saved records
    (results.json, thesis_setting.json, the figures), running nothing: for a change of the
    Markdown layout only. The command recorded is the run's own (the records' ``command``)."""
    from js10_env.evaluation import load_records

    out = Path(out)
    records = load_records(out / "results.json")
    thesis = load_records(out / "thesis_setting.json") if (out / "thesis_setting.json").is_file() else []
    from js10_env.plots import FIGURE_FILES

    figures = [out / name for name in FIGURE_FILES if (out / name).is_file()]  # in the order a full run draws them
    write_markdown(out, records, thesis, figures, command, readme)


def add_bench_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``js10 bench``."""
    p.add_argument("--episodes", type=int, default=10, help="episodes per policy (default 10)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"first evaluation seed (default {DEFAULT_SEED})")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results/)")
    p.add_argument("--readme", type=Path, default=None, help=f"replace the text between {README_START} and {README_END} in this file with results.md")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-traces", action="store_true", help="skip the thesis-setting traced episodes (implies fewer figures)")
    p.add_argument("--no-learned", action="store_true", help="baselines only, ignore shipped policies")
    only_help = "only these variants / policies, as js10 list names them (e.g. singular-escape shipped:Polishing-v0/ppo_seed0)"
    p.add_argument("--only", nargs="+", default=None, metavar="NAME", help=only_help)
    p.add_argument("--policies-dir", type=Path, default=None, help="score the policies of this folder (<folder>/<stem>.zip) instead of the shipped ones")
    p.add_argument("--workers", type=int, default=1, help="processes (default 1); with --ray the local Ray's CPUs (default all cores)")
    p.add_argument("--ray", action="store_true", help="run the jobs as Ray tasks (the ray extra; docs/agents.md, Sweeps on Ray)")
    p.add_argument("--address", default=None, metavar="ADDR", help="with --ray: a Ray cluster's address (HOST:PORT or auto; default a local Ray on 127.0.0.1)")
    p.add_argument("--rewrite", action="store_true", help="rewrite the Markdown (and --readme) from --out's saved records; runs nothing")
    p.set_defaults(handler=bench_main)


def bench_main(args: argparse.Namespace) -> int:
    """``js10 bench``."""
    command = "js10 bench" + (f" --episodes {args.episodes}" if args.episodes != 10 else "") + (f" --seed {args.seed}" if args.seed != DEFAULT_SEED else "")
    if args.only:
        command += " --only " + " ".join(args.only)
    if args.rewrite:
        try:
            rewrite_markdown(args.out, command, args.readme)
        except (Js10Error, FileNotFoundError) as exc:
            print(f"js10 bench: error: {exc}", file=sys.stderr)
            return 2
        return 0
    try:
        run_bench(
            episodes=args.episodes,
            seed=args.seed,
            out=args.out,
            only=args.only,
            plots=not args.no_plots,
            readme=args.readme,
            traces=not args.no_traces,
            learned=not args.no_learned,
            policies_dir=args.policies_dir,
            workers=args.workers,
            command=command,
            use_ray=args.ray,
            ray_address=args.address,
        )
    except BenchError as exc:
        print(f"js10 bench: error: {exc}", file=sys.stderr)
        return 1
    except (Js10Error, FileNotFoundError) as exc:
        print(f"js10 bench: error: {exc}", file=sys.stderr)
        return 2
    return 0
