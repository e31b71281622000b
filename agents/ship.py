"""Ship a finished training run as a policy that ``js10 bench`` and ``js10 eval`` score.

Copies the run's ``final_model.zip`` (always the final model: no checkpoint is picked after
looking at scores) to ``agents/policies/<Task>/<algo>_seed<S>.zip`` (``<Task>-v<N>/`` for env ids
past ``-v0``) with a ``.json`` beside it holding what made it: env id, algorithm, seed, timesteps,
wall time, the training command, the env kwargs (a residual policy needs its ``residual_base``)
the run's git commit and, for a run started from another model's weights (``--init-from``), that file
(repository-relative) and its SHA-256. Once installed it is known by name as
``shipped:<Task>-v<N>/<algo>_seed<S>`` (the version from the env id; see :mod:`js10_env.shipped`).

Run: python -m js10_env.agents.ship RUN_DIR [RUN_DIR ...] [--dest agents/policies]
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Any

import yaml

DEFAULT_DEST = Path(__file__).resolve().parent / "policies"


def ship(run_dir: str | Path, dest: str | Path = DEFAULT_DEST) -> Path:
    """Copy a completed run's final model and write its metadata; returns the shipped zip."""
    run = Path(run_dir)
    config_path = run / "config.yml"
    if not config_path.is_file():
        raise FileNotFoundError(f"run_dir {str(run)!r} has no config.yml (not a js10 train run folder)")
    config: dict[str, Any] = yaml.safe_load(config_path.read_text())
    outcome = config.get("outcome") or {}
    if outcome.get("status") != "completed":
        raise ValueError(f"run_dir {str(run)!r} did not complete (status {outcome.get('status')!r}); ship finished runs only")
    model = run / "final_model.zip"
    env_name = config["env_id"].split("/")[-1].removesuffix("-v0")
    name = f"{config['algo']}_seed{config['seed']}"
    out_dir = Path(dest) / env_name
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}.zip"
    shutil.copyfile(model, target)
    command = (run / "command.txt").read_text().strip().splitlines()
    meta = {
        "env_id": config["env_id"],
        "algo": config["algo"],
        "seed": config["seed"],
        "timesteps": outcome.get("num_timesteps"),
        "wall_time_s": outcome.get("wall_time_s"),
        "env_steps_per_s": outcome.get("env_steps_per_s"),
        "command": command[-1] if command else "",
        "env_kwargs": config.get("env_kwargs") or {},
        "hyperparams": config.get("hyperparams"),
        "training_env_seeds": config.get("training_env_seeds"),
        "git_commit": config.get("git_commit"),
        "versions": config.get("versions"),
    }
    if config.get("git_uncommitted"):  # tracked files that differed from git_commit when the run started
        meta["git_uncommitted"] = config["git_uncommitted"]
    if config.get("initialized_from"):  # the weights it started from (the file may since have been replaced)
        meta["initialized_from"] = _repo_relative(config["initialized_from"])
        meta["initialized_from_sha256"] = config.get("initialized_from_sha256")
    target.with_suffix(".json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
    return target


def _repo_relative(path: str) -> str:
    """``path`` relative to the repository holding this package where it lies inside it (then
    ``git show <git_commit>:<path>`` gives the file as it was at training), else as given."""
    repo = Path(__file__).resolve().parent.parent
    try:
        return str(Path(path).resolve().relative_to(repo))
    except ValueError:
        return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="js10 train run folders")
    parser.add_argument("--dest", default=str(DEFAULT_DEST))
    args = parser.parse_args()
    for run in args.runs:
        print(ship(run, args.dest))


if __name__ == "__main__":
    main()
