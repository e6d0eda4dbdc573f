"""The lattice simulator: steps applied from their schemas' cells, the physics checked globally.

Local preconditions and effects come from ``model/state.py`` (the one semantics); the
global rules are checked independently after every step: four collinear connectors per
robot, inside the grid, no overlap, no obstacle or rail collision, every robot connected
to a powered rail.
"""

from __future__ import annotations

from dataclasses import dataclass

from inchworm.model.geometry import Cell, is_bar
from inchworm.model.problem import Problem
from inchworm.model.state import State, Step, StepError, cell_text, goal_reached, initial_state, successor, unpowered


def apply(problem: Problem, state: State, step: Step, check: bool = True) -> State:
    """The state after ``step``; raises StepError with the reason when it cannot be taken or breaks the global rules."""
    result = successor(problem, state, step)
    if check:
        violation = check_global(problem, result)
        if violation is not None:
            raise StepError(f"the global rules break: {violation}")
    return result


def check_global(problem: Problem, state: State) -> str | None:
    """The first global rule the state breaks, or None."""
    seen: dict[Cell, str] = {}
    for robot in state.robots:
        if not is_bar(robot.cells):
            return f"robot {robot.name} is not four consecutive connectors"
        for cell in robot.cells:
            blocked = problem.forbidden(cell)
            if blocked:
                return f"robot {robot.name} meets {cell_text(cell)}, which is {blocked}"
            if cell in seen:
                return f"robots {seen[cell]} and {robot.name} overlap at {cell_text(cell)}"
            seen[cell] = robot.name
    robot = unpowered(problem, state.robots)
    if robot is not None:
        return f"robot {robot.name} at {robot.pose} is not connected to the powered structure"
    return None


@dataclass(frozen=True)
class Replay:
    """The states a replayed plan passes through, and the first step that failed, if any, with the reason."""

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
