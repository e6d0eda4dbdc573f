"""Planners behind one interface: a compiled task and options in, simulator steps out.

``PLANNERS`` is the registry that ``--planner`` reads: ``fd`` (Fast Downward on the full
task), ``assembly`` (build order and robot paths, docs/assembly.md) and ``auto`` (the
assembly planner, then Fast Downward in the remaining time), the default.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from typing import TYPE_CHECKING

from inchworm.errors import InputError, LimitError, NoPlanError, Position
from inchworm.planner.base import DEFAULT_PLANNER, Found, Planner, PlanOptions
from inchworm.planner.fast_downward import SEARCHES, configuration

if TYPE_CHECKING:
    from inchworm.compiler.task import CompiledTask


def _fd(task: CompiledTask, options: PlanOptions) -> Found:
    from inchworm.planner.fast_downward import plan_task

    return plan_task(task, options)


def _assembly(task: CompiledTask, options: PlanOptions) -> Found:
    from inchworm.planner.assembly import plan_assembly

    return plan_assembly(task, options)


AUTO_SHARE = 0.5  # of the time limit, for the assembly planner before Fast Downward takes over
AUTO_ALONE = 60.0  # seconds for the assembly planner under auto when there is no time limit


def _auto(task: CompiledTask, options: PlanOptions) -> Found:
    """The assembly planner first; Fast Downward on the full task in the remaining time when it fails."""
    start = time.monotonic()
    left = options.remaining()
    share = AUTO_ALONE if left is None else left * AUTO_SHARE
    try:
        return _assembly(task, replace(options, time_limit=share, started=start))
    except (NoPlanError, LimitError) as failure:
        if options.progress:
            print(f"auto: {failure}; Fast Downward takes over", file=sys.stderr, flush=True)
        rest = None if left is None else left - (time.monotonic() - start)
        if rest is not None and rest <= 0:
            raise
        found = _fd(task, replace(options, time_limit=rest, started=time.monotonic()))
        return replace(found, detail=f"{found.detail}, after the assembly planner found none "
                                     f"in {time.monotonic() - start:.1f} s")


PLANNERS: dict[str, Planner] = {"auto": _auto, "assembly": _assembly, "fd": _fd}


def find_plan(task: CompiledTask, options: PlanOptions) -> Found:
    """Run the planner the options name; raises NoPlanError, LimitError or PlannerError."""
    planner = PLANNERS.get(options.planner)
    if planner is None:
        known = ", ".join(sorted(PLANNERS))
        raise InputError(Position("<planner>", 1, 1), f"unknown planner '{options.planner}' (known: {known})")
    configuration(options.search, options.fd_alias, options.fd_search)  # a bad one is refused whoever plans
    _refuse_unreachable(task, options)
    return planner(task, options)


def _refuse_unreachable(task: CompiledTask, options: PlanOptions) -> None:
    """NoPlanError with the reason when the relaxation proves a goal part never holds (docs/assembly.md)."""
    from inchworm.compiler.reach import unreachable_reason

    reason = unreachable_reason(task.problem, task.specs, options.remaining())
    if reason is not None:
        raise NoPlanError(reason)


__all__ = ["DEFAULT_PLANNER", "PLANNERS", "SEARCHES", "Found", "PlanOptions", "find_plan"]
