"""Tests of js10_env.agents.train (``js10 train``): short SAC and PPO runs, resume, Ctrl-C, bad arguments.

The runs are a few hundred env steps with small buffers and batches, so the whole file takes
well under a minute on 2 cores; they check the run folder's files, not learning.
"""

from __future__ import annotations

import argparse
import csv
import functools
import hashlib
import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from js10_env import ENV_IDS
from js10_env.agents import train as train_mod
from js10_env.agents.train import (
    ALGO_NAMES,
    EVAL_SEED_OFFSET,
    SCORING_SEED_START,
    TrainConfigError,
    add_train_arguments,
    build_model_kwargs,
    find_replay_buffer,
    load_hyperparams,
    load_model,
    parse_key_value,
)

ENV = "JS10/FreeMotion-v0"
QUIET = ["--no-progress", "--verbose", "0", "--eval-episodes", "1"]
SAC_SMALL = ["learning_starts=50", "buffer_size=2000", "batch_size=64"]


def run_train(argv: list[str]) -> int:
    """``js10 train ARGV`` through the parser add_train_arguments builds (independent of js10_env.cli)."""
    parser = argparse.ArgumentParser(prog="js10 train")
    add_train_arguments(parser)
    args = parser.parse_args(argv)
    return args.handler(args)


def only_run_dir(root: Path, algo: str) -> Path:
    runs = sorted((root / "FreeMotion-v0").glob(f"{algo}_seed*_*"))
    assert runs, f"no {algo} run folder under {root}"
    return runs[-1]


def read_config(run_dir: Path) -> dict:
    with open(run_dir / "config.yml") as fh:
        return yaml.safe_load(fh)


def check_action(model, n: int = 7) -> None:
    action, _ = model.predict(np.zeros(53, dtype=np.float32), deterministic=True)
    assert action.shape == (n,)
    assert np.all(np.abs(action) <= 1.0 + 1e-6)


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One 200-step SAC run with evaluations at 100 and 200 and checkpoints at 100 and 200."""
    root = tmp_path_factory.mktemp("sac_runs")
    argv = ["--env", ENV, "--algo", "sac", "--timesteps", "200", "--run-root", str(root), "--eval-freq", "100", "--checkpoint-freq", "100"]
    assert run_train([*argv, *QUIET, "--hyperparams", *SAC_SMALL]) == 0
    return only_run_dir(root, "sac")


def test_sac_run_folder(sac_run: Path) -> None:
    cfg = read_config(sac_run)
    assert cfg["env_id"] == ENV and cfg["algo"] == "sac" and cfg["seed"] == 0
    assert cfg["total_timesteps"] == 200 and cfg["n_envs"] == 1
    assert cfg["hyperparams"]["learning_starts"] == 50 and cfg["hyperparams"]["gamma"] == 0.98
    assert cfg["hyperparams_overrides"] == {"learning_starts": 50, "buffer_size": 2000, "batch_size": 64}
    assert cfg["eval"]["seed"] == EVAL_SEED_OFFSET < SCORING_SEED_START
    assert cfg["resumed_from"] is None
    assert {"stable-baselines3", "torch", "gymnasium", "js10-env"} <= set(cfg["versions"])
    assert cfg["outcome"]["status"] == "completed" and cfg["outcome"]["num_timesteps"] == 200
    command = (sac_run / "command.txt").read_text()
    assert "--algo sac" in command and "learning_starts=50" in command and "cd " in command
    for name in ("final_model.zip", "best_model.zip", "evaluations.npz", "eval_curve.csv"):
        assert (sac_run / name).is_file(), name
    assert list((sac_run / "tb").glob("events.out.tfevents.*"))
    ckpts = sorted(p.name for p in (sac_run / "checkpoints").iterdir())
    assert ckpts == ["sac_100_steps.zip", "sac_200_steps.zip", "sac_replay_buffer_200_steps.pkl"]
    evals = np.load(sac_run / "evaluations.npz")
    assert list(evals["timesteps"]) == [100, 200] and evals["results"].shape == (2, 1)
    with open(sac_run / "eval_curve.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["timesteps"]) for r in rows] == [100, 200]
    assert {"mean_reward", "std_reward", "mean_position_rmse_mm"} <= set(rows[0])
    assert float(rows[0]["mean_reward"]) == pytest.approx(float(evals["results"][0, 0]), rel=1e-5)
    model = load_model(sac_run / "final_model.zip")
    assert type(model).__name__ == "SAC" and model.num_timesteps == 200
    check_action(model)
    assert type(load_model(sac_run)).__name__ == "SAC"  # a run folder means its final_model.zip


def test_resume_sac(sac_run: Path, tmp_path: Path) -> None:
    run_dir = tmp_path / "copy" / sac_run.name  # resumed in its own run folder: a copy, to leave the fixture's as it is
    shutil.copytree(sac_run, run_dir)
    ckpt = run_dir / "checkpoints" / "sac_200_steps.zip"
    assert find_replay_buffer(ckpt) == run_dir / "checkpoints" / "sac_replay_buffer_200_steps.pkl"
    argv = ["--env", ENV, "--algo", "sac", "--timesteps", "300", "--run-root", str(tmp_path), "--resume", str(ckpt), "--eval-freq", "0"]
    assert run_train([*argv, *QUIET, "--checkpoint-freq", "0"]) == 0
    assert not (tmp_path / "FreeMotion-v0").exists()  # the same run folder, not a new one under --run-root
    cfg = read_config(run_dir)
    assert cfg["resumed_from"] == str(ckpt.resolve()) and cfg["total_timesteps"] == 300
    assert [r["at_timesteps"] for r in cfg["resumes"]] == [200] and cfg["resumes"][0]["previous_outcome"]["status"] == "completed"
    assert cfg["hyperparams"]["learning_starts"] == 50  # the original run's
    assert cfg["outcome"]["resumed_replay_buffer"].endswith("sac_replay_buffer_200_steps.pkl")
    model = load_model(run_dir / "final_model.zip")
    assert model.num_timesteps == 300
    assert "# resumed from" in (run_dir / "command.txt").read_text()
    # Already at the total: a clear error, nothing written.
    assert run_train([*argv[:5], "200", *argv[6:], *QUIET]) == 2
    assert read_config(run_dir) == cfg


def test_ppo_parallel_run(tmp_path: Path) -> None:
    argv = ["--env", ENV, "--algo", "ppo", "--n-envs", "2", "--seed", "3", "--timesteps", "256", "--run-root", str(tmp_path)]
    argv += ["--eval-freq", "128", "--checkpoint-freq", "128", *QUIET, "--hyperparams", "n_steps=64", "batch_size=64", "n_epochs=2"]
    assert run_train(argv) == 0
    run_dir = only_run_dir(tmp_path, "ppo")
    assert run_dir.name.startswith("ppo_seed3_")
    cfg = read_config(run_dir)
    assert cfg["n_envs"] == 2 and cfg["training_env_seeds"] == [3, 4] and cfg["eval"]["seed"] == 3 + EVAL_SEED_OFFSET
    assert cfg["hyperparams"]["n_steps"] == 64 and cfg["hyperparams"]["gae_lambda"] == 0.95
    for name in ("final_model.zip", "best_model.zip", "evaluations.npz", "eval_curve.csv", "command.txt"):
        assert (run_dir / name).is_file(), name
    assert list((run_dir / "tb").glob("events.out.tfevents.*"))
    assert (run_dir / "checkpoints" / "ppo_128_steps.zip").is_file()
    assert not list((run_dir / "checkpoints").glob("*.pkl"))  # on-policy: no replay buffer
    model = load_model(run_dir / "final_model.zip")
    assert type(model).__name__ == "PPO" and model.num_timesteps == 256
    check_action(model)
    # Without config.yml next to it the algorithm is read from the zip itself.
    lone = tmp_path / "lone" / "model.zip"
    lone.parent.mkdir()
    lone.write_bytes((run_dir / "final_model.zip").read_bytes())
    assert type(load_model(lone)).__name__ == "PPO"


def interrupt_at(at: int):
    """An SB3 callback that raises KeyboardInterrupt at timestep ``at`` (a simulated Ctrl-C)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Interrupt(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps >= at:
                raise KeyboardInterrupt
            return True

    return Interrupt()


def test_keyboard_interrupt_saves_model(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(train_mod, "train", functools.partial(train_mod.train, callbacks=[interrupt_at(60)]))
    argv = ["--env", ENV, "--algo", "sac", "--timesteps", "1000", "--run-root", str(tmp_path), "--eval-freq", "0", "--checkpoint-freq", "0"]
    assert run_train([*argv, *QUIET, "--hyperparams", "learning_starts=20", "buffer_size=500", "batch_size=32"]) == 130
    run_dir = only_run_dir(tmp_path, "sac")
    assert (run_dir / "interrupted_model.zip").is_file() and (run_dir / "interrupted_replay_buffer.pkl").is_file()
    assert not (run_dir / "final_model.zip").exists()
    cfg = read_config(run_dir)
    assert cfg["outcome"]["status"] == "interrupted" and cfg["outcome"]["num_timesteps"] == 60
    assert "interrupted_model.zip" in capsys.readouterr().err
    assert find_replay_buffer(run_dir / "interrupted_model.zip") == run_dir / "interrupted_replay_buffer.pkl"
    assert load_model(run_dir / "interrupted_model.zip").num_timesteps == 60


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--env", ENV, "--algo", "dqn"], "--algo"),
        (["--env", ENV, "--algo", "sac", "--hyperparams", "learning_starts"], "--hyperparams"),
        (["--env", ENV, "--algo", "sac", "--hyperparams", "x=[1,"], "--hyperparams"),
        (["--env", ENV, "--algo", "sac", "--env-kwargs", "=3"], "--env-kwargs"),
        (["--algo", "sac"], "--env"),
    ],
)
def test_bad_arguments_exit(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        run_train(argv)
    assert exc.value.code == 2
    assert needle in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--env", "JS10/Nope-v0", "--algo", "sac"], "--env"),
        (["--env", ENV, "--algo", "sac", "--hyperparams", "foo=1"], "'foo'"),
        (["--env", ENV, "--algo", "ppo", "--hyperparams", "policy_kwargs=dict(net_arch=[64,"], "policy_kwargs"),
        (["--env", ENV, "--algo", "sac", "--env-kwargs", "task_dof=5"], "--env-kwargs"),
        (["--env", ENV, "--algo", "ppo", "--seed", "499999", "--n-envs", "2"], "--seed"),
        (["--env", ENV, "--algo", "sac", "--resume", "missing.zip"], "--resume"),
        (["--env", ENV, "--algo", "ppo", "--hyperparams", "n_timesteps=0"], "n_timesteps): must be >= 1, got 0"),  # not the 400 000 fallback
        (["--env", ENV, "--algo", "ppo", "--hyperparams", "n_envs=0"], "n_envs): must be >= 1, got 0"),  # not 1
    ],
)
def test_bad_values_error(extra: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run_train([*extra, "--run-root", str(tmp_path / "runs"), *QUIET]) == 2
    err = capsys.readouterr().err
    assert "js10 train: error:" in err and needle in err
    assert not (tmp_path / "runs").exists()  # nothing written for a bad argument


def test_python_api_raises_value_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="--env"):
        train_mod.train("JS10/Nope-v0", "sac", run_root=tmp_path)
    with pytest.raises(TrainConfigError, match="--algo"):
        train_mod.train(ENV, "a2c", run_root=tmp_path)


def test_parse_key_value() -> None:
    assert parse_key_value("learning_rate=3e-4") == ("learning_rate", 3e-4)  # YAML 1.1 would give a string
    assert parse_key_value("train_freq=[1, episode]") == ("train_freq", [1, "episode"])
    assert parse_key_value("policy_kwargs=dict(net_arch=[64, 64])") == ("policy_kwargs", "dict(net_arch=[64, 64])")
    assert parse_key_value("ent_coef=auto") == ("ent_coef", "auto")
    assert parse_key_value("net={pi: [8]}") == ("net", {"pi": [8]})
    with pytest.raises(argparse.ArgumentTypeError):
        parse_key_value("no_equals")


@pytest.mark.parametrize("algo", ["sac", "ppo"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_yaml_hyperparams(env_id: str, algo: str) -> None:
    hp = load_hyperparams(env_id, algo)
    rate = hp["learning_rate"]  # a number or "lin_<number>" (linear decay from it to 0)
    initial_rate = float(rate.removeprefix("lin_")) if isinstance(rate, str) else rate
    fine_tune = algo == "ppo" and env_id == "JS10/Polishing-v1"  # fine-tuned from -v0 (ppo.yml): a smaller rate, larger rollouts
    assert hp["policy"] == "MlpPolicy" and initial_rate == pytest.approx(1e-4 if fine_tune else 3e-4) and hp["gamma"] in (0.98, 0.99)
    assert isinstance(hp.get("env_kwargs", {}), dict)
    assert hp["n_timesteps"] <= (150_000 if algo == "sac" else 500_000)
    kwargs = build_model_kwargs(algo, hp, n_actions=7)
    arch = kwargs["policy_kwargs"]["net_arch"]
    assert arch == [256, 256] or arch == {"pi": [256, 256], "vf": [256, 256]}
    if algo == "sac":
        assert (hp["buffer_size"], hp["batch_size"], hp["train_freq"], hp["gradient_steps"]) == (200_000, 256, 1, 1)
    else:
        rollout = (5, 4096) if fine_tune else (10, None)
        assert hp["n_epochs"] == rollout[0] and (hp["n_steps"] == rollout[1] if fine_tune else 512 <= hp["n_steps"] <= 1024)
        assert (hp["n_steps"] * hp["n_envs"]) % hp["batch_size"] == 0


def test_td3_fallback_and_schedules() -> None:
    assert "td3" in ALGO_NAMES
    hp = load_hyperparams(ENV, "td3")
    kwargs = build_model_kwargs("td3", {**hp, "learning_rate": "lin_1e-3", "train_freq": [1, "episode"]}, n_actions=7)
    assert kwargs["action_noise"] is not None and kwargs["train_freq"] == (1, "episode")
    assert kwargs["learning_rate"](1.0) == pytest.approx(1e-3) and kwargs["learning_rate"](0.0) == pytest.approx(0.0)
    with pytest.raises(TrainConfigError, match="noise_type"):
        build_model_kwargs("ppo", {"noise_type": "normal"})


def test_js10_cli_train(tmp_path: Path) -> None:
    """The same through ``js10_env.cli.main`` (skipped while the other subcommands' modules are missing)."""
    for name in ("js10_env.evaluation", "js10_env.bench", "js10_env.plots"):
        pytest.importorskip(name)
    from js10_env.cli import main

    argv = ["train", "--env", ENV, "--algo", "ppo", "--timesteps", "64", "--n-envs", "1", "--run-root", str(tmp_path), "--eval-freq", "0"]
    assert main([*argv, "--checkpoint-freq", "0", *QUIET, "--hyperparams", "n_steps=64", "batch_size=32", "n_epochs=1"]) == 0
    run_dir = only_run_dir(tmp_path, "ppo")
    assert (run_dir / "final_model.zip").is_file() and (run_dir / "config.yml").is_file()
    check_action(load_model(run_dir / "final_model.zip"))


def _policy_tensors(path: Path) -> dict[str, np.ndarray]:
    model = load_model(path)
    return {k: v.detach().cpu().numpy().copy() for k, v in model.policy.state_dict().items()}


def test_a_run_is_reproduced_to_the_bit_by_its_seed(tmp_path: Path) -> None:
    """Two PPO runs of one command (two envs in the native vector env, the evaluation callback on) end
    with the same weights to the bit and the same evaluation curve; another seed's weights differ. So a
    shipped policy's recorded command makes that policy again on the same machine and versions."""
    small = ["--hyperparams", "n_steps=64", "batch_size=32", "n_epochs=2", "policy_kwargs=dict(net_arch=[16])"]
    argv = ["--env", ENV, "--algo", "ppo", "--n-envs", "2", "--vec", "native", "--timesteps", "256", "--eval-freq", "128", *small, *QUIET]
    for root, seed in (("a", "5"), ("b", "5"), ("c", "6")):
        assert run_train([*argv, "--seed", seed, "--run-root", str(tmp_path / root)]) == 0
    a, b, c = (only_run_dir(tmp_path / root, "ppo") for root in ("a", "b", "c"))
    want, got, other = (_policy_tensors(run / "final_model.zip") for run in (a, b, c))
    assert want.keys() == got.keys() and all(np.array_equal(want[k], got[k]) for k in want)
    assert (a / "eval_curve.csv").read_text() == (b / "eval_curve.csv").read_text()
    assert not all(np.array_equal(want[k], other[k]) for k in want)


def test_init_from_starts_a_new_run_from_another_ids_weights(tmp_path: Path) -> None:
    """A -v0 model's weights start a -v1 run: at learning rate 0 the final weights are the source's
    to the bit, the new run's config records where they came from, and a fresh run's are not."""
    small = ["--hyperparams", "n_steps=64", "batch_size=32", "n_epochs=1", "policy_kwargs=dict(net_arch=[16])"]
    argv = ["--env", ENV, "--algo", "ppo", "--n-envs", "1", "--timesteps", "64", "--run-root", str(tmp_path / "src"), "--eval-freq", "0", *small]
    assert run_train(argv + QUIET[:3]) == 0
    source = only_run_dir(tmp_path / "src", "ppo") / "final_model.zip"
    frozen = [*small, "learning_rate=0.0"]
    v1 = ["--env", "JS10/FreeMotion-v1", "--algo", "ppo", "--n-envs", "1", "--timesteps", "64", "--eval-freq", "0", *QUIET[:3]]
    v1 += ["--env-kwargs", "observation_extras=[]"]  # the YAML's -v1 extras would widen the source's 53 observations
    assert run_train([*v1, "--run-root", str(tmp_path / "init"), "--init-from", str(source), *frozen]) == 0
    run_dir = next((tmp_path / "init" / "FreeMotion-v1").glob("ppo_seed0_*"))
    want, got = _policy_tensors(source), _policy_tensors(run_dir / "final_model.zip")
    assert want.keys() == got.keys() and all(np.array_equal(want[k], got[k]) for k in want)
    assert read_config(run_dir)["initialized_from"] == str(source.resolve())
    assert read_config(run_dir)["initialized_from_sha256"] == hashlib.sha256(source.read_bytes()).hexdigest()
    from js10_env.agents.ship import ship

    meta = json.loads(ship(run_dir, tmp_path / "shipped").with_suffix(".json").read_text())
    assert meta["initialized_from"] == str(source.resolve())  # outside the repo: as given
    assert meta["initialized_from_sha256"] == hashlib.sha256(source.read_bytes()).hexdigest()
    assert f"--init-from {source.resolve()}" in (run_dir / "command.txt").read_text()
    assert run_train([*v1, "--run-root", str(tmp_path / "fresh"), *frozen]) == 0
    fresh = _policy_tensors(next((tmp_path / "fresh" / "FreeMotion-v1").glob("ppo_seed0_*")) / "final_model.zip")
    assert not all(np.array_equal(want[k], fresh[k]) for k in want)


def test_init_from_widens_a_source_without_extras_to_a_run_with_them(tmp_path: Path) -> None:
    """A 53-observation source starts a run with the -v1 YAML's observation extras: at learning rate 0
    the new policy's weights on the 53 values are the source's, its weights on the extras are zero, and so
    it acts as the source does on the 53 values whatever the extras hold (checked with the source model)."""
    small = ["--hyperparams", "n_steps=64", "batch_size=32", "n_epochs=1", "policy_kwargs=dict(net_arch=[16])"]
    argv = ["--env", ENV, "--algo", "ppo", "--n-envs", "1", "--timesteps", "64", "--run-root", str(tmp_path / "src"), "--eval-freq", "0", *small]
    assert run_train(argv + QUIET[:3]) == 0
    source_path = only_run_dir(tmp_path / "src", "ppo") / "final_model.zip"
    v1 = ["--env", "JS10/FreeMotion-v1", "--algo", "ppo", "--n-envs", "1", "--timesteps", "64", "--eval-freq", "0", *QUIET[:3]]
    assert run_train([*v1, "--run-root", str(tmp_path / "init"), "--init-from", str(source_path), *small, "learning_rate=0.0"]) == 0
    run_dir = next((tmp_path / "init" / "FreeMotion-v1").glob("ppo_seed0_*"))
    env = gym.make("JS10/FreeMotion-v1", **read_config(run_dir)["env_kwargs"])
    size = env.observation_space.shape[0]
    env.close()
    assert size > 53 and read_config(run_dir)["initialized_observation_added"] == size - 53
    source, widened = load_model(source_path), load_model(run_dir / "final_model.zip")
    assert widened.observation_space.shape == (size,)
    first = widened.policy.state_dict()["mlp_extractor.policy_net.0.weight"].cpu().numpy()
    assert np.array_equal(first[:, :53], source.policy.state_dict()["mlp_extractor.policy_net.0.weight"].cpu().numpy())
    assert not first[:, 53:].any()
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1.0, 1.0, (8, size)).astype(np.float32)
    want, _ = source.predict(obs[:, :53], deterministic=True)
    got, _ = widened.predict(obs, deterministic=True)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


def test_init_from_refuses_what_cannot_fit(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from js10_env.shipped import get_policy

    polishing = get_policy("shipped:Polishing-v0/ppo_seed0").path
    base = ["--env", ENV, "--algo", "ppo", "--timesteps", "64", "--run-root", str(tmp_path), *QUIET]
    cases = [
        (["--init-from", str(tmp_path / "missing.zip")], "no model at"),
        (["--init-from", str(polishing)], "shape"),  # 15 actions into a 7-action env
        (["--algo", "sac", "--init-from", str(polishing)], "trained with ppo, not --algo sac"),
        (["--init-from", str(polishing), "--resume", str(polishing)], "not with --resume"),
    ]
    for extra, needle in cases:
        assert run_train([*base, *extra]) == 2
        assert needle in capsys.readouterr().err, needle


def test_a_run_folder_is_evaluated_with_the_env_kwargs_it_was_trained_with(tmp_path: Path) -> None:
    """``js10 eval --policy <run folder>`` (and a lone copy of its model) resolve to the env id and
    env kwargs of training: from the run's config.yml, else from the identity entry in the file;
    before, a model without a .json beside it ran on the env's defaults, silently."""
    import shutil

    from js10_env.errors import ConfigError
    from js10_env.evaluation import policy_env_id, resolve_policy

    small = ["--hyperparams", "n_steps=64", "batch_size=32", "n_epochs=1", "policy_kwargs=dict(net_arch=[16])"]
    argv = ["--env", "JS10/FreeMotion-v1", "--algo", "ppo", "--n-envs", "1", "--timesteps", "64", "--eval-freq", "0", *QUIET[:3], *small]
    assert run_train([*argv, "--run-root", str(tmp_path), "--env-kwargs", "residual_scale=0.25", "offset_servo_gain=12.0"]) == 0
    run_dir = next((tmp_path / "FreeMotion-v1").glob("ppo_seed0_*"))
    trained = read_config(run_dir)["env_kwargs"]
    assert trained["offset_servo_gain"] == 12.0 and trained["residual_scale"] == 0.25  # the YAML's, with the two overrides
    assert policy_env_id(str(run_dir)) == "JS10/FreeMotion-v1"
    assert resolve_policy(str(run_dir), None).env_kwargs == trained
    lone = tmp_path / "elsewhere" / "model.zip"  # no .json, no config.yml: the identity entry js10 train wrote
    lone.parent.mkdir()
    shutil.copy(run_dir / "final_model.zip", lone)
    assert policy_env_id(str(lone)) == "JS10/FreeMotion-v1"
    assert resolve_policy(str(lone), None).env_kwargs == trained
    with pytest.raises(ConfigError, match="was trained on JS10/FreeMotion-v1"):
        resolve_policy(str(run_dir), "JS10/FreeMotion-v0")


def test_a_run_records_the_tracked_files_that_differ_from_its_commit(tmp_path: Path) -> None:
    """``git_uncommitted`` (config.yml, and a shipped policy's .json): the tracked files changed
    since HEAD, untracked ones left out; empty on a clean tree, None outside a repository."""
    import subprocess

    def git(*args: str) -> None:
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    git("init", "-q")
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 1\n")
    git("add", "a.py", "b.py")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "init")
    assert train_mod._git_uncommitted(tmp_path) == []
    (tmp_path / "b.py").write_text("y = 2\n")
    (tmp_path / "new.py").write_text("z = 0\n")  # untracked: not listed
    assert train_mod._git_uncommitted(tmp_path) == ["b.py"]
    outside = tmp_path.parent / f"{tmp_path.name}_no_repository"
    outside.mkdir()
    assert train_mod._git_uncommitted(outside) is None
