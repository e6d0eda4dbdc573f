"""The lattice simulator: robots as cells, actions applied from their schemas' cells.

Local preconditions come from the grounding (the one semantics); the global rules are
checked independently after every step: four collinear connectors per robot, inside the
grid, no overlap, no obstacle or rail collision, every robot connected to a powered rail.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

from inchworm.dsl.expressions import AXES
from inchworm.model.geometry import Cell, Pose, is_bar, neighbours, pose_of
from inchworm.model.grounding import GroundAction
from inchworm.model.problem import Problem


@dataclass(frozen=True)
class Robot:
    name: str
    cells: tuple[Cell, ...]  # connector 1 first
    structure: bool

    @property
    def pose(self) -> Pose:
        return pose_of(self.cells)


@dataclass(frozen=True)
class State:
    robots: tuple[Robot, ...]
    outside: tuple[str, ...]  # names of the robots still outside, next to enter first

    def occupancy(self) -> dict[Cell, Robot]:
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
    pass


def robot_names(count: int) -> tuple[str, ...]:
    return tuple(f"r{i}" for i in range(1, count + 1))


def initial_state(problem: Problem) -> State:
    placed = tuple(Robot(f"s{i}", pose.cells(), True) for i, pose in enumerate(problem.structure, 1))
    return State(placed, robot_names(problem.robots))


def _fmt(cell: Cell) -> str:
    return f"({cell[0]},{cell[1]},{cell[2]})"


def local_failure(problem: Problem, state: State, step: Step, occupancy: dict[Cell, Robot] | None = None) -> str | None:
    """Why the step's local preconditions fail in ``state``, or None when it applies."""
    action = step.action
    occupancy = state.occupancy() if occupancy is None else occupancy
    anchors = problem.anchors
    if action.schema.draws_robot:
        if not any(a.pose.origin == action.origin and a.pose.axis == action.schema.aperture_axis
                   for a in problem.apertures):
            return f"no aperture along {AXES[action.schema.aperture_axis]} at {_fmt(action.origin)}"
        if not state.outside:
            return "no robot is left outside"
        if step.robot is not None and step.robot not in state.outside:
            return f"robot {step.robot} is not outside"
        if step.outside is not None and step.outside != len(state.outside):
            return f"{len(state.outside)} robots wait outside, not {step.outside}"
    else:
        mover = occupancy.get(action.before[0])
        if mover is None or set(mover.cells) != set(action.before):
            return f"no robot lies at {action.before_pose}"
        if step.robot is not None and mover.name != step.robot:
            return f"the robot at {action.before_pose} is {mover.name}, not {step.robot}"
        if step.connector1 is not None and mover.cells[0] != step.connector1:
            return f"the robot at {action.before_pose} has connector 1 at {_fmt(mover.cells[0])}, not {_fmt(step.connector1)}"
        if mover.structure:
            return f"the robot at {action.before_pose} is part of the structure and cannot move"
    for cell in action.free:
        blocked = problem.forbidden(cell)
        if blocked:
            return f"cell {_fmt(cell)} is {blocked}"
        if cell in occupancy:
            return f"cell {_fmt(cell)} is occupied by robot {occupancy[cell].name}"
    for cell in action.supported:
        if cell not in anchors and not (cell in occupancy and occupancy[cell].structure):
            return f"cell {_fmt(cell)} holds no supported connector to grip"
    for cell in action.occupied:
        if cell not in anchors and cell not in occupancy:
            return f"cell {_fmt(cell)} holds no connector to grip"
    return None


def apply(problem: Problem, state: State, step: Step, check: bool = True) -> State:
    """The state after ``step``; raises StepError with the reason when it cannot be taken."""
    occupancy = state.occupancy()
    reason = local_failure(problem, state, step, occupancy)
    if reason is not None:
        raise StepError(reason)
    action = step.action
    structure = action.schema.becomes_structure
    if action.schema.draws_robot:
        name = step.robot if step.robot is not None else state.outside[0]
        moved = Robot(name, action.after, structure)
        robots = state.robots + (moved,)
        outside = tuple(n for n in state.outside if n != name)
    else:
        mover = occupancy[action.before[0]]
        after = action.after if mover.cells == action.before else _reorder(mover.cells, action)
        moved = replace(mover, cells=after, structure=structure)
        robots = tuple(moved if r is mover else r for r in state.robots)
        outside = state.outside
    result = State(robots, outside)
    if check:
        violation = check_global(problem, result)
        if violation is not None:
            raise StepError(f"the global rules break: {violation}")
    return result


def _reorder(cells: tuple[Cell, ...], action: GroundAction) -> tuple[Cell, ...]:
    """Each connector goes where the schema sends its local index, whichever end is connector 1."""
    index = {cell: k for k, cell in enumerate(action.before)}
    return tuple(action.after[index[cell]] for cell in cells)


def check_global(problem: Problem, state: State) -> str | None:
    """The first global rule the state breaks, or None."""
    seen: dict[Cell, str] = {}
    for robot in state.robots:
        if not is_bar(robot.cells):
            return f"robot {robot.name} is not four consecutive connectors"
        for cell in robot.cells:
            blocked = problem.forbidden(cell)
            if blocked:
                return f"robot {robot.name} meets {_fmt(cell)}, which is {blocked}"
            if cell in seen:
                return f"robots {seen[cell]} and {robot.name} overlap at {_fmt(cell)}"
            seen[cell] = robot.name
    robot = unpowered(problem, state.robots)
    if robot is not None:
        return f"robot {robot.name} at {robot.pose} is not connected to the powered structure"
    return None


def unpowered(problem: Problem, robots: tuple[Robot, ...]) -> Robot | None:
    """The first robot with no chain of face-adjacent connectors to a powered rail, or None."""
    anchors = problem.anchors
    owner = {cell: robot for robot in robots for cell in robot.cells}
    powered: set[str] = set()
    queue = deque(r for r in robots if any(n in anchors for c in r.cells for n in neighbours(c)))
    powered.update(r.name for r in queue)
    while queue:
        robot = queue.popleft()
        for cell in robot.cells:
            for n in neighbours(cell):
                other = owner.get(n)
                if other is not None and other.name not in powered:
                    powered.add(other.name)
                    queue.append(other)
    return next((r for r in robots if r.name not in powered), None)


def goal_reached(problem: Problem, state: State) -> bool:
    occupancy = state.occupancy()
    goal = problem.goal
    if goal.reach is not None and not any(c in occupancy for c in problem.reach_cells()):
        return False
    if not all(c in occupancy for c in goal.occupied):
        return False
    poses = {r.pose for r in state.robots}
    return all(p in poses for p in goal.poses)


def configuration(state: State) -> tuple[frozenset, int]:
    """The physical configuration: which cells hold structure and transit robots, and how many wait."""
    return (frozenset((frozenset(r.cells), r.structure) for r in state.robots), len(state.outside))


@dataclass(frozen=True)
class Replay:
    states: tuple[State, ...]
    failed_step: int | None  # 1-based index of the first failing step
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.failed_step is None


def replay(problem: Problem, steps: list[Step], require_goal: bool = True) -> Replay:
    """Apply the steps in order, stopping at the first that fails; then check the goal."""
    state = initial_state(problem)
    start = check_global(problem, state)
    if start is not None:
        return Replay((state,), 0, f"the initial state breaks the global rules: {start}")
    states = [state]
    for number, step in enumerate(steps, 1):
        try:
            state = apply(problem, state, step)
        except StepError as error:
            return Replay(tuple(states), number, str(error))
        states.append(state)
    if require_goal and not goal_reached(problem, state):
        return Replay(tuple(states), len(steps) + 1, "the plan ends without reaching the goal")
    return Replay(tuple(states), None)
