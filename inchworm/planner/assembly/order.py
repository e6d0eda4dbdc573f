"""The build order: a greedy best-first search over structures, one delivery per edge.

The nodes and their successors are ``builds``. The heuristic counts the goal parts still
missing and the scaffold still needed to the nearest of them: the larger of the gap from
what transit robots reach (distance fields around obstacles) and the scaffold chain behind
the goal. Goal groups are placed one at a time first (``serialized``); the whole-goal search
follows when that fails, and a second search that counts steps then looks for a shorter
plan. See docs/assembly.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from inchworm.errors import LimitError, NoPlanError
from inchworm.model.geometry import ROBOT_LENGTH, robots_to_hold
from inchworm.model.grounding import GroundAction
from inchworm.model.problem import Problem
from inchworm.planner.assembly.beam import beam_shorter
from inchworm.planner.assembly.builds import (
    Build,
    Key,
    Options,
    evaluated,
    root_build,
    successors,
)
from inchworm.planner.assembly.frontier import Frontier
from inchworm.planner.assembly.goals import Goals
from inchworm.planner.assembly.transit import Moves

if TYPE_CHECKING:
    from inchworm.planner.assembly.capacity import Capacity

PROGRESS_EVERY = 1.0  # seconds between progress lines
SUBGOAL_BUDGET = 150  # structures a focused search on one goal group may expand
CHAINED_SHARE = 4  # budgets for the focused search along the scaffold chain: a scaffold takes more robots
SUBGOAL_CHOICES = 3  # goal groups tried after each placement before the serialized search goes back
PROBE_BUDGET = 30  # expansions for a failed goal group at each earlier structure (a backjump), SUBGOAL_BUDGET in all
STEPS_PER_ROBOT = 4  # plan steps worth one robot in the search for a shorter plan
SHORTER_MIN_BUDGET = 100  # expansions the search for a shorter plan may always take
SHORTER_SHARE = 4  # the search for a shorter plan takes at most 1/this of the expansions the first took
OTHER_GAPS = 0.02  # weight of the gaps to every missing part, beside the nearest one
BEAM_SHARE = 1.0  # the beam search for a shorter plan may take as long as the searches before it...
BEAM_MIN_SECONDS = 1.0  # ...and at least this long (within the deadline)
BEAM_FIRST_SECONDS = 0.2  # the beam's time when a plan is wanted at once (``improve=False``: repair's rest)


@dataclass(frozen=True)
class Outcome:
    """A build order found: its ground actions, the robots delivered and the structures explored."""

    actions: list[GroundAction]
    delivered: int
    explored: int


def heuristic(goals: Goals, build: Build) -> float:
    """Robots still needed, estimated: the missing parts by weight, the scaffold to the nearest of them.

    Gaps are in robot lengths; once there, the goal's own robots carry the next ones, so the
    other gaps count only a little (they still tell nearer from farther).
    """
    value = sum(goals.parts[i].weight for i in build.missing)
    gaps = [max(0, build.distances[g] - 1) / ROBOT_LENGTH for g in goals.groups_of(build.missing)]
    nearest = min(gaps, default=0.0)
    if goals.chains is not None and build.missing:
        nearest = max(nearest, build.chain)
    return value + nearest + OTHER_GAPS * sum(gaps)


def robots_needed(goals: Goals, missing: frozenset[int]) -> int:
    """A lower bound on the deliveries still needed: disjoint poses, cells four to a robot, reach."""
    poses = sum(1 for i in missing if goals.parts[i].pose is not None)
    cells = sum(1 for i in missing if goals.parts[i].pose is None and goals.parts[i].weight)
    reach = any(goals.parts[i].pose is None and not goals.parts[i].weight for i in missing)
    return max(robots_to_hold(poses, cells), int(reach))


@dataclass
class Clock:
    """The search's wall-clock budget, its progress lines, and what the structures explored so far achieved."""

    deadline: float | None
    report: Callable[[str], None] | None
    parts: int = 0  # the goal's parts
    robots: int = 0  # the problem's robots
    start: float = field(default_factory=time.monotonic)
    explored: int = 0
    placed: int = 0  # robots in the largest structure so far
    best: tuple[int, int] = (-1, 0)  # the most goal parts a structure met, and the fewest robots it took
    last_report: float = field(default_factory=time.monotonic)

    def tick(self, build: Build) -> None:
        self.explored += 1
        self.placed = max(self.placed, build.delivered)
        met = self.parts - len(build.missing)
        if (met, -build.delivered) > (self.best[0], -self.best[1]):
            self.best = (met, build.delivered)
        now = time.monotonic()
        if self.deadline is not None and now > self.deadline:
            raise LimitError(f"assembly: the time limit struck after {self.explored} structures explored "
                             f"({now - self.start:.1f} s); {self.left_open()}")
        if self.report is not None and now - self.last_report >= PROGRESS_EVERY:
            self.last_report = now
            self.report(f"{self.placed} robots placed in the largest structure, {self.explored} structures explored")

    def left_open(self) -> str:
        """What the goal still lacks in the best structure explored, and the robots it and the largest took."""
        met, used = self.best
        return (f"left open: {self.parts - met} of {self.parts} goal parts (the best structure met {met} "
                f"with {used} of the {self.robots} robots; the largest used {self.placed})")


Estimate = Callable[[Build], float]
Rank = Callable[[Build], tuple[int, ...]]  # breaks ties between equal estimates


def best_first(problem: Problem, moves: Moves, goals: Goals, start: Build, estimate: Estimate,
               reached: Callable[[Build], bool], clock: Clock, budget: int | None = None,
               bound: int | None = None, chained: bool = True, capacity: Capacity | None = None,
               rank: Rank | None = None, explore: bool = True) -> Build | None:
    """Greedy best-first from ``start`` until a build ``reached`` accepts; None when exhausted or over ``budget``.
    With a ``bound``, builds of that many steps or more are left out; ``chained`` says whether ``estimate``
    reads the scaffold chain (it costs every placement of each build evaluated); with a ``capacity``, builds
    whose delivery overloads the frame are dropped when taken from the queue.

    Children are queued under an estimate of their heuristic; a build's transit paths are
    computed exactly when it is first taken from the queue, and it goes back when the exact
    value is worse than the estimate. Queued builds keep no paths (at GS 30-60 a thousand of
    them passed 1 GiB); one that comes out again has them computed again.
    """
    frontier = Frontier(rank or fewest_steps, explore)
    frontier.push(0.0, start)
    seen: dict[Key, int] = {start.key: start.steps}
    closed: dict[Key, int] = {}  # the steps of each structure expanded
    expanded = 0
    while (drawn := frontier.pop()) is not None:
        entry, explored = drawn
        build, value = entry.build, entry.value
        if seen.get(build.key, -1) < build.steps or closed.get(build.key, math.inf) <= build.steps:
            continue
        if entry.exact:
            options = Options.of(problem, moves, build)
        else:
            if shuts_a_goal_pose(problem, moves, goals, build):
                continue
            if capacity is not None and not _stands(capacity, build, estimate, value, frontier):
                continue
            build, options = evaluated(problem, moves, goals, build, chained)
            value = estimate(build)
            if value > entry.value + 1e-9 and not explored:
                frontier.requeue(value, build, exact=True)
                continue
        closed[build.key] = build.steps
        frontier.expanded(value, explored)
        clock.tick(build)
        expanded += 1
        if budget is not None and expanded > budget:
            return None
        if not build.can_deliver(problem):
            continue
        children = _children(problem, goals, successors(problem, moves, goals, build, options), bound)
        done = [c for c in children if reached(c) and (capacity is None or capacity.holds(c))
                and not (c.missing and shuts_a_goal_pose(problem, moves, goals, c))]
        if done:
            return min(done, key=lambda c: c.steps)
        for child in children:
            if seen.get(child.key, math.inf) <= child.steps:
                continue
            seen[child.key] = child.steps
            frontier.push(estimate(child), child)
    return None


def shuts_a_goal_pose(problem: Problem, moves: Moves, goals: Goals, build: Build) -> bool:
    """True when the robot the build placed last leaves a missing goal pose that no action can ever reach
    (``Goals.shut``): no plan goes on from it. Its parent did not, so only the last robot is asked about."""
    last = build.robots[-1] if build.parent is not None else None
    if last is None or not last.structure:
        return False
    structure = {c for r in build.robots[:-1] if r.structure for c in r.cells}
    return goals.shut(problem, moves, build.missing, structure, last.pose)


def fewest_steps(build: Build) -> tuple[int, ...]:
    return (build.steps,)


def nearest(goals: Goals, group: int | None = None) -> Rank:
    """Ties to the build whose newest robot stands nearest a missing part (of ``group``, when given), then
    fewest steps."""
    def rank(build: Build) -> tuple[int, ...]:
        if build.parent is None or not build.missing:
            return (0, build.steps)
        groups = {group} if group is not None else goals.groups_of(build.missing)
        return (min(goals.distance(g, build.robots[-1].cells) for g in groups), build.steps)
    return rank


def _stands(capacity: Capacity, build: Build, estimate: Estimate, h: float, frontier: Frontier) -> bool:
    """True when ``build`` is within capacity and its strain, now known, keeps it where it was queued (else it
    is queued again, before its paths are computed)."""
    if not capacity.holds(build):
        return False
    value = estimate(build)
    if value > h + 1e-9:
        frontier.requeue(value, build)
        return False
    return True


def _children(problem: Problem, goals: Goals, children: list[Build], bound: int | None) -> list[Build]:
    """The children that leave enough robots for the goal and (with a ``bound``) have fewer steps."""
    return [c for c in children if c.inserted + max(0, robots_needed(goals, c.missing) - len(c.waiting))
            <= problem.robots and (bound is None or c.steps < bound)]


def strained(estimate: Estimate, capacity: Capacity | None) -> Estimate:
    """``estimate`` plus the strain of the build's structure, with a ``capacity`` (supported orders first)."""
    if capacity is None:
        return estimate
    return lambda build: estimate(build) + capacity.strain(build)


def focused(goals: Goals, group: int, chained: bool = False) -> Estimate:
    """The heuristic of one goal group alone: its missing parts and the gap to them (when ``chained``, at least
    the scaffold chain behind them: ``goals`` then holds the group's own chains)."""
    members = goals.groups[group].parts

    def estimate(build: Build) -> float:
        missing = [i for i in members if i in build.missing]
        if not missing:
            return 0.0
        gap = max(0, build.distances[group] - 1) / ROBOT_LENGTH
        return sum(goals.parts[i].weight for i in missing) + (max(gap, build.chain) if chained else gap)
    return estimate


def serialized(problem: Problem, moves: Moves, goals: Goals, root: Build, clock: Clock,
               bottom_up: bool, capacity: Capacity | None = None) -> Build | None:
    """Goal groups one after another, each by a short focused search, backtracking when one cannot be.

    The next group is the lowest (when ``bottom_up``: structures stand on what is below
    them), then the nearest to what transit robots can reach. At most ``SUBGOAL_CHOICES``
    groups are tried after each placement before going back; None when all fail. A group
    that cannot be placed is usually cut off by an earlier placement (a post across the
    rail to the next cube), so it is first tried, briefly, at each earlier structure from
    the latest back: where it fits, the search jumps back there and places it first.
    """
    serial = Serial(problem, moves, goals, clock, bottom_up, capacity)
    stack = [serial.level(root)]
    while stack:
        top = stack[-1]
        if not top.build.missing:
            return top.build if top.build.reaches_goal(problem) else None
        if not top.untried:
            stack.pop()
            continue
        group = top.untried.pop(0)
        if group in top.tried:
            continue
        found = serial.place(top.build, group)
        if found is not None:
            serial.push(stack, len(stack) - 1, group, found)
        else:
            top.tried.add(group)
            serial.backjump(stack, group)
    return None


@dataclass
class Level:
    """A structure on the serialized search's stack: the goal groups still to try from it, and those
    placed from it or failed there."""

    build: Build
    untried: list[int]
    tried: set[int] = field(default_factory=set)


@dataclass(frozen=True)
class Serial:
    """The steps of the serialized search, over its fixed inputs."""

    problem: Problem
    moves: Moves
    goals: Goals
    clock: Clock
    bottom_up: bool
    capacity: Capacity | None = None

    def level(self, build: Build) -> Level:
        """``build`` with its exact distances, and the groups to try from it: the lowest first (when
        ``bottom_up``), then the nearest, at most ``SUBGOAL_CHOICES``."""
        build, _ = evaluated(self.problem, self.moves, self.goals, build, False)
        groups = sorted(self.goals.groups_of(build.missing),
                        key=lambda g: (self.goals.groups[g].floor if self.bottom_up else 0, build.distances[g]))
        return Level(build, groups[:SUBGOAL_CHOICES])

    def place(self, build: Build, group: int, budget: int = SUBGOAL_BUDGET) -> Build | None:
        """A build from ``build`` with every part of ``group`` placed, by a focused search within ``budget``
        (ties to fewer steps, then again with ties to the robot placed nearest the group); for poses or cells
        neither places, a third that follows the scaffold chain to them, within ``CHAINED_SHARE`` budgets."""
        members = self.goals.groups[group].parts
        placed = lambda b: not any(i in b.missing for i in members)  # noqa: E731
        estimate = strained(focused(self.goals, group), self.capacity)
        for rank in (fewest_steps, nearest(self.goals, group)):
            found = best_first(self.problem, self.moves, self.goals, build, estimate, placed, self.clock, budget,
                               chained=False, capacity=self.capacity, rank=rank)
            if found is not None:
                return found
        if not any(self.goals.parts[i].weight for i in members):
            return None
        goals = self.goals.of_group(self.problem, self.moves, group)
        start = replace(build, chain=goals.chains.gap([None] + [r.pose for r in build.robots if r.structure]))
        return best_first(self.problem, self.moves, goals, start, strained(focused(goals, group, True),
                          self.capacity), placed, self.clock, CHAINED_SHARE * budget, chained=False,
                          capacity=self.capacity)

    def push(self, stack: list[Level], at: int, group: int, found: Build) -> None:
        """``found`` (``group`` placed from ``stack[at]``) on top of ``stack[at]``, the levels above it dropped."""
        del stack[at + 1:]
        stack[at].tried.add(group)
        stack.append(self.level(found))

    def backjump(self, stack: list[Level], group: int) -> None:
        """Try ``group`` briefly at each earlier level, the latest first, within ``SUBGOAL_BUDGET`` in all;
        where it fits, push it there."""
        spent = 0
        for at in range(len(stack) - 2, -1, -1):
            if spent >= SUBGOAL_BUDGET:
                break
            if group in stack[at].tried:
                continue
            before = self.clock.explored
            found = self.place(stack[at].build, group, PROBE_BUDGET)
            spent += self.clock.explored - before
            if found is not None:
                self.push(stack, at, group, found)
                break


def search(problem: Problem, moves: Moves, goals: Goals, deadline: float | None,
           report: Callable[[str], None] | None = None, improve: bool = True,
           capacity: Capacity | None = None) -> Outcome:
    """The build order: goal groups one at a time first, then (when that fails) greedy best-first on the
    whole goal; then (``improve``) a search for a shorter plan, and a beam search priced in steps (``beam``;
    briefly without ``improve``); with a ``capacity``, every state within it. Raises NoPlanError when every
    build was tried, LimitError at the deadline before any plan."""
    clock = Clock(deadline, report, len(goals.parts), problem.robots + len(problem.transit))
    root = root_build(problem, goals)
    if root.reaches_goal(problem):
        return Outcome([], 0, 0)
    if not root.waiting and (not problem.open_apertures or not problem.robots):
        raise NoPlanError(f"assembly: no robot can move, so the goal cannot be reached: {_idle(problem)}")
    if capacity is not None and not capacity.holds(root):
        raise NoPlanError(f"assembly: the site as it stands is over capacity: {capacity.standing(root)}")
    found = None
    if len(goals.groups) > 1:
        found = serialized(problem, moves, goals, root, clock, True, capacity) or \
            serialized(problem, moves, goals, root, clock, False, capacity)
    if found is None:
        found = best_first(problem, moves, goals, root, strained(lambda b: heuristic(goals, b), capacity),
                           lambda b: not b.missing and b.reaches_goal(problem), clock, capacity=capacity,
                           rank=nearest(goals))
    if found is None:
        raise NoPlanError(_exhausted(problem, clock, capacity), proof=False)
    if improve:
        found = shorter(problem, moves, goals, root, found, clock, capacity) or found
    if not any(part.pose is not None for part in goals.parts):  # goal poses go in an order cheap builds break
        found = beam_shorter(problem, moves, goals, root, found, lambda b: heuristic(goals, b),
                             lambda b: shuts_a_goal_pose(problem, moves, goals, b), _beam_until(clock, improve),
                             capacity) or found
    return Outcome(found.plan(), found.delivered, clock.explored)


def _beam_until(clock: Clock, improve: bool) -> float:
    """When the beam search for a shorter plan stops: after ``BEAM_SHARE`` of the time searched so far, at least
    ``BEAM_MIN_SECONDS`` (without ``improve``, ``BEAM_FIRST_SECONDS``), never past the deadline."""
    now = time.monotonic()
    until = now + (max(BEAM_MIN_SECONDS, BEAM_SHARE * (now - clock.start)) if improve else BEAM_FIRST_SECONDS)
    return until if clock.deadline is None else min(until, clock.deadline)


def shorter(problem: Problem, moves: Moves, goals: Goals, root: Build, found: Build, clock: Clock,
            capacity: Capacity | None = None) -> Build | None:
    """A second search that counts plan steps too, bounded by the plan found and by a share of the
    expansions the first took; None when it finds nothing shorter in that effort or before the deadline."""
    estimate = strained(lambda b: heuristic(goals, b) + b.steps / STEPS_PER_ROBOT, capacity)
    try:
        return best_first(problem, moves, goals, root, estimate, lambda b: not b.missing and b.reaches_goal(problem),
                          clock, budget=max(SHORTER_MIN_BUDGET, clock.explored // SHORTER_SHARE), bound=found.steps,
                          capacity=capacity, explore=False)
    except LimitError:
        return None


def _exhausted(problem: Problem, clock: Clock, capacity: Capacity | None) -> str:
    """The line of a search that tried every build: within capacity, and why deliveries were refused."""
    if capacity is None or not capacity.refused:
        return (f"assembly: no plan that delivers one robot at a time{_from_site(problem)} "
                f"({clock.explored} structures explored); try --planner fd")
    refused = f"{capacity.refused} {'delivery' if capacity.refused == 1 else 'deliveries'}"
    return (f"assembly: no plan within capacity that delivers one robot at a time{_from_site(problem)} "
            f"({clock.explored} structures explored, {refused} refused as over capacity; the first, "
            f"{capacity.first})")


def _idle(problem: Problem) -> str:
    """Why no robot can move on a site where none is in transit."""
    if not problem.open_apertures:
        return "every aperture is closed and no robot is in transit"
    return "no robot waits outside and none is in transit"


def _from_site(problem: Problem) -> str:
    """' from the site as it stands (...)' when the problem starts from a site, else ''."""
    said = []
    if problem.transit:
        said.append(_count(len(problem.transit), "robot") + " in transit")
    if problem.failed:
        said.append(_count(len(problem.failed), "failed robot"))
    closed = len(problem.apertures) - len(problem.open_apertures)
    if closed:
        said.append(f"{closed} of {len(problem.apertures)} apertures closed")
    return f" from the site as it stands ({', '.join(said)})" if said else ""


def _count(n: int, what: str) -> str:
    return f"{n} {what}" + ("" if n == 1 else "s")

