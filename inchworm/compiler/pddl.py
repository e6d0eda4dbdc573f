"""The PDDL writer: a domain per variant from the schemas, and a problem from the model.

Every part is built first as data (types, predicates, ``Atom`` literals, goals), then
written as text; ``compiler/up.py`` builds the unified-planning problem from the same data.
"""

from __future__ import annotations

from dataclasses import dataclass

from inchworm.compiler.naming import Signature, coord_name, count_name, offset_param
from inchworm.compiler.variants import (
    CANONICAL_ANGLES, LiftedAction, Variant, angle_names, pose_reps, robot_rep,
)
from inchworm.dsl.expressions import AXES
from inchworm.errors import escape
from inchworm.model.geometry import Cell, Pose
from inchworm.model.problem import Problem
from inchworm.model.state import Robot, State, initial_state

REQUIREMENTS = (":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions")
Typed = tuple[tuple[str, str], ...]  # (name, type) pairs: parameters or objects


@dataclass(frozen=True)
class Atom:
    """One literal, ``(predicate arg ...)`` or its negation."""

    predicate: str
    args: tuple[str, ...]
    negated: bool = False

    def negate(self) -> Atom:
        return Atom(self.predicate, self.args, not self.negated)

    def __str__(self) -> str:
        atom = "(" + " ".join((self.predicate, *self.args)) + ")"
        return f"(not {atom})" if self.negated else atom


@dataclass(frozen=True)
class AnyOf:
    """A disjunction of atoms, written ``(not (and (not a) (not b)))``.

    The same formula as ``(or a b)``; the PyPI ``pddl`` parser refuses ``or`` in a problem's
    goal whatever the requirements, and reads this form (docs/api.md, "Standard parsers").
    """

    options: tuple[Atom, ...]

    def __str__(self) -> str:
        if len(self.options) == 1:
            return str(self.options[0])
        return "(not (and " + " ".join(str(o.negate()) for o in self.options) + "))"


Condition = Atom | AnyOf


@dataclass(frozen=True)
class ActionParts:
    """One lifted action as the PDDL domain writes it: its name, typed parameters, preconditions and effects."""

    name: str
    parameters: Typed
    preconditions: tuple[Atom, ...]
    effects: tuple[Atom, ...]


def types(variant: Variant) -> Typed:
    """(type, parent) pairs; the parent ``object`` is PDDL's root."""
    own = "countable" if variant.countable else "robot"
    return (("xcoord", "coord"), ("ycoord", "coord"), ("zcoord", "coord"), ("coord", "object"),
            ("angle", "object"), (own, "object"))


def predicates(variant: Variant) -> tuple[tuple[str, Typed], ...]:
    coords = (("?x", "xcoord"), ("?y", "ycoord"), ("?z", "zcoord"))
    robot = () if variant.countable else (("?r", "robot"),)
    outside = (("is_outside", (("?c", "countable"),)), ("robot_less", (("?c1", "countable"), ("?c2", "countable")))) \
        if variant.countable else (("is_outside", (("?r", "robot"),)),)
    return (("at_robot", robot + coords + (("?a", "angle"),)), ("dyn_at", coords), ("obstacle_at", coords),
            ("supported", coords), *outside, ("at_aperture", coords + (("?a", "angle"),)),
            ("plus_one", (("?c1", "coord"), ("?c2", "coord"))))


def _cell(signature: Signature, offset: Cell) -> tuple[str, ...]:
    return tuple(offset_param(i, offset[i]) for i in range(3))


def _at(signature: Signature, rep: tuple[Cell, str]) -> Atom:
    robot = ("?r",) if signature.agent else ()
    return Atom("at_robot", robot + _cell(signature, rep[0]) + (rep[1],))


def action_parts(action: LiftedAction, variant: Variant) -> ActionParts:
    sig = Signature(action, agent=not variant.countable)
    schema = action.schema
    pre: list[Atom] = []
    eff: list[Atom] = []
    for axis in range(3):
        values = list(sig.ranges[axis])
        pre += [Atom("plus_one", (offset_param(axis, a), offset_param(axis, b))) for a, b in zip(values, values[1:])]
    if schema.draws_robot:
        angle = CANONICAL_ANGLES[schema.aperture_axis]
        pre.append(Atom("at_aperture", _cell(sig, (0, 0, 0)) + (angle,)))
        if sig.agent:
            pre.append(Atom("is_outside", ("?r",)))
            eff.append(Atom("is_outside", ("?r",), True))
        else:
            pre += [Atom("is_outside", ("?c1",)), Atom("robot_less", ("?c1", "?c2"))]
            eff += [Atom("is_outside", ("?c1",), True), Atom("is_outside", ("?c2",))]
    else:
        before = action.before_rep()
        pre.append(_at(sig, before))
        pre.append(Atom("supported", _cell(sig, (0, 0, 0)), True))
        eff.append(_at(sig, before).negate())
    for cell in schema.free:
        pre.append(Atom("dyn_at", _cell(sig, cell), True))
        pre.append(Atom("obstacle_at", _cell(sig, cell), True))
    pre += [Atom("supported", _cell(sig, c)) for c in schema.supported]
    pre += [Atom("dyn_at", _cell(sig, c)) for c in schema.occupied]
    eff.append(_at(sig, action.after_rep()))
    before_cells, after_cells = set(schema.before), set(schema.after)
    eff += [Atom("dyn_at", _cell(sig, c), True) for c in schema.before if c not in after_cells]
    eff += [Atom("dyn_at", _cell(sig, c)) for c in schema.after if c not in before_cells]
    if schema.becomes_structure:
        eff += [Atom("supported", _cell(sig, c)) for c in schema.after]
    return ActionParts(action.name, tuple(sig.parameters()), tuple(pre), tuple(eff))


def _typed(pairs: Typed) -> str:
    return " ".join(f"{name} - {kind}" for name, kind in pairs)


def action_text(action: LiftedAction, variant: Variant) -> str:
    parts = action_parts(action, variant)
    lines = [f"  (:action {parts.name}", f"    :parameters ({_typed(parts.parameters)})", "    :precondition (and"]
    lines += [f"      {p}" for p in parts.preconditions]
    lines += ["    )", "    :effect (and"]
    lines += [f"      {e}" for e in parts.effects]
    lines += ["    )", "  )"]
    return "\n".join(lines)


def _type_lines(variant: Variant) -> list[str]:
    by_parent: dict[str, list[str]] = {}
    for name, parent in types(variant):
        by_parent.setdefault(parent, []).append(name)
    return [" ".join(names) + ("" if parent == "object" else f" - {parent}") for parent, names in by_parent.items()]


def domain_text(actions: tuple[LiftedAction, ...], variant: Variant) -> str:
    lines = [f"; inchworm domain, variant {variant.name}: {len(actions)} lifted actions",
             f"(define (domain inchworm-{variant.name})",
             f"  (:requirements {' '.join(REQUIREMENTS)})",
             "  (:types"]
    lines += [f"    {t}" for t in _type_lines(variant)]
    lines += ["  )", f"  (:constants {' '.join(angle_names(variant))} - angle)", "  (:predicates"]
    lines += [f"    ({name} {_typed(params)})" for name, params in predicates(variant)]
    lines += ["  )"]
    return "\n".join(lines) + "\n" + "\n".join(action_text(a, variant) for a in actions) + "\n)\n"


def _cell_args(cell: Cell) -> tuple[str, ...]:
    return tuple(coord_name(i, cell[i]) for i in range(3))


def robot_names(state: State) -> list[str]:
    """Every robot's name in the agent variants, on the lattice or outside."""
    return sorted({r.name for r in state.robots} | set(state.outside))


def _goal_pose(pose: Pose, variant: Variant, robots: list[str]) -> AnyOf:
    """A goal pose holds whichever end a robot's connector 1 is at (and whoever it is)."""
    if variant.countable:
        return AnyOf(tuple(Atom("at_robot", _cell_args(c) + (a,)) for c, a in pose_reps(pose, variant)))
    return AnyOf(tuple(Atom("at_robot", (r,) + _cell_args(c) + (a,)) for r in robots for c, a in pose_reps(pose, variant)))


def goal_conditions(problem: Problem, variant: Variant, state: State | None = None) -> list[Condition]:
    goal = problem.goal
    state = initial_state(problem) if state is None else state
    conditions: list[Condition] = []
    if goal.reach is not None:
        conditions.append(AnyOf(tuple(Atom("dyn_at", _cell_args(c)) for c in problem.reach_cells())))
    conditions += [Atom("dyn_at", _cell_args(c)) for c in goal.occupied]
    conditions += [_goal_pose(p, variant, robot_names(state)) for p in goal.poses]
    return conditions


def _robot_fact(robot: Robot, variant: Variant) -> Atom:
    """at_robot for a simulator robot: canonical origin, or connector 1 and its direction."""
    cell, angle = robot_rep(robot.cells, variant)
    who = () if variant.countable else (robot.name,)
    return Atom("at_robot", who + _cell_args(cell) + (angle,))


def state_atoms(problem: Problem, state: State, variant: Variant) -> list[Atom]:
    """The fluent facts of a simulator state, as the PDDL problem's init writes them."""
    facts: list[Atom] = []
    if variant.countable:
        facts.append(Atom("is_outside", (count_name(len(state.outside)),)))
    else:
        facts += [Atom("is_outside", (n,)) for n in state.outside]
    for cell in sorted(problem.anchors):
        facts += [Atom("dyn_at", _cell_args(cell)), Atom("supported", _cell_args(cell))]
    for robot in state.robots:
        facts.append(_robot_fact(robot, variant))
        facts += [Atom("dyn_at", _cell_args(c)) for c in robot.cells]
        if robot.structure:
            facts += [Atom("supported", _cell_args(c)) for c in robot.cells]
    return facts


def state_facts(problem: Problem, state: State, variant: Variant) -> list[str]:
    return [str(a) for a in state_atoms(problem, state, variant)]


def objects(problem: Problem, variant: Variant, state: State) -> Typed:
    X, Y, Z = problem.size
    result = [(coord_name(i, v), f"{AXES[i]}coord") for i, n in enumerate((X, Y, Z)) for v in range(n)]
    if variant.countable:
        result += [(count_name(k), "countable") for k in range(problem.robots + 1)]
    else:
        result += [(name, "robot") for name in robot_names(state)]
    return tuple(result)


def init_atoms(problem: Problem, variant: Variant, state: State) -> list[Atom]:
    init: list[Atom] = []
    for i, n in enumerate(problem.size):
        init += [Atom("plus_one", (coord_name(i, v), coord_name(i, v + 1))) for v in range(n - 1)]
    if variant.countable:
        init += [Atom("robot_less", (count_name(k), count_name(k - 1))) for k in range(1, problem.robots + 1)]
    for aperture in problem.open_apertures:
        init.append(Atom("at_aperture", _cell_args(aperture.pose.origin) + (CANONICAL_ANGLES[aperture.pose.axis],)))
    init += [Atom("obstacle_at", _cell_args(c)) for c in sorted(problem.obstacles)]
    return init + state_atoms(problem, state, variant)


def _object_lines(pairs: Typed) -> list[str]:
    by_type: dict[str, list[str]] = {}
    for name, kind in pairs:
        by_type.setdefault(kind, []).append(name)
    return [" ".join(names) + f" - {kind}" for kind, names in by_type.items()]


def problem_text(problem: Problem, variant: Variant, state: State | None = None) -> str:
    """The PDDL problem; its init is the problem's initial state, or ``state`` when given."""
    state = initial_state(problem) if state is None else state
    lines = [f"; inchworm problem from {escape(problem.path)}, variant {variant.name}",  # a comment stays one line
             f"(define (problem inchworm-{variant.name}-task)",
             f"  (:domain inchworm-{variant.name})",
             f"  (:requirements {' '.join(REQUIREMENTS)})",
             "  (:objects"]
    lines += [f"    {o}" for o in _object_lines(objects(problem, variant, state))]
    lines += ["  )", "  (:init"]
    lines += [f"    {f}" for f in init_atoms(problem, variant, state)]
    lines += ["  )", "  (:goal (and"]
    lines += [f"    {g}" for g in goal_conditions(problem, variant, state)]
    lines += ["  ))", ")"]
    return "\n".join(lines) + "\n"
