"""What a Dask worker runs for one job: the child process under its limits, and the row it leaves.

The wall-clock limit is enforced here by killing the child's process group; what phase it
was in (from the child's ``phase`` lines) decides whether that was a grounding or a search failure.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from typing import IO

from inchworm.processes import send_signal
from inchworm.sweep.child import GROUNDING_PHASES, STOP_GRACE_SECONDS
from inchworm.sweep.jobs import Job

GRACE_SECONDS = 1.0  # past the limit, so that Fast Downward's own limit reports first when it can
STARTUP_SECONDS = 120.0  # at most, for the child's interpreter and imports on a loaded machine
SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _started(output: IO[bytes]) -> bool:
    return os.pread(output.fileno(), 6, 0) == b"phase "  # pread: the offset the child writes at stays put


def _wait(pid: int, output: IO[bytes], limit: float) -> tuple[bool, float]:
    """Wait for the child to exit, without reaping it (its group id stays ours). The limit counts from its
    first phase line, after the interpreter's start and imports. Returns (exited, when the job started)."""
    spawned = time.monotonic()
    started = None
    while True:
        if os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None:
            return True, started or spawned
        now = time.monotonic()
        if started is None and (_started(output) or now > spawned + STARTUP_SECONDS):
            started = now
        if started is not None and now > started + limit + GRACE_SECONDS:
            return False, started
        time.sleep(0.05)


def _stop(pid: int) -> None:
    """SIGTERM, so the child stops the planners it started in their own groups; then SIGKILL its group."""
    send_signal(pid, signal.SIGTERM, group=True)
    deadline = time.monotonic() + STOP_GRACE_SECONDS
    while time.monotonic() < deadline and os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is None:
        time.sleep(0.05)
    send_signal(pid, signal.SIGKILL, group=True)


def _read_output(stdout: str) -> tuple[str, dict | None]:
    phase, result = "generate", None
    for line in stdout.splitlines():
        if line.startswith("phase "):
            phase = line.split(" ", 1)[1].strip()
        elif line.startswith("result "):
            result = json.loads(line[len("result "):])
    return phase, result


def _died(phase: str, killed: bool, code: int, stderr: str, limit: float) -> dict:
    """The outcome of a child that left no result: killed at the wall limit, or crashed."""
    grounding = phase in GROUNDING_PHASES
    if killed:
        return {"outcome": "translate_failed" if grounding else "search_time_limit",
                "reason": f"wall-clock limit of {limit:g} s reached in {phase} (killed)"}
    last = stderr.strip().splitlines()[-1] if stderr.strip() else ""
    if "MemoryError" in last:
        return {"outcome": "translate_failed" if grounding else "search_memory_limit",
                "reason": f"memory limit in {phase}"}
    how = f"signal {-code}" if code < 0 else f"exit code {code}"
    return {"outcome": "error", "reason": f"the job's process died in {phase} ({how}) {last}"[:300]}


def run_job(job: Job) -> dict:
    """Run one job to its row (``plan`` holds the plan text when solved); never raises for a failed job."""
    env = {**os.environ, **SINGLE_THREADED}
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        child = subprocess.Popen([sys.executable, "-m", "inchworm.sweep.child"], stdin=subprocess.PIPE,
                                 stdout=out, stderr=err, start_new_session=True, env=env)
        try:
            child.stdin.write(json.dumps(job.message()).encode())
            child.stdin.close()
        except BrokenPipeError:  # it died before reading (its stderr says why)
            pass
        exited, started = _wait(child.pid, out, job.time_limit)
        if not exited:
            _stop(child.pid)
        send_signal(child.pid, signal.SIGKILL, group=True)  # anything left in its group
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        phase, result = _read_output(out.read().decode(errors="replace"))
        stderr = err.read().decode(errors="replace")
    if result is None:
        result = _died(phase, not exited, child.returncode, stderr, job.time_limit)
    return {"peak_mb": usage.ru_maxrss / 1024, **result, "id": job.id, "phase": phase,
            "total_seconds": time.monotonic() - started, "worker": socket.gethostname()}
