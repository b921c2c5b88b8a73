"""What machine a benchmark ran on: every benchmark prints it with its figures."""

from __future__ import annotations

import os
import platform
from pathlib import Path


def cpu() -> str:
    """Model name of the CPU and the cores this process may use."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {len(os.sched_getaffinity(0))} cores usable"
