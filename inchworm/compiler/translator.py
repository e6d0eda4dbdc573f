"""Fast Downward's translator as a subprocess, measured: wall time, peak memory, task size."""

from __future__ import annotations

import functools
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from inchworm.files import scratch_directory
from inchworm.processes import limit_address_space


@dataclass(frozen=True)
class SasSummary:
    """Sizes of an ``output.sas`` task."""

    variables: int
    facts: int
    state_bits: int  # sum of ceil(log2(domain size)) over the variables: a packed state's size
    operators: int
    axioms: int


def summarize_sas(path: Path) -> SasSummary:
    variables = facts = bits = operators = axioms = 0
    with open(path, encoding="utf-8") as handle:
        lines = iter(handle)
        for line in lines:
            tag = line.strip()
            if tag == "begin_variable":
                next(lines)  # name
                next(lines)  # axiom layer
                size = int(next(lines))
                variables += 1
                facts += size
                bits += max(1, math.ceil(math.log2(size)))
            elif tag == "begin_operator":
                operators += 1
            elif tag == "begin_rule":
                axioms += 1
    return SasSummary(variables, facts, bits, operators, axioms)


@dataclass(frozen=True)
class TranslatorRun:
    """One run of Fast Downward's translator: how it ended, its wall time and peak memory, and the task's sizes."""

    ok: bool
    status: str  # "ok", "time limit", "memory limit" or "failed (exit N)"
    seconds: float
    peak_mb: float
    summary: SasSummary | None


def _limit_memory(megabytes: int | None):
    return None if megabytes is None else functools.partial(limit_address_space, megabytes)


def run_translator(domain: Path, problem: Path, time_limit: float | None = None,
                   memory_limit_mb: int | None = None, keep_sas: Path | None = None) -> TranslatorRun:
    """Translate PDDL to FDR with ``fast_downward.translate``; the child's own peak RSS is measured."""
    with scratch_directory("translate") as work:
        sas = Path(work) / "output.sas"
        command = [sys.executable, "-m", "fast_downward.translate", str(Path(domain).resolve()),
                   str(Path(problem).resolve()), "--sas-file", str(sas)]
        start = time.perf_counter()
        child = subprocess.Popen(command, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 preexec_fn=_limit_memory(memory_limit_mb))
        status = "ok"
        deadline = None if time_limit is None else start + time_limit
        try:
            while True:
                pid, code, usage = os.wait4(child.pid, os.WNOHANG)
                if pid:
                    break
                if deadline is not None and time.perf_counter() > deadline:
                    child.kill()
                    pid, code, usage = os.wait4(child.pid, 0)
                    status = "time limit"
                    break
                time.sleep(0.02)
        except BaseException:  # Ctrl-C, SIGTERM's Terminated...: the translator must not outlive us
            child.kill()
            child.wait()
            raise
        child.returncode = os.waitstatus_to_exitcode(code)
        seconds = time.perf_counter() - start
        peak_mb = usage.ru_maxrss / 1024
        if status == "ok" and child.returncode != 0:
            memory = child.returncode == 20 or (memory_limit_mb is not None and peak_mb > 0.9 * memory_limit_mb)
            status = "memory limit" if memory else f"failed (exit {child.returncode})"
        if status != "ok" or not sas.exists():
            return TranslatorRun(False, status if status != "ok" else "failed (no output)", seconds, peak_mb, None)
        if keep_sas is not None:
            os.replace(sas, keep_sas)
            sas = keep_sas
        return TranslatorRun(True, "ok", seconds, peak_mb, summarize_sas(sas))
