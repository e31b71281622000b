"""Rerun a shipped policy's recorded training command and compare the weights it ends with against the
shipped file's, to the bit.

The command is the ``command`` of the policy's ``.json`` (``js10 train ...``), run with a fresh
``--run-root`` under ``--work`` (and ``--no-progress``); nothing else of it changes. A run started
from another model (``--init-from``) needs that file as it was: the script refuses one whose SHA-256
is not the ``initialized_from_sha256`` the ``.json`` records (an older file is in git history). Runs
take minutes (FreeMotion-v0's 80k steps: about 4 min on 2 cores). The same weights come back only with
the same code, package versions and machine type: the script prints where the ``.json``'s ``git_commit``
and ``versions`` differ from today's (a policy trained on an older env, or another MuJoCo, may train to
other weights from the same command).

Run: python benchmarks/reproduce_shipped.py shipped:FreeMotion-v0/ppo_seed0 [--work /tmp/js10-reproduce]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np


def _option(argv: list[str], name: str) -> str | None:
    return argv[argv.index(name) + 1] if name in argv else None


def reproduce_command(meta: dict, run_root: Path) -> list[str]:
    """The recorded command as an argv with ``--run-root`` replaced; SystemExit if it cannot be rerun as recorded."""
    argv = shlex.split(meta.get("command") or "")
    if argv[:2] != ["js10", "train"]:
        raise SystemExit(f"the .json's command is not a js10 train command: {meta.get('command')!r}")
    init = _option(argv, "--init-from")
    if init is not None:
        want = meta.get("initialized_from_sha256")
        got = hashlib.sha256(Path(init).read_bytes()).hexdigest() if Path(init).is_file() else None
        if got is None or got != want:
            raise SystemExit(f"--init-from {init}: {'missing' if got is None else 'changed since'} (the run started from SHA-256 {want}; restore it from git)")
    if "--run-root" in argv:
        i = argv.index("--run-root")
        del argv[i : i + 2]
    return [sys.executable, "-m", "js10_env.cli", *argv[1:], "--run-root", str(run_root), "--no-progress"]


def provenance_differences(meta: dict) -> list[str]:
    """Where the run's recorded code and versions differ from this checkout's and this environment's."""
    from js10_env.agents.train import _git_commit, _versions

    out = []
    then, now = meta.get("git_commit"), _git_commit()
    if then and now and then != now:
        repo = Path(__file__).resolve().parents[1]
        changed = subprocess.run(["git", "diff", "--quiet", then, now, "--", "js10_env"], capture_output=True, cwd=repo).returncode
        out.append(f"git commit {then[:10]} then, {now[:10]} now ({'js10_env differs' if changed else 'js10_env the same'})")
    recorded, current = meta.get("versions") or {}, _versions()
    out += [f"{k} {recorded[k]} then, {current.get(k)} now" for k in sorted(recorded) if recorded[k] != current.get(k)]
    return out


def same_weights(shipped: Path, reproduced: Path) -> tuple[bool, list[str]]:
    """Whether every policy tensor is equal to the bit; the names of those that differ."""
    from js10_env.agents.train import load_model

    a, b = (load_model(str(p)).policy.state_dict() for p in (shipped, reproduced))
    if a.keys() != b.keys():
        return False, sorted(set(a) ^ set(b))
    differ = [k for k in a if not np.array_equal(a[k].cpu().numpy(), b[k].cpu().numpy())]
    return not differ, differ


def main() -> None:
    from js10_env.shipped import PREFIX, get_policy

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("policy", help="shipped:<Task>-v<N>/<stem>")
    p.add_argument("--work", default=None, help="folder for the rerun (default: a new temporary folder)")
    args = p.parse_args()
    policy = get_policy(args.policy.removeprefix(PREFIX))
    work = Path(args.work or tempfile.mkdtemp(prefix="js10-reproduce-"))
    argv = reproduce_command(policy.metadata, work)
    for line in provenance_differences(policy.metadata):
        print("differs from the recorded run:", line, flush=True)
    print("running:", shlex.join(argv[2:]), flush=True)
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    subprocess.run(argv, check=True, env=env, stdout=subprocess.DEVNULL)
    runs = sorted(work.glob("*/*/final_model.zip"))
    if len(runs) != 1:
        raise SystemExit(f"expected one finished run under {work}, found {len(runs)}")
    same, differ = same_weights(policy.path, runs[0])
    print(f"{policy.spec}: {'the same weights to the bit' if same else 'different weights: ' + ', '.join(differ)} ({runs[0]})")
    raise SystemExit(0 if same else 1)


if __name__ == "__main__":
    main()
