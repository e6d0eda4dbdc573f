"""Planners behind one interface: a compiled task and options in, simulator steps out.

``PLANNERS`` is the registry that ``--planner`` reads: ``fd`` (Fast Downward on the full
task), ``assembly`` (build order and robot paths, docs/assembly.md) and ``auto`` (both at
once, the shorter plan: ``portfolio.py``), the default.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from inchworm.errors import InputError, NoPlanError, Position
from inchworm.planner import children
from inchworm.planner.base import DEFAULT_PLANNER, Found, Planner, PlanOptions
from inchworm.planner.children import Child
from inchworm.planner.fast_downward import SEARCHES, configuration

if TYPE_CHECKING:
    from inchworm.compiler.task import CompiledTask


def _fd(task: CompiledTask, options: PlanOptions) -> Found:
    from inchworm.planner.fast_downward import plan_task

    return plan_task(task, options)


def _assembly(task: CompiledTask, options: PlanOptions) -> Found:
    from inchworm.planner.assembly import plan_assembly

    return plan_assembly(task, options)


def _auto(task: CompiledTask, options: PlanOptions) -> Found:
    """Both planners at once, the shorter plan (inchworm/planner/portfolio.py)."""
    from inchworm.planner.portfolio import plan_portfolio

    return plan_portfolio(task, options)


PLANNERS: dict[str, Planner] = {"auto": _auto, "assembly": _assembly, "fd": _fd}


def find_plan(task: CompiledTask, options: PlanOptions, precheck: bool = True) -> Found:
    """Run the planner the options name; raises NoPlanError, LimitError or PlannerError.

    ``precheck``: first the relaxation's proof of an unreachable goal (``refuse_unreachable``). With
    ``options.statics`` a goal of robot poses that cannot stand under its own weight is refused first."""
    planner = PLANNERS.get(options.planner)
    if planner is None:
        known = ", ".join(sorted(PLANNERS))
        raise InputError(Position("<planner>", 1, 1), f"unknown planner '{options.planner}' (known: {known})")
    configuration(options.search, options.fd_alias, options.fd_search)  # a bad one is refused whoever plans
    if precheck:
        refuse_unreachable(task, options)
    if options.statics:
        from inchworm.planner.capacity import goal_overload

        reason = goal_overload(task)
        if reason is not None:
            raise NoPlanError(reason)
    return planner(task, options)


def refuse_unreachable(task: CompiledTask, options: PlanOptions) -> None:
    """NoPlanError with the reason when the relaxation proves a goal part never holds (docs/assembly.md).

    It runs in a forked child: the planners' children, forked next, must not inherit the heap its arrays
    leave behind (it would count against their memory limit, or hide it). On a site the relaxation starts
    from the transit robots too, so it stays sound (docs/assembly.md)."""
    reason = proof_reason(start_proof(task, options))
    if reason is not None:
        raise NoPlanError(reason)


def start_proof(task: CompiledTask, options: PlanOptions, beside: bool = False) -> Child:
    """The relaxation's proof that a goal part never holds, started in a forked child; ``proof_reason`` reads it.
    ``beside`` a planner, it delays no plan, so it may take the CPU time left (``BESIDE_SECONDS`` without a limit)
    rather than the pre-check's share of it."""
    from inchworm.compiler.reach import (
        BESIDE_SECONDS,
        PRECHECK_SECONDS,
        unreachable_reason,
    )

    left = options.remaining()
    if beside:
        time_left, seconds = None, BESIDE_SECONDS if left is None else max(left, 0.0)
    else:
        time_left, seconds = left, PRECHECK_SECONDS
    return children.start(lambda: unreachable_reason(task.problem, task.specs, time_left, seconds))


def proof_reason(child: Child) -> str | None:
    """The reason the child of ``start_proof`` proved (waiting for it), None when it proved nothing; stops it."""
    try:
        return child.reader.recv()
    except EOFError:  # the child died (out of memory...): nothing proven
        return None
    finally:
        children.stop(child)


__all__ = ["DEFAULT_PLANNER", "PLANNERS", "SEARCHES", "Found", "PlanOptions", "find_plan"]
