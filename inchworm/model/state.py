"""The state of a site: robots as cells, and the transition a ground action makes.

The local preconditions of a step come from the grounding (the one semantics). The
global physical rules are not checked here: the simulator checks them after every step.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING

from inchworm.dsl.expressions import AXES
from inchworm.model.geometry import Cell, Pose, pose_of, unpowered_bar
from inchworm.model.grounding import GroundAction

if TYPE_CHECKING:
    from inchworm.model.problem import Problem


@dataclass(frozen=True)
class Robot:
    """One robot on the lattice: its four connectors (connector 1 first), and whether it is structure."""

    name: str
    cells: tuple[Cell, ...]
    structure: bool

    @cached_property
    def pose(self) -> Pose:
        return pose_of(self.cells)


@dataclass(frozen=True)
class State:
    """The robots on the lattice, and the names of those still outside (next to enter first)."""

    robots: tuple[Robot, ...]
    outside: tuple[str, ...]

    def occupancy(self) -> dict[Cell, Robot]:
        """Which robot holds each occupied cell."""
        return {cell: robot for robot in self.robots for cell in robot.cells}


@dataclass(frozen=True)
class Step:
    """A ground action as a plan names it; ``robot`` and ``connector1`` are checked when given."""

    action: GroundAction
    robot: str | None = None  # agent variants name the mover
    connector1: Cell | None = None  # non-canonical variants say which end is connector 1
    outside: int | None = None  # countable insertions say how many robots wait outside
    label: str = ""


class StepError(Exception):
    """A step that cannot be taken; the message says why."""


def outside_names(count: int, taken: set[str] | frozenset[str]) -> tuple[str, ...]:
    """The names of the robots waiting outside: r1, r2, ..., skipping names the site's robots hold."""
    names: list[str] = []
    number = 0
    while len(names) < count:
        number += 1
        if f"r{number}" not in taken:
            names.append(f"r{number}")
    return tuple(names)


def initial_state(problem: Problem) -> State:
    """The structure (s1... unless named), the robots in transit, and those outside (r1..., skipping taken names)."""
    names = problem.structure_names or tuple(f"s{i}" for i in range(1, len(problem.structure) + 1))
    placed = tuple(Robot(name, pose.cells(), True) for name, pose in zip(names, problem.structure))
    placed += tuple(Robot(r.name, r.cells, False) for r in problem.transit)
    taken = {r.name for r in placed} | {r.name for r in problem.failed}
    return State(placed, outside_names(problem.robots, taken))


def cell_text(cell: Cell) -> str:
    return f"({cell[0]},{cell[1]},{cell[2]})"


def local_failure(problem: Problem, state: State, step: Step, occupancy: dict[Cell, Robot] | None = None) -> str | None:
    """Why the step's local preconditions fail in ``state``, or None when it applies."""
    action = step.action
    occupancy = state.occupancy() if occupancy is None else occupancy
    reason = _draw_failure(problem, state, step) if action.schema.draws_robot else _mover_failure(step, occupancy)
    return reason or _grip_failure(problem, action, occupancy)


def _draw_failure(problem: Problem, state: State, step: Step) -> str | None:
    action = step.action
    if not any(a.pose.origin == action.origin and a.pose.axis == action.schema.aperture_axis
               for a in problem.open_apertures):
        closed = any(a.pose.origin == action.origin for a in problem.apertures)
        return (f"the aperture at {cell_text(action.origin)} is closed" if closed else
                f"no aperture along {AXES[action.schema.aperture_axis]} at {cell_text(action.origin)}")
    if not state.outside:
        return "no robot is left outside"
    if step.robot is not None and step.robot not in state.outside:
        return f"robot {step.robot} is not outside"
    if step.outside is not None and step.outside != len(state.outside):
        return f"{len(state.outside)} robots wait outside, not {step.outside}"
    return None


def _mover_failure(step: Step, occupancy: dict[Cell, Robot]) -> str | None:
    action = step.action
    mover = occupancy.get(action.before[0])
    if mover is None or set(mover.cells) != set(action.before):
        return f"no robot lies at {action.before_pose}"
    if step.robot is not None and mover.name != step.robot:
        return f"the robot at {action.before_pose} is {mover.name}, not {step.robot}"
    if step.connector1 is not None and mover.cells[0] != step.connector1:
        return (f"the robot at {action.before_pose} has connector 1 at {cell_text(mover.cells[0])}, "
                f"not {cell_text(step.connector1)}")
    if mover.structure:
        return f"the robot at {action.before_pose} is part of the structure and cannot move"
    return None


def _grip_failure(problem: Problem, action: GroundAction, occupancy: dict[Cell, Robot]) -> str | None:
    anchors = problem.anchors
    for cell in action.free:
        blocked = problem.forbidden(cell)
        if blocked:
            return f"cell {cell_text(cell)} is {blocked}"
        if cell in occupancy:
            return f"cell {cell_text(cell)} is occupied by robot {occupancy[cell].name}"
    for cell in action.supported:
        if cell not in anchors and not (cell in occupancy and occupancy[cell].structure):
            return f"cell {cell_text(cell)} holds no supported connector to grip"
    for cell in action.occupied:
        if cell not in anchors and cell not in occupancy:
            return f"cell {cell_text(cell)} holds no connector to grip"
    return None


def successor(problem: Problem, state: State, step: Step) -> State:
    """The state after ``step`` by its local preconditions and effects; raises StepError when it cannot be taken."""
    occupancy = state.occupancy()
    reason = local_failure(problem, state, step, occupancy)
    if reason is not None:
        raise StepError(reason)
    action = step.action
    structure = action.schema.becomes_structure
    if action.schema.draws_robot:
        name = step.robot if step.robot is not None else state.outside[0]
        robots = state.robots + (Robot(name, action.after, structure),)
        return State(robots, tuple(n for n in state.outside if n != name))
    mover = occupancy[action.before[0]]
    after = action.after if mover.cells == action.before else _reorder(mover.cells, action)
    moved = replace(mover, cells=after, structure=structure)
    return State(tuple(moved if r is mover else r for r in state.robots), state.outside)


def _reorder(cells: tuple[Cell, ...], action: GroundAction) -> tuple[Cell, ...]:
    """Each connector goes where the schema sends its local index, whichever end is connector 1."""
    index = {cell: k for k, cell in enumerate(action.before)}
    return tuple(action.after[index[cell]] for cell in cells)


def unpowered(problem: Problem, robots: tuple[Robot, ...]) -> Robot | None:
    """The first robot with no chain of face-adjacent connectors to a powered rail, or None."""
    index = unpowered_bar(problem.anchors, [r.cells for r in robots])
    return None if index is None else robots[index]


def goal_reached(problem: Problem, state: State) -> bool:
    occupancy = state.occupancy()
    goal = problem.goal
    if goal.reach is not None and not any(c in occupancy for c in problem.reach_cells()):
        return False
    if not all(c in occupancy for c in goal.occupied):
        return False
    poses = {r.pose for r in state.robots}
    return all(p in poses for p in goal.poses)


def physical_key(state: State) -> tuple[frozenset, int]:
    """What a state is physically, whatever the robots' names.

    The cells of structure and of transit robots, and how many robots wait outside.
    """
    return (frozenset((frozenset(r.cells), r.structure) for r in state.robots), len(state.outside))
