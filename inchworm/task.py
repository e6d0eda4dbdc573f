"""The Python API: load a task, plan, validate, schedule, view.

The command line is a thin layer over this module, and so is the viewer::

    import inchworm
    task = inchworm.load("examples/reach6.yaml", actions=["paper"], variant="caco")
    result = task.plan(search="lama", time_limit=60)
    print(result.length, result.labels[0])
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm.compiler.task import CompiledTask, compile_task
from inchworm.dsl.packs import DEFAULT_PACKS
from inchworm.errors import NoPlanError, PlanRejected
from inchworm.model.state import State, Step
from inchworm.planner import find_plan
from inchworm.planner.base import DEFAULT_PLANNER, PlanOptions
from inchworm.simulator import Replay, replay

if TYPE_CHECKING:
    from inchworm.compiler.reach import ReachMap
    from inchworm.model.problem import Problem
    from inchworm.planner.repair import Repair
    from inchworm.simulator.schedule import Schedule
    from inchworm.statics.check import StaticsReport


@dataclass(frozen=True)
class PlanResult:
    """A plan the simulator accepted: its steps and the states it passes through."""

    steps: tuple[Step, ...] = field(repr=False)
    states: tuple[State, ...] = field(repr=False)
    seconds: float  # wall-clock time of the whole planning call
    planner: str  # which planner found it ("fd" or "assembly")
    detail: str = ""  # how, in one line (search, via, fallbacks)

    @property
    def labels(self) -> tuple[str, ...]:
        """The steps as the plan file writes them: ``(name arg ...)``."""
        return tuple(s.label for s in self.steps)

    @property
    def length(self) -> int:
        return len(self.steps)

    def __len__(self) -> int:
        return len(self.steps)

    def text(self) -> str:
        """The plan file: one ground action per line."""
        return "".join(label + "\n" for label in self.labels)


PlanLike = str | Path | Iterable[str] | Iterable[Step] | PlanResult


@dataclass(frozen=True)
class Task(CompiledTask):
    """A compiled task with the API's verbs: ``plan``, ``validate``, ``schedule``, ``view``, ``to_up``."""

    def steps(self, plan: PlanLike) -> list[Step]:
        """Simulator steps of a plan file (a path), of ground-action strings, or of a plan result."""
        return list(plan.steps) if isinstance(plan, PlanResult) else super().steps(plan)

    def validate(self, plan: PlanLike) -> Replay:
        """Replay a plan in the simulator; ``.ok`` tells whether it is valid, ``.reason`` why not."""
        return replay(self.problem, self.steps(plan))

    def statics(self, plan: PlanLike, name: str = "the plan") -> StaticsReport:
        """The frame analysed at the start and after every step (docs/model.md, "Statics"); raises PlanRejected for an invalid plan."""
        # scipy's sparse solvers, imported only when statics is asked for
        from inchworm.statics.check import check_states

        steps = self.steps(plan)
        checked = replay(self.problem, steps)
        if not checked.ok:
            raise PlanRejected(checked, [s.label for s in steps], name)
        return check_states(self.problem, checked.states, self.physics)

    def schedule(self, plan: PlanLike, name: str = "the plan") -> Schedule:
        """The plan in parallel time steps, checked (docs/schedules.md); raises PlanRejected for an invalid plan."""
        from inchworm.simulator.schedule import schedule_plan

        steps = self.steps(plan)
        schedule, checked = schedule_plan(self.problem, steps, self.variant.name)
        if not checked.ok:
            result = replay(self.problem, steps)
            if not result.ok:
                raise PlanRejected(result, [s.label for s in steps], name)
            raise RuntimeError(f"the schedule of a valid plan failed its check: {checked.reason}")
        return schedule

    def plan(self, planner: str = DEFAULT_PLANNER, search: str = "lama", via: str = "fdr",
             time_limit: float | None = None, memory_limit: int | None = None,
             options: PlanOptions | None = None, statics: bool = False, **more) -> PlanResult:
        """Find a plan and replay it in the simulator; raises NoPlanError, LimitError or PlanRejected.

        ``statics``: every state the plan passes through within the frame's capacity (``self.physics``),
        checked again after the replay; a plan that breaks is "no plan within capacity" (NoPlanError).

        The keywords are ``PlanOptions``' fields (``fd_alias``, ``fd_search``, ``progress``...),
        range-checked as the command line checks them (InputError); ``time_limit`` is wall-clock
        seconds for the whole call (docs/api.md).
        """
        if options is None:
            options = PlanOptions(planner=planner, search=search, via=via, time_limit=time_limit,
                                  memory_limit=memory_limit, statics=statics, **more)
        start = time.monotonic()
        if options.started is None:
            options = replace(options, started=start)
        found = find_plan(self, options)
        checked = replay(self.problem, list(found.steps))
        if not checked.ok:
            raise PlanRejected(checked, [s.label for s in found.steps], f"the {found.planner} planner's plan")
        if options.statics and not found.statics_checked:
            from inchworm.statics.check import check_states

            report = check_states(self.problem, checked.states, self.physics, stop_at_failure=True)
            if not report.ok:
                name = "Fast Downward" if found.planner == "fd" else f"the {found.planner} planner"
                raise NoPlanError(f"no plan within capacity: {name}'s plan of {len(found.steps)} steps is over "
                                  f"capacity at {report.reason([s.label for s in found.steps])}", proof=False)
        return PlanResult(tuple(found.steps), checked.states, time.monotonic() - start, found.planner, found.detail)

    def timed_steps(self, plan: PlanLike, at: int) -> tuple[list[Step], int]:
        """The plan's steps and how many of them come before ``at``: steps, or time steps of a schedule file."""
        from inchworm.simulator.schedule_file import is_schedule_file, read_schedule

        if isinstance(plan, (str, Path)) and Path(plan).is_file() and is_schedule_file(plan):
            layers = read_schedule(plan, self.reader(), self.variant.name).layers
            if not 0 <= at <= len(layers):
                from inchworm.errors import InputError, Position

                raise InputError(Position("<--at>", 1, 1), f"time step {at} is past the schedule: it has "
                                                           f"{len(layers)} time steps (use 0 to {len(layers)})")
            return [s for layer in layers for s in layer], sum(len(layer) for layer in layers[:at])
        return self.steps(plan), at

    def state_at(self, plan: PlanLike, at: int, path: str = "") -> Problem:
        """The site after step ``at`` of a plan (after time step ``at`` of a schedule file), as a problem."""
        from inchworm.planner.repair import state_at

        steps, count = self.timed_steps(plan, at)
        return state_at(self, steps, count, path)

    def at_site(self, site: Problem) -> Task:
        """The same actions and variant on another site (``state_at``'s or a repair's)."""
        return replace(self, problem=site)

    def repair(self, plan: PlanLike, at: int, fail: Sequence[str] = (), fail_at: Sequence[tuple[int, int, int]] = (),
               jam: Sequence[int | str] = (), planner: str = DEFAULT_PLANNER, time_limit: float | None = None,
               options: PlanOptions | None = None, **more) -> Repair:
        """Apply faults after step ``at`` (robots by name or cell, apertures by number or 'x,y,z') and plan
        the rest; raises NoPlanError with the reason when no repair exists (docs/repair.md)."""
        from inchworm.planner.repair import Faults, repair

        if options is None:
            options = PlanOptions(planner=planner, time_limit=time_limit, **more)
        steps, count = self.timed_steps(plan, at)
        return repair(self, steps, count, Faults(tuple(fail), tuple(fail_at), tuple(jam)), options)

    def view(self, result: PlanLike | None = None, **options):
        """Show the problem (and a plan's states) in meshcat; in Jupyter the returned viewer shows inline."""
        from inchworm.viewer.command import show

        return show(self, result, **options)

    def reach_map(self) -> ReachMap:
        """The lattice points some build with these actions could ever touch from the apertures (docs/api.md)."""
        from inchworm.compiler.reach import reach_map

        return reach_map(self.problem, self.actions, self.variant)

    def to_up(self):
        """The task as a ``unified_planning.model.Problem`` equal to the PDDL we write."""
        from inchworm.compiler.up import to_up

        return to_up(self)


def load(problem: str | Path, actions: Sequence[str | Path] | str | Path = DEFAULT_PACKS, variant: str = "caco") -> Task:
    """Load a problem file with the action packs named (built in, plugin or directories; a string is one)."""
    compiled = compile_task(problem, actions, variant)
    return Task(**{f.name: getattr(compiled, f.name) for f in fields(CompiledTask)})
