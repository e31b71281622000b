"""Ray: ``js10 sweep`` (Tune trials that write run folders, retries, the score table), ``js10 bench
--ray`` (the serial run's records to the bit) and the RLlib example, on one local Ray instance
on 127.0.0.1 with 2 CPUs. Skipped without the ``ray`` extra (``pip install -e ".[ray]"``).
"""

from __future__ import annotations

import importlib.util
import json
import math
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest
import yaml

ray = pytest.importorskip("ray")

from js10_env.errors import ConfigError  # noqa: E402 - after the skip

ROOT = Path(__file__).resolve().parent.parent
ENV_ID = "JS10/SingularApproach-v0"  # the shortest episodes (150 steps)
TINY = {"n_steps": 64, "batch_size": 64, "n_epochs": 1, "n_envs": 1, "policy_kwargs": "dict(net_arch=[16])"}
TRAIN_FLAGS = ["--timesteps", "128", "--eval-freq", "0", "--checkpoint-freq", "0"]


@pytest.fixture(scope="module")
def local_ray() -> Iterator[Any]:
    """A local Ray on 127.0.0.1 with 2 CPUs, no dashboard; shut down after the module's tests."""
    ray.init(address="local", num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1")
    try:
        yield ray
    finally:
        ray.shutdown()


@pytest.fixture()
def sets_file(tmp_path: Path) -> Path:
    """A sets file with the set ``tiny`` (one rollout of 64 steps, a 16-unit network) for ppo on every env id."""
    path = tmp_path / "sets.yml"
    path.write_text(yaml.safe_dump({"ppo": {"*": {"tiny": TINY}}}))
    return path


def _runs(root: Path, seed: int) -> list[Path]:
    return sorted((root / "tiny" / ENV_ID.split("/")[1]).glob(f"ppo_seed{seed}_*"))


def test_sweep_writes_run_folders_and_prints_the_table(local_ray: Any, tmp_path: Path, sets_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from js10_env.cli import main

    root = tmp_path / "runs"
    argv = ["sweep", "--env", ENV_ID, "--algo", "ppo", "--seeds", "0", "1", "--sets", "tiny", "--sets-file", str(sets_file), *TRAIN_FLAGS]
    argv += ["--episodes", "1", "--run-root", str(root), "--name", "tiny-grid", "--json", str(tmp_path / "scores.json")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "SingularApproach-v0" in out and "ppo/tiny_seed0" in out and "ppo/tiny_seed1" in out and "settling_time_s" in out, out
    for seed in (0, 1):
        (run,) = _runs(root, seed)
        config = yaml.safe_load((run / "config.yml").read_text())
        assert config["env_id"] == ENV_ID and config["seed"] == seed and config["total_timesteps"] == 128
        assert config["hyperparams_overrides"] == TINY and config["outcome"]["status"] == "completed"
        assert (run / "final_model.zip").is_file() and (run / "command.txt").is_file() and (run / "tb").is_dir()
        assert "js10 sweep --env" in (run / "command.txt").read_text()
        assert yaml.safe_load((run / "sweep.yml").read_text())["set"] == "tiny"
    records = json.loads((tmp_path / "scores.json").read_text())
    assert [r["policy"] for r in records] == ["ppo/tiny_seed0", "ppo/tiny_seed1", "ppo/tiny (2 seeds pooled)"]
    assert (root / "_tune" / "tiny-grid").is_dir()


def test_sweep_retries_a_failed_trial_and_reports_what_still_fails(local_ray: Any, tmp_path: Path, sets_file: Path) -> None:
    """Seed 0 fails once, then trains; seed 1 fails every time: retried once, then reported."""
    from js10_env.sweep import run_sweep

    marks = tmp_path / "attempts"
    marks.mkdir()

    def flaky(config: Mapping[str, Any]) -> None:
        from js10_env.sweep import train_trial

        tag = config["trial"]["tag"]
        attempt = len(list(marks.glob(f"{tag}.*"))) + 1
        (marks / f"{tag}.{attempt}").touch()
        if tag.endswith("seed1") or attempt == 1:
            raise RuntimeError(f"injected failure of {tag}, attempt {attempt}")
        train_trial(config)

    kwargs = {"timesteps": 128, "eval_freq": 0, "checkpoint_freq": 0}
    result = run_sweep([ENV_ID], ["ppo"], [0, 1], ["tiny"], sets_file, tmp_path / "runs", kwargs, episodes=1, max_failures=1, trial_fn=flaky)
    ok, failed = result.outcomes
    assert ok.retries == 1 and ok.run_dir is not None and (ok.run_dir / "final_model.zip").is_file()
    assert failed.retries == 1 and failed.run_dir is None and (failed.error or "").startswith("RuntimeError: injected failure")  # not Ray's wrapper
    assert result.failed == [failed] and [r.policy for r in result.records] == ["ppo/tiny_seed0"]


def test_sweep_arguments_are_checked_before_ray_starts(tmp_path: Path, sets_file: Path) -> None:
    from js10_env.sweep import run_sweep

    with pytest.raises(ConfigError, match="--sets: no set 'huge'"):
        run_sweep([ENV_ID], ["ppo"], [0], ["huge"], sets_file)
    bad = tmp_path / "bad.yml"
    bad.write_text(yaml.safe_dump({"ppo": {"*": {"typo": {"n_stepz": 8}}}}))
    with pytest.raises(ConfigError, match="--sets typo .*n_stepz"):
        run_sweep([ENV_ID], ["ppo"], [0], ["typo"], bad)
    bad.write_text(yaml.safe_dump({"ppo": {"JS10/Nope-v0": {"x": {}}}}))
    with pytest.raises(ConfigError, match="--sets-file .*unknown env id"):
        run_sweep([ENV_ID], ["ppo"], [0], ["x"], bad)
    with pytest.raises(ConfigError, match="--sets-file .*no such file"):
        run_sweep([ENV_ID], ["ppo"], [0], ["x"], tmp_path / "missing.yml")
    with pytest.raises(ConfigError, match="--seeds: given more than once"):
        run_sweep([ENV_ID], ["ppo"], [0, 0])
    with pytest.raises(ConfigError, match="--env: unknown env id"):
        run_sweep(["JS10/Nope-v0"])
    with pytest.raises(ConfigError, match="--num-cpus: a cluster"):
        run_sweep([ENV_ID], address="127.0.0.1:6379", num_cpus=2)
    with pytest.raises(ConfigError, match="--eval-seed: must be an int >= 0"):
        run_sweep([ENV_ID], eval_seed=-1)
    (tmp_path / "runs" / "_tune" / "taken").mkdir(parents=True)
    with pytest.raises(ConfigError, match="--name: a sweep named 'taken' exists"):
        run_sweep([ENV_ID], run_root=tmp_path / "runs", name="taken")


def test_sweep_refuses_a_trial_larger_than_the_ray_instance(local_ray: Any, tmp_path: Path, sets_file: Path) -> None:
    """More CPUs per trial than the Ray instance has: refused, where Tune would wait for ever."""
    from js10_env.sweep import run_sweep

    with pytest.raises(ConfigError, match="--cpus-per-trial: 3 is more than the 2 CPUs"):
        run_sweep([ENV_ID], ["ppo"], [0], ["tiny"], sets_file, tmp_path / "runs", cpus_per_trial=3.0)


def test_an_unreachable_cluster_is_a_config_error_naming_the_flag(monkeypatch: pytest.MonkeyPatch) -> None:
    """ray.init's ConnectionError (no cluster at the address) as a ConfigError naming --address."""
    from js10_env.sweep import ray_session

    def refuse(**kwargs: Any) -> None:
        raise ConnectionError("Could not find any running Ray instance.")

    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", refuse)
    with pytest.raises(ConfigError, match="--address auto: cannot connect to a Ray cluster there: Could not find"), ray_session("auto"):
        pass


def test_sweep_output_prints_errors_as_they_are(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A failed trial's error is printed as written (no rich markup: brackets stay), and --json
    naming a folder is refused before the sweep runs."""
    from js10_env.cli import main
    from js10_env.sweep import SweepResult, SweepTrial, TrialOutcome, print_outcome

    failed = TrialOutcome(SweepTrial(ENV_ID, "ppo", 0), error="ConfigError: vec must be one of [dummy, subproc], got [/tmp/x]")
    print_outcome(SweepResult([failed], [], ["scoring [bold]x[/bold] failed"]))
    err = capsys.readouterr().err
    assert "one of [dummy, subproc], got [/tmp/x]" in err and "scoring [bold]x[/bold] failed" in err
    assert main(["sweep", "--env", ENV_ID, "--json", str(tmp_path)]) == 2
    assert "--json" in capsys.readouterr().err


def _plain(path: Path) -> list[dict[str, Any]]:
    """The records of a results file without their wall times (json.dumps writes each float's repr: exact)."""
    records = json.loads(path.read_text())
    for r in records:
        r.pop("wall_time_s")
    return records


def test_bench_ray_equals_the_serial_run_to_the_bit(local_ray: Any, tmp_path: Path) -> None:
    from js10_env.bench import run_bench

    common = {"episodes": 2, "only": ["singular-plain", "singular-dissipation"], "plots": False, "learned": False}
    serial = run_bench(out=tmp_path / "serial", **common)
    on_ray = run_bench(out=tmp_path / "ray", use_ray=True, **common)
    assert [r.policy for r in on_ray] == [r.policy for r in serial] == ["baseline:singular-plain", "baseline:singular-dissipation"]
    for a, b in zip(serial, on_ray, strict=True):
        assert json.dumps(a.metrics) == json.dumps(b.metrics) and json.dumps(a.per_episode) == json.dumps(b.per_episode)
    for name in ("results.json", "thesis_setting.json"):
        assert _plain(tmp_path / "ray" / name) == _plain(tmp_path / "serial" / name)
    assert (tmp_path / "ray" / "summary.md").read_text() == (tmp_path / "serial" / "summary.md").read_text()


def test_bench_address_needs_ray(tmp_path: Path) -> None:
    from js10_env.bench import run_bench

    with pytest.raises(ConfigError, match="--address 127.0.0.1:6379: needs --ray"):
        run_bench(out=tmp_path, ray_address="127.0.0.1:6379", learned=False)
    with pytest.raises(ConfigError, match="--seed must be an int >= 0"):
        run_bench(out=tmp_path, seed=-1, learned=False)


def test_rllib_example_trains_a_few_iterations(local_ray: Any) -> None:
    pytest.importorskip("tree", reason="RLlib needs the rllib extra (it pins gymnasium): scripts/test.sh runs this test in .venv-rllib")
    pytest.importorskip("lz4", reason="RLlib needs the rllib extra (it pins gymnasium): scripts/test.sh runs this test in .venv-rllib")
    spec = importlib.util.spec_from_file_location("rllib_ppo", ROOT / "examples" / "rllib_ppo.py")
    assert spec is not None and spec.loader is not None
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    value = example.train_ppo(ENV_ID, iterations=2, env_runners=2, train_batch=128, max_episode_steps=40)
    assert math.isfinite(value)
