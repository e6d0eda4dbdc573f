"""The PDDL writer: a domain per variant from the schemas, and a problem from the model."""

from __future__ import annotations

from inchworm.compiler.naming import Signature, coord_name, count_name, offset_param
from inchworm.compiler.variants import (
    CANONICAL_ANGLES, DIRECTED_ANGLES, LiftedAction, Variant, angle_names, direction_between, pose_reps,
)
from inchworm.dsl.expressions import AXES
from inchworm.model.geometry import Cell, Pose
from inchworm.model.problem import Problem
from inchworm.simulator import Robot, State, initial_state

REQUIREMENTS = ":strips :typing :negative-preconditions :disjunctive-preconditions :existential-preconditions"


def _at(signature: Signature, rep: tuple[Cell, str]) -> str:
    robot = "?r " if signature.agent else ""
    return f"(at_robot {robot}{signature.cell_params(rep[0])} {rep[1]})"


def action_text(action: LiftedAction, variant: Variant) -> str:
    sig = Signature(action, agent=not variant.countable)
    schema = action.schema
    pre: list[str] = []
    eff: list[str] = []
    for axis in range(3):
        values = list(sig.ranges[axis])
        pre += [f"(plus_one {offset_param(axis, a)} {offset_param(axis, b)})" for a, b in zip(values, values[1:])]
    if schema.draws_robot:
        angle = CANONICAL_ANGLES[schema.aperture_axis]
        pre.append(f"(at_aperture {sig.cell_params((0, 0, 0))} {angle})")
        if sig.agent:
            pre.append("(is_outside ?r)")
            eff.append("(not (is_outside ?r))")
        else:
            pre += ["(is_outside ?c1)", "(robot_less ?c1 ?c2)"]
            eff += ["(not (is_outside ?c1))", "(is_outside ?c2)"]
    else:
        before = action.before_rep()
        pre.append(_at(sig, before))
        pre.append(f"(not (supported {sig.cell_params((0, 0, 0))}))")
        eff.append(f"(not {_at(sig, before)})")
    for cell in schema.free:
        pre.append(f"(not (dyn_at {sig.cell_params(cell)}))")
        pre.append(f"(not (obstacle_at {sig.cell_params(cell)}))")
    pre += [f"(supported {sig.cell_params(c)})" for c in schema.supported]
    pre += [f"(dyn_at {sig.cell_params(c)})" for c in schema.occupied]
    eff.append(_at(sig, action.after_rep()))
    before_cells, after_cells = set(schema.before), set(schema.after)
    eff += [f"(not (dyn_at {sig.cell_params(c)}))" for c in schema.before if c not in after_cells]
    eff += [f"(dyn_at {sig.cell_params(c)})" for c in schema.after if c not in before_cells]
    if schema.becomes_structure:
        eff += [f"(supported {sig.cell_params(c)})" for c in schema.after]
    params = " ".join(f"{name} - {kind}" for name, kind in sig.parameters())
    lines = [f"  (:action {action.name}", f"    :parameters ({params})", "    :precondition (and"]
    lines += [f"      {p}" for p in pre]
    lines += ["    )", "    :effect (and"]
    lines += [f"      {e}" for e in eff]
    lines += ["    )", "  )"]
    return "\n".join(lines)


def domain_text(actions: tuple[LiftedAction, ...], variant: Variant) -> str:
    robot = "?r - robot " if not variant.countable else ""
    coords = "?x - xcoord ?y - ycoord ?z - zcoord"
    types = "xcoord ycoord zcoord - coord\n    angle"
    types += "\n    robot" if not variant.countable else "\n    countable"
    outside = "(is_outside ?r - robot)" if not variant.countable else "(is_outside ?c - countable)\n    (robot_less ?c1 ?c2 - countable)"
    header = f"""; inchworm domain, variant {variant.name}: {len(actions)} lifted actions
(define (domain inchworm-{variant.name})
  (:requirements {REQUIREMENTS})
  (:types
    {types}
  )
  (:constants {' '.join(angle_names(variant))} - angle)
  (:predicates
    (at_robot {robot}{coords} ?a - angle)
    (dyn_at {coords})
    (obstacle_at {coords})
    (supported {coords})
    {outside}
    (at_aperture {coords} ?a - angle)
    (plus_one ?c1 ?c2 - coord)
  )
"""
    return header + "\n".join(action_text(a, variant) for a in actions) + "\n)\n"


def _cell_args(cell: Cell) -> str:
    return " ".join(coord_name(i, cell[i]) for i in range(3))


def _goal_pose(pose: Pose, variant: Variant) -> str:
    """A goal pose holds whichever end a robot's connector 1 is at (and whoever it is)."""
    facts = []
    for cell, angle in pose_reps(pose, variant):
        if variant.countable:
            facts.append(f"(at_robot {_cell_args(cell)} {angle})")
        else:
            facts.append(f"(exists (?r - robot) (at_robot ?r {_cell_args(cell)} {angle}))")
    return facts[0] if len(facts) == 1 else "(or " + " ".join(facts) + ")"


def goal_conditions(problem: Problem, variant: Variant) -> list[str]:
    goal = problem.goal
    conditions: list[str] = []
    if goal.reach is not None:
        options = [f"(dyn_at {_cell_args(c)})" for c in problem.reach_cells()]
        conditions.append("(or " + " ".join(options) + ")" if options else "(or)")
    conditions += [f"(dyn_at {_cell_args(c)})" for c in goal.occupied]
    conditions += [_goal_pose(p, variant) for p in goal.poses]
    return conditions


def _robot_fact(robot: Robot, variant: Variant) -> str:
    """at_robot for a simulator robot: canonical origin, or connector 1 and its direction."""
    if variant.canonical:
        pose = robot.pose
        cell, angle = pose.origin, CANONICAL_ANGLES[pose.axis]
    else:
        cell = robot.cells[0]
        angle = DIRECTED_ANGLES[direction_between(robot.cells[0], robot.cells[1])]
    who = "" if variant.countable else f"{robot.name} "
    return f"(at_robot {who}{_cell_args(cell)} {angle})"


def state_facts(problem: Problem, state: State, variant: Variant) -> list[str]:
    """The fluent facts of a simulator state, as the PDDL problem's init writes them."""
    facts: list[str] = []
    if variant.countable:
        facts.append(f"(is_outside {count_name(len(state.outside))})")
    else:
        facts += [f"(is_outside {n})" for n in state.outside]
    for cell in sorted(problem.anchors):
        facts += [f"(dyn_at {_cell_args(cell)})", f"(supported {_cell_args(cell)})"]
    for robot in state.robots:
        facts.append(_robot_fact(robot, variant))
        facts += [f"(dyn_at {_cell_args(c)})" for c in robot.cells]
        if robot.structure:
            facts += [f"(supported {_cell_args(c)})" for c in robot.cells]
    return facts


def problem_text(problem: Problem, variant: Variant, state: State | None = None) -> str:
    """The PDDL problem; its init is the problem's initial state, or ``state`` when given."""
    state = initial_state(problem) if state is None else state
    X, Y, Z = problem.size
    objects = [" ".join(coord_name(i, v) for v in range(n)) + f" - {AXES[i]}coord" for i, n in enumerate((X, Y, Z))]
    init: list[str] = []
    for i, n in enumerate((X, Y, Z)):
        init += [f"(plus_one {coord_name(i, v)} {coord_name(i, v + 1)})" for v in range(n - 1)]
    if variant.countable:
        objects.append(" ".join(count_name(k) for k in range(problem.robots + 1)) + " - countable")
        init += [f"(robot_less {count_name(k)} {count_name(k - 1)})" for k in range(1, problem.robots + 1)]
    else:
        names = sorted({r.name for r in state.robots} | set(state.outside))
        if names:
            objects.append(" ".join(names) + " - robot")
    for aperture in problem.apertures:
        init.append(f"(at_aperture {_cell_args(aperture.pose.origin)} {CANONICAL_ANGLES[aperture.pose.axis]})")
    init += [f"(obstacle_at {_cell_args(c)})" for c in sorted(problem.obstacles)]
    init += state_facts(problem, state, variant)
    goal = goal_conditions(problem, variant)
    lines = [f"; inchworm problem from {problem.path}, variant {variant.name}",
             f"(define (problem inchworm-{variant.name}-task)",
             f"  (:domain inchworm-{variant.name})",
             "  (:objects"]
    lines += [f"    {o}" for o in objects]
    lines += ["  )", "  (:init"]
    lines += [f"    {f}" for f in init]
    lines += ["  )", "  (:goal (and"]
    lines += [f"    {g}" for g in goal]
    lines += ["  ))", ")"]
    return "\n".join(lines) + "\n"
