"""Planners in forked child processes: start one, pause and resume it, measure and stop it with its family.

A child's *family* is the child and every process group its own children lead: Fast Downward's
driver runs in a session of its own (``fast_downward.run_planner``), so stopping the child alone
would leave the search running. Linux ``/proc`` tells the family; a child also dies with its
parent (``PR_SET_PDEATHSIG``), so a supervisor killed by SIGKILL leaves no planner behind.
"""

from __future__ import annotations

import ctypes
import os
import pickle
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, Pipe
from typing import Any, NoReturn

from inchworm.errors import Terminated
from inchworm.processes import group_running, processes, proportional_megabytes, send_signal

PR_SET_PDEATHSIG = 1
STOP_SECONDS = 1.0  # SIGTERM to SIGKILL for a child and its groups, signalled together


@dataclass
class Child:
    """A forked child that reports one value on ``reader``; ``groups`` are the process groups it started."""

    pid: int
    reader: Connection
    since: float  # when it was started or last resumed
    paused: bool = False
    groups: set[int] = field(default_factory=set)
    reaped: bool = False


def _terminate(signum: int, frame: object) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second SIGTERM must not interrupt the cleanup
    raise Terminated()


def _unraisable(unraisable: sys.UnraisableHookArgs) -> None:
    """A SIGTERM that lands where Python cannot raise (a fork handler, a finaliser) ends the child at once,
    instead of a traceback on stderr and a child running on until SIGKILL."""
    if isinstance(unraisable.exc_value, Terminated):
        os._exit(1)
    sys.__unraisablehook__(unraisable)


def _die_with_parent(parent: int) -> None:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):  # not Linux: the supervisor's cleanup is the only guard
        return
    if os.getppid() != parent:  # the parent died before prctl took effect
        raise Terminated()


def start(work: Callable[[], Any], out_of_memory: Any = None) -> Child:
    """Fork a child that runs ``work()`` and sends its value back, or ``out_of_memory`` when a MemoryError
    escapes (even from the sending: it is pickled before the work starts). The child ignores SIGINT (the
    supervisor decides when planners stop) and turns SIGTERM into ``Terminated``, so that ``finally``
    blocks, Fast Downward's runner among them, clean up."""
    reader, writer = Pipe(duplex=False)
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:
        reader.close()
        _run_child(work, pickle.dumps(out_of_memory), writer, parent)
    writer.close()
    return Child(pid, reader, time.monotonic())


def _run_child(work: Callable[[], Any], out_of_memory: bytes, writer: Connection, parent: int) -> NoReturn:
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, _terminate)
        sys.unraisablehook = _unraisable
        _die_with_parent(parent)
        try:
            writer.send(work())
        except MemoryError:
            writer.send_bytes(out_of_memory)
    except BaseException:  # Terminated, or the supervisor gone: nothing to report to anyone
        code = 1
    finally:
        os._exit(code)  # never unwind into the parent's stack that the fork copied


def family(child: Child) -> list[int]:
    """The child's pid and the pids of the process groups its children lead; updates ``child.groups``."""
    table = [info for info in processes() if info.alive]
    mine = os.getpgrp()
    child.groups |= {info.group for info in table if info.parent == child.pid and info.group != mine}
    return [child.pid] + [info.pid for info in table if info.group in child.groups and info.pid != child.pid]


def pause(child: Child) -> None:
    """SIGSTOP the child, then its groups (stopped first, it cannot start one after the look)."""
    send_signal(child.pid, signal.SIGSTOP)
    family(child)
    for group in child.groups:
        send_signal(group, signal.SIGSTOP, group=True)
    child.paused = True


def resume(child: Child) -> None:
    if child.reaped:
        return
    for group in child.groups:
        send_signal(group, signal.SIGCONT, group=True)
    send_signal(child.pid, signal.SIGCONT)
    child.paused = False
    child.since = time.monotonic()


def megabytes(child: Child) -> float:
    """The family's memory: proportional set size (pages shared with the supervisor count by share)."""
    return sum(proportional_megabytes(pid) for pid in family(child))


def _exited(child: Child, block: bool = False) -> bool:
    if child.reaped:
        return True
    try:
        pid, _ = os.waitpid(child.pid, 0 if block else os.WNOHANG)
    except ChildProcessError:
        pid = child.pid
    child.reaped = pid == child.pid
    return child.reaped


def ending(child: Child) -> str:
    """How a child that closed its pipe ended: its exit status or signal (it is reaped)."""
    try:
        _, status = os.waitpid(child.pid, 0)
    except ChildProcessError:
        return "already reaped"
    child.reaped = True
    if os.WIFSIGNALED(status):
        return f"killed by {signal.Signals(os.WTERMSIG(status)).name}"
    return f"exit status {os.WEXITSTATUS(status)}"


def stop(child: Child, grace: float = STOP_SECONDS) -> None:
    """SIGCONT, then SIGTERM to the child and its groups at once, SIGKILL to what is left after ``grace``; reaps it.

    A child already reaped is never signalled again (its pid may belong to another process by now).
    """
    if not child.reaped:
        family(child)
        resume(child)
        send_signal(child.pid, signal.SIGTERM)
    groups = [group for group in child.groups if group_running(group)]
    for group in groups:  # Fast Downward's search stops at once; its runner in the child need not be waited for
        send_signal(group, signal.SIGTERM, group=True)
    deadline = time.monotonic() + grace
    while time.monotonic() < deadline and not (_exited(child) and not any(map(group_running, groups))):
        time.sleep(0.01)
    if not child.reaped:
        send_signal(child.pid, signal.SIGKILL)
        _exited(child, block=True)
    for group in groups:
        send_signal(group, signal.SIGKILL, group=True)
    child.reader.close()
