"""The Python API: load a task, plan, validate, write PDDL or FDR, view.

The command line is a thin layer over this module, and so is the viewer::

    import inchworm
    task = inchworm.load("examples/reach6.yaml", actions=["paper"], variant="caco")
    result = task.plan(search="lama", time_limit=60)
    print(result.length, result.steps[0])
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm import limits
from inchworm.compiler import pddl
from inchworm.compiler.naming import PlanReader
from inchworm.compiler.variants import VARIANTS, LiftedAction, Variant, lifted_actions
from inchworm.dsl.packs import DEFAULT_PACKS, load_actions
from inchworm.dsl.spec import ActionSpec
from inchworm.errors import InputError, PlanRejected, Position
from inchworm.files import open_atomic, write_atomic
from inchworm.model.problem import Problem, load_problem
from inchworm.planner import DEFAULT_PLANNER
from inchworm.simulator import Replay, State, Step, replay

if TYPE_CHECKING:
    from inchworm.planner import PlanOptions
    from inchworm.simulator.schedule import Schedule


@dataclass(frozen=True)
class PlanResult:
    """A plan the simulator accepted: its steps as ``(name arg ...)`` and the states it passes through."""

    steps: tuple[str, ...]
    states: tuple[State, ...] = field(repr=False)
    seconds: float  # wall-clock time of the whole planning call
    planner: str  # which planner found it ("fd" or "assembly")
    detail: str = ""  # how, in one line (search, via, fallbacks)
    simulator_steps: tuple[Step, ...] = field(default=(), repr=False)

    @property
    def length(self) -> int:
        return len(self.steps)

    def __len__(self) -> int:
        return len(self.steps)

    def text(self) -> str:
        """The plan file: one ground action per line."""
        return "".join(s + "\n" for s in self.steps)


PlanLike = str | Path | Iterable[str] | Iterable[Step] | PlanResult


@dataclass(frozen=True)
class Task:
    """What every command starts from: the problem, the actions and the variant."""

    problem: Problem
    specs: tuple[ActionSpec, ...]
    variant: Variant
    actions: tuple[LiftedAction, ...]

    def reader(self) -> PlanReader:
        return PlanReader(self.variant, self.actions)

    def steps(self, plan: PlanLike) -> list[Step]:
        """Simulator steps of a plan file (a path), of ground-action strings, or of a plan result."""
        if isinstance(plan, PlanResult):
            plan = plan.steps
        if isinstance(plan, Path) or (isinstance(plan, str) and not plan.lstrip().startswith("(")):
            return self.reader().read(plan)
        items = [plan] if isinstance(plan, str) else list(plan)
        if all(isinstance(item, Step) for item in items):
            return items
        return [self.reader().step(line.split(";", 1)[0], Position("<plan>", n, 1))
                for n, line in enumerate(items, 1) if line.split(";", 1)[0].strip()]

    def validate(self, plan: PlanLike) -> Replay:
        """Replay a plan in the simulator; ``.ok`` tells whether it is valid, ``.reason`` why not."""
        return replay(self.problem, self.steps(plan))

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

    def write_pddl(self, outdir: str | Path) -> tuple[Path, Path]:
        outdir = Path(outdir)
        domain = write_atomic(outdir / "domain.pddl", pddl.domain_text(self.actions, self.variant))
        problem = write_atomic(outdir / "problem.pddl", pddl.problem_text(self.problem, self.variant))
        return domain, problem

    def write_fdr(self, path: str | Path) -> Path:
        from inchworm.compiler.fdr import write_fdr

        path = Path(path)
        with open_atomic(path) as handle:
            write_fdr(self.problem, self.actions, self.variant, handle)
        return path

    def plan(self, planner: str = DEFAULT_PLANNER, search: str = "lama", via: str = "fdr",
             time_limit: float | None = None, memory_limit: int | None = None,
             options: PlanOptions | None = None, **more) -> PlanResult:
        """Find a plan and replay it in the simulator; raises NoPlanError, LimitError or PlanRejected.

        The keywords are ``PlanOptions``' fields (``fd_alias``, ``fd_search``, ``progress``...);
        ``time_limit`` is wall-clock seconds for the whole call (docs/api.md).
        """
        from inchworm.planner import PlanOptions, find_plan

        if options is None:
            options = PlanOptions(planner=planner, search=search, via=via, time_limit=time_limit,
                                  memory_limit=memory_limit, **more)
        start = time.monotonic()
        if options.started is None:
            options = replace(options, started=start)
        found = find_plan(self, options)
        checked = replay(self.problem, list(found.steps))
        if not checked.ok:
            raise PlanRejected(checked, [s.label for s in found.steps], f"the {found.planner} planner's plan")
        return PlanResult(tuple(s.label for s in found.steps), checked.states, time.monotonic() - start,
                          found.planner, found.detail, tuple(found.steps))

    def view(self, result: PlanLike | None = None, **options):
        """Show the problem (and a plan's states) in meshcat; in Jupyter the returned viewer shows inline."""
        from inchworm.viewer.command import show

        return show(self, result, **options)

    def to_up(self):
        """The task as a ``unified_planning.model.Problem`` equal to the PDDL we write."""
        from inchworm.compiler.up import to_up

        return to_up(self)


def load(problem: str | Path, actions: Sequence[str | Path] | str | Path = DEFAULT_PACKS, variant: str = "caco") -> Task:
    """Load a problem file with the action packs named (built in, plugin or directories; a string is one)."""
    if isinstance(actions, (str, Path)):
        actions = (str(actions),)
    if variant not in VARIANTS:
        known = ", ".join(sorted(VARIANTS))
        raise InputError(Position("<variant>", 1, 1), f"unknown variant '{variant}' (known: {known})")
    specs = load_actions(tuple(str(a) for a in actions))
    loaded = load_problem(problem)
    chosen = VARIANTS[variant]
    lifted = lifted_actions(specs, chosen)
    _check_size(loaded, lifted, chosen)
    return Task(loaded, specs, chosen, lifted)


def _check_size(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant) -> None:
    """Refuse, before grounding, a task whose ground operators could not fit in memory."""
    X, Y, Z = problem.size
    agents = 1 if variant.countable else max(1, problem.robots + len(problem.structure))
    limits.active().check("ground_operators", len(actions) * X * Y * Z * agents, Position(problem.path, 1, 1),
                          "the estimate of ground operators (lifted actions x grid cells"
                          + (" x robots)" if agents > 1 else ")"))
