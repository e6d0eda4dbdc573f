"""The machine a benchmark ran on, for the tables in docs/."""

from __future__ import annotations

import os
import platform
from importlib import metadata


def _cpu() -> str:
    try:
        for line in open("/proc/cpuinfo", encoding="utf-8"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _memory_gib() -> float:
    try:
        for line in open("/proc/meminfo", encoding="utf-8"):
            if line.startswith("MemTotal"):
                return int(line.split()[1]) / 1024 / 1024
    except OSError:
        pass
    return 0.0


def describe() -> str:
    versions = []
    for package in ("fast-downward.translate", "up-fast-downward", "numpy"):
        try:
            versions.append(f"{package} {metadata.version(package)}")
        except metadata.PackageNotFoundError:
            pass
    return (f"{_cpu()}, {os.cpu_count()} cores, {_memory_gib():.0f} GiB RAM, "
            f"Python {platform.python_version()}, " + ", ".join(versions))
