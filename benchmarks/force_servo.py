"""The integral servo on Polishing's force set-point (``force_servo_gain``), under a policy: by
default the tuned eq. 4.19 baseline (``baseline:polishing-eq4.19``), or any policy spec (a
shipped policy run with the servo it was not trained with, say).

The servo is not a thesis law. From 0.2 s after contact (js10_env/actions.py,
``ForceServoGate``) each policy step moves a held force offset by -K_f (F - F_d) dt, F the F/T
reading's normal force. K_f = 0 is the policy as it is. The table gives the force RMSE (N) and,
after the slash, the impact peak (N) per split and plant, on the bench's evaluation seeds.

Run: python benchmarks/force_servo.py [--policy baseline:polishing-eq4.19] [--gains 0 20 40] [--episodes 10]
     [--splits nominal randomized ood]
"""

from __future__ import annotations

import argparse
import warnings

from servo_table import add_sweep_arguments, print_gain_table  # benchmarks/ (the script's folder is on sys.path)

from js10_env.evaluation import resolve_policy

ENV_ID = "JS10/Polishing-v1"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", default="baseline:polishing-eq4.19", help="a policy spec for Polishing-v1 (js10 list)")
    add_sweep_arguments(parser, [0.0, 20.0, 40.0], "force servo gains K_f (1/s); 0 is the policy as it is")
    args = parser.parse_args()
    warnings.filterwarnings("ignore")
    base_kwargs = resolve_policy(args.policy, ENV_ID).env_kwargs
    print(f"{args.policy} on {ENV_ID}: {args.episodes} episodes from seed {args.seed}; force RMSE (N) / impact peak (N)")
    print_gain_table(
        ENV_ID,
        args,
        "K_f",
        lambda gain: (args.policy, {**base_kwargs, "force_servo_gain": gain}),
        lambda m: f"{m['force_rmse_N']['mean']:.3f} / {m['impact_peak_N']['mean']:.1f}",
    )


if __name__ == "__main__":
    main()
