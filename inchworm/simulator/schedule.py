"""Parallel schedules: a plan's steps grouped into time steps whose steps are independent.

A step's footprint is every cell its ground action reads or writes (``before``, ``after``,
``free``, ``occupied``, ``supported``, all from the grounding) and, for insertions, the
robots waiting outside. Two steps conflict when their footprints meet; conflicting steps
keep their plan order and each step goes into the earliest time step after all the
conflicting steps before it (ASAP layering). Within a time step no two footprints meet, so
each step sees the same cells whatever the order, and every interleaving is the same valid
plan: ``check_schedule`` proves it by the pairwise check plus replays in the simulator.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import Any

from inchworm.model.geometry import Cell
from inchworm.model.problem import Problem
from inchworm.model.state import State, Step, StepError, goal_reached, initial_state
from inchworm.simulator.lattice import Replay, apply, check_global

FORMAT = "inchworm-schedule/1"
OUTSIDE = "outside"  # the footprint token of the robots waiting outside: it orders every insertion


def reads(step: Step) -> frozenset:
    """What the step's preconditions look at: its mover, the cells to keep free and to grip."""
    action = step.action
    token = {OUTSIDE} if action.schema.draws_robot else set()
    return frozenset(action.before + action.free + action.occupied + action.supported) | token


def writes(step: Step) -> frozenset:
    """What the step changes: the mover's cells before and after, and the robots outside."""
    action = step.action
    token = {OUTSIDE} if action.schema.draws_robot else set()
    return frozenset(action.before + action.after) | token


def footprint(step: Step) -> frozenset:
    return reads(step) | writes(step)


Latest = dict[Any, int]  # per footprint cell: the time step of the latest step that touched it


def ready(latest: Latest, step: Step, after: int = 0) -> int:
    """The ASAP time step of ``step``: one after the latest step its footprint meets, and after ``after``
    (its robot's previous step, when that is not in ``latest``)."""
    return 1 + max(after, max((latest.get(c, 0) for c in footprint(step)), default=0))


def record(latest: Latest, step: Step, time: int) -> None:
    for cell in footprint(step):
        latest[cell] = time


def asap_times(steps: Sequence[Step]) -> list[int]:
    """The 1-based time step of each plan step: one after the latest earlier step it conflicts with."""
    latest: Latest = {}
    times = []
    for step in steps:
        time = ready(latest, step)
        record(latest, step, time)
        times.append(time)
    return times


def group(steps: Sequence[Step], times: Sequence[int]) -> list[list[Step]]:
    """The steps of each time step, in plan order within a time step."""
    layers: list[list[Step]] = [[] for _ in range(max(times, default=0))]
    for step, time in zip(steps, times):
        layers[time - 1].append(step)
    return layers


def _fmt(cell: Any) -> str:
    return "the robots outside" if cell == OUTSIDE else f"cell ({cell[0]},{cell[1]},{cell[2]})"


def conflict(first: Step, second: Step) -> str | None:
    """Why ``second`` cannot share a time step with ``first`` (which comes before it), or None."""
    checks = ((writes(first) & reads(second), "the second reads {}, which the first changes"),
              (reads(first) & writes(second), "the second changes {}, which the first reads"),
              (footprint(first) & footprint(second), "both grip {}"))
    for shared, why in checks:
        if shared:
            return why.format(_fmt(min(shared, key=str)))
    return None


@dataclass(frozen=True)
class Scheduled:
    """One step in a schedule: which plan step, its robot, and the robot's connectors (connector 1 first)."""

    step: int  # 1-based number in the plan
    time: int  # 1-based time step
    action: str  # the ground action, as in the plan file
    robot: str
    before: tuple[Cell, ...]  # () for an insertion: the robot comes from outside
    after: tuple[Cell, ...]
    structure: bool  # the robot becomes part of the structure

    @property
    def name(self) -> str:
        """The action's name without arguments."""
        return self.action.strip("()").split()[0]


@dataclass(frozen=True)
class Timeline:
    """One robot's steps in time order, with the time steps it is busy."""

    robot: str
    entries: tuple[Scheduled, ...]

    @property
    def busy(self) -> int:
        return len(self.entries)

    @property
    def first(self) -> int:
        return self.entries[0].time

    @property
    def last(self) -> int:
        return self.entries[-1].time


@dataclass(frozen=True)
class Schedule:
    """A plan in time steps, each step with its robot and cells; the figures are derived from them."""

    problem: str
    variant: str
    time_steps: tuple[tuple[Scheduled, ...], ...]

    @property
    def makespan(self) -> int:
        return len(self.time_steps)

    @property
    def plan_length(self) -> int:
        return sum(len(t) for t in self.time_steps)

    def entries(self) -> list[Scheduled]:
        return [entry for actions in self.time_steps for entry in actions]

    def timelines(self) -> tuple[Timeline, ...]:
        """Each robot's actions in time order, robots in the order they first act."""
        by_robot: dict[str, list[Scheduled]] = {}
        for entry in self.entries():
            by_robot.setdefault(entry.robot, []).append(entry)
        return tuple(Timeline(robot, tuple(entries)) for robot, entries in by_robot.items())

    def utilisation(self) -> float:
        """The share of robot-time steps spent acting, over the robots that act and the whole makespan."""
        robots = len(self.timelines())
        return self.plan_length / (robots * self.makespan) if robots else 0.0

    def summary(self) -> dict[str, int | float]:
        """The figures ``inchworm schedule`` prints: makespan against plan length, robots, utilisation."""
        return {
            "plan_length": self.plan_length,
            "makespan": self.makespan,
            "makespan_ratio": round(self.makespan / self.plan_length, 4) if self.plan_length else 0.0,
            "robots": len(self.timelines()),
            "utilisation": round(self.utilisation(), 4),
            "max_parallel": max((len(t) for t in self.time_steps), default=0),
        }


def build_schedule(problem: Problem, layers: Sequence[Sequence[Step]], numbers: Sequence[Sequence[int]] | None = None,
                   variant: str = "", require_goal: bool = True) -> tuple[Schedule, ScheduleCheck]:
    """Check the time steps (``check_schedule``) and name each step's robot and cells from the replay.

    ``numbers`` are the plan numbers of the steps (default: their order in the schedule). When
    the check fails, the schedule holds the steps before the failure.
    """
    numbers = _count(layers) if numbers is None else numbers
    checked = check_schedule(problem, layers, numbers, require_goal)
    states = checked.states
    time_steps = []
    index = 0
    for time, (layer, layer_numbers) in enumerate(zip(layers, numbers), 1):
        entries = []
        for step, number in zip(layer, layer_numbers):
            if index + 1 >= len(states):
                break
            entries.append(_entry(states[index], states[index + 1], step, number, time))
            index += 1
        time_steps.append(tuple(entries))
    return Schedule(problem.path, variant, tuple(time_steps)), checked


def _entry(state: State, after: State, step: Step, number: int, time: int) -> Scheduled:
    """The robot lying on the step's ``after`` cells is the one that moved (or entered)."""
    action = step.action
    moved = next(r for r in after.robots if action.after[0] in r.cells)
    before = () if action.schema.draws_robot else next(r for r in state.robots if r.name == moved.name).cells
    return Scheduled(number, time, step.label, moved.name, before, moved.cells, moved.structure)


def schedule_plan(problem: Problem, steps: Sequence[Step], variant: str = "",
                  require_goal: bool = True) -> tuple[Schedule, ScheduleCheck]:
    """The ASAP schedule of a plan, checked; ``check.ok`` is False when the plan itself fails."""
    times = asap_times(steps)
    numbers = group(range(1, len(steps) + 1), times)
    return build_schedule(problem, group(steps, times), numbers, variant, require_goal)


@dataclass(frozen=True)
class ScheduleCheck:
    """The check of a schedule: the states after each step in schedule order, and the first failure."""

    states: tuple[State, ...]
    failed_time: int | None = None  # 1-based time step (0: the initial state; makespan + 1: the goal)
    failed_step: int | None = None  # 1-based position in schedule order
    reason: str = ""  # names the time step and the steps by their plan numbers

    @property
    def ok(self) -> bool:
        return self.failed_time is None

    def as_replay(self) -> Replay:
        return Replay(self.states, None if self.ok else (self.failed_step or len(self.states)), self.reason)


def check_schedule(problem: Problem, layers: Sequence[Sequence[Step]], numbers: Sequence[Sequence[int]] | None = None,
                   require_goal: bool = True) -> ScheduleCheck:
    """Every interleaving of every time step is valid, and the last reaches the goal.

    Pairwise disjoint footprints make each step's cells the same whatever runs first in its
    time step; the simulator then replays the schedule in order and each time step reversed
    (the global rules checked after every step), and both orders must end in the same state.
    ``numbers`` name the steps in messages (default: their order in the schedule).
    """
    if numbers is None:
        numbers = _count(layers)
    state = initial_state(problem)
    start = check_global(problem, state)
    if start is not None:
        return ScheduleCheck((state,), 0, None, f"the initial state breaks the global rules: {start}")
    states = [state]
    for time, (layer, names) in enumerate(zip(layers, numbers), 1):
        first = len(states)
        name = lambda k: f"step {names[k]} {layer[k].label}"  # noqa: E731
        for i, j in combinations(range(len(layer)), 2):
            why = conflict(layer[i], layer[j])
            if why is not None:
                return ScheduleCheck(tuple(states), time, first + j,
                                     f"time step {time}: {name(i)} and {name(j)} are not independent: {why}")
        begin = state
        for k, step in enumerate(layer):
            try:
                state = apply(problem, state, step)
            except StepError as error:
                return ScheduleCheck(tuple(states), time, first + k, f"time step {time}, {name(k)}: {error}")
            states.append(state)
        reverse = begin
        for k in reversed(range(len(layer))):
            try:
                reverse = apply(problem, reverse, layer[k])
            except StepError as error:
                return ScheduleCheck(tuple(states), time, first + k,
                                     f"time step {time}, {name(k)}, taken in reverse order: {error}")
        if set(reverse.robots) != set(state.robots) or reverse.outside != state.outside:
            return ScheduleCheck(tuple(states), time, first,
                                 f"time step {time}: its steps end in different states in reverse order")
    if require_goal and not goal_reached(problem, state):
        return ScheduleCheck(tuple(states), len(layers) + 1, None, "the schedule ends without reaching the goal")
    return ScheduleCheck(tuple(states))


def _count(layers: Sequence[Sequence[Step]]) -> list[list[int]]:
    counter = iter(range(1, sum(len(layer) for layer in layers) + 1))
    return [[next(counter) for _ in layer] for layer in layers]


def time_step_states(schedule: Schedule, checked: ScheduleCheck) -> list[State]:
    """The state before the first time step and after each one (from an accepted check)."""
    states, index = [checked.states[0]], 0
    for actions in schedule.time_steps:
        index += len(actions)
        states.append(checked.states[index])
    return states
