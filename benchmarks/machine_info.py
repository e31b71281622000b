"""The machine a benchmark ran on, for the headers of its Markdown tables."""

from __future__ import annotations

import os
import platform


def machine() -> str:
    """CPU model (from /proc/cpuinfo where there is one) and the number of logical cores."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            model = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{model}, {os.cpu_count()} logical cores"
