#!/usr/bin/env bash
# The RLlib test's environment: .venv-rllib, a venv layered over .venv (it sees .venv's packages and adds,
# ahead of them, the gymnasium that RLlib pins and RLlib's own extra packages), so that
# tests/test_ray.py's RLlib test runs in CI without the main venv losing its gymnasium. Needs scripts/setup.sh
# first (.venv). Idempotent. Usage: bash scripts/rllib_venv.sh && .venv-rllib/bin/python -m pytest tests/test_ray.py -k rllib
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || { echo "scripts/rllib_venv.sh: run scripts/setup.sh first (no .venv)" >&2; exit 1; }
main_site=$(.venv/bin/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
if [ ! -x .venv-rllib/bin/python ]; then
  python3 -m venv .venv-rllib
fi
overlay_site=$(.venv-rllib/bin/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
# .venv's packages after the overlay's own; cmeel_pth puts Pinocchio's cmeel prefix on the path, as .venv's .pth does
printf '%s\nimport cmeel_pth\n' "$main_site" > "$overlay_site/js10_main_venv.pth"
# the gymnasium pin of the installed Ray's rllib extra (gymnasium==1.2.2 for Ray 2.61), read from Ray's metadata
pin=$(.venv/bin/python -c "
from importlib.metadata import requires
print(next(r.split(';')[0].strip() for r in requires('ray') if r.startswith('gymnasium') and 'rllib' in r))")
# --ignore-installed --no-deps: into the overlay, leaving .venv's gymnasium where it is
.venv-rllib/bin/python -m pip install -q --ignore-installed --no-deps "$pin"
# RLlib's extra packages that .venv lacks (the others, such as pandas and pyarrow, come with ray[tune])
.venv-rllib/bin/python -m pip install -q dm_tree lz4 "ormsgpack>=1.7.0" scipy
.venv-rllib/bin/python -c "import gymnasium, ray, tree, lz4, js10_env; print('rllib overlay: gymnasium', gymnasium.__version__, 'ray', ray.__version__)"
