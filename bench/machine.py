"""One line naming where and when a benchmark ran, for bench/RESULTS.md."""
from __future__ import annotations

import datetime
import os
import platform
from importlib.metadata import version


def describe() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    versions = ", ".join(f"{p} {version(p)}" for p in ("mujoco", "gymnasium", "numpy",
                                                         "neat-python"))
    return (f"{datetime.date.today().isoformat()}, {cpu}, {os.cpu_count()} cores (shared), "
            f"Python {platform.python_version()}, {versions}")
