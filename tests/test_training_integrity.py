"""Training integrity: Ctrl-C during ``js10 train`` and ``--resume``, and the policy-file check.

- A tiny SAC training runs in a subprocess (its own process group, as a terminal runs it) and
  gets SIGINT once it has written its first checkpoint: it exits with 130 leaving
  ``interrupted_model.zip``; ``js10 train --resume`` of that file (as the message says) continues
  in the same run folder to the requested total, the evaluations going on from the run's own.
- :func:`js10_env.policy_files.check_policy_file` refuses, each with a clear
  ``PolicyFileError``: a missing file, a file that is no zip, a truncated zip, a zip whose
  contents fail their CRC, a zip that is no SB3 model, a policy trained on another env id (its
  ``.json``, its run's config.yml, its identity entry) or with another observation or action
  layout (its identity entry, or its spaces); it accepts the zips ``js10 train`` writes (which
  hold the identity entry) and the shipped ones.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from js10_env.agents.train import load_model
from js10_env.policy_files import IDENTITY_ENTRY, PolicyFileError, check_policy_file, write_identity
from js10_env.shipped import get_policy

ENV = "JS10/FreeMotion-v0"
TOTAL = 1200
TRAIN = [sys.executable, "-m", "js10_env.cli", "train", "--env", ENV, "--algo", "sac", "--no-progress", "--verbose", "0"]
EVERY = ["--eval-freq", "300", "--eval-episodes", "1", "--checkpoint-freq", "100"]
SMALL = ["learning_starts=50", "buffer_size=5000", "batch_size=16", "policy_kwargs=dict(net_arch=[16, 16])"]

pytestmark = pytest.mark.filterwarnings("ignore:.*is out of date.*")


def _read_config(run_dir: Path) -> dict:
    return yaml.safe_load((run_dir / "config.yml").read_text())


@pytest.fixture(scope="module")
def interrupted_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str]:
    """A SAC run to TOTAL steps Ctrl-C'd after its first checkpoint: (run folder, steps done, stderr)."""
    root = tmp_path_factory.mktemp("runs")
    command = [*TRAIN, "--timesteps", str(TOTAL), "--run-root", str(root), *EVERY, "--hyperparams", *SMALL]
    # SIGINT back to its default in the child: a shell running this suite in the background (CI
    # without job control) passes SIGINT down ignored, and Python then installs no KeyboardInterrupt
    proc = subprocess.Popen(
        command, cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # noqa: PLW1509 - the child only resets a signal
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 180
        while not list(root.glob("FreeMotion-v0/*/checkpoints/sac_*_steps.zip")):  # training is under way
            if proc.poll() is not None or time.monotonic() > deadline:
                out, err = proc.communicate()
                pytest.fail(f"no checkpoint before the run ended (rc {proc.returncode}):\n{err[-3000:]}")
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C in a terminal: the whole process group
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err[-3000:]
    (run_dir,) = root.glob("FreeMotion-v0/sac_seed0_*")
    steps = _read_config(run_dir)["outcome"]["num_timesteps"]
    return run_dir, steps, err


def test_ctrl_c_leaves_a_checkpoint(interrupted_run: tuple[Path, int, str]) -> None:
    run_dir, steps, err = interrupted_run
    cfg = _read_config(run_dir)
    assert cfg["outcome"]["status"] == "interrupted" and 100 <= steps < TOTAL
    model_file = run_dir / "interrupted_model.zip"
    assert f"--resume {model_file}" in err
    assert (run_dir / "interrupted_replay_buffer.pkl").is_file()
    info = check_policy_file(model_file, ENV)
    assert info.num_timesteps == steps and info.identity["env_id"] == ENV and info.identity["observation_size"] == 53
    for checkpoint in (run_dir / "checkpoints").glob("sac_*_steps.zip"):  # none half-written
        assert check_policy_file(checkpoint, ENV).num_timesteps == int(checkpoint.stem.split("_")[1])


def test_resume_continues_to_the_total_in_the_same_run_folder(interrupted_run: tuple[Path, int, str], tmp_path: Path) -> None:
    original, steps, _ = interrupted_run
    run_dir = tmp_path / original.name  # a copy: the fixture's folder stays as it was
    shutil.copytree(original, run_dir)
    before = np.load(run_dir / "evaluations.npz")["timesteps"].tolist() if (run_dir / "evaluations.npz").is_file() else []
    command = [*TRAIN, "--resume", str(run_dir / "interrupted_model.zip"), *EVERY]
    result = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr[-3000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == [run_dir.name]  # no other run folder (nor runs/)
    cfg = _read_config(run_dir)
    assert cfg["total_timesteps"] == TOTAL and cfg["outcome"]["status"] == "completed" and cfg["outcome"]["num_timesteps"] == TOTAL
    assert cfg["resumes"][0]["at_timesteps"] == steps and cfg["resumes"][0]["previous_outcome"]["status"] == "interrupted"
    assert cfg["hyperparams"]["batch_size"] == 16 and cfg["outcome"]["resumed_replay_buffer"].endswith("interrupted_replay_buffer.pkl")
    assert cfg["outcome"]["wall_time_s"] >= cfg["resumes"][0]["previous_outcome"]["wall_time_s"]
    assert load_model(run_dir / "final_model.zip").num_timesteps == TOTAL
    assert check_policy_file(run_dir / "final_model.zip", ENV).num_timesteps == TOTAL
    assert check_policy_file(run_dir / "best_model.zip", ENV).identity["env_id"] == ENV
    after = np.load(run_dir / "evaluations.npz")["timesteps"].tolist()
    assert after[: len(before)] == before and after == sorted(after) and after[-1] > steps  # the run's own, then on
    assert (run_dir / "tb" / f"progress_from_{steps}_steps.csv").is_file() and (run_dir / "tb" / "progress.csv").is_file()
    assert max(int(p.stem.split("_")[1]) for p in (run_dir / "checkpoints").glob("sac_*_steps.zip")) > steps
    assert "# resumed from" in (run_dir / "command.txt").read_text()


# --------------------------------------------------------------------------- check_policy_file


def _shipped_copy(tmp_path: Path, name: str = "shipped:FreeMotion-v0/ppo_seed0", with_json: bool = True) -> Path:
    shipped = get_policy(name)
    folder = tmp_path / "policy"
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / shipped.path.name
    shutil.copyfile(shipped.path, target)
    if with_json:
        shutil.copyfile(shipped.path.with_suffix(".json"), target.with_suffix(".json"))
    return target


def _without_identity(path: Path) -> None:
    """Rewrite the zip at ``path`` without its identity entry (as the files shipped before it existed)."""
    with zipfile.ZipFile(path) as zf:
        entries = {n: zf.read(n) for n in zf.namelist() if n != IDENTITY_ENTRY}
    with zipfile.ZipFile(path, "w") as zf:
        for name, data in entries.items():
            zf.writestr(name, data)


def test_shipped_copy_passes(tmp_path: Path) -> None:
    info = check_policy_file(_shipped_copy(tmp_path), ENV)
    assert info.env_id == ENV and info.observation_shape == (53,) and info.action_shape == (7,)


def test_missing_and_non_zip_files_are_refused(tmp_path: Path) -> None:
    with pytest.raises(PolicyFileError, match="does not exist"):
        check_policy_file(tmp_path / "nothing.zip", ENV)
    text = tmp_path / "notes.zip"
    text.write_text("not a zip\n")
    with pytest.raises(PolicyFileError, match="corrupt or truncated"):
        check_policy_file(text, ENV)


def test_truncated_zip_is_refused(tmp_path: Path) -> None:
    path = _shipped_copy(tmp_path)
    data = path.read_bytes()
    for keep in (1000, len(data) // 2, len(data) - 10):
        path.write_bytes(data[:keep])
        with pytest.raises(PolicyFileError, match="truncated"):
            check_policy_file(path, ENV)


def test_corrupt_zip_is_refused(tmp_path: Path) -> None:
    path = _shipped_copy(tmp_path)
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("policy.pth")
    data = bytearray(path.read_bytes())
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)  # the entry's data
    for i in range(start + 100, start + 140):
        data[i] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(PolicyFileError, match="corrupt"):
        check_policy_file(path, ENV)


def test_zip_that_is_no_sb3_model_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "model.zip"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("data", "{}")
    with pytest.raises(PolicyFileError, match=r"truncated or no Stable-Baselines3 model.*policy\.pth"):
        check_policy_file(path, ENV)
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("data", "not json")
        zf.writestr("policy.pth", b"")
    with pytest.raises(PolicyFileError, match="no JSON"):
        check_policy_file(path, ENV)


def test_policy_of_another_env_id_is_refused(tmp_path: Path) -> None:
    path = _shipped_copy(tmp_path)
    with pytest.raises(PolicyFileError, match=r"trained on JS10/FreeMotion-v0 \(per its identity entry\), not on JS10/SingularApproach-v0"):
        check_policy_file(path, "JS10/SingularApproach-v0")  # the entry that js10 train writes into the zip comes first
    _without_identity(path)  # its .json says FreeMotion-v0
    with pytest.raises(PolicyFileError, match=r"trained on JS10/FreeMotion-v0 \(per its ppo_seed0\.json\), not on JS10/SingularApproach-v0"):
        check_policy_file(path, "JS10/SingularApproach-v0")
    path.with_suffix(".json").unlink()
    (path.parent / "config.yml").write_text(yaml.safe_dump({"env_id": ENV}))  # as in a training run folder
    with pytest.raises(PolicyFileError, match="per its run's config.yml"):
        check_policy_file(path, "JS10/ObstacleCircling-v0")
    (path.parent / "config.yml").unlink()
    write_identity(path, {"env_id": "JS10/FreeMotion-v1"})
    with pytest.raises(PolicyFileError, match="per its identity entry"):
        check_policy_file(path, ENV)


def test_policy_of_another_layout_is_refused(tmp_path: Path) -> None:
    path = _shipped_copy(tmp_path, with_json=False)
    from js10_env.observation import OBS_LAYOUT

    layout = {k: list(v) for k, v in OBS_LAYOUT.items()}
    layout["tool_twist"], layout["reference_position"] = layout["reference_position"], layout["tool_twist"]  # reordered
    write_identity(path, {"env_id": ENV, "observation_layout": layout, "observation_size": 53, "js10_env": "0.0.1"})
    with pytest.raises(PolicyFileError, match=r"another observation layout.*reference_position.*tool_twist"):
        check_policy_file(path, ENV)
    write_identity(path, {"env_id": ENV, "action_layout": {"offsets": [0, 3], "log_stiffness": [3, 6]}})
    with pytest.raises(PolicyFileError, match="action layout"):
        check_policy_file(path, ENV)
    polishing = _shipped_copy(tmp_path / "other", "shipped:Polishing-v0/ppo_seed0", with_json=False)
    with pytest.raises(PolicyFileError, match=r"actions of shape \(15,\).*takes \(7,\)"):  # no record beside it: its spaces tell
        check_policy_file(polishing, ENV)


def test_identity_entry_is_ignored_by_sb3_and_replaced_not_duplicated(tmp_path: Path) -> None:
    path = _shipped_copy(tmp_path, with_json=False)
    write_identity(path, {"env_id": ENV})
    write_identity(path, {"env_id": ENV, "note": "second"})
    with zipfile.ZipFile(path) as zf:
        assert zf.namelist().count(IDENTITY_ENTRY) == 1 and json.loads(zf.read(IDENTITY_ENTRY))["note"] == "second"
    assert load_model(path).observation_space.shape == (53,)
