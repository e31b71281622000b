"""The shared part of the servo benchmarks (integral_servo.py, force_servo.py): their command-line
arguments and one table of a metric cell per split and plant (rows) and servo gain (columns)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from js10_env.evaluation import DEFAULT_SEED, evaluate_split


def add_sweep_arguments(parser: argparse.ArgumentParser, gains: list[float], gains_help: str) -> None:
    """``--gains`` (default ``gains``), ``--episodes``, ``--seed`` and ``--splits``."""
    parser.add_argument("--gains", type=float, nargs="+", default=gains, help=gains_help)
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help="the bench's evaluation seeds by default")
    parser.add_argument("--splits", nargs="+", default=["nominal", "randomized", "ood"])


def print_gain_table(
    env_id: str, args: argparse.Namespace, gain_label: str, setup: Callable[[float], tuple[Any, dict[str, Any]]], cell: Callable[[dict[str, Any]], str]
) -> None:
    """For each gain of ``args.gains``, ``setup(gain)`` gives (policy, env kwargs), scored on every
    split of ``args.splits``; ``cell(metrics)`` is the printed value, with the share of episodes that
    ended early after it where any did. Prints a Markdown table, one column per gain."""
    print("| split | plant | " + " | ".join(f"{gain_label} = {k:g} 1/s" for k in args.gains) + " |")
    print("|---|---|" + "---:|" * len(args.gains))
    rows: dict[tuple[str, str], list[str]] = {}
    for gain in args.gains:
        policy, kwargs = setup(gain)
        for split in args.splits:
            for record in evaluate_split(env_id, policy, split, episodes=args.episodes, seed=args.seed, env_kwargs=kwargs):
                m = record.metrics
                text = cell(m)
                if m["terminated"]["mean"] > 0:
                    text += f" ({m['terminated']['mean']:.0%} ended early)"
                rows.setdefault((split, record.plant or ""), []).append(text)
    for (split, plant), cells in rows.items():
        print(f"| {split} | {plant} | " + " | ".join(cells) + " |")
