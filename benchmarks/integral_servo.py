"""The integral servo on the set-point alone: the reference point for what the learned -v1
policies add on FreeMotion and ObstacleCircling.

The servo is not a thesis law. It is ``offset_servo_gain`` (js10_env/config.py) at a zero
residual action: the id's servo-tier variant (``baseline:freemotion-servo``,
``baseline:obstacle-servo``; docs/baselines.md), the shipped -v1 policies' settings with their
residual at zero, here with the servo gain swept. Each policy step the servo moves the held
set-point offset by -K e dt, and every other dimension stays at the thesis action (the residual
base). K = 0 is the thesis controller itself. The table gives the position RMSE (and, on
ObstacleCircling, the smallest clearance) on the bench's splits and evaluation seeds for each gain.

Run: python benchmarks/integral_servo.py [--env JS10/FreeMotion-v1] [--gains 0 30 60] [--episodes 10]
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any

from servo_table import add_sweep_arguments, print_gain_table  # benchmarks/ (the script's folder is on sys.path)

from js10_env.baselines import servo_variant_for


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="JS10/FreeMotion-v1", help="a -v1 id with a set-point servo variant (FreeMotion, ObstacleCircling)")
    add_sweep_arguments(parser, [0.0, 30.0, 60.0], "servo gains K (1/s); 0 is the thesis action")
    args = parser.parse_args()
    warnings.filterwarnings("ignore")
    variant = servo_variant_for(args.env)
    if variant is None or "offset_servo_gain" not in variant.env_kwargs:
        raise SystemExit(f"{args.env}: no servo-tier variant with the set-point servo (js10 list baseline)")
    obstacle = "ObstacleCircling" in args.env
    print(f"{args.env}: {args.episodes} episodes from seed {args.seed}; position RMSE in mm" + (", smallest clearance in mm" if obstacle else ""))

    def cell(m: dict[str, Any]) -> str:
        return f"{m['position_rmse_mm']['mean']:.4f}" + (f", {m['min_clearance_mm']['mean']:.1f}" if obstacle else "")

    spec = f"baseline:{variant.name}"
    print_gain_table(args.env, args, "K", lambda gain: (spec, {**variant.env_kwargs, "offset_servo_gain": gain}), cell)


if __name__ == "__main__":
    main()
