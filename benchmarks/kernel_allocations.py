"""How many heap allocations numba's kernels make per env step, per env id: the compiled physics
loop (``sim_loop.run_physics_steps``: the model terms, A^-1, the OSC, the potentials) and the
per-policy-step kernels. numba counts them only when its statistics are compiled in, so run it with
``NUMBA_NRT_STATS=1`` and a fresh ``NUMBA_CACHE_DIR``. For a before/after, run it once per
checkout (``PYTHONPATH=<checkout>``).

Zero actions from seed 3, 5 warm-up env steps, then ``--steps`` counted ones.
Run: NUMBA_NRT_STATS=1 NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/kernel_allocations.py [--steps 20] [--env ID ...]
"""

from __future__ import annotations

import argparse
import os
import warnings

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
DEFAULT_IDS = ("JS10/FreeMotion-v1", "JS10/SingularApproach-v1", "JS10/ObstacleCircling-v1", "JS10/Polishing-v1", "JS10/ObstacleCircling-v2")


def main(argv: list[str] | None = None) -> int:
    import gymnasium as gym
    from numba.core.runtime import rtsys

    import js10_env

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--env", action="append", help="env ids (default: the four -v1 tasks and ObstacleCircling-v2)")
    args = parser.parse_args(argv)
    if os.environ.get("NUMBA_NRT_STATS") != "1":
        parser.error("set NUMBA_NRT_STATS=1 (and a fresh NUMBA_CACHE_DIR): numba counts allocations only then")
    print(f"js10_env from {os.path.dirname(js10_env.__file__)}")
    for env_id in args.env or DEFAULT_IDS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = gym.make(env_id).unwrapped
        env.reset(seed=3)
        action = np.zeros(env.action_space.shape)
        for _ in range(5):
            env.step(action)
        before = rtsys.get_allocation_stats().alloc
        for _ in range(args.steps):
            env.step(action)
        per_step = (rtsys.get_allocation_stats().alloc - before) / args.steps
        print(f"{env_id}: {per_step:.1f} numba allocations per env step ({env.physics.frame_skip} physics steps)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
