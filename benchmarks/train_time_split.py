"""Where a PPO training run's time goes: the env's steps against everything else (policy inference,
rollout bookkeeping, the gradient updates).

It builds the run as ``js10 train`` does (the id's YAML hyperparameters and env kwargs,
``make_envs``), wraps the VecEnv so that the time inside ``reset``/``step_wait`` is counted, and
trains ``--timesteps`` steps with SB3's PPO on this process's CPU. From the env's share s of the
wall time it prints what a vector env k times as fast would do to training: 1 / (1 - s + s / k)
(Amdahl's law; k = 1.5 is the scale-out issue's target).

``--samples-per-update S`` sets n_steps to S / n_envs, so that runs with different ``--n-envs`` collect
the same rollout per update (the YAML's n_steps x 2 envs is 2048 for FreeMotion-v1); without it n_steps
is the YAML's.

Run: python benchmarks/train_time_split.py [--env JS10/FreeMotion-v1] [--timesteps 16384]
     [--n-envs 2] [--vec native|native-workers|dummy|subproc] [--samples-per-update S] [--torch-threads N] [--markdown]
"""

from __future__ import annotations

import argparse
import os
import time

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnvWrapper

from js10_env.agents.train import build_model_kwargs, load_hyperparams, make_envs


class TimedVecEnv(VecEnvWrapper):
    """A VecEnv that adds the seconds spent in ``reset`` and ``step_wait`` to :attr:`env_seconds`."""

    def __init__(self, venv) -> None:  # noqa: ANN001 - SB3's VecEnv
        super().__init__(venv)
        self.env_seconds = 0.0

    def reset(self):  # noqa: ANN201
        start = time.perf_counter()
        obs = self.venv.reset()
        self.env_seconds += time.perf_counter() - start
        return obs

    def step_wait(self):  # noqa: ANN201
        start = time.perf_counter()
        out = self.venv.step_wait()
        self.env_seconds += time.perf_counter() - start
        return out


def measure(env_id: str, timesteps: int, n_envs: int, vec: str, seed: int = 0, samples_per_update: int | None = None) -> dict[str, float]:
    """Train ``timesteps`` steps; returns wall seconds, env seconds, their share and the rates."""
    hyper = load_hyperparams(env_id, "ppo")
    if samples_per_update is not None:
        if samples_per_update % n_envs or samples_per_update // n_envs < 2:
            raise SystemExit(f"--samples-per-update must be a multiple of --n-envs with at least 2 steps per env, got {samples_per_update}")
        hyper = {**hyper, "n_steps": samples_per_update // n_envs}
    venv = TimedVecEnv(make_envs(env_id, n_envs, seed, hyper.get("env_kwargs"), vec=vec))
    kwargs = build_model_kwargs("ppo", hyper)
    model = PPO(hyper.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu", verbose=0, **kwargs)
    start = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    wall = time.perf_counter() - start
    steps = model.num_timesteps
    venv.close()
    share = venv.env_seconds / wall
    return {"wall_s": wall, "env_s": venv.env_seconds, "share": share, "train_steps_per_s": steps / wall, "env_steps_per_s": steps / venv.env_seconds}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", action="append", help="env id (repeatable; default JS10/FreeMotion-v1 and JS10/Polishing-v1)")
    parser.add_argument("--timesteps", type=int, default=16384)
    parser.add_argument("--n-envs", type=int, default=2)
    parser.add_argument("--vec", default="native", choices=("native", "native-workers", "dummy", "subproc"))
    parser.add_argument("--samples-per-update", type=int, default=None, help="n_steps x n_envs (default: the YAML's n_steps)")
    parser.add_argument("--torch-threads", type=int, default=None, help="torch.set_num_threads (default: torch's; js10 train's default is 1)")
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    if args.torch_threads:
        torch.set_num_threads(args.torch_threads)
    rows = []
    for env_id in args.env or ["JS10/FreeMotion-v1", "JS10/Polishing-v1"]:
        m = measure(env_id, args.timesteps, args.n_envs, args.vec, samples_per_update=args.samples_per_update)
        gain = 1.0 / (1.0 - m["share"] + m["share"] / 1.5)
        bound = 1.0 / (1.0 - m["share"])
        rows.append((env_id, m, gain, bound))
    per_update = f", {args.samples_per_update} samples per update" if args.samples_per_update else ""
    print(f"torch threads {torch.get_num_threads()}, {args.n_envs} envs ({args.vec}), {args.timesteps} steps per run{per_update}")
    head = (
        "| env id | wall (s) | in the env (s) | env share | training steps/s | env steps/s while stepping"
        " | training at a 1.5x env | at an infinitely fast env |"
    )
    print(head if args.markdown else head.replace("|", " "))
    if args.markdown:
        print("|---|" + "---:|" * 7)
    for env_id, m, gain, bound in rows:
        rates = [f"{m['train_steps_per_s']:.0f}", f"{m['env_steps_per_s']:.0f}", f"{gain:.2f}x", f"{bound:.2f}x"]
        cells = [env_id, f"{m['wall_s']:.1f}", f"{m['env_s']:.1f}", f"{100 * m['share']:.0f} %", *rates]
        print("| " + " | ".join(cells) + " |" if args.markdown else "  ".join(cells))


if __name__ == "__main__":
    main()
