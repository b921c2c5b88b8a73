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


def l2_bytes() -> int:
    """A core's L2 cache in bytes (from sysfs; 512 KB where it does not say)."""
    for index in sorted(Path("/sys/devices/system/cpu/cpu0/cache").glob("index*")):
        try:
            if (index / "level").read_text().strip() != "2":
                continue
            size = (index / "size").read_text().strip().upper()
        except OSError:
            continue
        scale = {"K": 1024, "M": 1024**2}.get(size[-1:], 1)
        return int(size.rstrip("KM")) * scale
    return 512 * 1024
