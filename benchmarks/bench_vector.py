"""Env steps/s of the native vector env against one env and the other vector envs, side by side.

For each env id, in one process and interleaved over ``--repeats`` rounds (so that a drift of the
machine's speed hits every variant alike), with uniform random actions:

* ``single``: one ``gym.make`` env, reset at each episode's end;
* ``native N``: :class:`js10_env.vector.JS10VectorEnv` (``gym.make_vec``, next-step autoreset);
* ``sync N``: Gymnasium's ``SyncVectorEnv`` of ``gym.make`` envs;
* ``sb3 dummy N``: SB3's ``DummyVecEnv`` of Monitor-wrapped ``gym.make`` envs (``js10 train``'s default for one process).

It also times the parts of a single env's step spent in the physics loop (``PhysicsLoop.run``) and,
within it, in the compiled calls themselves (``sim_loop.run_physics_steps``: model, OSC and
``mj_step`` for the policy step's 20 physics steps). The rest is Python (action decoding, the loop's
inputs and outputs, bookkeeping, observation, reward, info) and MuJoCo's functions called from
Python (the ``mj_forward`` of the F/T reading, the clearance's ``mj_geomDistance``). Batching all the
Python away could speed a step up by at most ``step / compiled``; with MuJoCo's per-arm C calls kept,
which batching does not remove, by ``step / (compiled + MuJoCo calls)``. These bound what any
in-process vector env of these envs can gain on one core. The last two columns time the same compiled
work per env step in one env and in the native vector env (whose N arms share the caches), and give the
bound again with the vector env's cost of it.

Run: python benchmarks/bench_vector.py [--env ID ...] [--num-envs 16] [--steps 4000] [--repeats 3] [--markdown]
(``--steps``: env steps per variant and round, spread over the N envs.)
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import gymnasium as gym
import numpy as np
from machine_info import machine  # benchmarks/ (the script's folder is on sys.path)

import js10_env  # noqa: F401 - registers the ids


def _random_steps(env: gym.Env, steps: int, rng: np.random.Generator) -> float:
    """Seconds for ``steps`` uniform random actions from ``reset(seed=0)``, reset at each episode's end."""
    env.reset(seed=0)
    shape = env.action_space.shape
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, shape))
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - t0


def _single(env_id: str, steps: int, rng: np.random.Generator) -> float:
    env = gym.make(env_id)
    rate = steps / _random_steps(env, steps, rng)
    env.close()
    return rate


def _vector(env_id: str, kind: str, n: int, steps: int, rng: np.random.Generator) -> float:
    if kind == "sb3":
        from stable_baselines3.common.env_util import make_vec_env

        venv = make_vec_env(env_id, n_envs=n, seed=0)
        venv.reset()
        shape = (n, *venv.action_space.shape)
        step = venv.step
    else:
        venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point" if kind == "native" else "sync")
        venv.reset(seed=0)
        shape = venv.action_space.shape
        step = venv.step
    rounds = max(1, steps // n)
    t0 = time.perf_counter()
    for _ in range(rounds):
        step(rng.uniform(-1.0, 1.0, shape))
    rate = rounds * n / (time.perf_counter() - t0)
    venv.close()
    return rate


def _timed(fn, spent: list[float]):  # noqa: ANN001, ANN202
    def timed(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        t = time.perf_counter()
        out = fn(*args, **kwargs)
        spent[0] += time.perf_counter() - t
        return out

    return timed


MUJOCO_CALLS = ("mj_forward", "mj_step", "mj_inverse", "mj_rnePostConstraint", "mj_sensorAcc", "mj_geomDistance", "mj_objectVelocity", "mj_contactForce")
"""MuJoCo's C functions the env calls from Python (``mujoco.<name>``), outside the compiled loop."""


def physics_share(env_id: str, steps: int) -> tuple[float, float, float]:
    """Fractions of a single env's step time spent in ``PhysicsLoop.run``, within it in the compiled
    loop's calls themselves (``sim_loop.run_physics_steps``), and in MuJoCo's functions called from
    Python (:data:`MUJOCO_CALLS`; per-arm C work, e.g. the ``mj_forward`` of the F/T reading, which
    no batching of the Python removes)."""
    import mujoco

    from js10_env import physics as physics_module

    env = gym.make(env_id)
    env.reset(seed=0)  # builds the physics loop's state before its methods are wrapped
    physics = env.unwrapped.physics
    run_spent, kernel_spent, mujoco_spent = [0.0], [0.0], [0.0]
    physics.run = _timed(physics.run, run_spent)
    compiled = physics_module.run_physics_steps
    originals = {name: getattr(mujoco, name) for name in MUJOCO_CALLS}
    physics_module.run_physics_steps = _timed(compiled, kernel_spent)
    for name, fn in originals.items():
        setattr(mujoco, name, _timed(fn, mujoco_spent))
    try:
        total = _random_steps(env, steps, np.random.default_rng(1))
    finally:
        physics_module.run_physics_steps = compiled
        for name, fn in originals.items():
            setattr(mujoco, name, fn)
    env.close()
    return run_spent[0] / total, kernel_spent[0] / total, mujoco_spent[0] / total


def call_overhead_us(env_id: str, calls: int = 20000) -> float:
    """Microseconds of one ``run_physics_steps`` call that runs no physics step (``start == stop``),
    with the arguments of a real call of ``env_id``: what one compiled call for all N arms, instead
    of one per arm, could save per arm."""
    from js10_env import physics as physics_module

    env = gym.make(env_id)
    env.reset(seed=0)
    compiled, seen = physics_module.run_physics_steps, []

    def spy(*args):  # noqa: ANN002, ANN202
        seen.append(args)
        return compiled(*args)

    physics_module.run_physics_steps = spy
    try:
        env.step(env.action_space.sample())
    finally:
        physics_module.run_physics_steps = compiled
    env.close()
    args = list(seen[0])
    args[2] = args[3] = 0  # start, stop: no physics step
    t0 = time.perf_counter()
    for _ in range(calls):
        compiled(*args)
    return (time.perf_counter() - t0) / calls * 1e6


def measure(env_id: str, n: int, steps: int, repeats: int) -> dict[str, float]:
    """Median env steps/s per variant over the interleaved rounds, the physics share, and the time
    per env step inside ``sim_loop.run_physics_steps`` (the same compiled work per arm) in the
    single env and in the native vector env of the same rounds. The vector env's N arms share the
    caches (N models, datas and workspaces), so that work may cost more there, and the bounds from
    one env's shares are then optimistic. Every variant runs with the same timing wrapper around
    the compiled call."""
    from js10_env import physics as physics_module

    rng = np.random.default_rng(0)
    _single(env_id, 200, rng)  # warm: kernels compiled, caches hot
    rates: dict[str, list[float]] = {"single": [], f"native {n}": [], f"sync {n}": [], f"sb3 dummy {n}": []}
    compiled_us: dict[str, list[float]] = {"single": [], "native": []}
    compiled, spent = physics_module.run_physics_steps, [0.0]
    physics_module.run_physics_steps = _timed(compiled, spent)
    try:
        for _ in range(repeats):
            spent[0] = 0.0
            rates["single"].append(_single(env_id, steps, rng))
            compiled_us["single"].append(spent[0] / steps * 1e6)
            spent[0] = 0.0
            rates[f"native {n}"].append(_vector(env_id, "native", n, steps, rng))
            compiled_us["native"].append(spent[0] / (max(1, steps // n) * n) * 1e6)
            rates[f"sync {n}"].append(_vector(env_id, "sync", n, steps, rng))
            rates[f"sb3 dummy {n}"].append(_vector(env_id, "sb3", n, steps, rng))
    finally:
        physics_module.run_physics_steps = compiled
    out = {k: statistics.median(v) for k, v in rates.items()}
    out["physics share"], out["compiled share"], out["mujoco share"] = physics_share(env_id, steps)
    out["call overhead"] = call_overhead_us(env_id)
    out["compiled us single"], out["compiled us native"] = (statistics.median(v) for v in compiled_us.values())
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", action="append", default=None, help="env id (repeatable; default FreeMotion-v0 and Polishing-v1)")
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    ids = args.env or ["JS10/FreeMotion-v0", "JS10/Polishing-v1"]
    n = args.num_envs
    print(f"`python benchmarks/bench_vector.py --num-envs {n} --steps {args.steps} --repeats {args.repeats}`; {machine()}\n")
    cols = ["single", f"native {n}", f"sync {n}", f"sb3 dummy {n}"]
    head = " | ".join(f"{c} (env steps/s)" for c in cols)
    print(
        f"| env id | {head} | native / single | PhysicsLoop.run share | compiled-call share | MuJoCo calls from Python | "
        "bound: all Python batched away | bound: all Python batched away, MuJoCo's calls kept | one compiled call, no steps (µs) | "
        "Python per step, and what of it may remain at 1.5x (µs) | compiled work per env step, single / native N (µs) | "
        "bound with the native env's compiled cost |"
    )
    print("|---|" + "---:|" * (len(cols) + 10))
    for env_id in ids:
        r = measure(env_id, n, args.steps, args.repeats)
        share, kernel, c_calls = r["physics share"], r["compiled share"], r["mujoco share"]
        cells = " | ".join(f"{r[c]:.0f}" for c in cols)
        ratio = r[f"native {n}"] / r["single"]
        step_us = 1e6 / r["single"]
        python_us = step_us * (1.0 - kernel - c_calls)
        left_us = step_us / 1.5 - step_us * (kernel + c_calls)  # the Python a 1.5x vector env may keep per arm
        single_us, native_us = r["compiled us single"], r["compiled us native"]
        print(
            f"| {env_id} | {cells} | {ratio:.2f} | {100 * share:.0f} % | {100 * kernel:.0f} % | {100 * c_calls:.0f} % | "
            f"{1 / kernel:.2f}x | {1 / (kernel + c_calls):.2f}x | {r['call overhead']:.1f} | {python_us:.0f}, {max(left_us, 0.0):.0f} | "
            f"{single_us:.0f} / {native_us:.0f} | {step_us / (native_us + step_us * c_calls):.2f}x |",
            flush=True,
        )


if __name__ == "__main__":
    main()
