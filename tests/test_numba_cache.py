"""numba's cache follows every kernel source: an edit of js10_env/control/kernels.py reaches the
kernels compiled in other files (js10_env/sim_loop.py inlines them), warm cache or not.

numba checks a cached function against its own file only; js10_env._numba_cache keys the cache
directory by a hash of every kernel module's source. The tests copy the package to a temporary
directory and run subprocesses that import the copy."""

from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from js10_env import _numba_cache
from js10_env.control.kernels import HAVE_NUMBA

PACKAGE = Path(_numba_cache.__file__).resolve().parent
KERNEL_DEF = re.compile(r"^\s*@(?:numba\.)?(?:_jit|njit|jit)\b|\bnjit\(", re.MULTILINE)

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not in use")


def kernel_modules() -> set[str]:
    """Modules of the package that define numba kernels (relative paths)."""
    return {p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py") if KERNEL_DEF.search(p.read_text())}


def test_the_hash_covers_every_kernel_module() -> None:
    assert kernel_modules() == set(_numba_cache.KERNEL_MODULES)


def test_the_kernel_modules_read_no_other_package_module() -> None:
    """numba freezes the values of globals into compiled code: a name a kernel takes from another
    js10_env module must be in the hash too."""
    for rel in _numba_cache.KERNEL_MODULES:
        tree = ast.parse((PACKAGE / rel).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "js10_env":
                if node.module == "js10_env":
                    assert [a.name for a in node.names] == ["_numba_cache"], f"{rel}: from js10_env import {[a.name for a in node.names]}"
                    continue
                target = node.module.removeprefix("js10_env.").replace(".", "/") + ".py"
                assert target in _numba_cache.KERNEL_MODULES, f"{rel} imports {node.module}: add it to _numba_cache.KERNEL_MODULES"
            elif isinstance(node, ast.Import):
                assert not any(a.name.startswith("js10_env") for a in node.names), rel


def test_every_kernel_module_sets_the_cache_before_its_kernels() -> None:
    line = "from js10_env import _numba_cache"
    for rel in _numba_cache.KERNEL_MODULES:
        text = (PACKAGE / rel).read_text()
        assert line in text, rel
        first = KERNEL_DEF.search(text)
        assert first is not None and text.index(line) < first.start(), rel


def test_the_hash_changes_with_any_kernel_source(tmp_path: Path) -> None:
    root = tmp_path / "js10_env"
    for rel in _numba_cache.KERNEL_MODULES:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(PACKAGE / rel, root / rel)
    base = _numba_cache.sources_hash(root)
    assert base == _numba_cache.sources_hash(PACKAGE)
    for rel in _numba_cache.KERNEL_MODULES:
        text = (root / rel).read_text()
        (root / rel).write_text(text + "\n")
        assert _numba_cache.sources_hash(root) != base, rel
        (root / rel).write_text(text)
    assert _numba_cache.sources_hash(root) == base


@needs_numba
def test_this_process_caches_under_the_hashed_directory() -> None:
    from numba.core import config

    from js10_env.sim_loop import run_physics_steps

    assert _numba_cache.CACHE_DIR == config.CACHE_DIR
    assert Path(config.CACHE_DIR).name == f"numba-{_numba_cache.sources_hash()}"
    assert Path(run_physics_steps.stats.cache_path).is_relative_to(config.CACHE_DIR)


# ---------------------------------------------------------------------------------------------
# an edit in a copy of the package

PROBE_KERNEL = """

@_jit
def _cache_probe_value() -> float:
    return 1.0
"""
PROBE_CALLER = """

from js10_env.control.kernels import _cache_probe_value  # noqa: E402


@_jit
def _cache_probe() -> float:
    return _cache_probe_value() + 0.0
"""
PROBE_RUN = """
import json
from js10_env import _numba_cache, sim_loop
value = sim_loop._cache_probe()
print(json.dumps({"value": value, "file": sim_loop.__file__, "hits": sum(sim_loop._cache_probe.stats.cache_hits.values()),
                  "cache_dir": _numba_cache.CACHE_DIR}))
"""


def copy_package(tmp_path: Path) -> Path:
    root = tmp_path / "copy"
    shutil.copytree(PACKAGE, root / "js10_env", ignore=shutil.ignore_patterns("__pycache__"))
    return root


def run_copy(root: Path, code: str, cache_dir: Path | None, timeout: float = 120.0) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "JS10_NO_NUMBA", "PYTHONPATH")}
    env["PYTHONPATH"] = str(root)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    out = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert Path(result["file"]).resolve().is_relative_to(root.resolve())  # the copy, not the checkout
    return result


@needs_numba
@pytest.mark.parametrize("user_cache", [False, True], ids=["in-tree", "NUMBA_CACHE_DIR"])
def test_an_edited_kernel_reaches_its_caller_in_another_file_with_a_warm_cache(tmp_path: Path, user_cache: bool) -> None:
    root = copy_package(tmp_path)
    kernels, sim_loop = root / "js10_env/control/kernels.py", root / "js10_env/sim_loop.py"
    kernels.write_text(kernels.read_text() + PROBE_KERNEL)
    sim_loop.write_text(sim_loop.read_text() + PROBE_CALLER)
    parent = tmp_path / "numba-cache" if user_cache else root / "js10_env/__pycache__"
    cache = parent if user_cache else None

    cold = run_copy(root, PROBE_RUN, cache)
    warm = run_copy(root, PROBE_RUN, cache)
    assert cold["value"] == warm["value"] == 1.0
    assert cold["hits"] == 0 and warm["hits"] == 1  # the second process loaded the caller from the cache
    assert Path(warm["cache_dir"]).parent == parent

    kernels.write_text(kernels.read_text().replace("    return 1.0\n", "    return 2.0\n"))  # sim_loop.py untouched
    edited = run_copy(root, PROBE_RUN, cache)
    assert edited["value"] == 2.0
    assert edited["cache_dir"] != warm["cache_dir"]
    assert Path(edited["cache_dir"]).parent == parent


ENV_RUN = """
import json
import numpy as np
from js10_env import sim_loop
from js10_env.env import JS10Env
env = JS10Env(task="SingularApproach")
speeds = []
record = env.task.record
env.task.record = lambda e, batch: (speeds.append(float(batch.speed.max())), record(e, batch))
env.reset(seed=0)
for _ in range(2):
    env.step(np.zeros(env.action_space.shape))
print(json.dumps({"loop": env.physics_loop, "speed": max(speeds), "file": sim_loop.__file__}))
"""


@needs_numba
@pytest.mark.skipif(not os.environ.get("JS10_SLOW_TESTS"), reason="compiles the physics loop twice (about a minute): set JS10_SLOW_TESTS=1")
def test_an_edited_kernel_reaches_the_compiled_physics_loop(tmp_path: Path) -> None:
    """The real case: kernels.apply_and_record (called by kernels.physics_step, which the compiled
    loop in sim_loop.py inlines) edited to record every speed as 123 m/s."""
    root = copy_package(tmp_path)
    cache = tmp_path / "numba-cache"
    before = run_copy(root, ENV_RUN, cache, timeout=600)
    assert before["loop"] == "compiled"
    assert 0.0 <= before["speed"] < 10.0
    kernels = root / "js10_env/control/kernels.py"
    text = kernels.read_text()
    line = "    speeds[i] = math.sqrt(twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2])\n"
    assert text.count(line) == 1
    kernels.write_text(text.replace(line, "    speeds[i] = 123.0\n"))
    after = run_copy(root, ENV_RUN, cache, timeout=600)
    assert after["loop"] == "compiled"
    assert after["speed"] == 123.0


def test_a_cold_cache_is_announced_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A first use prints one line saying that the kernels compile now (it would look like a
    hang); a warm cache, a second env in the process and JS10_QUIET=1 print nothing."""
    import io

    from js10_env import _numba_cache

    cold = tmp_path / "numba-cold"
    monkeypatch.setattr(_numba_cache, "CACHE_DIR", str(cold))
    monkeypatch.setattr(_numba_cache, "_ANNOUNCED", False)
    monkeypatch.delenv("JS10_QUIET", raising=False)
    assert not _numba_cache.is_warm(str(cold))
    out = io.StringIO()
    assert _numba_cache.announce_compile(out) and "compiles them now" in out.getvalue() and str(cold) in out.getvalue()
    assert not _numba_cache.announce_compile(out)  # once per process
    (cold / "sub").mkdir(parents=True)
    (cold / "sub" / "kernels.physics_step-1.py311.nbi").write_bytes(b"")
    monkeypatch.setattr(_numba_cache, "_ANNOUNCED", False)
    assert _numba_cache.is_warm(str(cold)) and not _numba_cache.announce_compile(out)
    monkeypatch.setattr(_numba_cache, "CACHE_DIR", str(tmp_path / "numba-other"))
    monkeypatch.setenv("JS10_QUIET", "1")
    assert not _numba_cache.announce_compile(out)
