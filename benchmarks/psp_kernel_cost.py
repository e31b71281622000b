"""What one call of the obstacle potential's kernel costs (``kernels.obstacle_psp_torque``, eq. 4.5-4.7,
run at every physics step of ObstacleCircling): microseconds per call from Python, and, with
``NUMBA_NRT_STATS=1`` in the environment (and a fresh ``NUMBA_CACHE_DIR``, since the statistics are
compiled in), numba's heap allocations per call.

Two readings of the potential on ObstacleCircling-v1's state after 10 zero-action steps of seed
2 000 000: the default (the 11 segment PSPs, each with its own Lambda_i) and the shipped policies'
(the thesis's 5 PSPs with the tool's Lambda(X), k_o 4, 0.6 m).
For a before/after, run it once per checkout: ``PYTHONPATH=<checkout> python benchmarks/psp_kernel_cost.py``.
Each run also prints a SHA-256 of the kernel's outputs (torque, clearance, speed) at ``--states`` random states
around that one (joint angles, speeds, mass matrix and obstacle centre perturbed; the inverse's floor at 1e-3
and at 10, its rare path), so two checkouts' kernels can be compared to the bit.

Run: NUMBA_NRT_STATS=1 NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/psp_kernel_cost.py [--calls 20000] [--states 400]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import time

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
READINGS = {
    "segment PSPs, own Lambda_i (default)": {},
    "thesis PSPs, the tool's Lambda (shipped)": {"obstacle_points": "thesis", "obstacle_inertia": "tool", "obstacle_gain": 4.0, "obstacle_influence": 0.6},
}


def main(argv: list[str] | None = None) -> int:
    import gymnasium as gym
    from numba.core.runtime import rtsys

    import js10_env
    from js10_env.control.kernels import obstacle_psp_torque

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--states", type=int, default=400, help="random states of the output digest")
    args = parser.parse_args(argv)
    counting = os.environ.get("NUMBA_NRT_STATS") == "1"
    print(f"js10_env from {os.path.dirname(js10_env.__file__)}")
    for label, kwargs in READINGS.items():
        env = gym.make("JS10/ObstacleCircling-v1", **kwargs).unwrapped
        env.reset(seed=2_000_000)
        for _ in range(10):
            env.step(np.zeros(env.action_space.shape))
        p, s = env.obstacle_potential, env.state
        joints, seg_joint, seg_place, starts, ends, radii = p.kernel_args
        call_args = (
            s.q, s.qd, joints, seg_joint, seg_place, starts, ends, radii, p.center, p.obstacle.radius, p.gain, p.influence, 1e-3,
            s.mass_matrix_inv, True, s.jacobian, p.tool_inertia,
        )  # fmt: skip
        obstacle_psp_torque(*call_args)
        before = rtsys.get_allocation_stats().alloc if counting else 0
        obstacle_psp_torque(*call_args)
        allocations = rtsys.get_allocation_stats().alloc - before if counting else 0
        start = time.perf_counter()
        for _ in range(args.calls):
            obstacle_psp_torque(*call_args)
        per_call = (time.perf_counter() - start) / args.calls * 1e6
        counted = f"{allocations} allocations per call" if counting else "allocations not counted (set NUMBA_NRT_STATS=1)"
        digest = hashlib.sha256()
        rng = np.random.default_rng(0)
        for _ in range(args.states):
            q, qd = s.q + rng.normal(0.0, 0.6, 6), rng.normal(0.0, 1.0, 6)
            mass_inv = s.mass_matrix_inv + 0.01 * rng.uniform() * np.eye(6)
            center = p.center + rng.normal(0.0, 0.1, 3)
            for floor in (1e-3, 10.0):
                torque, worst, fastest = obstacle_psp_torque(
                    q, qd, joints, seg_joint, seg_place, starts, ends, radii, center, p.obstacle.radius, p.gain, p.influence, floor,
                    mass_inv, True, s.jacobian, p.tool_inertia,
                )  # fmt: skip
                digest.update(torque.tobytes() + np.array([worst, fastest]).tobytes())
        print(f"{label}: {len(seg_joint)} PSPs, {per_call:.2f} us per call, {counted}; outputs at {args.states} states: sha256 {digest.hexdigest()[:16]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
