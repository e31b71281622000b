"""Which policy Polishing-v1's fine-tunes start from: each candidate scored on Polishing-v1's
randomized plants on validation seeds that the bench never uses.

The candidates are the ``-v0`` Polishing policies (``agents/policies/Polishing/ppo_seed*.zip``),
run as they are on Polishing-v1 with the env kwargs of the shipped Polishing-v1 policies (the
residual base and the force servo), and, with ``--shipped``, the shipped Polishing-v1 policies
themselves. The validation seeds start at 2 000 000 (the baselines' tuning seeds,
benchmarks/tune_baselines.py); the bench evaluates on 1 000 000.., training uses seeds below
1 000 000. The table gives the impact peak (N, mean and 95 % CI high), the time to contact (s) and
the force RMSE (N): the randomized split's impact is the one criterion the fine-tunes of every
``-v0`` seed (each from its own) did not meet.

Run: python benchmarks/polishing_init_selection.py [--episodes 10] [--seed 2000000] [--shipped]
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

from js10_env.evaluation import evaluate_split, load_sb3_model

ENV_ID = "JS10/Polishing-v1"
VALIDATION_SEED = 2_000_000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=VALIDATION_SEED, help="first validation seed (not the bench's 1 000 000..)")
    parser.add_argument("--shipped", action="store_true", help="also score the shipped Polishing-v1 policies")
    args = parser.parse_args()
    warnings.filterwarnings("ignore")
    import js10_env  # noqa: F401 - registers the ids
    from js10_env.shipped import policies_dir, shipped_policies

    shipped = {p.name: p for p in shipped_policies().values() if p.env_id == ENV_ID}
    env_kwargs = dict(next(iter(shipped.values())).env_kwargs)
    candidates = [(f"-v0 `{p.parent.name}/{p.stem}`", p) for p in sorted((policies_dir() / "Polishing").glob("ppo_seed*.zip"))]
    if args.shipped:
        candidates += [(f"shipped `{name}`", p.path) for name, p in shipped.items()]
    print(f"{ENV_ID}, split randomized, {args.episodes} episodes from seed {args.seed}, env kwargs of the shipped -v1 policies\n")
    print("| policy | impact_peak_N (mean, CI high) | time_to_contact_s | force_rmse_N |")
    print("|---|---:|---:|---:|")
    for label, path in candidates:
        model = load_sb3_model(Path(path))
        m = evaluate_split(ENV_ID, model, "randomized", episodes=args.episodes, seed=args.seed, env_kwargs=env_kwargs)[0].metrics
        impact, contact, force = m["impact_peak_N"], m["time_to_contact_s"]["mean"], m["force_rmse_N"]["mean"]
        print(f"| {label} | {impact['mean']:.1f}, {impact['ci95_high']:.1f} | {contact:.2f} | {force:.3f} |", flush=True)


if __name__ == "__main__":
    main()
