"""Fast Downward as a subprocess: translate+search from PDDL, or search only from FDR.

Runs inside a private temporary directory, so no ``output.sas`` or ``sas_plan`` is left in
the user's working directory. The time limit is wall-clock: the planner runs in its own
process group, which is stopped (SIGTERM, then SIGKILL) when the limit strikes and on any
exception, Ctrl-C and SIGTERM included.
"""

from __future__ import annotations

import math
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, replace
from importlib import util
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm.files import scratch_directory
from inchworm.errors import ExitCode, InputError, LimitError, NoPlanError, PlannerError, Position, quote
from inchworm.processes import group_running, send_signal
from inchworm.progress import Progress

from inchworm.planner.base import Found, PlanOptions

if TYPE_CHECKING:
    from inchworm.compiler.task import CompiledTask


@dataclass(frozen=True)
class Configuration:
    """What Fast Downward runs: a driver alias, or a search string (``--search``)."""

    label: str  # how messages name it: the --search name, or the alias or search string given
    alias: str | None = None
    search: str | None = None
    option: str = "<search>"  # where a refusal points: <search>, <fd-alias> or <fd-search>

    def arguments(self, inputs: list[Path]) -> list[str]:
        before = ["--alias", self.alias] if self.alias else []
        after = ["--search", self.search] if self.search else []
        return before + [str(p.resolve()) for p in inputs] + after


SEARCHES: dict[str, Configuration] = {
    "lama": Configuration("lama", alias="lama-first"),
    "lama-anytime": Configuration("lama-anytime", alias="lama"),  # lama-first, then weighted A* until the limit
    "astar-hmax": Configuration("astar-hmax", search="astar(hmax())"),
    "astar-lmcut": Configuration("astar-lmcut", search="astar(lmcut())"),
    "astar-blind": Configuration("astar-blind", search="astar(blind())"),
}

_SOLVED = {0, 1, 2, 3}
_UNSOLVABLE = {10, 11, 12, 13}
_LIMIT = {20, 21, 22, 23, 24}
_CPU_LIMIT_SIGNAL = {256 - 24, -24}  # a component killed by SIGXCPU when the time limit strikes
_INPUT_ERRORS = {2, 31, 33, 36}  # the driver's usage errors, the translator's and search's input errors
_UNSUPPORTED = {34, 37}
GRACE = 2.0  # seconds between SIGTERM and SIGKILL
CPU_MARGIN = 2  # seconds Fast Downward's own CPU limit runs past our wall-clock limit


def configuration(search: str = "lama", fd_alias: str | None = None, fd_search: str | None = None) -> Configuration:
    """The configuration the options name; ``fd_alias`` and ``fd_search`` are passed as they are."""
    if fd_alias and fd_search:
        raise InputError(Position("<fd-search>", 1, 1), "give --fd-alias or --fd-search, not both")
    if fd_alias:
        return Configuration(f"--fd-alias {fd_alias}", alias=fd_alias, option="<fd-alias>")
    if fd_search:
        return Configuration(f"--fd-search {quote(fd_search)}", search=fd_search, option="<fd-search>")
    if search not in SEARCHES:
        known = ", ".join(SEARCHES)
        raise InputError(Position("<search>", 1, 1), f"unknown search {quote(search)} (known: {known})")
    return SEARCHES[search]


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
    """What one Fast Downward run gave: its best plan (or none), exit code, time and log."""

    plan: list[str] | None  # ground actions '(name arg ...)', or None when no plan was found
    exit_code: int  # the driver's own exit code (-15 or -9 when the wall-clock limit stopped it)
    seconds: float
    log: str
    plans: int = 0  # how many plans the search wrote (anytime searches write several)
    stopped: bool = False  # the wall-clock limit struck and the planner was stopped


@dataclass(frozen=True)
class SearchStatus:
    """What Fast Downward's log tells so far, for the progress line."""

    stage: str = "starting Fast Downward"
    expanded: int = 0
    best: tuple[tuple[str, int], ...] = ()  # best heuristic value per heuristic
    f_bound: int | None = None
    plans: int = 0

    def detail(self) -> str:
        parts = [f"{self.expanded:,} expanded"] if self.expanded else []
        if self.f_bound is not None:
            parts.append(f"f = {self.f_bound}")
        parts += [f"best {name} {value}" for name, value in self.best]
        if self.plans:
            parts.append(f"{self.plans} plan{'s' if self.plans > 1 else ''} found")
        return ", ".join(parts)


_EXPANDED = re.compile(r"(\d+) expanded")
_BEST = re.compile(r"New best heuristic value for ([\w()]+): (\d+)")
_F_LAYER = re.compile(r"f = (\d+)")


def read_status(status: SearchStatus, line: str) -> SearchStatus:
    """``status`` after one more line of Fast Downward's log."""
    if "Running translator" in line:
        return replace(status, stage="Fast Downward: translating")
    if "Running search" in line:
        return replace(status, stage="Fast Downward: searching")
    if line.startswith("Solution found"):
        return replace(status, plans=status.plans + 1)
    best = _BEST.search(line)
    if best:
        name, value = best.group(1).removesuffix("_heuristic"), int(best.group(2))
        return replace(status, best=tuple((n, v) for n, v in status.best if n != name) + ((name, value),))
    expanded = _EXPANDED.search(line)
    if expanded:
        f_layer = _F_LAYER.search(line)
        return replace(status, expanded=int(expanded.group(1)),
                       f_bound=int(f_layer.group(1)) if f_layer else status.f_bound)
    return status


def stop_group(process: subprocess.Popen, grace: float = GRACE) -> None:
    """Stop the planner's whole process group: SIGTERM, then SIGKILL after ``grace`` seconds."""
    if not send_signal(process.pid, signal.SIGTERM, group=True):
        process.wait()
        return
    deadline = time.monotonic() + grace
    while time.monotonic() < deadline:
        process.poll()
        if not group_running(process.pid):
            break
        time.sleep(0.02)
    send_signal(process.pid, signal.SIGKILL, group=True)
    process.wait()


def _plan_files(work: Path) -> list[Path]:
    """``sas_plan``, or the numbered plans of an anytime search in the order they were found."""
    numbered = [p for p in work.glob("sas_plan.*") if p.suffix[1:].isdigit()]
    single = [work / "sas_plan"] if (work / "sas_plan").exists() else []
    return single + sorted(numbered, key=lambda p: int(p.suffix[1:]))


def _read_plan(path: Path) -> list[str] | None:
    """A plan file's actions, or None when it was cut short (a planner stopped while writing)."""
    text = path.read_text()
    if "; cost = " not in text:
        return None
    lines = [ln.strip() for ln in text.splitlines()]
    return [ln for ln in lines if ln and not ln.startswith(";")]


def best_plan(work: Path) -> tuple[list[str] | None, int]:
    """The shortest complete plan in ``work`` (the last, for anytime searches) and how many there are."""
    plans = [p for p in (_read_plan(f) for f in _plan_files(work)) if p is not None]
    if not plans:
        return None, 0
    return min(reversed(plans), key=len), len(plans)


_ENDINGS = ("Usage error occurred", "Terminating.", "Tried to use unsupported feature", "Peak memory")


def _reason(log: str) -> str:
    """Fast Downward's own one-line reason for refusing a configuration or an input."""
    lines = [ln.strip() for ln in log.splitlines() if ln.strip() and not ln.startswith(("INFO", "["))]
    for line in lines:
        if " error: " in line:
            return line.split(" error: ", 1)[1]
    for before, line in zip(lines, lines[1:]):
        if line.startswith(_ENDINGS) and not before.startswith(_ENDINGS):
            return before.rstrip(".!")
    return lines[-1] if lines else "no reason given"


def _refused(config: Configuration, code: int, log: str) -> InputError:
    where = Position(config.option, 1, 1)
    if code in _UNSUPPORTED and "does not support axioms" in log:
        return InputError(where, f"{config.label} cannot handle this task: Fast Downward compiles its "
                                 "disjunctive goal (reach, or a pose either end of a robot may hold) to an "
                                 "axiom, which this configuration does not support; use astar-hmax or "
                                 "astar-blind for optimal plans")
    if code in _UNSUPPORTED:
        return InputError(where, f"{config.label} cannot handle this task: {_reason(log)}")
    if "Portfolios need a time limit" in log:
        return InputError(where, f"{config.label} is a portfolio, which shares out a time limit: give --time-limit")
    return InputError(where, f"Fast Downward refused {config.label}: {_reason(log)}")


def _pump(stream, lines: list[str], progress: Progress) -> None:
    """Collect Fast Downward's log as it streams, and keep the progress line up to date."""
    status = SearchStatus()
    try:
        for line in stream:
            lines.append(line)
            if progress.enabled:
                new = read_status(status, line)
                if new != status:
                    status = new
                    progress.show(status.stage, status.detail())
    except (OSError, ValueError):  # the pipe was closed under us after the planner was stopped
        return


def run_planner(inputs: list[Path], search: str = "lama", time_limit: float | None = None,
                memory_limit_mb: int | None = None, config: Configuration | None = None,
                progress: Progress | None = None) -> PlannerResult:
    """Plan for ``[domain, problem]`` (PDDL) or ``[output.sas]`` (FDR) within ``time_limit`` wall-clock seconds.

    An anytime search stopped by the limit returns the best plan it had written.
    """
    config = config or configuration(search)
    progress = progress or Progress(False)
    if time_limit is not None and time_limit <= 0:
        raise LimitError("the time limit was reached before Fast Downward started")
    command = [sys.executable, str(driver_path())]
    if time_limit is not None:  # portfolios need one to share out; the margin lets our wall clock strike first
        command += ["--overall-time-limit", f"{math.ceil(time_limit) + CPU_MARGIN}s"]
    if memory_limit_mb is not None:
        command += ["--overall-memory-limit", f"{int(memory_limit_mb)}M"]
    command += config.arguments(inputs)
    with scratch_directory("fd") as scratch:
        work = Path(scratch)
        lines: list[str] = []
        start = time.monotonic()
        process = subprocess.Popen(command, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, text=True, errors="replace", start_new_session=True)
        reader = threading.Thread(target=_pump, args=(process.stdout, lines, progress), daemon=True)
        reader.start()
        stopped = False
        try:
            process.wait(timeout=time_limit)
        except subprocess.TimeoutExpired:
            stopped = True
            stop_group(process)
        except BaseException:
            stop_group(process)
            raise
        finally:
            reader.join(timeout=GRACE)
            process.stdout.close()
        seconds = time.monotonic() - start
        log = "".join(lines)
        code = process.returncode
        plan, count = best_plan(work)
    if plan is not None:
        return PlannerResult(plan, code, seconds, log, count, stopped)
    if stopped:
        raise LimitError(f"time limit reached (wall clock): Fast Downward ({config.label}) was stopped "
                         f"after {seconds:.1f} s without a plan")
    if code in _UNSOLVABLE:
        return PlannerResult(None, code, seconds, log)
    if code in _CPU_LIMIT_SIGNAL:
        code = 23
    if code in _LIMIT:
        raise LimitError(f"Fast Downward reached its {'time' if code in (21, 23) else 'memory'} limit "
                         f"after {seconds:.1f} s")
    if code in _INPUT_ERRORS | _UNSUPPORTED:
        raise _refused(config, code, log)
    tail = "\n".join(log.strip().splitlines()[-5:])
    raise PlannerError(f"Fast Downward failed with exit code {code}: {tail}", ExitCode.INTERNAL)


def proves_unsolvable(config: Configuration, code: int) -> bool:
    """Whether an exit without a plan proves that none exists: Fast Downward proved it (10, 11), or one of
    our own configurations, all complete searches, ran out of states (12); not a bounded search (13)."""
    return code in (10, 11) or (code == 12 and config in SEARCHES.values())


def plan_task(task: CompiledTask, options: PlanOptions) -> Found:
    """Fast Downward on the full task: PDDL through its translator, or our direct FDR (kept in ``options.workdir``)."""
    config = configuration(options.search, options.fd_alias, options.fd_search)
    progress = Progress(options.progress)
    try:
        with scratch_directory("plan") as scratch:
            if options.via == "fdr":
                progress.show("writing FDR")
                inputs = [task.write_fdr((options.workdir or Path(scratch)) / "output.sas")]
            else:
                progress.show("writing PDDL")
                inputs = list(task.write_pddl(scratch))
            result = run_planner(inputs, time_limit=options.remaining(), memory_limit_mb=options.memory_limit,
                                 config=config, progress=progress)
            if result.plan is None:
                raise NoPlanError(f"no plan: the search space was exhausted ({result.seconds:.1f} s)",
                                  proof=proves_unsolvable(config, result.exit_code))
            raw = Path(scratch) / "sas_plan"
            raw.write_text("\n".join(result.plan) + "\n")
            steps = task.reader().read(raw)
    finally:
        progress.done()
    how = f"{config.label} via {options.via} in {result.seconds:.2f} s"
    if result.plans > 1:
        how += f", best of {result.plans} plans"
    if result.stopped:
        how += ", stopped at the time limit"
    return Found(tuple(steps), "fd", how)
