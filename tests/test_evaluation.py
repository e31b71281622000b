"""The evaluation harness, the benchmark and the figures: statistics, determinism, the CLI, errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from js10_env import cli
from js10_env.bench import README_END, README_START, check_readme_markers, replace_readme_section
from js10_env.errors import ConfigError, ModelFileError
from js10_env.evaluation import (
    PRIMARY_METRICS,
    EvalResult,
    aggregate,
    evaluate,
    format_metric,
    load_records,
    markdown_table,
    parse_env_kwargs,
    t_quantile_975,
    to_json,
)

ENV = "JS10/SingularApproach-v0"  # the shortest episodes (150 steps)
VARIANT = "singular-escape"
SINGULAR_METRICS = {"final_error_mm", "settled", "settling_time_s", "residual_speed_mm_s", "peak_torque_Nm", "min_singular_value", "wrist_drift_deg"}
RECORD_KEYS = {"env_id", "policy", "episodes", "seed", "metrics"}
STAT_KEYS = {"mean", "std", "ci95_low", "ci95_high", "n"}


# ---------------------------------------------------------------------------- statistics
def _t_cdf(x: float, df: int, n: int = 200_001) -> float:
    """Student-t CDF by Simpson's rule on the density (independent of the table)."""
    t = np.linspace(0.0, x, n)
    c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)
    f = c * (1 + t * t / df) ** (-(df + 1) / 2)
    h = x / (n - 1)
    return 0.5 + h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())


KNOWN_T = [(1, 12.706), (4, 2.776), (9, 2.262), (29, 2.045), (100, 1.984), (2, 4.303), (30, 2.042), (31, 2.040), (1000, 1.962)]


@pytest.mark.parametrize(("df", "expected"), KNOWN_T)
def test_t_quantile_known_values(df: int, expected: float) -> None:
    assert t_quantile_975(df) == pytest.approx(expected, abs=6e-4)


@pytest.mark.parametrize("df", [1, 3, 12, 30, 31, 45, 100])
def test_t_quantile_is_the_975_point_of_the_density(df: int) -> None:
    assert _t_cdf(t_quantile_975(df), df) == pytest.approx(0.975, abs=2e-6)


def test_t_quantile_bad_df() -> None:
    for bad in (0, 0.5, math.nan, -3):
        with pytest.raises(ConfigError, match="df"):
            t_quantile_975(bad)
    assert t_quantile_975(4) > t_quantile_975(4.5) > t_quantile_975(5)


def test_aggregate_known_numbers() -> None:
    a = aggregate([1.0, 2.0, 3.0, 4.0, 5.0])
    std = math.sqrt(2.5)
    half = 2.776445 * std / math.sqrt(5)
    assert a["n"] == 5
    assert a["mean"] == pytest.approx(3.0)
    assert a["std"] == pytest.approx(std)
    assert a["ci95_low"] == pytest.approx(3.0 - half)
    assert a["ci95_high"] == pytest.approx(3.0 + half)
    assert set(a) == STAT_KEYS


def test_aggregate_leaves_nan_out() -> None:
    a = aggregate([1.0, math.nan, 3.0])
    assert a["n"] == 2 and a["mean"] == pytest.approx(2.0) and a["std"] == pytest.approx(math.sqrt(2))
    assert a["ci95_high"] - a["mean"] == pytest.approx(12.706205)
    one = aggregate([math.nan, 7.0])
    assert one["n"] == 1 and one["mean"] == 7.0 and math.isnan(one["std"]) and math.isnan(one["ci95_low"])
    none = aggregate([math.nan, math.nan])
    assert none["n"] == 0 and all(math.isnan(none[k]) for k in ("mean", "std", "ci95_low", "ci95_high"))
    assert format_metric(none) == "—"
    assert format_metric(aggregate([1.0, math.nan, 3.0]), episodes=3).endswith("(n=2)")


def _record(env_id: str, policy: str, per_episode: dict[str, list[float]]) -> EvalResult:
    n = len(next(iter(per_episode.values())))
    return EvalResult(env_id, policy, n, 7, {}, {k: aggregate(v) for k, v in per_episode.items()}, per_episode, 0.5, 1.0)


def test_json_round_trip_keeps_nan_and_inf(tmp_path: Path) -> None:
    r = _record("JS10/Polishing-v0", "x", {"force_rmse_N": [math.nan, 2.0], "impact_peak_N": [math.inf, 1.0]})
    text = to_json(r, tmp_path / "r.json")
    json.loads(text)  # strict JSON: no NaN tokens
    assert "NaN" not in text
    back = load_records(tmp_path / "r.json")[0]
    assert math.isnan(back.per_episode["force_rmse_N"][0]) and back.metrics["force_rmse_N"]["n"] == 1
    assert back.per_episode["impact_peak_N"][0] == math.inf


# ---------------------------------------------------------------------------- markdown
def test_markdown_table() -> None:
    recs = [
        _record("JS10/Polishing-v0", "baseline:a", {"peak_force_N": [10.0, 12.0], "force_rmse_N": [math.nan, 2.0], "impact_peak_N": [33.123, 34.2]}),
        _record("JS10/Polishing-v0", "agents/policies/Polishing/sac.zip", {"impact_peak_N": [3.0, 3.5]}),
        _record("JS10/FreeMotion-v0", "baseline:b", {"position_rmse_mm": [3.7213, 3.7301], "torque_effort": [0.01234, 0.01301]}),
    ]
    md = markdown_table(recs)
    # one table per env id, in ENV_IDS order, primary metrics first
    assert md.index("### JS10/FreeMotion-v0") < md.index("### JS10/Polishing-v0")
    lines = md.splitlines()
    header = next(line for line in lines if line.startswith("| policy") and "impact_peak_N" in line)
    cols = [c.strip() for c in header.strip("|").split("|")]
    assert cols[:2] == ["policy", "success"]
    assert cols[2:6] == list(PRIMARY_METRICS["JS10/Polishing-v0"])
    assert "peak_force_N" in cols
    row = next(line for line in lines if "`baseline:a`" in line)
    assert "33.7 [" in row and "(n=1)" in row
    row2 = next(line for line in lines if "sac.zip" in line)
    assert "—" in row2  # metrics that policy's record lacks
    row3 = next(line for line in lines if "`baseline:b`" in line)
    assert "3.73 [" in row3 and "0.0127 [" in row3
    for table in md.split("### ")[1:]:
        rows = [line for line in table.splitlines() if line.startswith("|")]
        assert len(rows) >= 3 and len({r.count("|") for r in rows}) == 1


# ---------------------------------------------------------------------------- running policies
@pytest.fixture(scope="module")
def two_runs() -> tuple[EvalResult, EvalResult]:
    spec = f"baseline:{VARIANT}"
    return evaluate(ENV, spec, episodes=2, seed=123), evaluate(ENV, spec, episodes=2, seed=123)


def test_identical_seeds_identical_results(two_runs: tuple[EvalResult, EvalResult]) -> None:
    a, b = two_runs
    assert json.loads(to_json(a))["per_episode"] == json.loads(to_json(b))["per_episode"]
    assert json.loads(to_json(a))["metrics"] == json.loads(to_json(b))["metrics"]
    assert a.episodes == 2 and all(len(v) == 2 for v in a.per_episode.values())
    # the two episodes (seeds 123, 124) are different randomized settings
    assert a.per_episode["final_error_mm"][0] != a.per_episode["final_error_mm"][1]
    assert set(a.metrics) >= SINGULAR_METRICS
    assert 0.0 <= a.success_rate <= 1.0


def test_policy_object_and_env_kwargs(two_runs: tuple[EvalResult, EvalResult]) -> None:
    from js10_env.baselines import BASELINES

    variant = BASELINES[VARIANT]
    calls = []

    class Wrapped:
        def __init__(self) -> None:
            self.inner = None

        def predict(self, obs, state=None, episode_start=None, deterministic=True):  # noqa: ANN001, ANN201
            calls.append(bool(episode_start[0]))
            return self.inner.predict(obs, state, episode_start, deterministic)

    import gymnasium as gym

    env = gym.make(ENV, **variant.env_kwargs)
    w = Wrapped()
    w.inner = variant.make_policy(env)
    env.close()
    r = evaluate(ENV, w, episodes=1, seed=123, env_kwargs=variant.env_kwargs, policy_name="wrapped")
    assert r.policy == "wrapped"
    assert calls[0] and not any(calls[1:]) and len(calls) == r.per_episode["episode_steps"][0]
    assert r.per_episode["final_error_mm"][0] == two_runs[0].per_episode["final_error_mm"][0]


def test_cli_eval_writes_json(tmp_path: Path, two_runs: tuple[EvalResult, EvalResult], capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rec.json"
    rc = cli.main(["eval", "--env", ENV, "--policy", f"baseline:{VARIANT}", "--episodes", "1", "--seed", "123", "--json", str(out), "--quiet"])
    assert rc == 0
    rec = json.loads(out.read_text())
    assert set(rec) >= RECORD_KEYS
    assert rec["env_id"] == ENV and rec["policy"] == f"baseline:{VARIANT}" and rec["episodes"] == 1 and rec["seed"] == 123
    assert set(rec["metrics"]) >= SINGULAR_METRICS
    for stats in rec["metrics"].values():
        assert set(stats) == STAT_KEYS
    assert rec["metrics"]["final_error_mm"]["mean"] == pytest.approx(two_runs[0].per_episode["final_error_mm"][0])
    assert "final_error_mm" in capsys.readouterr().out


def test_bad_specs_name_the_argument(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ConfigError, match="policy.*unknown baseline variant"):
        evaluate(ENV, "baseline:no-such-variant", episodes=1)
    with pytest.raises(ModelFileError, match="policy.*no such model file"):
        evaluate(ENV, str(tmp_path / "missing.zip"), episodes=1)
    with pytest.raises(ConfigError, match=r"policy 'baseline:freemotion-3dof' runs on JS10/FreeMotion-v0 \(any version\), but env is"):
        evaluate(ENV, "baseline:freemotion-3dof", episodes=1)
    with pytest.raises(ConfigError, match="env"):
        evaluate("JS10/Nope-v0", f"baseline:{VARIANT}", episodes=1)
    with pytest.raises(ConfigError, match="episodes"):
        evaluate(ENV, f"baseline:{VARIANT}", episodes=0)
    assert cli.main(["eval", "--env", ENV, "--policy", "baseline:nope"]) == 2
    assert "policy" in capsys.readouterr().err
    assert cli.main(["eval", "--env", ENV, "--policy", f"baseline:{VARIANT}", "--env-kwargs", "novalue"]) == 2
    assert "--env-kwargs" in capsys.readouterr().err


def test_parse_env_kwargs() -> None:
    kwargs = parse_env_kwargs(["task_dof=6", "thesis_setting=true", "osc.kp=900", "name=abc"])
    assert kwargs == {"task_dof": 6, "thesis_setting": True, "osc": {"kp": 900}, "name": "abc"}


def test_saved_sb3_model_with_metadata(tmp_path: Path) -> None:
    import gymnasium as gym
    from stable_baselines3 import PPO

    folder = tmp_path / "SingularApproach"
    folder.mkdir()
    env = gym.make(ENV, action_mode="fixed_gains")
    PPO("MlpPolicy", env, n_steps=64, batch_size=32, seed=0, device="cpu").save(folder / "tiny.zip")
    env.close()
    meta = {"env_id": ENV, "algo": "ppo", "seed": 0, "timesteps": 0, "command": "test", "wall_time_s": 0.0, "env_kwargs": {"action_mode": "fixed_gains"}}
    (folder / "tiny.json").write_text(json.dumps(meta))
    r = evaluate(ENV, str(folder / "tiny.zip"), episodes=1, seed=5)
    assert r.env_kwargs == {"action_mode": "fixed_gains"} and r.policy == str(folder / "tiny.zip")
    assert set(r.metrics) >= SINGULAR_METRICS
    with pytest.raises(ConfigError, match="trained on JS10/SingularApproach-v0, but env is JS10/Polishing-v0"):
        evaluate("JS10/Polishing-v0", str(folder / "tiny.zip"), episodes=1)
    # bench finds it as a shipped policy (<dir>/<EnvName>/<name>.zip) and --only selects it
    from js10_env.bench import bench_jobs

    jobs = bench_jobs(["SingularApproach/tiny"], policies_dir=tmp_path)
    assert [(j.env_id, j.name, j.trace) for j in jobs] == [(ENV, "SingularApproach/tiny", False)]
    assert len(bench_jobs(policies_dir=tmp_path)) == len(bench_jobs(learned=False)) + 1


# ---------------------------------------------------------------------------- figures
def synthetic_trace(name: str, seconds: float = 0.6) -> dict[str, np.ndarray]:
    """A trace dict of the env's layout, made up (1 kHz physics, 50 Hz policy)."""
    t = np.arange(int(seconds * 1000)) * 1e-3
    p = t[::20]
    ref = np.stack([0.85 + 0.2 * np.cos(t), 0.2 * np.sin(t), np.full_like(t, 0.5)], axis=1)
    pos = ref + 1e-3 * np.sin(7 * t)[:, None]
    force = np.where(t > 0.2, 5.0 + 20.0 * np.exp(-(t - 0.2) / 0.02), 0.0) if name.startswith("polishing") else np.zeros_like(t)
    return {
        "time": t,
        "position": pos,
        "reference": ref,
        "position_error_mm": 1e3 * np.linalg.norm(pos - ref, axis=1),
        "orientation_error_deg": 0.1 * np.abs(np.sin(t)),
        "normal_force_N": force,
        "ft_force_z_N": -force + 0.1,
        "torque_Nm": np.sin(t)[:, None] * np.arange(1, 7),
        "q": np.cos(t)[:, None] * np.linspace(0.1, 0.6, 6),
        "policy_time": p,
        "clearance_mm": 100 - 50 * p,
        "min_singular_value": 0.1 + 0.01 * p,
    }


FIGURE_VARIANTS = [
    "freemotion-3dof",
    "freemotion-6dof",
    "singular-plain",
    "singular-escape",
    "obstacle-off",
    "obstacle-on",
    "polishing-no-damping",
    "polishing-impact-damping",
    "polishing-eq4.19",
]


def test_plots_from_synthetic_traces(tmp_path: Path) -> None:
    from js10_env.plots import FIGURE_FILES, draw_figures, load_trace, make_all_figures, save_trace

    traces = {n: synthetic_trace(n) for n in FIGURE_VARIANTS}
    recs = [_record(e, f"baseline:{i}", {m: [1.0, 2.0] for m in PRIMARY_METRICS[e]}) for i, e in enumerate(PRIMARY_METRICS)]
    messages: list[str] = []
    paths = draw_figures(traces, recs, tmp_path / "figs", log=messages.append)
    assert tuple(p.name for p in paths) == FIGURE_FILES  # the order js10 bench --rewrite lists them in
    for p in paths:
        assert p.suffix == ".png" and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # saved traces redraw the same figures; missing ones are skipped with a message
    res = tmp_path / "res"
    for n in ("singular-plain", "polishing-eq4.19"):
        save_trace(res / "traces" / f"{n}.npz", traces[n], {"variant": n})
    back, meta = load_trace(res / "traces" / "singular-plain.npz")
    assert meta == {"variant": "singular-plain"} and np.array_equal(back["q"], traces["singular-plain"]["q"])
    messages.clear()
    paths = make_all_figures(res, log=messages.append)
    assert sorted(p.name for p in paths) == ["fig5.17-5.19_impact.png", "fig5.20-5.23_polishing.png", "fig5.8-5.14_singular_approach.png"]
    assert any("skipping" in m and "freemotion-3dof" in m for m in messages)
    assert any("primary-metric" in m for m in messages)
    assert draw_figures({}, [], tmp_path / "none", log=messages.append) == []


# ---------------------------------------------------------------------------- README and bench
def test_readme_marker_replacement(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\nbefore\n{README_START}\nold table\n{README_END}\nafter\n")
    replace_readme_section(readme, "| new | table |\n")
    text = readme.read_text()
    assert text == f"# x\n\nbefore\n{README_START}\n| new | table |\n{README_END}\nafter\n"
    replace_readme_section(readme, "| new | table |\n")  # idempotent
    assert readme.read_text() == text
    readme.write_text(f"no markers here\n{README_END}\n")
    with pytest.raises(ConfigError, match=r"--readme .*README\.md.*missing: <!-- js10-bench:start -->"):
        replace_readme_section(readme, "x")
    with pytest.raises(ConfigError, match="no such file"):
        check_readme_markers(tmp_path / "nope.md")


def test_bench_one_variant(tmp_path: Path) -> None:
    out = tmp_path / "results"
    readme = tmp_path / "README.md"
    readme.write_text(f"top\n{README_START}\n{README_END}\nbottom\n")
    rc = cli.main(["bench", "--only", VARIANT, "--episodes", "1", "--out", str(out), "--readme", str(readme), "--no-learned"])
    assert rc == 0
    recs = json.loads((out / "results.json").read_text())
    plain = [r for r in recs if not r["split"]]
    assert isinstance(recs, list) and len(plain) == 1 and plain[0]["policy"] == f"baseline:{VARIANT}" and set(plain[0]) >= RECORD_KEYS
    # the best thesis variant also runs on the v1 splits: nominal, randomized and one row per OOD plant
    rows = [(r["env_id"], r["split"], r["plant"]) for r in recs if r["split"]]
    assert rows == [("JS10/SingularApproach-v1", "nominal", ""), ("JS10/SingularApproach-v1", "randomized", "")] + [
        ("JS10/SingularApproach-v1", "ood", p) for p in ("exact", "high_friction", "heavy_payload", "noisy_ft")
    ]
    randomized = next(r for r in recs if r["split"] == "randomized")
    assert len(randomized["plants"]) == 1 and randomized["plants"][0]["payload_mass"] <= 0.5
    md = (out / "results.md").read_text()
    summary = (out / "summary.md").read_text()
    assert f"`baseline:{VARIANT}`" in md and "split `ood`" in md and "@ heavy_payload" in md
    assert "no learned policy shipped" in md and "| JS10/SingularApproach-v1 | no learned policy |" in summary
    assert summary.strip() in readme.read_text() and readme.read_text().startswith("top\n") and readme.read_text().endswith("bottom\n")
    trace = np.load(out / "traces" / f"{VARIANT}.npz")
    assert trace["q"].shape[1] == 6 and trace["time"].shape[0] == trace["q"].shape[0]
    assert (out / "fig5.8-5.14_singular_approach.png").is_file() and (out / "primary_metrics.png").is_file()
    thesis = json.loads((out / "thesis_setting.json").read_text())
    assert thesis[0]["env_kwargs"]["thesis_setting"] is True
    # the figures can be redrawn from what bench saved
    assert cli.main(["plot", "--results", str(out), "--out", str(tmp_path / "redraw")]) == 0
    assert (tmp_path / "redraw" / "fig5.8-5.14_singular_approach.png").is_file()
    # bad names and missing markers fail before any simulation
    assert cli.main(["bench", "--only", "nope", "--out", str(out)]) == 2
    readme.write_text("no markers\n")
    assert cli.main(["bench", "--only", VARIANT, "--out", str(out), "--readme", str(readme)]) == 2


def test_seed_pooling_and_the_beat_verdict() -> None:
    from js10_env.bench import pool_seeds, verdict_markdown
    from js10_env.evaluation import EvalResult, aggregate

    def rec(name: str, impact: list[float], tc: list[float], force: list[float], path: list[float]) -> EvalResult:
        per = {"impact_peak_N": impact, "time_to_contact_s": tc, "force_rmse_N": force, "path_rmse_mm": path}
        return EvalResult("JS10/Polishing-v0", name, len(impact), 1_000_000, {}, {k: aggregate(v) for k, v in per.items()}, per, 1.0, 1.0)

    base = rec("baseline:polishing-eq4.19", [40, 41, 39], [2.5, 2.6, 2.4], [0.6, 0.61, 0.59], [0.3, 0.31, 0.29])
    good = [rec(f"agents/policies/Polishing/ppo_seed{s}.zip", [20, 21, 22], [1.5, 1.6, 1.4], [0.4, 0.41, 0.39], [0.3, 0.3, 0.3]) for s in range(3)]
    pooled = pool_seeds([base, *good])
    assert [r.policy for r in pooled][-1] == "agents/policies/Polishing/ppo (3 seeds pooled)" and pooled[-1].episodes == 3
    assert pooled[-1].per_episode["impact_peak_N"] == [20, 21, 22]  # per evaluation episode, the seeds' mean
    assert "beats it" in verdict_markdown(pooled) and "does not" not in verdict_markdown(pooled)
    slow = [rec(f"agents/policies/Polishing/ppo_seed{s}.zip", [20, 21, 22], [3.0, 3.1, 2.9], [0.4, 0.41, 0.39], [0.3, 0.3, 0.3]) for s in range(3)]
    text = verdict_markdown(pool_seeds([base, *slow]))
    assert "does not beat it" in text and "time_to_contact_s (no later): 3 vs 2.5 NO" in text
    # a seed that never touches (impact and time undefined) fails, whatever the other seeds do
    nan = float("nan")
    hover = rec("agents/policies/Polishing/ppo_seed2.zip", [nan, nan, nan], [nan, nan, nan], [nan, nan, nan], [nan, nan, nan])
    text = verdict_markdown(pool_seeds([base, *good[:2], hover]))
    assert "does not beat it" in text and "impact_peak_N: n/a" in text
    # a seed that misses the workpiece in one episode: that episode is undefined for the pool
    once = rec("agents/policies/Polishing/ppo_seed2.zip", [nan, 21, 22], [nan, 1.6, 1.4], [nan, 0.41, 0.39], [nan, 0.3, 0.3])
    text = verdict_markdown(pool_seeds([base, *good[:2], once]))
    assert "does not beat it" in text and "impact_peak_N: defined in 2 of 3 episodes NO" in text


def test_pooled_seeds_on_the_same_episodes_are_not_independent_episodes() -> None:
    """Seeds scored on the same evaluation episodes (the bench's case): the pooled interval is over
    the episodes of the seeds' means, n = the episode count (by hand: mean +- t(0.975, 2) s / sqrt(3)),
    not over the seeds' values as if each were a new plant (which would narrow it by sqrt(3) for
    three identical seeds). Seeds scored on different episodes are independent and pooled as they are."""
    from js10_env.bench import pool_seeds
    from js10_env.evaluation import EvalResult, aggregate

    def rec(name: str, values: list[float], seed: int = 1_000_000) -> EvalResult:
        per = {"impact_peak_N": values}
        return EvalResult("JS10/Polishing-v1", name, len(values), seed, {}, {"impact_peak_N": aggregate(values)}, per, 1.0, 1.0)

    seeds = [[10.0, 20.0, 33.0], [12.0, 22.0, 35.0], [11.0, 18.0, 31.0]]  # the same three plants, a seed offset each
    pooled = pool_seeds([rec(f"p/ppo_seed{s}", v) for s, v in enumerate(seeds)])[-1]
    means = [11.0, 20.0, 33.0]
    sd = math.sqrt(sum((m - 64.0 / 3.0) ** 2 for m in means) / 2.0)
    half = 4.302652729911275 * sd / math.sqrt(3.0)  # Student t, 2 degrees of freedom
    got = pooled.metrics["impact_peak_N"]
    assert pooled.episodes == 3 and got["n"] == 3 and got["mean"] == pytest.approx(64.0 / 3.0)
    assert (got["ci95_low"], got["ci95_high"]) == pytest.approx((64.0 / 3.0 - half, 64.0 / 3.0 + half))
    apart = pool_seeds([rec(f"p/ppo_seed{s}", v, seed=1_000_000 + 3 * s) for s, v in enumerate(seeds)])[-1]
    assert apart.episodes == 9 and apart.metrics["impact_peak_N"]["n"] == 9  # other episodes: independent


@pytest.mark.parametrize("command", ["eval", "bench", "plot", "train"])
def test_every_subcommand_has_help(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    from js10_env.cli import main

    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0 and "usage: js10 " + command in capsys.readouterr().out


def test_verdict_adds_information_rows_for_beyond_thesis_variants() -> None:
    """ObstacleCircling: the verdict is against the best thesis variant (the obstacle law as
    printed); the beyond-thesis scripted variant gets its own row, marked as information."""
    from js10_env.bench import verdict_markdown
    from js10_env.evaluation import EvalResult, aggregate

    def rec(name: str, rmse: list[float], collisions: list[float], clearance: list[float]) -> EvalResult:
        per = {"position_rmse_mm": rmse, "collision_count": collisions, "min_clearance_mm": clearance}
        return EvalResult("JS10/ObstacleCircling-v0", name, len(rmse), 1_000_000, {}, {k: aggregate(v) for k, v in per.items()}, per, 1.0, 1.0)

    thesis = rec("baseline:obstacle-on-thesis-literal", [0.5, 0.6, 0.7], [0, 0, 1], [30, 31, 29])
    beyond = rec("baseline:obstacle-on-joint-limits", [0.2, 0.21, 0.22], [0, 0, 0], [50, 51, 49])
    learned = rec("agents/policies/ObstacleCircling/ppo_seed0.zip", [0.3, 0.31, 0.29], [0, 0, 0], [40, 41, 39])
    text = verdict_markdown([thesis, beyond, learned])
    rows = [line for line in text.splitlines() if line.startswith("| JS10/ObstacleCircling-v0")]
    assert len(rows) == 2
    assert "`baseline:obstacle-on-thesis-literal` |" in rows[0] and "**beats it**" in rows[0]
    assert "obstacle-on-joint-limits" in rows[1] and "(information) not better" in rows[1]


def test_split_rows_and_the_ood_verdict_tolerances() -> None:
    """The v1 verdicts: beat the baseline on nominal and randomized; on an OOD plant no worse than
    it by more than max(10 %, the absolute tolerance), and no early ends where it finishes."""
    from js10_env.bench import split_verdict_markdown
    from js10_env.evaluation import EvalResult, aggregate, split_rows

    assert split_rows("nominal", "FreeMotion") == [("", {"plant_randomization": False})]
    assert [name for name, _ in split_rows("ood", "Polishing")][-2:] == ["soft_surface", "stiff_surface"]
    with pytest.raises(ConfigError, match="split must be one of"):
        split_rows("train", "FreeMotion")
    with pytest.raises(ConfigError, match="plant must be one of"):
        split_rows("ood", "FreeMotion", "soft_surface")

    def rec(name: str, split: str, plant: str, rmse: list[float], ended: list[float]) -> EvalResult:
        per = {"position_rmse_mm": rmse, "terminated": ended}
        r = EvalResult("JS10/FreeMotion-v1", name, len(rmse), 1_000_000, {}, {k: aggregate(v) for k, v in per.items()}, per, 1.0, 1.0)
        r.split, r.plant = split, plant
        return r

    base = "baseline:freemotion-3dof"
    learned = "shipped:FreeMotion-v1/ppo (3 seeds pooled)"
    records = [
        rec(base, "nominal", "", [0.6, 0.61, 0.59], [0, 0, 0]),
        rec(learned, "nominal", "", [0.2, 0.21, 0.19], [0, 0, 0]),
        rec(base, "ood", "exact", [0.010, 0.011, 0.009], [0, 0, 0]),
        rec(learned, "ood", "exact", [0.055, 0.056, 0.054], [0, 0, 0]),  # +0.045 mm: within the 0.05 mm tolerance
        rec(base, "ood", "heavy_payload", [2.0, 2.1, 1.9], [0, 0, 0]),
        rec(learned, "ood", "heavy_payload", [2.3, 2.3, 2.3], [0, 0, 0]),  # +15 %: worse
        rec(base, "ood", "noisy_ft", [0.6, 0.6, 0.6], [0, 0, 0]),
        rec(learned, "ood", "noisy_ft", [0.5, 0.5, 0.5], [0, 0, 1]),  # better, but one episode ended early
    ]
    rows = {line.split(" | ")[1]: line for line in split_verdict_markdown(records).splitlines() if line.startswith("| JS10/FreeMotion-v1")}
    assert rows["nominal"].endswith("**beats it** |")
    assert rows["ood `exact`"].endswith("| no worse |")
    assert rows["ood `heavy_payload`"].endswith("**worse** |")
    assert rows["ood `noisy_ft`"].endswith("**worse** |") and "ended early: 0.33 vs 0 NO" in rows["ood `noisy_ft`"]
    # the README's one-table form: a column per split row, the same verdicts
    from js10_env.bench import split_matrix_markdown

    matrix = next(line for line in split_matrix_markdown(records).splitlines() if line.startswith("| JS10/FreeMotion-v1"))
    cells = [c.strip() for c in matrix.strip("|").split("|")]
    assert cells[:7] == ["JS10/FreeMotion-v1", "**beats it**", "—", "no worse", "—", "**worse**", "**worse**"]

    # a baseline without a value (undefined in all its episodes, as Polishing's metrics without contact): not comparable,
    # unless something else fails
    nan = float("nan")
    no_value = [rec(base, "ood", "high_friction", [nan, nan, nan], [0, 0, 0]), rec(learned, "ood", "high_friction", [1.0, 1.1, 0.9], [0, 0, 0])]
    row = next(line for line in split_verdict_markdown(records + no_value).splitlines() if "`high_friction`" in line)
    assert row.endswith("| not comparable |") and "position_rmse_mm: 1 vs none (the baseline has none" in row
    ended = [no_value[0], rec(learned, "ood", "high_friction", [1.0, 1.1, 0.9], [0, 1, 0])]
    row = next(line for line in split_verdict_markdown(records + ended).splitlines() if "`high_friction`" in line)
    assert row.endswith("| **worse** |")
    rarely = [no_value[0], rec(learned, "ood", "high_friction", [1.0, 1.1, nan], [0, 0, 0])]  # the learned one defined in 2 of 3
    row = next(line for line in split_verdict_markdown(records + rarely).splitlines() if "`high_friction`" in line)
    assert row.endswith("| **worse** |") and "defined in 2 of 3 episodes NO" in row
    matrix = next(line for line in split_matrix_markdown(records + no_value).splitlines() if line.startswith("| JS10/FreeMotion-v1"))
    assert [c.strip() for c in matrix.strip("|").split("|")][4] == "not comparable"


def test_eval_refuses_a_corrupt_policy_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """js10 eval checks a policy file before loading it (js10_env.policy_files): a truncated zip
    gives a clear error naming the file, exit 2."""
    from js10_env.shipped import get_policy

    good = get_policy("shipped:SingularApproach-v0/ppo_seed0").path
    bad = tmp_path / "ppo_seed0.zip"
    bad.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    assert cli.main(["eval", "--env", "JS10/SingularApproach-v0", "--policy", str(bad), "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert "js10 eval: error:" in err and "ppo_seed0.zip" in err


def test_the_servo_tier_gets_split_rows_and_its_own_matrix() -> None:
    """Every -v1 task with a servo variant has it on every split row (untraced, no v0 row); the
    matrix against it applies the same criteria to the same records, beside the thesis one."""
    from js10_env.bench import BenchJob, bench_jobs, split_jobs, split_matrix_markdown, split_verdict_markdown
    from js10_env.evaluation import EvalResult, aggregate, split_rows

    jobs = split_jobs([BenchJob("JS10/FreeMotion-v1", "shipped:FreeMotion-v1/ppo_seed0", "FreeMotion-v1/ppo_seed0")])
    servo_rows = [j for j in jobs if j.spec == "baseline:freemotion-servo"]
    assert len(servo_rows) == sum(len(split_rows(s, "FreeMotion")) for s in ("nominal", "randomized", "ood"))
    servo_ids = {"baseline:obstacle-servo": {"JS10/ObstacleCircling-v1", "JS10/ObstacleCircling-v2"}, "baseline:polishing-force-servo": {"JS10/Polishing-v1"}}
    for spec, env_ids in servo_ids.items():
        assert {j.env_id for j in jobs if j.spec == spec} == env_ids
    assert not any(j.env_id == "JS10/SingularApproach-v1" and "servo" in j.spec for j in jobs)
    assert not any("servo" in j.spec and (j.trace or not j.split) for j in bench_jobs(learned=False))

    def rec(name: str, split: str, plant: str, rmse: list[float]) -> EvalResult:
        per = {"position_rmse_mm": rmse, "terminated": [0.0] * len(rmse)}
        r = EvalResult("JS10/FreeMotion-v1", name, len(rmse), 1_000_000, {}, {k: aggregate(v) for k, v in per.items()}, per, 1.0, 1.0)
        r.split, r.plant = split, plant
        return r

    learned = "shipped:FreeMotion-v1/ppo (3 seeds pooled)"
    records = [
        rec("baseline:freemotion-3dof", "nominal", "", [0.6, 0.61, 0.59]),
        rec("baseline:freemotion-servo", "nominal", "", [0.08, 0.081, 0.079]),
        rec(learned, "nominal", "", [0.06, 0.061, 0.059]),  # beats both
        rec("baseline:freemotion-3dof", "ood", "heavy_payload", [2.0, 2.1, 1.9]),
        rec("baseline:freemotion-servo", "ood", "heavy_payload", [0.05, 0.05, 0.05]),
        rec(learned, "ood", "heavy_payload", [0.2, 0.2, 0.2]),  # no worse than the thesis, worse than the servo (+0.15 mm)
    ]
    thesis_row = next(line for line in split_matrix_markdown(records).splitlines() if line.startswith("| JS10/FreeMotion-v1"))
    servo_text = split_matrix_markdown(records, "servo")
    assert servo_text.startswith("#### What the learning adds")
    servo_row = next(line for line in servo_text.splitlines() if line.startswith("| JS10/FreeMotion-v1"))
    assert [c.strip() for c in thesis_row.strip("|").split("|")][1:6] == ["**beats it**", "—", "—", "—", "no worse"]
    assert [c.strip() for c in servo_row.strip("|").split("|")][1:6] == ["**beats it**", "—", "—", "—", "**worse**"]
    detail = split_verdict_markdown(records, "servo")
    assert "`shipped:FreeMotion-v1/ppo (3 seeds pooled)` vs `baseline:freemotion-servo`" in detail
    assert split_matrix_markdown([r for r in records if "servo" not in r.policy], "servo") == ""  # no servo rows: no table
    with pytest.raises(ConfigError, match="against must be one of"):
        split_matrix_markdown(records, "oracle")


def test_a_split_row_chooses_the_plant_over_a_policys_own_plant_options(monkeypatch: pytest.MonkeyPatch) -> None:
    """A policy whose own env kwargs fix a plant (plant_effects), scored on the randomized split: its
    plant options give way to the row's, so each episode draws its plant (fixed, all three would be
    one plant); without a split its own plant stays."""
    from js10_env import evaluation
    from js10_env.arm import PlantEffects

    real = evaluation.resolve_policy

    def fixed_plant(spec: str, env_id: str | None) -> evaluation.ResolvedPolicy:
        resolved = real(spec, env_id)
        return evaluation.ResolvedPolicy(resolved.label, {**resolved.env_kwargs, "plant_effects": PlantEffects.exact()}, resolved.factory, resolved.env_id)

    monkeypatch.setattr(evaluation, "resolve_policy", fixed_plant)
    (record,) = evaluation.evaluate_split("JS10/SingularApproach-v1", "baseline:singular-escape", "randomized", episodes=3)
    assert len({json.dumps(p, sort_keys=True) for p in record.plants}) == 3  # a new plant per episode
    _, _, kwargs = evaluation._policy_factory("baseline:singular-escape", "JS10/SingularApproach-v1", None)
    assert kwargs["plant_effects"] == PlantEffects.exact()
