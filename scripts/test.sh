#!/usr/bin/env bash
# The test command: setup, ruff (lint and format), then the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL="${MUJOCO_GL:-egl}"
.venv/bin/ruff check .
.venv/bin/ruff format --check .
.venv/bin/python -m pytest tests -p no:cacheprovider
# RLlib pins its own gymnasium: its example's test runs in .venv-rllib, a venv layered over .venv
# (scripts/rllib_venv.sh), where the main run above skips it.
bash scripts/rllib_venv.sh
.venv-rllib/bin/python -m pytest tests/test_ray.py -k rllib -p no:cacheprovider
