"""One job in its own process (``python -m inchworm.sweep.child``): a job on stdin, its phases and result on stdout.

The worker starts it in a new session and stops its process group at the wall-clock limit;
the memory limit is this process's address space (``RLIMIT_AS``), which Fast Downward's
translator and search inherit. Output lines: ``phase NAME`` as a phase starts (generate,
translate, search; or plan for a planner other than fd), then one ``result {json}``.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm.files import scratch_directory
from inchworm.processes import limit_address_space

if TYPE_CHECKING:
    from inchworm.task import Task

GROUNDING_PHASES = ("generate", "translate")
STOP_GRACE_SECONDS = 3.0  # between SIGTERM and SIGKILL: Fast Downward's runner stops its group in 2 s
_current = ["generate"]


def _phase(name: str) -> None:
    _current[0] = name
    print(f"phase {name}", flush=True)


def _terminate(signum: int, frame: object) -> None:
    from inchworm.errors import Terminated

    raise Terminated()  # unwinds through the planner runners, which stop their process groups


def _die_with_parent() -> None:
    """When the worker goes away (Ctrl-C, a cluster shut down), stop as at the limit: SIGTERM, then SIGKILL."""
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(STOP_GRACE_SECONDS)
        os.killpg(0, signal.SIGKILL)

    threading.Thread(target=watch, daemon=True).start()


def _peak_mb(in_process: bool) -> float:
    """The largest resident set among the planner processes, and this one when it generated the task."""
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if in_process:
        peak = max(peak, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    return peak / 1024


def _failure(outcome: str, reason: str, **measured) -> dict:
    return {"outcome": outcome, "reason": " ".join(reason.split())[:300], **measured}


def _limit_outcome(error: Exception) -> str:
    """run_planner and the planners say which limit struck in their message."""
    return "search_memory_limit" if "memory" in str(error) else "search_time_limit"


def _other_planner(task: Task, job: dict, deadline: float) -> dict:
    """A registered planner other than fd, through Task.plan: one phase, no translate/search split."""
    from inchworm.errors import InchwormError, LimitError, NoPlanError

    _phase("plan")
    start = time.monotonic()
    try:
        result = task.plan(planner=job["planner"], search=job["search"], via=job["via"],
                           time_limit=deadline - start, memory_limit=job["memory_limit"])
    except NoPlanError as error:
        return _failure("no_plan", str(error), search_seconds=time.monotonic() - start)
    except LimitError as error:
        return _failure(_limit_outcome(error), str(error), search_seconds=time.monotonic() - start)
    except InchwormError as error:
        return _failure("error", str(error), search_seconds=time.monotonic() - start)
    return {"outcome": "solved", "reason": result.detail, "search_seconds": time.monotonic() - start,
            "plan_length": result.length, "plan": result.text()}


def run(job: dict, work: Path) -> dict:
    """Generate (and translate) the task, then search it; the outcome and what was measured."""
    from inchworm.task import load
    from inchworm.errors import InchwormError, LimitError
    from inchworm.planner.fast_downward import run_planner
    from inchworm.compiler.translator import run_translator, summarize_sas

    _phase("generate")  # the worker's clock starts here, after the imports
    start = time.monotonic()
    deadline = start + job["time_limit"]
    problem = work / f"{job['instance']}.yaml"
    problem.write_text(job["problem_text"], encoding="utf-8")
    try:
        task = load(problem, job["packs"], job["variant"])
        if job["planner"] != "fd":
            return _other_planner(task, job, deadline)
        sas = work / "output.sas"
        if job["via"] == "fdr":
            task.write_fdr(sas)
        else:
            domain, pddl_problem = task.write_pddl(work)
    except InchwormError as error:
        return _failure("error", str(error))
    if job["via"] == "pddl":
        _phase("translate")
        translated = run_translator(domain, pddl_problem, deadline - time.monotonic(), job["memory_limit"],
                                    keep_sas=sas)
        if not translated.ok:
            return _failure("translate_failed", f"translator: {translated.status}",
                            ground_seconds=time.monotonic() - start)
    summary = summarize_sas(sas)
    measured = {"ground_seconds": time.monotonic() - start, "operators": summary.operators,
                "variables": summary.variables}
    _phase("search")
    searching = time.monotonic()
    if deadline - searching < 1:
        return _failure("search_time_limit", "no time left for the search", **measured)
    try:
        found = run_planner([sas], job["search"], deadline - searching, job["memory_limit"])
    except LimitError as error:
        return _failure(_limit_outcome(error), str(error), search_seconds=time.monotonic() - searching, **measured)
    except InchwormError as error:
        return _failure("error", str(error), search_seconds=time.monotonic() - searching, **measured)
    measured["search_seconds"] = time.monotonic() - searching
    if found.plan is None:
        return _failure("no_plan", "the search space was exhausted", **measured)
    plan = "".join(line + "\n" for line in found.plan)
    raw = work / "sas_plan"
    raw.write_text(plan, encoding="utf-8")
    checked = task.validate(raw)
    if not checked.ok:
        return _failure("error", f"the simulator rejected the plan: step {checked.failed_step}: {checked.reason}",
                        **measured)
    return {"outcome": "solved", "reason": "", "plan_length": len(found.plan), "plan": plan, **measured}


def main() -> None:
    job = json.load(sys.stdin)
    signal.signal(signal.SIGTERM, _terminate)
    _die_with_parent()
    limit_address_space(job["memory_limit"])
    with scratch_directory("job") as work:
        try:
            result = run(job, Path(work))
        except MemoryError:
            grounding = _current[0] in GROUNDING_PHASES
            result = _failure("translate_failed" if grounding else "search_memory_limit",
                              f"memory limit in {_current[0]}")
        except Exception as error:  # recorded as the job's outcome; the sweep goes on
            result = _failure("error", f"{type(error).__name__}: {error}")
        except BaseException:  # Terminated: stopped at the limit; the worker records it from the phase
            sys.exit(1)
    result["peak_mb"] = _peak_mb(in_process=job["via"] == "fdr" or job["planner"] != "fd")
    print("result " + json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
