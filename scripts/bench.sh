#!/usr/bin/env bash
# The main job: setup, then the benchmark (every thesis baseline and every shipped learned policy
# on all four tasks, 10 evaluation episodes each): score table, results/ (JSON, Markdown,
# figures) and the README's score block, regenerated. Extra arguments go to `js10 bench`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL="${MUJOCO_GL:-egl}"
.venv/bin/js10 bench --out results --readme README.md "$@"
