#!/usr/bin/env bash
# The main job (for now): setup, then a short demo of the thesis controller on every task,
# and the core speed benchmark.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL="${MUJOCO_GL:-egl}"
.venv/bin/python -m js10_env.demo
.venv/bin/python benchmarks/bench_core.py --steps 5000
