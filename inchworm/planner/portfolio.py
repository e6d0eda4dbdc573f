"""``auto``: the assembly planner and Fast Downward as a portfolio, each in a child process.

Both start at once. With two or more usable cores (``os.sched_getaffinity``) they run side by
side; on one core they take turns of ``SLICE_SECONDS``, the waiting one stopped (SIGSTOP, its
process groups included) until its turn (SIGCONT). The first plan is kept. The other planner
then gets ``WAIT_SHARE`` times the time the first plan took, at least ``WAIT_MIN_SECONDS`` and
never past the time limit, to find a shorter one; the shorter plan is returned (with
``improve=False``, as repair plans, the first plan is). When both fail,
a proof from either (Fast Downward's exhausted complete search) is the answer "no plan";
otherwise the limit is. Decisions and measurements: docs/assembly.md.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, replace
from multiprocessing.connection import wait
from typing import TYPE_CHECKING

from inchworm.errors import ExitCode, InchwormError, InputError, LimitError, NoPlanError, PlannerError, Position
from inchworm.planner import children
from inchworm.planner.base import Found, PlanOptions
from inchworm.planner.children import Child
from inchworm.processes import limit_address_space
from inchworm.progress import Progress

if TYPE_CHECKING:
    from inchworm.compiler.task import CompiledTask

NAMES = {"assembly": "the assembly planner", "fd": "Fast Downward"}
SLICE_SECONDS = 1.0  # one core: each planner's turn
WAIT_SHARE = 1.0  # after the first plan, the other planner gets this times the time it took...
WAIT_MIN_SECONDS = 5.0  # ...and at least this long (docs/assembly.md: LAMA's shorter plans come in 4 s)
POLL_SECONDS = 0.25  # how often the supervisor looks at turns and memory
COLLECT_SECONDS = 1.0  # at the limit without a plan, how long planners get to report
ANSWER_SECONDS = 1.0  # with a plan in hand, the wait for a shorter one ends this long before the limit


@dataclass(frozen=True)
class Failure:
    """Why a planner has no plan, as it crosses the pipe (exceptions do not pickle reliably)."""

    kind: str  # "no plan", "limit", "refused" (bad input) or "error"
    message: str
    proof: bool = False  # "no plan" proven: no plan exists
    where: Position | None = None
    exit_code: int = ExitCode.INTERNAL

    @staticmethod
    def of(error: InchwormError) -> Failure:
        if isinstance(error, NoPlanError):
            return Failure("no plan", str(error), error.proof)
        if isinstance(error, LimitError):
            return Failure("limit", str(error))
        if isinstance(error, InputError):
            return Failure("refused", error.message, where=error.where, exit_code=error.exit_code)
        return Failure("error", str(error), exit_code=error.exit_code)

    def error(self) -> InchwormError:
        if self.kind == "refused" and self.where is not None:
            return InputError(self.where, self.message)
        return PlannerError(self.message, ExitCode(self.exit_code))


@dataclass(frozen=True)
class Answer:
    """A planner's plan as it crosses the pipe: the steps' labels (schemas stay in the child)."""

    labels: tuple[str, ...]
    detail: str
    statics_checked: bool = False  # see Found


@dataclass
class Run:
    """One planner's child as the supervisor follows it (filled in as its report arrives)."""

    name: str  # "assembly" or "fd"
    child: Child
    answer: Answer | Failure | None = None
    seconds: float = 0.0  # from the portfolio's start to the report

    @property
    def plan(self) -> Answer | None:
        return self.answer if isinstance(self.answer, Answer) else None


def _plan_in_child(name: str, task: CompiledTask, options: PlanOptions) -> Answer | Failure:
    from inchworm.planner.assembly import plan_assembly
    from inchworm.planner.fast_downward import plan_task

    options = replace(options, planner=name, progress=False)
    if name == "assembly" and options.memory_limit is not None:  # Fast Downward's driver bounds its own search
        limit_address_space(options.memory_limit)
    try:
        found = (plan_assembly if name == "assembly" else plan_task)(task, options)
    except InchwormError as error:
        return Failure.of(error)
    except MemoryError:  # the child sends the failure it was given for it
        raise
    except Exception as error:  # a bug in one planner must not stop the other: reported like one
        return Failure("error", f"internal error: {type(error).__name__}: {error}")
    if options.statics and name == "fd":  # Fast Downward knows nothing of statics: only plans that stand count
        from inchworm.planner.capacity import breaks

        reason = breaks(task, found.steps, NAMES[name])
        if reason is not None:
            return Failure("no plan", reason)
        found = replace(found, statics_checked=True)
    return Answer(tuple(s.label for s in found.steps), found.detail, found.statics_checked)


def usable_cores() -> int:
    """The cores this process may run on (its affinity mask, as ``taskset`` sets it)."""
    affinity = getattr(os, "sched_getaffinity", None)
    return len(affinity(0)) if affinity else os.cpu_count() or 1


def plan_portfolio(task: CompiledTask, options: PlanOptions) -> Found:
    """Both planners at once; the shorter plan, the proof of no plan, or the limit (see the module)."""
    start = time.monotonic()
    left = options.remaining()
    if left is not None and left <= 0:
        raise LimitError("the time limit was reached before planning started")
    deadline = None if left is None else start + left
    one_core = usable_cores() < 2
    runs: list[Run] = []
    progress = Progress(options.progress)
    out_of_memory = Failure("limit", "out of memory" if options.memory_limit is None
                            else f"the memory limit of {options.memory_limit} MB was reached")
    try:
        for name in ("assembly", "fd"):
            runs.append(Run(name, children.start(lambda name=name: _plan_in_child(name, task, options), out_of_memory)))
            if one_core and name == "fd":
                children.pause(runs[-1].child)  # the assembly planner takes the first turn
        _supervise(runs, start, deadline, one_core, options.memory_limit, progress, options.improve)
        for run in runs:
            if run.answer is None:
                run.seconds = time.monotonic() - start
    finally:
        progress.done()
        for run in runs:
            children.stop(run.child)
    return _answer(task, runs, "interleaved on one core" if one_core else "side by side")


def _supervise(runs: list[Run], start: float, deadline: float | None, one_core: bool, memory_limit: int | None,
               progress: Progress, improve: bool = True) -> None:
    """Collect reports until both are in, a proof of no plan arrives, or the wait or the limit ends (without
    ``improve``, at the first plan)."""
    while any(r.answer is None for r in runs) and not _proven(runs):
        until = _until(runs, start, deadline, improve)
        now = time.monotonic()
        if until is not None and now >= until:
            if not any(r.plan for r in runs):  # stopping at the limit themselves: an anytime plan may come
                for run in runs:
                    children.resume(run.child)
                _collect(runs, start, now + COLLECT_SECONDS)
            return
        _collect(runs, start, now + (POLL_SECONDS if until is None else min(POLL_SECONDS, until - now)))
        if memory_limit is not None:
            _share_memory(runs, start, memory_limit)
        if one_core:
            _take_turns(runs)
        progress.show(f"auto ({'interleaved' if one_core else 'side by side'})", _status(runs))


def _collect(runs: list[Run], start: float, until: float) -> None:
    """Read the reports that arrive before ``until``; a child gone without one has failed."""
    pending = {run.child.reader: run for run in runs if run.answer is None}
    if not pending:
        return
    for reader in wait(list(pending), max(0.0, until - time.monotonic())):
        run = pending[reader]
        try:
            run.answer = reader.recv()
        except (EOFError, OSError):
            run.answer = Failure("error", f"its process ended without a report ({children.ending(run.child)})")
        run.seconds = time.monotonic() - start
        alone = [r for r in runs if r.answer is None]
        if len(alone) == 1 and alone[0].child.paused:
            children.resume(alone[0].child)  # the other is done: no more turns


def _until(runs: list[Run], start: float, deadline: float | None, improve: bool = True) -> float | None:
    """When the supervisor stops waiting: the limit, or the end of the wait after the first plan (at once
    without ``improve``; with a plan in hand, ``ANSWER_SECONDS`` before the limit, so that the plan, named
    and replayed, is out within it)."""
    first = min((r.seconds for r in runs if r.plan), default=None)
    if first is None:
        return deadline
    wait_end = start + first + (max(WAIT_MIN_SECONDS, WAIT_SHARE * first) if improve else 0.0)
    return wait_end if deadline is None else min(deadline - ANSWER_SECONDS, wait_end)


def _proven(runs: list[Run]) -> bool:
    return not any(r.plan for r in runs) and any(isinstance(r.answer, Failure) and r.answer.proof for r in runs)


def _take_turns(runs: list[Run]) -> None:
    """One core: the running planner yields to the waiting one once its turn of SLICE_SECONDS is over."""
    pending = [r for r in runs if r.answer is None]
    if len(pending) < 2:
        return
    running = next((r for r in pending if not r.child.paused), pending[0])
    waiting = next(r for r in pending if r is not running)
    if time.monotonic() - running.child.since >= SLICE_SECONDS:
        children.pause(running.child)
        children.resume(waiting.child)


def _share_memory(runs: list[Run], start: float, limit: int) -> None:
    """Both together stay within ``limit`` MB: when they pass it, the larger one is stopped."""
    pending = [r for r in runs if r.answer is None]
    used = {r.name: children.megabytes(r.child) for r in pending}
    if len(pending) < 2 or sum(used.values()) <= limit:
        return
    larger = max(pending, key=lambda r: used[r.name])
    children.stop(larger.child, grace=0.5)
    larger.answer = Failure("limit", f"stopped at {used[larger.name]:.0f} MB: the two planners together "
                                     f"reached the memory limit of {limit} MB")
    larger.seconds = time.monotonic() - start
    children.resume(next(r for r in pending if r is not larger).child)


def _status(runs: list[Run]) -> str:
    def state(run: Run) -> str:
        if run.plan:
            return f"{len(run.plan.labels)} steps"
        if isinstance(run.answer, Failure):
            return run.answer.kind
        return "waiting its turn" if run.child.paused else "running"

    return ", ".join(f"{NAMES[r.name]}: {state(r)}" for r in runs)


def _answer(task: CompiledTask, runs: list[Run], mode: str) -> Found:
    """The shorter plan (the assembly planner's on a tie, whichever finished first), or the failure both planners'
    reports make."""

    found = sorted((r for r in runs if r.plan), key=lambda r: (len(r.plan.labels), r.name != "assembly"))
    if not found:
        raise _failure(runs)
    best = found[0]
    other = next(r for r in runs if r is not best)
    steps = tuple(task.reader().step(label, Position(f"<{best.name} plan>", n, 1))
                  for n, label in enumerate(best.plan.labels, 1))
    return Found(steps, best.name, f"{best.plan.detail} (auto, {mode}; {_other(other, len(steps))})",
                 best.plan.statics_checked)


def _other(run: Run, taken: int) -> str:
    """What the planner whose plan was not taken did, for the plan line."""
    name = NAMES[run.name]
    if run.plan:
        steps = len(run.plan.labels)
        return f"{name} found {steps} steps{' too' if steps == taken else ''} in {run.seconds:.1f} s"
    if isinstance(run.answer, Failure):
        message = run.answer.message
        return message if message.startswith(name) else f"{name}: {message}"
    return f"{name} was stopped after {run.seconds:.1f} s without a plan"


def _failure(runs: list[Run]) -> InchwormError:
    return failure([(r.name, r.answer if isinstance(r.answer, Failure) else None) for r in runs])


def failure(reports: list[tuple[str, Failure | None]]) -> InchwormError:
    """Both planners' failures as one (None: stopped at the time limit): a proof of no plan; else the limit
    when one struck; else a planner's error; else "no plan found", which proves nothing."""
    failures = [(name, f or Failure("limit", "stopped at the time limit")) for name, f in reports]
    proofs = [(name, f) for name, f in failures if f.proof]
    if proofs:
        name, proof = proofs[0]
        return NoPlanError(f"{proof.message} ({NAMES[name]}, under auto)")
    summary = "; ".join(f"{NAMES[name]}: {f.message}" for name, f in failures)
    if any(f.kind == "limit" for _, f in failures):
        return LimitError(f"no plan within the limits ({summary})")
    errors = [f for _, f in failures if f.kind in ("refused", "error")]
    if errors:
        return errors[0].error()
    return NoPlanError(f"no plan found ({summary})", proof=False)
