"""Planners behind one interface: a task and options in, simulator steps out.

``PLANNERS`` is the registry that ``--planner`` reads: ``fd`` (Fast Downward on the full
task), ``assembly`` (build order and robot paths, docs/assembly.md) and ``auto`` (both at
once, the shorter plan: ``portfolio.py``), the default.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm.errors import InputError, Position
from inchworm.planner.fast_downward import SEARCHES, PlannerResult, configuration, driver_path, run_planner

if TYPE_CHECKING:
    from inchworm.simulator import Step
    from inchworm.task import Task


DEFAULT_PLANNER = "auto"  # the benchmark in docs/assembly.md: it solves what fd solves, and far more


@dataclass(frozen=True)
class PlanOptions:
    """How to plan. ``time_limit`` is wall-clock seconds for the whole call."""

    planner: str = DEFAULT_PLANNER
    search: str = "lama"
    via: str = "fdr"  # what Fast Downward reads: our direct FDR, or the PDDL (through its translator)
    time_limit: float | None = None
    memory_limit: int | None = None  # MB
    workdir: Path | None = None  # where the planner's input files go (a temporary directory when None)
    progress: bool = False  # report long work on stderr
    fd_alias: str | None = None  # a Fast Downward alias, passed as it is (instead of search)
    fd_search: str | None = None  # a Fast Downward search string, passed as it is (instead of search)
    started: float | None = None  # time.monotonic() when the command began: the time limit counts from it
    pipeline: bool = True  # the assembly planner re-times its deliveries for a short parallel schedule

    def remaining(self, start: float | None = None) -> float | None:
        """The wall-clock seconds left of ``time_limit`` since ``start`` (time.monotonic(); default ``started``)."""
        if self.time_limit is None:
            return None
        start = self.started if start is None else start
        return self.time_limit if start is None else self.time_limit - (time.monotonic() - start)


@dataclass(frozen=True)
class Found:
    """A plan as a planner returns it, before the simulator's replay."""

    steps: tuple[Step, ...]
    planner: str
    detail: str = ""


Planner = Callable[["Task", PlanOptions], Found]


def _fd(task: Task, options: PlanOptions) -> Found:
    from inchworm.planner.fast_downward import plan_task

    return plan_task(task, options)


def _assembly(task: Task, options: PlanOptions) -> Found:
    from inchworm.planner.assembly import plan_assembly

    return plan_assembly(task, options)


def _auto(task: Task, options: PlanOptions) -> Found:
    """Both planners at once, the shorter plan (inchworm/planner/portfolio.py)."""
    from inchworm.planner.portfolio import plan_portfolio

    return plan_portfolio(task, options)


PLANNERS: dict[str, Planner] = {"auto": _auto, "assembly": _assembly, "fd": _fd}


def find_plan(task: Task, options: PlanOptions) -> Found:
    """Run the planner the options name; raises NoPlanError, LimitError or PlannerError."""
    planner = PLANNERS.get(options.planner)
    if planner is None:
        known = ", ".join(sorted(PLANNERS))
        raise InputError(Position("<planner>", 1, 1), f"unknown planner '{options.planner}' (known: {known})")
    configuration(options.search, options.fd_alias, options.fd_search)  # a bad one is refused whoever plans
    return planner(task, options)


__all__ = ["DEFAULT_PLANNER", "PLANNERS", "SEARCHES", "Found", "PlanOptions", "PlannerResult", "driver_path", "find_plan",
           "run_planner"]
