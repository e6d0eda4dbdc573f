"""A task compiled for one variant: the problem, the action specs and their lifted actions.

What the planners and the simulator start from; the API facade (``inchworm.task``) adds
planning, validation, schedules and the viewer on top of it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from inchworm import limits
from inchworm.compiler import pddl
from inchworm.compiler.naming import PlanReader
from inchworm.compiler.variants import VARIANTS, LiftedAction, Variant, lifted_actions
from inchworm.dsl.packs import DEFAULT_PACKS, actions_of, load_pack
from inchworm.dsl.physics import DEFAULT_PHYSICS, Physics, resolve_physics
from inchworm.dsl.spec import ActionSpec
from inchworm.errors import InputError, Position
from inchworm.files import open_atomic, write_atomic
from inchworm.model.problem import Problem, load_problem
from inchworm.model.state import Step

StepsLike = str | Path | Iterable[str] | Iterable[Step]


@dataclass(frozen=True)
class CompiledTask:
    """The problem, the actions and the variant: what every command starts from."""

    problem: Problem
    specs: tuple[ActionSpec, ...]
    variant: Variant
    actions: tuple[LiftedAction, ...]
    physics: Physics = DEFAULT_PHYSICS  # the packs' then the problem's ``physics:`` over the defaults

    def reader(self) -> PlanReader:
        """One reader per task: it indexes the lifted actions by name once, not for every plan line."""
        return self._reader

    @cached_property
    def _reader(self) -> PlanReader:
        return PlanReader(self.variant, self.actions)

    def steps(self, plan: StepsLike) -> list[Step]:
        """Simulator steps of a plan file (a path), of ground-action strings, or of steps."""
        if isinstance(plan, Path) or (isinstance(plan, str) and not plan.lstrip().startswith("(")):
            return self.reader().read(plan)
        items = [plan] if isinstance(plan, str) else list(plan)
        if all(isinstance(item, Step) for item in items):
            return items
        return [self.reader().step(line.split(";", 1)[0], Position("<plan>", n, 1))
                for n, line in enumerate(items, 1) if line.split(";", 1)[0].strip()]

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


def compile_task(problem: str | Path, actions: Sequence[str | Path] | str | Path = DEFAULT_PACKS,
                 variant: str = "caco") -> CompiledTask:
    """Load a problem file with the action packs named (built in, plugin or directories; a string is one)."""
    if isinstance(actions, (str, Path)):
        actions = (str(actions),)
    if variant not in VARIANTS:
        known = ", ".join(sorted(VARIANTS))
        raise InputError(Position("<variant>", 1, 1), f"unknown variant '{variant}' (known: {known})")
    packs = [load_pack(str(a)) for a in actions]
    specs = actions_of(packs)
    loaded = load_problem(problem)
    chosen = VARIANTS[variant]
    lifted = lifted_actions(specs, chosen)
    _check_size(loaded, lifted, chosen)
    physics = resolve_physics(*(p.physics for p in packs), loaded.physics)
    return CompiledTask(loaded, specs, chosen, lifted, physics)


def _check_size(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant) -> None:
    """Refuse, before grounding, a task whose ground operators could not fit in memory."""
    X, Y, Z = problem.size
    agents = 1 if variant.countable else max(1, problem.robot_count)
    limits.active().check("ground_operators", len(actions) * X * Y * Z * agents, Position(problem.path, 1, 1),
                          "the estimate of ground operators (lifted actions x grid cells"
                          + (" x robots)" if agents > 1 else ")"))
