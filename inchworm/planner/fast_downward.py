"""Fast Downward as a subprocess: translate+search from PDDL, or search only from FDR.

Runs inside a private temporary directory, so no ``output.sas`` or ``sas_plan`` is left in
the user's working directory.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from importlib import util
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm.errors import ExitCode, LimitError, NoPlanError, PlannerError

if TYPE_CHECKING:
    from inchworm.planner import Found, PlanOptions
    from inchworm.task import Task

SEARCHES: dict[str, tuple[list[str], list[str]]] = {  # (driver options, search options)
    "lama": (["--alias", "lama-first"], []),
    "astar-hmax": ([], ["--search", "astar(hmax())"]),
}

_SOLVED = {0, 1, 2, 3}
_UNSOLVABLE = {10, 11, 12, 13}
_LIMIT = {20, 21, 22, 23, 24}
_CPU_LIMIT_SIGNAL = {256 - 24, -24}  # a component killed by SIGXCPU when the time limit strikes


def driver_path() -> Path:
    """The driver script shipped in up-fast-downward; it finds its own ``downward`` binary."""
    spec = util.find_spec("up_fast_downward")
    if spec is None or spec.origin is None:
        raise PlannerError("Fast Downward is not installed: pip install up-fast-downward", ExitCode.INTERNAL)
    driver = Path(spec.origin).parent / "downward" / "fast-downward.py"
    if not driver.exists():
        raise PlannerError(f"Fast Downward's driver is missing at {driver}", ExitCode.INTERNAL)
    return driver


@dataclass(frozen=True)
class PlannerResult:
    plan: list[str] | None  # ground actions '(name arg ...)', or None when no plan was found
    exit_code: int  # the driver's own exit code
    seconds: float
    log: str


def run_planner(inputs: list[Path], search: str, time_limit: float | None = None,
                memory_limit_mb: int | None = None) -> PlannerResult:
    """Plan for ``[domain, problem]`` (PDDL) or ``[output.sas]`` (FDR)."""
    if search not in SEARCHES:
        raise PlannerError(f"unknown search '{search}'", ExitCode.BAD_INPUT)
    command = [sys.executable, str(driver_path())]
    if time_limit is not None:
        command += ["--overall-time-limit", f"{max(1, int(time_limit))}s"]
    if memory_limit_mb is not None:
        command += ["--overall-memory-limit", f"{int(memory_limit_mb)}M"]
    with tempfile.TemporaryDirectory(prefix="inchworm-fd-") as work:
        driver_options, search_options = SEARCHES[search]
        command += driver_options + [str(p.resolve()) for p in inputs] + search_options
        start = time.perf_counter()
        completed = subprocess.run(command, cwd=work, capture_output=True, text=True)
        seconds = time.perf_counter() - start
        log = completed.stdout + completed.stderr
        code = completed.returncode
        plan_file = Path(work) / "sas_plan"
        if code in _SOLVED and plan_file.exists():
            lines = [ln.strip() for ln in plan_file.read_text().splitlines()]
            return PlannerResult([ln for ln in lines if ln and not ln.startswith(";")], code, seconds, log)
    if code in _UNSOLVABLE:
        return PlannerResult(None, code, seconds, log)
    if code in _CPU_LIMIT_SIGNAL:
        code = 23
    if code in _LIMIT:
        raise LimitError(f"Fast Downward reached its {'time' if code in (21, 23) else 'memory'} limit "
                           f"after {seconds:.1f} s")
    tail = "\n".join(log.strip().splitlines()[-5:])
    raise PlannerError(f"Fast Downward failed with exit code {code}: {tail}", ExitCode.INTERNAL)



def plan_task(task: Task, options: PlanOptions) -> Found:
    """Fast Downward on the full task: PDDL through its translator, or our direct FDR."""
    from inchworm.planner import Found

    with tempfile.TemporaryDirectory(prefix="inchworm-plan-") as scratch:
        workdir = options.workdir or Path(scratch)
        domain, problem = task.write_pddl(workdir)
        inputs = [task.write_fdr(workdir / "output.sas")] if options.via == "fdr" else [domain, problem]
        result = run_planner(inputs, options.search, options.time_limit, options.memory_limit)
        if result.plan is None:
            raise NoPlanError(f"no plan: the search space was exhausted ({result.seconds:.1f} s)")
        raw = Path(scratch) / "sas_plan"
        raw.write_text("\n".join(result.plan) + "\n")
        steps = task.reader().read(raw)
    return Found(tuple(steps), "fd", f"{options.search} via {options.via} in {result.seconds:.2f} s")
