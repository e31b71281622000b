"""The integral servo on the set-point alone: the reference point for what the learned -v1
policies add on FreeMotion and ObstacleCircling.

The servo is not a thesis law. It is ``offset_servo_gain`` (js10_env/config.py) at a zero
residual action. The run uses the id's env kwargs from ``agents/hyperparams/ppo.yml``, with
incremental offsets and the observed error at the measured state's time. Each policy step the
servo moves the held set-point offset by -K e dt, and every other dimension stays at the thesis
action (the residual base). K = 0 is the thesis controller itself. The table gives the position
RMSE (and, on ObstacleCircling, the smallest clearance) on the bench's splits and evaluation
seeds for each gain.

Run: python benchmarks/integral_servo.py [--env JS10/FreeMotion-v1] [--gains 0 30 60] [--episodes 10]
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any

import numpy as np
from servo_table import add_sweep_arguments, print_gain_table  # benchmarks/ (the script's folder is on sys.path)

from js10_env.agents.train import load_hyperparams


class ZeroResidual:
    """The residual base's own action: zeros of the env's action size."""

    def __init__(self, size: int, name: str) -> None:
        self.size, self.name = size, name

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        return np.zeros(self.size, dtype=np.float32), state


def servo_kwargs(env_id: str, gain: float) -> dict[str, Any]:
    """The id's ppo.yml env kwargs with incremental offsets, the measured-time reference and the servo at ``gain``."""
    kwargs = dict(load_hyperparams(env_id, "ppo").get("env_kwargs") or {})
    if kwargs.get("residual_base") is None:
        raise SystemExit(f"{env_id}: its ppo.yml entry has no residual_base, so a zero action is not the thesis action")
    return {**kwargs, "offset_mode": "incremental", "observation_reference_time": "measurement", "offset_servo_gain": gain}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="JS10/FreeMotion-v1", help="a -v1 id whose ppo.yml entry has a residual base")
    add_sweep_arguments(parser, [0.0, 30.0, 60.0], "servo gains K (1/s); 0 is the thesis action")
    args = parser.parse_args()
    warnings.filterwarnings("ignore")
    import gymnasium as gym

    import js10_env  # noqa: F401 - registers the ids

    obstacle = "ObstacleCircling" in args.env
    print(f"{args.env}: {args.episodes} episodes from seed {args.seed}; position RMSE in mm" + (", smallest clearance in mm" if obstacle else ""))

    def setup(gain: float) -> tuple[ZeroResidual, dict[str, Any]]:
        kwargs = servo_kwargs(args.env, gain)
        size = gym.make(args.env, **kwargs).action_space.shape[0]
        return ZeroResidual(size, f"integral servo K={gain:g}"), kwargs

    def cell(m: dict[str, Any]) -> str:
        return f"{m['position_rmse_mm']['mean']:.4f}" + (f", {m['min_clearance_mm']['mean']:.1f}" if obstacle else "")

    print_gain_table(args.env, args, "K", setup, cell)


if __name__ == "__main__":
    main()
