"""``js10 warmup``: compile the numba kernels ahead of first use.

The kernels are compiled with ``cache=True``: the first process that runs an env compiles them
(tens of seconds on a slow machine) and writes them to numba's cache (``__pycache__`` next to
the package's modules, or ``NUMBA_CACHE_DIR``); later processes load them in about a second.
This command builds every registered env id, resets it and runs a few steps, so that the
compiling happens now instead of in the first evaluation or training run, and prints each env's
time and which kernels it compiled or found in the cache::

    js10 warmup              # every env id
    js10 warmup --env JS10/Polishing-v0 --steps 3
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from js10_env.errors import ConfigError, Js10Error


@dataclass
class KernelStats:
    """What numba did for the package's kernels during a warmup."""

    compiled: list[str] = field(default_factory=list)
    """Kernels compiled now (cache misses)."""
    loaded: list[str] = field(default_factory=list)
    """Kernels loaded from the cache."""
    cache_dirs: list[str] = field(default_factory=list)


def _dispatchers() -> dict[str, object]:
    """Every numba dispatcher defined in an imported ``js10_env`` module, by qualified name."""
    try:
        from numba.core.registry import CPUDispatcher
    except ImportError:
        return {}
    out: dict[str, object] = {}
    for mod_name, mod in list(sys.modules.items()):
        if mod is None or not (mod_name == "js10_env" or mod_name.startswith("js10_env.")):
            continue
        for attr, value in list(vars(mod).items()):
            if isinstance(value, CPUDispatcher) and getattr(value.py_func, "__module__", None) == mod_name:
                out[f"{mod_name.removeprefix('js10_env.')}.{attr}"] = value
    return out


def _counts() -> dict[str, tuple[int, int, str]]:
    """(cache misses, cache hits, cache dir) of each kernel in this process so far."""
    out = {}
    for name, disp in sorted(_dispatchers().items()):
        s = disp.stats  # type: ignore[attr-defined]
        out[name] = (sum(s.cache_misses.values()), sum(s.cache_hits.values()), str(s.cache_path or ""))
    return out


def kernel_stats(since: dict[str, tuple[int, int, str]] | None = None) -> KernelStats:
    """The package's kernels compiled (cache misses) and loaded (hits) in this process, or since
    the :func:`_counts` snapshot ``since``."""
    stats = KernelStats()
    dirs: set[str] = set()
    for name, (misses, hits, where) in _counts().items():
        m0, h0, _ = (since or {}).get(name, (0, 0, ""))
        if misses > m0:
            stats.compiled.append(name)
        elif hits > h0:
            stats.loaded.append(name)
        if where and (misses or hits):
            dirs.add(where)
    stats.cache_dirs = sorted(dirs)
    return stats


def warmup(env_ids: Sequence[str] | None = None, steps: int = 5, log: Callable[[str], None] | None = print) -> dict[str, float]:
    """Build each env id (default: every registered one), reset it (seed 0) and run ``steps``
    steps of seeded random actions; returns the seconds each took. ``log`` gets one line per env
    and a summary of the kernels compiled and loaded."""
    import gymnasium as gym

    from js10_env.control.kernels import HAVE_NUMBA
    from js10_env.registration import ENV_IDS

    ids = list(ENV_IDS if env_ids is None else env_ids)
    unknown = [e for e in ids if e not in ENV_IDS]
    if unknown:
        raise ConfigError(f"env id(s) {unknown} unknown; known: {list(ENV_IDS)}")
    if not (isinstance(steps, int) and steps >= 1):
        raise ConfigError(f"steps must be an int >= 1, got {steps!r}")
    say = log or (lambda s: None)
    if not HAVE_NUMBA:
        say("js10 warmup: numba is not in use (not installed, or JS10_NO_NUMBA set): the numpy path needs no compiling; building the envs anyway")
    times: dict[str, float] = {}
    t_all = time.perf_counter()
    for env_id in ids:
        before = _counts()
        t0 = time.perf_counter()
        with warnings.catch_warnings():  # gymnasium's "v0 is out of date" once a v1 exists: building v0 is the point here
            warnings.filterwarnings("ignore", message=".*is out of date.*")
            env = gym.make(env_id)
        try:
            env.reset(seed=0)
            env.action_space.seed(0)
            for _ in range(steps):
                _, _, terminated, truncated, _ = env.step(env.action_space.sample())
                if terminated or truncated:
                    env.reset()
            loop = getattr(env.unwrapped, "physics_loop", None)
        finally:
            env.close()
        times[env_id] = time.perf_counter() - t0
        after = kernel_stats(before)
        new_c, new_l = after.compiled, after.loaded
        what = []
        if new_c:
            what.append(f"compiled {len(new_c)}: {', '.join(new_c)}")
        if new_l:
            what.append(f"loaded {len(new_l)} from the cache")
        loop_text = f", physics loop {loop}" if loop else ""
        say(f"{env_id}: make, reset and {steps} steps in {times[env_id]:.1f} s{loop_text}" + (f" ({'; '.join(what)})" if what else ""))
    final = kernel_stats()
    if HAVE_NUMBA:
        where = ", ".join(final.cache_dirs) or "none written"
        say(
            f"js10 warmup: {len(ids)} env ids in {time.perf_counter() - t_all:.1f} s; numba kernels compiled {len(final.compiled)}, "
            f"loaded from the cache {len(final.loaded)}; cache: {where}"
        )
    return times


def add_warmup_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``js10 warmup``."""
    p.add_argument("--env", nargs="+", default=None, metavar="ENV_ID", help="only these env ids (default: every registered one)")
    p.add_argument("--steps", type=int, default=5, help="env steps after the reset (default 5)")
    p.set_defaults(handler=warmup_main)


def warmup_main(args: argparse.Namespace) -> int:
    """``js10 warmup``."""
    try:
        warmup(args.env, args.steps, log=lambda s: print(s, flush=True))
    except Js10Error as exc:
        print(f"js10 warmup: error: {exc}", file=sys.stderr)
        return 2
    return 0
