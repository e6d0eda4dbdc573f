"""Processes as Linux's /proc shows them, and the address-space limit set on a child.

One place for what the planner runners, the sweep's children, the cleanup of temporaries
and the tests ask of the process table.
"""

from __future__ import annotations

import os
import resource
from dataclasses import dataclass
from pathlib import Path

PROC = Path("/proc")


@dataclass(frozen=True)
class ProcessInfo:
    """One line of the process table: its state letter (``R``, ``S``, ``Z``...), parent and process group."""

    pid: int
    state: str
    parent: int
    group: int

    @property
    def alive(self) -> bool:
        """Running or sleeping: neither a zombie waiting for its reaper nor dead."""
        return self.state not in ("Z", "X")


def process_info(pid: int) -> ProcessInfo | None:
    """The process ``pid``, or None when there is none."""
    try:
        state, parent, group = (PROC / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[:3]
    except (OSError, IndexError, ValueError):
        return None
    return ProcessInfo(pid, state, int(parent), int(group))


def processes() -> list[ProcessInfo]:
    """Every process this machine shows."""
    found = (process_info(int(entry.name)) for entry in PROC.iterdir() if entry.name.isdigit())
    return [info for info in found if info is not None]


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (zombies do not count); without /proc, whether a signal reaches it."""
    if not PROC.is_dir():
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except (PermissionError, OverflowError):  # another user's process, or no such id here: leave it be
            return True
        return True
    info = process_info(pid)
    return info is not None and info.alive


def max_pid() -> int:
    """The largest process id this machine hands out (Linux's ``pid_max``; 2**22, its ceiling, without /proc)."""
    try:
        return int((PROC / "sys" / "kernel" / "pid_max").read_text())
    except (OSError, ValueError):
        return 1 << 22


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``."""
    return [info.pid for info in processes() if info.parent == pid]


def descendants(pid: int) -> set[int]:
    """Children of ``pid``, their children, and so on."""
    parents = {info.pid: info.parent for info in processes()}
    found: set[int] = set()
    frontier = {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def group_running(group: int) -> bool:
    """Whether a process of ``group`` still runs (zombies waiting for their reaper do not count)."""
    if not PROC.is_dir():
        try:
            os.killpg(group, 0)
        except (ProcessLookupError, PermissionError):
            return False
        return True
    return any(info.group == group and info.alive for info in processes())


def command_line(pid: int) -> str:
    """The process's command line, its arguments joined by spaces ('' when it is gone)."""
    try:
        return (PROC / str(pid) / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def send_signal(pid: int, number: int, group: bool = False) -> bool:
    """Signal a process, or its whole process group; False when there is none (or it is not ours to signal)."""
    try:
        (os.killpg if group else os.kill)(pid, number)
    except (ProcessLookupError, PermissionError):
        return False
    return True


def limit_address_space(megabytes: int) -> None:
    """Cap this process's address space (``RLIMIT_AS``), as a child does before it runs a planner.

    A hard limit already lower than ``megabytes`` stays as it is.
    """
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = megabytes * 1024 * 1024
    limit = limit if hard == resource.RLIM_INFINITY else min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def proportional_megabytes(pid: int) -> float:
    """The process's proportional set size in MB (pages shared with others count by share); 0 when gone."""
    try:
        rollup = (PROC / str(pid) / "smaps_rollup").read_text()
    except OSError:
        return 0.0
    line = next((line for line in rollup.splitlines() if line.startswith("Pss:")), None)
    return 0.0 if line is None else int(line.split()[1]) / 1024
