"""Is this checkout as fast as another one? Runs ``benchmarks/bench_env.py`` of each checkout in
turn (A, B, A, B, ...; each in its own process with that checkout first on ``sys.path``) and
prints, per env id, every run's env-step cost in raw ``mj_step``s (bench_env's interleaved
measurement, which the machine's drift changes much less than a rate) and the medians.

For refactors that must not slow the env: ``git worktree add /tmp/old <commit>`` then
``python benchmarks/speed_ab.py --checkout /tmp/old``. A checkout's first run may include
numba's compile; ``--warmup`` (default 1) runs each side once unrecorded first.
Run: python benchmarks/speed_ab.py --checkout DIR [--runs 3] [--env ID ...] [--steps 200] [--rounds 15]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def costs(checkout: Path, env_ids: list[str], steps: int, rounds: int) -> dict[str, float]:
    """One bench_env run of ``checkout``: env id -> cost in raw mj_steps."""
    cmd = [sys.executable, "-W", "ignore", str(checkout / "benchmarks" / "bench_env.py"), "--steps", str(steps), "--repeats", "1", "--rounds", str(rounds)]
    for e in env_ids:
        cmd += ["--env", e]
    env = {**os.environ, "PYTHONPATH": str(checkout), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd="/tmp", env=env).stdout
    found = {}
    for line in out.splitlines():  # rows: id, env/s 1 proc, env/s 2 Subproc, physics/s, raw/s, ratio, cost, env/s at raw
        parts = line.split()
        if parts and parts[0] in env_ids:
            found[parts[0]] = float(parts[-2])
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--checkout", required=True, type=Path, help="the other checkout (B)")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--warmup", type=int, default=1)
    parser.add_argument("--env", action="append", default=None)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args()
    env_ids = args.env or ["JS10/FreeMotion-v0", "JS10/SingularApproach-v0", "JS10/ObstacleCircling-v0", "JS10/Polishing-v0"]
    sides = {"this": HERE, "other": args.checkout.resolve()}
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in sides}
    for i in range(args.warmup + args.runs):
        for name, path in sides.items():
            result = costs(path, env_ids, args.steps, args.rounds)
            if i >= args.warmup:
                runs[name].append(result)
    print(f"cost of an env step in raw mj_steps (this = {HERE}, other = {sides['other']}); {args.runs} runs each, interleaved")
    print(f"{'env id':28s} {'this: runs':>24s} {'median':>7s} {'other: runs':>24s} {'median':>7s} {'this/other':>10s}")
    for e in env_ids:
        a = [r[e] for r in runs["this"]]
        b = [r[e] for r in runs["other"]]
        ma, mb = statistics.median(a), statistics.median(b)
        print(f"{e:28s} {' '.join(f'{v:5.1f}' for v in a):>24s} {ma:7.1f} {' '.join(f'{v:5.1f}' for v in b):>24s} {mb:7.1f} {ma / mb:10.3f}")


if __name__ == "__main__":
    main()
