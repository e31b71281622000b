"""numba's on-disk cache, keyed by the sources of every module that holds numba kernels.

numba checks a cached function only against its own defining file, so an edit of
``control/kernels.py`` would leave the cached compiled loop of ``sim_loop.py`` (which inlines
those kernels) running the old code. Imported by each kernel module before it defines a kernel,
this module points numba's cache directory (``numba.config.CACHE_DIR``) at
``<parent>/numba-<hash>``, the hash over the sources of :data:`KERNEL_MODULES`: any edit of any of
them starts a fresh cache directory, and every kernel compiles anew.

``<parent>`` is ``NUMBA_CACHE_DIR`` where the user set it, else the package's ``__pycache__``
where it is writable (numba's own default place), else ``$XDG_CACHE_HOME/js10_env`` (by default
``~/.cache/js10_env``). The directories of earlier sources are left in place (delete them at
will: ``rm -r js10_env/__pycache__/numba-*``). Without numba, or with ``JS10_NO_NUMBA=1``, it does
nothing. The setting is numba's process-wide one: numba functions with ``cache=True`` that other
packages define after this import are cached under the same directory.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
"""The js10_env package directory."""

KERNEL_MODULES: tuple[str, ...] = ("control/kernels.py", "chain.py", "sim_loop.py")
"""Every module that defines numba kernels (relative to the package), and every js10_env module
such a kernel reads a name from (numba freezes global values into the compiled code); a test
checks the list against the package."""


def sources_hash(root: Path = PACKAGE, modules: tuple[str, ...] = KERNEL_MODULES) -> str:
    """Short SHA-256 over the names and contents of ``modules`` under ``root``."""
    h = hashlib.sha256()
    for rel in modules:
        h.update(rel.encode() + b"\0")
        h.update((root / rel).read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def cache_parent() -> Path:
    """Where the hashed cache directories go (see the module's docstring)."""
    user = os.environ.get("NUMBA_CACHE_DIR", "")
    if user:
        return Path(user)
    in_tree = PACKAGE / "__pycache__"
    if _writable(in_tree):
        return in_tree
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "js10_env"


def configure() -> str | None:
    """Point numba's cache at ``<parent>/numba-<hash>``; returns it (None: numba not in use)."""
    if os.environ.get("JS10_NO_NUMBA", "") not in ("", "0"):
        return None
    try:
        from numba.core import config
    except ImportError:
        return None
    config.CACHE_DIR = str(cache_parent() / f"numba-{sources_hash()}")
    return config.CACHE_DIR


CACHE_DIR: str | None = configure()
"""numba's cache directory for this process's kernels (None: numba not in use)."""

COMPILE_NOTICE = (
    "js10_env: first use of these kernels: numba compiles them now (about 30-60 s, once per install "
    "and kernel version; `js10 warmup` does it ahead), cache {cache}"
)


def is_warm(cache_dir: str | None = None) -> bool:
    """Whether ``cache_dir`` (default :data:`CACHE_DIR`) already holds compiled kernels (numba's
    ``.nbi`` index files); True without numba."""
    cache_dir = cache_dir or CACHE_DIR
    if cache_dir is None:
        return True
    root = Path(cache_dir)
    return root.is_dir() and any(root.rglob("*.nbi"))


def announce_compile(stream: object = None) -> bool:
    """Print :data:`COMPILE_NOTICE` once per process where the cache is cold (a first use would
    otherwise look like a hang); returns whether it printed. Set ``JS10_QUIET=1`` to silence it."""
    import sys

    global _ANNOUNCED
    if _ANNOUNCED or is_warm() or os.environ.get("JS10_QUIET", "") not in ("", "0"):
        return False
    _ANNOUNCED = True
    print(COMPILE_NOTICE.format(cache=CACHE_DIR), file=stream or sys.stderr, flush=True)
    return True


_ANNOUNCED = False
