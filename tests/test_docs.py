"""The documentation works: README.md and docs/*.md link only to files (and headings) that exist,
and every ```python block in them runs.

A block fenced as ```python no-run is shown but not run (for a long call such as a training run);
use that sparingly, the point of the test is that the examples a newcomer copies do run.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK_TIMEOUT_S = 120

_FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.M | re.S)
_LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)|!\[[^\]]*\]\(([^)\s]+)\)")


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


def _prose(text: str) -> str:
    """The page without its fenced code blocks and inline code (links inside code are not links)."""
    return re.sub(r"`[^`\n]*`", "", _FENCE.sub("", text))


def _anchor(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for line in _FENCE.sub("", path.read_text()).splitlines():
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        base = _anchor(m.group(1))
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def _links() -> list:
    found = []
    for page in PAGES:
        for m in _LINK.finditer(_prose(page.read_text())):
            target = m.group(1) or m.group(2)
            found.append(pytest.param(page, target, id=f"{_rel(page)}->{target}"))
    return found


def _python_blocks() -> list:
    blocks = []
    for page in PAGES:
        text = page.read_text()
        for m in _FENCE.finditer(text):
            info = m.group(1).split()
            if info[:1] == ["python"] and "no-run" not in info:
                line = text[: m.start()].count("\n") + 1
                where = f"{_rel(page)}:{line}"
                blocks.append(pytest.param(where, m.group(2), id=where))
    return blocks


def test_pages_exist() -> None:
    names = {p.name for p in PAGES if p.parent.name == "docs"}
    assert "README.md" in names, "docs/README.md (the index) is missing"
    assert len(names) > 1


@pytest.mark.parametrize(("page", "target"), _links())
def test_relative_link_resolves(page: Path, target: str) -> None:
    if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto: ...
        return
    path_part, _, anchor = target.partition("#")
    dest = (page.parent / path_part).resolve() if path_part else page
    assert dest.exists(), f"{_rel(page)} links to {target!r}: {dest} does not exist"
    assert ROOT in dest.parents or dest == ROOT, f"{_rel(page)} links outside the repo: {target!r}"
    if anchor and dest.suffix == ".md":
        assert anchor in _anchors(dest), f"{_rel(page)} links to {target!r}: no heading with anchor #{anchor} in {_rel(dest)}"


@pytest.mark.parametrize(("where", "code"), _python_blocks())
def test_python_block_runs(where: str, code: str) -> None:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=BLOCK_TIMEOUT_S)
    assert proc.returncode == 0, f"the python block at {where} failed (exit {proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
