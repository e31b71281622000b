"""First-use cost of the compiled kernels: each task's construction, reset and first env step in
a fresh process with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new folder, so the
package's own cache is left alone), then the same in a second process that finds the cache.

The first step compiles the kernels the task needs (numba, ``cache=True``); later processes
load them from the cache, as SubprocVecEnv workers and later runs do. The last row is a Polishing
env that records a trace (``record_trace=True``, as the figures do), which runs the step-by-step path. ``--checkout DIR``
measures the package in another checkout (e.g. an earlier commit's worktree) instead.
Run: python benchmarks/cold_start.py [--checkout DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, sys, time
if len(sys.argv) > 1:
    sys.path.insert(0, sys.argv[1])
t = time.perf_counter()
from js10_env.env import JS10Env
out = {"import": time.perf_counter() - t}
CASES = (
    ("FreeMotion", {}, ""), ("FreeMotion", {"task_dof": 6}, "-6dof"), ("SingularApproach", {}, ""), ("ObstacleCircling", {}, ""),
    ("Polishing", {}, ""), ("Polishing", {"record_trace": True}, "-traced"),
)  # the last: the step-by-step path that a recorded trace (the figures) runs
for task, kwargs, suffix in CASES:
    t = time.perf_counter()
    env = JS10Env(task=task, **kwargs)
    env.reset(seed=0)
    t1 = time.perf_counter()
    env.step(env.action_space.sample())
    name = task + suffix
    out[name] = (t1 - t, time.perf_counter() - t1, getattr(env, "physics_loop", "per-step"))
import js10_env
out["package"] = js10_env.__file__
print(json.dumps(out))
"""


def run(cache: str, checkout: str | None) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    command = [sys.executable, "-c", CHILD] + ([checkout] if checkout else [])
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--checkout", help="a checkout of the repository whose js10_env to measure")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        for label in ("empty cache", "warm cache"):
            result = run(cache, args.checkout)
            package = result.pop("package")
            total = result["import"] + sum(v[0] + v[1] for k, v in result.items() if k != "import")
            print(f"{label}: import {result['import']:.1f} s, total {total:.1f} s ({package})")
            for name, value in result.items():
                if name != "import":
                    build, first, loop = value
                    print(f"  {name:18s} construct+reset {build:5.1f} s, first step {first:5.1f} s ({loop} loop)")


if __name__ == "__main__":
    main()
