"""The ``js10`` command line: ``eval``, ``bench``, ``plot`` and ``train`` (each has ``--help``).

Each subcommand lives with the code it drives: evaluation and the benchmark in
:mod:`js10_env.evaluation` and :mod:`js10_env.bench`, figures in :mod:`js10_env.plots`,
training in :mod:`js10_env.agents.train`. This module only wires them together.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="js10", description="JS-10 operational-space control benchmark: evaluate, benchmark, plot, train.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{eval,bench,plot,train}")

    from js10_env import bench, evaluation, plots

    evaluation.add_eval_arguments(sub.add_parser("eval", help="score one policy on one env id", description=evaluation.__doc__))
    bench.add_bench_arguments(sub.add_parser("bench", help="the main job: every baseline and shipped policy on every task", description=bench.__doc__))
    plots.add_plot_arguments(sub.add_parser("plot", help="redraw the thesis figures from saved results", description=plots.__doc__))
    from js10_env.agents import train

    train.add_train_arguments(sub.add_parser("train", help="train an SB3 agent on an env id", description=train.__doc__))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.handler(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
