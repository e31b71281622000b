"""The installed package, as a user gets it (marker ``install``; ``pytest -m install`` runs only
this, ``-m "not install"`` skips it): build the wheel, install it into a fresh venv, use it from a
temporary folder.

* The wheel is built from a copy of the working tree (``pip wheel --no-deps``; no build
  isolation where the running setuptools is new enough), so the tree gets no ``build/``.
* Its top-level names are ``js10_env`` and its ``.dist-info`` only (``baselines/`` and ``agents/``
  install as ``js10_env.baselines`` / ``js10_env.agents``), and every module and data file of
  ``js10_env/``, ``baselines/`` and ``agents/`` is in it under that name.
* The fresh venv gets the heavy dependencies from the running environment: a ``.pth`` puts its
  site-packages on ``sys.path`` and runs its ``.pth`` files, except the editable install's
  (``__editable__*``), so the repo's ``js10_env`` cannot be what gets imported; the wheel is
  installed with ``--no-deps --ignore-installed`` (pip sees the parent's js10-env and must
  neither skip nor touch it). The checks assert ``js10_env.__file__`` (and the subpackages')
  lie in the fresh venv and that no editable finder is on ``sys.meta_path``.
* From a temporary folder: every env id through ``gymnasium.make`` (after
  ``gym.make("js10_env:JS10/FreeMotion-v0")``, which imports the package: gymnasium 1.x loads
  no ``gymnasium.envs`` entry points), one
  episode of a baseline variant through :func:`js10_env.evaluation.evaluate` and of a shipped
  policy by name, through the installed ``js10`` script (``js10 eval --policy shipped:...``),
  ``js10 list`` and the hyperparameter files. The episodes run with ``JS10_NO_NUMBA=1``: the
  fresh install has an empty numba cache, and compiling the kernels would take ~50 s (the
  compiled path is what the rest of the suite tests).
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import textwrap
import time
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.install

REPO = Path(__file__).resolve().parent.parent
#: Repo folder -> installed package folder (pyproject.toml's package-dir).
MAPPED = {"js10_env": "js10_env", "baselines": "js10_env/baselines", "agents": "js10_env/agents"}
DATA_SUFFIXES = {".py", ".xml", ".typed", ".yml", ".zip", ".json"}
SKIP_DIRS = {"__pycache__", ".pytest_cache", ".ruff_cache"}

CHECK = r"""
import importlib.util, json, os, subprocess, sys, time

t0 = time.perf_counter()
import gymnasium as gym

gym.make("js10_env:JS10/FreeMotion-v0").close()  # gymnasium imports js10_env, which registers the ids
import js10_env, js10_env.agents, js10_env.agents.train, js10_env.baselines, js10_env.shipped

ids = sorted(e for e in gym.registry if e.startswith("JS10/"))
for env_id in ids:
    env = gym.make(env_id)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()
from js10_env.evaluation import evaluate

prefix = os.path.realpath(sys.prefix)
files = {m.__name__: os.path.realpath(m.__file__) for m in (js10_env, js10_env.baselines, js10_env.agents, js10_env.agents.train, js10_env.shipped)}
assert all(f.startswith(prefix + os.sep) for f in files.values()), (prefix, files)
assert not any("editable" in repr(f).lower() for f in sys.meta_path), sys.meta_path
site_dir = os.path.dirname(os.path.dirname(files["js10_env"]))
stray = [n for n in ("baselines", "agents") if os.path.exists(os.path.join(site_dir, n))]
assert not stray, stray
base = evaluate(None, "baseline:freemotion-3dof", episodes=1)
loaded = js10_env.shipped.load_policy("shipped:Polishing-v0/ppo_seed0")
hyper = js10_env.agents.train._hyperparams_origin("JS10/Polishing-v0", "ppo")
print(json.dumps({
    "ids": ids, "env_ids": list(js10_env.ENV_IDS), "files": files, "prefix": prefix,
    "baseline": {"policy": base.policy, "env_id": base.env_id, "steps": base.metrics["episode_steps"]["mean"]},
    "loaded": {"type": type(loaded.model).__name__, "env_id": loaded.env_id, "path": os.path.realpath(loaded.path), "kwargs": sorted(loaded.env_kwargs)},
    "shipped": js10_env.shipped.list_policies(), "hyperparams": hyper, "seconds": time.perf_counter() - t0,
}))
"""


def _copy_tree(dst: Path) -> None:
    """The files a build reads: pyproject.toml, README.md and the three package folders."""
    dst.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        if (REPO / name).is_file():
            shutil.copy2(REPO / name, dst / name)
    for folder in MAPPED:
        shutil.copytree(REPO / folder, dst / folder, ignore=shutil.ignore_patterns(*SKIP_DIRS, "*.pyc", "*.nbi", "*.nbc"))


def _expected_files(src: Path) -> set[str]:
    """Every module and data file of the package folders, as the wheel must name it."""
    out = set()
    for folder, target in MAPPED.items():
        for path in (src / folder).rglob("*"):
            if path.is_file() and path.suffix in DATA_SUFFIXES and not SKIP_DIRS & set(path.parts):
                out.add(f"{target}/{path.relative_to(src / folder).as_posix()}")
    return out


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False)
    assert done.returncode == 0, f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


def _build_wheel(src: Path, dist: Path) -> Path:
    cmd = [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q", "-w", str(dist)]
    try:
        import setuptools

        if int(setuptools.__version__.split(".")[0]) >= 77:  # what pyproject's build-system asks for
            cmd.append("--no-build-isolation")
    except ImportError:
        pass
    _run(cmd, src, timeout=300)
    wheels = list(dist.glob("js10_env-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def _fresh_venv(root: Path) -> Path:
    """A venv without pip whose interpreter also sees the running environment's site-packages
    (and runs their .pth files, except the editable install's)."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(root)], check=True, timeout=120)
    python = root / "bin" / "python"
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], capture_output=True, text=True, check=True)
    new_site = Path(purelib.stdout.strip())
    parents = [p for p in dict.fromkeys([*site.getsitepackages(), sysconfig.get_paths()["purelib"]]) if Path(p).is_dir() and Path(p) != new_site]
    (new_site / "_js10_parent_site.py").write_text(
        textwrap.dedent(f"""\
        # Written by tests/test_install.py: the parent environment's packages, not its editable js10 install.
        import os, site, sys

        for d in {parents!r}:
            if d not in sys.path:
                sys.path.append(d)
            for name in sorted(os.listdir(d)):
                if name.endswith(".pth") and not name.startswith("__editable__"):
                    site.addpackage(d, name, None)
        """)
    )
    (new_site / "_js10_parent_site.pth").write_text("import _js10_parent_site\n")
    return python


def test_wheel_installs_and_runs_from_another_folder(tmp_path: Path) -> None:
    t0 = time.perf_counter()
    src = tmp_path / "src"
    _copy_tree(src)
    wheel = _build_wheel(src, tmp_path / "dist")

    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names}
    assert {t for t in top if not t.endswith(".dist-info")} == {"js10_env"}, sorted(top)
    missing = _expected_files(src) - set(names)
    assert not missing, f"not in the wheel: {sorted(missing)}"
    meta = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    entry_points = zipfile.ZipFile(wheel).read(meta).decode()
    assert "js10 = js10_env.cli:main" in entry_points

    python = _fresh_venv(tmp_path / "venv")
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env.update(PYTHONNOUSERSITE="1", JS10_NO_NUMBA="1", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    _run([str(python), "-m", "pip", "install", "--no-deps", "--no-index", "--ignore-installed", "-q", str(wheel)], work, env)
    record = next((tmp_path / "venv").glob("lib/python*/site-packages/js10_env-*.dist-info/RECORD")).read_text()
    installed_top = {line.split(",")[0].split("/")[0] for line in record.splitlines() if line}
    assert {t for t in installed_top if not t.endswith(".dist-info") and t != ".."} == {"js10_env"}, sorted(installed_top)

    out = json.loads(_run([str(python), "-c", CHECK], work, env).stdout.strip().splitlines()[-1])
    venv = os.path.realpath(tmp_path / "venv")
    assert out["ids"] == sorted(out["env_ids"]) and len(out["ids"]) >= 4
    assert all(f.startswith(venv) for f in out["files"].values()), out["files"]
    assert out["baseline"] == {"policy": "baseline:freemotion-3dof", "env_id": "JS10/FreeMotion-v0", "steps": out["baseline"]["steps"]}
    assert out["baseline"]["steps"] > 0
    assert out["loaded"]["type"] == "PPO" and out["loaded"]["env_id"] == "JS10/Polishing-v0" and out["loaded"]["path"].startswith(venv)
    assert "residual_base" in out["loaded"]["kwargs"]
    assert "shipped:Polishing-v0/ppo_seed0" in out["shipped"]
    assert out["hyperparams"].startswith(venv) and out["hyperparams"].endswith("[JS10/Polishing-v0]"), out["hyperparams"]

    js10 = str(tmp_path / "venv" / "bin" / "js10")
    listed = _run([js10, "list"], work, env).stdout.splitlines()
    assert any(line.split()[:2] == ["shipped", "shipped:SingularApproach-v0/ppo_seed0"] for line in listed), listed
    assert any(line.split()[:2] == ["baseline", "baseline:singular-escape"] for line in listed), listed
    _run([js10, "eval", "--policy", "shipped:SingularApproach-v0/ppo_seed0", "--episodes", "1", "--quiet", "--json", str(tmp_path / "eval.json")], work, env)
    result = json.loads((tmp_path / "eval.json").read_text())
    assert result["env_id"] == "JS10/SingularApproach-v0" and result["policy"] == "shipped:SingularApproach-v0/ppo_seed0" and result["episodes"] == 1
    assert not list(work.iterdir()), "the installed package wrote into the working folder"
    print(f"install test: {time.perf_counter() - t0:.1f} s (wheel {wheel.stat().st_size / 1e6:.1f} MB)")
