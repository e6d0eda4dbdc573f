"""Ground action names, as PDDL writes them and planners print them: ``(name arg ...)``.

The PDDL writer, the FDR writer and the plan reader all name actions here, so a plan
found through either compiler reads back into the same simulator steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from inchworm.compiler.variants import LiftedAction, Variant
from inchworm.dsl.expressions import AXES
from inchworm import limits
from inchworm.dsl.source import read_text
from inchworm.errors import InputError, Position, quote
from inchworm.model.geometry import Cell, add
from inchworm.model.grounding import GroundAction, Grounding, Schema
from inchworm.model.problem import Problem
from inchworm.model.state import State, Step, initial_state, local_failure, successor


def coord_name(axis: int, value: int) -> str:
    return f"{AXES[axis]}{value}"


def count_name(value: int) -> str:
    return f"n{value}"


def offset_param(axis: int, offset: int) -> str:
    if offset == 0:
        return f"?{AXES[axis]}0"
    return f"?{AXES[axis]}{'p' if offset > 0 else 'm'}{abs(offset)}"


@dataclass(frozen=True)
class Signature:
    """The parameters of a lifted action: a chain of coordinates per axis, robot and counter."""

    action: LiftedAction
    agent: bool

    @cached_property
    def ranges(self) -> tuple[range, range, range]:
        offsets = self.action.schema.all_offsets() + ((0, 0, 0),)
        return tuple(range(min(o[i] for o in offsets), max(o[i] for o in offsets) + 1) for i in range(3))

    @property
    def counted(self) -> bool:
        return self.action.schema.draws_robot and not self.agent

    def cell_params(self, offset: Cell) -> str:
        return " ".join(offset_param(i, offset[i]) for i in range(3))

    def parameters(self) -> list[tuple[str, str]]:
        params: list[tuple[str, str]] = [("?r", "robot")] if self.agent else []
        for axis in range(3):
            params.extend((offset_param(axis, o), f"{AXES[axis]}coord") for o in self.ranges[axis])
        if self.counted:
            params.extend([("?c1", "countable"), ("?c2", "countable")])
        return params

    def ground_args(self, origin: Cell, robot: str | None = None, outside: int | None = None) -> list[str]:
        args: list[str] = [robot or "?"] if self.agent else []
        for axis in range(3):
            args.extend(coord_name(axis, origin[axis] + o) for o in self.ranges[axis])
        if self.counted:
            args.extend([count_name(outside), count_name(outside - 1)])
        return args

    def ground_name(self, origin: Cell, robot: str | None = None, outside: int | None = None) -> str:
        return "(" + " ".join([self.action.name] + self.ground_args(origin, robot, outside)) + ")"


def _index(name: str) -> int:
    """The number in an object name such as ``x12`` or ``n3``: ASCII digits only, no sign."""
    digits = name[1:]
    if not (digits.isascii() and digits.isdigit()) or len(digits) > limits.active().number_digits:
        raise ValueError(name)
    return int(digits)


def connector1(action: LiftedAction, origin: Cell) -> Cell | None:
    """Where the mover's connector 1 is, in non-canonical variants."""
    rep = action.before_rep()
    if action.reverse is None or rep is None:
        return None
    return add(origin, rep[0])


@dataclass(frozen=True)
class PlanReader:
    """Reads plan lines back into simulator steps for one variant's lifted actions."""

    variant: Variant
    actions: tuple[LiftedAction, ...]

    @cached_property
    def by_name(self) -> dict[str, Signature]:
        return {a.name: Signature(a, not self.variant.countable) for a in self.actions}

    def step(self, line: str, where: Position) -> Step:
        body = line.strip()
        if not (body.startswith("(") and body.endswith(")")):
            raise InputError(where, f"expected a ground action '(name arg ...)', found {quote(body)}")
        words = body[1:-1].lower().split()
        if not words:
            raise InputError(where, "empty action '()'")
        signature = self.by_name.get(words[0])
        if signature is None:
            raise InputError(where, f"unknown action {quote(words[0])} for variant {self.variant.name}")
        params = signature.parameters()
        args = words[1:]
        if len(args) != len(params):
            raise InputError(where, f"{quote(words[0])} takes {len(params)} arguments, not {len(args)}")
        values = dict(zip((p for p, _ in params), args))
        try:
            origin = tuple(_index(values[offset_param(i, 0)]) for i in range(3))
            outside = _index(values["?c1"]) if signature.counted else None
        except (ValueError, KeyError):
            raise InputError(where, f"malformed arguments in {quote(body)}") from None
        robot = values.get("?r")
        expected = signature.ground_name(origin, robot, outside)
        if expected != "(" + " ".join(words) + ")":
            raise InputError(where, f"inconsistent arguments: expected {expected}")
        action = GroundAction(signature.action.schema, origin)
        return Step(action, robot, connector1(signature.action, origin), outside, expected)

    def read(self, path: Path | str) -> list[Step]:
        """Steps of a plan file; ``;`` starts a comment, as in Fast Downward's plans."""
        path = Path(path)
        lines = read_text(path, "plan").splitlines()
        bound = limits.active()
        steps: list[Step] = []
        for number, line in enumerate(lines, 1):
            bound.check("plan_line_chars", len(line), Position(str(path), number, 1), "the length of this line")
            content = line.split(";", 1)[0]
            if content.strip():
                column = len(content) - len(content.lstrip()) + 1
                steps.append(self.step(content, Position(str(path), number, column)))
        return steps


def namings(lifted: list[LiftedAction], origin: Cell, variant: Variant, state: State,
            occupancy: dict) -> list[Step]:
    """Every way the variant names one ground behaviour at ``origin`` in ``state``, as simulator steps.

    Countable insertions carry the number waiting outside, agent insertions each robot
    outside; moves take the mover's name (agents) and the lifted action whose connector 1 is
    where the mover's is (non-canonical).
    """
    agent = not variant.countable
    if lifted[0].schema.draws_robot:
        signature = Signature(lifted[0], agent)
        action = GroundAction(lifted[0].schema, origin)
        if not agent:
            outside = len(state.outside)
            return [Step(action, None, None, outside, signature.ground_name(origin, None, outside))]
        return [Step(action, name, None, None, signature.ground_name(origin, name)) for name in state.outside]
    mover = occupancy[add(origin, lifted[0].schema.before[0])]
    steps = []
    for candidate in lifted:
        first = connector1(candidate, origin)
        if first is not None and first != mover.cells[0]:
            continue
        robot = mover.name if agent else None
        steps.append(Step(GroundAction(candidate.schema, origin), robot, first, None,
                          Signature(candidate, agent).ground_name(origin, robot)))
    return steps


def variant_steps(actions: tuple[LiftedAction, ...], variant: Variant, grounding: Grounding, state: State) -> list[Step]:
    """Every ground action of the variant applicable in ``state``, as a named simulator step."""
    by_schema: dict[Schema, list[LiftedAction]] = {}
    for action in actions:
        by_schema.setdefault(action.schema, []).append(action)
    occupancy = state.occupancy()
    problem = grounding.problem
    steps: list[Step] = []
    for ground_action in grounding.candidates(r.pose for r in state.robots if not r.structure):
        lifted = by_schema.get(ground_action.schema)
        if lifted and local_failure(problem, state, Step(ground_action), occupancy) is None:
            steps += namings(lifted, ground_action.origin, variant, state, occupancy)
    return steps


def name_steps(actions: tuple[LiftedAction, ...], variant: Variant, problem: Problem,
               ground_actions: list[GroundAction]) -> list[Step]:
    """Name a plan found at the ground level in the variant's lifted actions, following each robot.

    A ground action is matched by its behaviour (``Schema.key``), then named as ``namings``
    says (the next robot outside, for agent insertions).
    """
    by_key: dict[tuple, list[LiftedAction]] = {}
    for action in actions:
        by_key.setdefault(action.schema.key(), []).append(action)
    state = initial_state(problem)
    steps: list[Step] = []
    for ground_action in ground_actions:
        lifted = by_key.get(ground_action.schema.key())
        if not lifted:
            raise ValueError(f"no lifted action of variant {variant.name} behaves as {ground_action.schema.name}")
        step = namings(lifted, ground_action.origin, variant, state, state.occupancy())[0]
        state = successor(problem, state, step)
        steps.append(step)
    return steps
