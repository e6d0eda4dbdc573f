"""The build order: a greedy best-first search over structures, one delivery per edge.

A node is the set of robots that stand still (structure, and transit robots parked on a
goal). Its successors deliver one more robot: inserted at an aperture, carried along a
shortest transit path, then placed as structure or parked where the goal wants it. The
heuristic counts the goal parts still missing and the scaffold still needed to the nearest
of them: the larger of the gap from what transit robots reach (distance fields around
obstacles) and the scaffold chain behind the goal. Goal groups are placed one at a time
first (``serialized``); the whole-goal search follows when that fails, and a second search
that counts steps then looks for a shorter plan. See docs/assembly.md.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from inchworm.errors import LimitError, NoPlanError
from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, pose_of
from inchworm.model.grounding import GroundAction
from inchworm.model.problem import Problem
from inchworm.planner.assembly.goals import FAR, Goals
from inchworm.planner.assembly.transit import Moves, Paths, placements, shortest_paths
from inchworm.simulator import Robot, State, goal_reached, initial_state

PROGRESS_EVERY = 1.0  # seconds between progress lines
SUBGOAL_BUDGET = 150  # structures a focused search on one goal group may expand
SUBGOAL_CHOICES = 3  # goal groups tried after each placement before the serialized search goes back
PROBE_BUDGET = 30  # expansions for a failed goal group at each earlier structure (a backjump), SUBGOAL_BUDGET in all
STEPS_PER_ROBOT = 4  # plan steps worth one robot in the search for a shorter plan
SHORTER_MIN_BUDGET = 100  # expansions the search for a shorter plan may always take
SHORTER_SHARE = 4  # the search for a shorter plan takes at most 1/this of the expansions the first took
OTHER_GAPS = 0.02  # weight of the gaps to every missing part, beside the nearest one


@dataclass(frozen=True)
class Delivery:
    """One robot's trip: its transit moves (the insertion first), then ``last`` (None: it parks)."""

    trip: tuple[GroundAction, ...] = ()
    last: GroundAction | None = None

    @staticmethod
    def along(paths: Paths, pose: Pose | None, last: GroundAction | None = None) -> Delivery:
        """The trip to ``pose`` (None: placed straight from outside); the paths themselves are not kept."""
        return Delivery(tuple(paths.path(pose)) if pose is not None else (), last)

    @property
    def length(self) -> int:
        return len(self.trip) + (self.last is not None)

    def actions(self) -> tuple[GroundAction, ...]:
        return self.trip + ((self.last,) if self.last is not None else ())


@dataclass(frozen=True, eq=False)
class Build:
    """A structure as it stands between deliveries: a node of the build-order search."""

    robots: tuple[Robot, ...]  # the initial structure, then every delivered robot in order
    key: frozenset[tuple[Pose, bool]]
    steps: int  # plan steps so far
    delivered: int
    distances: tuple[int, ...]  # per goal group: from the nearest cell a transit robot can reach
    missing: frozenset[int]  # goal parts not yet satisfied
    chain: int  # scaffold robots still to place before a goal part can be (goals.Chains)
    parent: Build | None = field(default=None, repr=False)
    delivery: Delivery = field(default=Delivery(), repr=False)

    def occupancy(self) -> dict[Cell, Robot]:
        return {cell: robot for robot in self.robots for cell in robot.cells}

    def plan(self) -> list[GroundAction]:
        deliveries: list[Delivery] = []
        node: Build | None = self
        while node is not None:
            deliveries.append(node.delivery)
            node = node.parent
        return [action for delivery in reversed(deliveries) for action in delivery.actions()]


@dataclass(frozen=True)
class Options:
    """What one more delivery can do from a build: its transit paths and every placement along them."""

    problem: Problem
    moves: Moves
    occupancy: dict[Cell, Robot]
    paths: Paths

    @staticmethod
    def of(problem: Problem, moves: Moves, build: Build) -> Options:
        occupancy = build.occupancy()
        return Options(problem, moves, occupancy, shortest_paths(problem, moves, occupancy))

    @cached_property
    def placements(self) -> tuple[tuple[Pose | None, GroundAction], ...]:
        """(the pose it is made from, the action), computed when first asked for."""
        return tuple(placements(self.problem, self.moves, self.paths, self.occupancy))


@dataclass(frozen=True)
class Outcome:
    actions: list[GroundAction]
    delivered: int
    explored: int


def heuristic(goals: Goals, build: Build) -> float:
    """Robots still needed, estimated: the missing parts by weight, the scaffold to the nearest of them.

    Gaps are in robot lengths; once there, the goal's own robots carry the next ones, so the
    other gaps count only a little (they still tell nearer from farther).
    """
    value = sum(goals.parts[i].weight for i in build.missing)
    gaps = [max(0, build.distances[g] - 1) / ROBOT_LENGTH for g in {goals.group_of[i] for i in build.missing}]
    nearest = min(gaps, default=0.0)
    if goals.chains is not None and build.missing:
        nearest = max(nearest, build.chain)
    return value + nearest + OTHER_GAPS * sum(gaps)


def robots_needed(goals: Goals, missing: frozenset[int]) -> int:
    """A lower bound on the deliveries still needed: disjoint poses, cells four to a robot, reach."""
    poses = sum(1 for i in missing if goals.parts[i].pose is not None)
    cells = sum(1 for i in missing if goals.parts[i].pose is None and goals.parts[i].weight)
    reach = any(goals.parts[i].pose is None and not goals.parts[i].weight for i in missing)
    return max(poses, math.ceil(cells / ROBOT_LENGTH), int(reach))


def frontier_distances(goals: Goals, poses: Iterable[Pose], known: tuple[int, ...] | None = None) -> tuple[int, ...]:
    """Per goal group, the distance from the nearest cell of ``poses`` (or ``known``, when nearer)."""
    cells = np.array([c for pose in poses for c in pose.cells()], dtype=np.int64).reshape(-1, 3)
    found = []
    for g, group in enumerate(goals.groups):
        d = int(group.field[cells[:, 0], cells[:, 1], cells[:, 2]].min()) if len(cells) else FAR
        found.append(d if known is None else min(d, known[g]))
    return tuple(found)


def placed_chain(goals: Goals, build: Build, options: Options) -> int:
    """The scaffold still needed, one placement looked ahead: 0 when a delivery now can satisfy a missing
    part, else one more than the shortest chain behind a robot that a delivery now can place."""
    if goals.chains is None:
        return 0
    wanted = Wanted.of(goals, build.missing)
    best = FAR
    for _, action in options.placements:
        pose = pose_of(action.after)
        if wanted.blocks(pose):
            continue
        if wanted.parked(pose):
            return 0
        best = min(best, 1 + goals.chains.gap([pose]))
    if any(wanted.parked(pose) for pose in options.paths.poses()):
        return 0
    return best


def _root(problem: Problem, goals: Goals) -> Build:
    robots = initial_state(problem).robots
    cells = {c for r in robots for c in r.cells} | problem.anchors
    poses = {r.pose for r in robots}
    missing = frozenset(i for i, p in enumerate(goals.parts) if not p.satisfied(cells, poses))
    far = tuple(FAR for _ in goals.groups)
    chain = goals.chains.gap([None] + [r.pose for r in robots]) if goals.chains is not None else 0
    return Build(robots, frozenset((r.pose, True) for r in robots), 0, 0, far, missing, chain)


@dataclass(frozen=True)
class Wanted:
    """A build's missing goal parts as lookups: what a robot at a pose satisfies, and what it would block."""

    cells: frozenset[Cell]  # where a connector satisfies a missing cell or reach part
    poses: frozenset[Pose]  # missing goal poses
    covering: dict[Cell, frozenset[Pose]]  # the missing goal poses over each cell

    @staticmethod
    def of(goals: Goals, missing: frozenset[int]) -> Wanted:
        cells: set[Cell] = set()
        covering: dict[Cell, set[Pose]] = {}
        for i in missing:
            part = goals.parts[i]
            if part.pose is None:
                cells.update(part.cells)
            else:
                for cell in part.cells:
                    covering.setdefault(cell, set()).add(part.pose)
        return Wanted(frozenset(cells), frozenset(p for ps in covering.values() for p in ps),
                      {c: frozenset(ps) for c, ps in covering.items()})

    def parked(self, pose: Pose) -> bool:
        """True when a robot at ``pose`` satisfies a missing part (a transit robot stays only where it does)."""
        return pose in self.poses or any(c in self.cells for c in pose.cells())

    def blocks(self, pose: Pose) -> bool:
        """True when a robot at ``pose`` would overlap a missing goal pose it is not (structure never moves)."""
        return any(c in self.covering and self.covering[c] != {pose} for c in pose.cells())


def _child(goals: Goals, parent: Build, robot: Robot, delivery: Delivery,
           distances: tuple[int, ...], chain: int) -> Build:
    pose = robot.pose
    cells = frozenset(robot.cells)
    missing = frozenset(i for i in parent.missing if not goals.parts[i].satisfied(cells, frozenset((pose,))))
    return Build(parent.robots + (robot,), parent.key | {(pose, robot.structure)}, parent.steps + delivery.length,
                 parent.delivered + 1, distances, missing, chain, parent, delivery)


def _estimate(moves: Moves, goals: Goals, build: Build, robot: Robot) -> tuple[tuple[int, ...], int]:
    """The frontier distances and the scaffold once ``robot`` stands, guessed before its paths are: the
    parent's, or one move short of the robot's own cells where that is nearer (the exact values come when
    the build is taken from the queue).

    FAR when it blocks every aperture (no robot could enter again).
    """
    cells = set(robot.cells)
    if all(not cells.isdisjoint(a.after + a.free) for a in moves.insertions):
        return tuple(FAR for _ in goals.groups), FAR
    if not robot.structure:
        return build.distances, build.chain
    near = frontier_distances(goals, [robot.pose])
    chain = build.chain if goals.chains is None else min(build.chain, goals.chains.gap([robot.pose]))
    return tuple(min(d, max(0, n - 1)) for d, n in zip(build.distances, near)), chain


def successors(moves: Moves, goals: Goals, build: Build, options: Options) -> list[Build]:
    """Every structure one more delivery makes, the shortest delivery kept for each."""
    name = f"d{build.delivered + 1}"
    best: dict[tuple[Pose, bool], tuple[Robot, Pose | None, GroundAction | None, int]] = {}
    paths = options.paths
    wanted = Wanted.of(goals, build.missing)

    def offer(robot: Robot, pose: Pose | None, last: GroundAction | None) -> None:
        key = (robot.pose, robot.structure)
        length = (paths.depth[pose] if pose is not None else 0) + (last is not None)
        known = best.get(key)
        if known is None or length < known[3]:
            best[key] = (robot, pose, last, length)

    for pose, action in options.placements:
        if not wanted.blocks(pose_of(action.after)):
            offer(Robot(name, action.after, True), pose, action)
    for pose in paths.poses():
        if wanted.parked(pose) and not wanted.blocks(pose):
            offer(Robot(name, pose.cells(), False), pose, None)
    return [_child(goals, build, robot, Delivery.along(paths, pose, last),
                   *_estimate(moves, goals, build, robot))
            for robot, pose, last, _ in best.values()]


@dataclass
class Clock:
    """The search's wall-clock budget and its progress lines."""

    deadline: float | None
    report: Callable[[str], None] | None
    start: float = field(default_factory=time.monotonic)
    explored: int = 0
    placed: int = 0  # robots in the best structure so far
    last_report: float = field(default_factory=time.monotonic)

    def tick(self, build: Build) -> None:
        self.explored += 1
        now = time.monotonic()
        if self.deadline is not None and now > self.deadline:
            raise LimitError(f"assembly: the time limit struck after {self.explored} structures explored "
                             f"({now - self.start:.1f} s)")
        if self.report is not None and now - self.last_report >= PROGRESS_EVERY:
            self.last_report = now
            self.report(f"{self.placed} robots placed in the best structure, {self.explored} structures explored")


def evaluated(problem: Problem, moves: Moves, goals: Goals, build: Build,
              chained: bool = True) -> tuple[Build, Options]:
    """The build with its exact frontier distances and (when ``chained``) scaffold length, and what it offers
    the next delivery."""
    options = Options.of(problem, moves, build)
    chain = placed_chain(goals, build, options) if chained else build.chain
    return replace(build, distances=frontier_distances(goals, options.paths.poses()), chain=chain), options


Estimate = Callable[[Build], float]


def best_first(problem: Problem, moves: Moves, goals: Goals, start: Build, estimate: Estimate,
               reached: Callable[[Build], bool], clock: Clock, budget: int | None = None,
               bound: int | None = None, chained: bool = True) -> Build | None:
    """Greedy best-first from ``start`` until a build ``reached`` accepts; None when exhausted or over ``budget``.
    With a ``bound``, builds of that many steps or more are left out; ``chained`` says whether ``estimate``
    reads the scaffold chain (it costs every placement of each build evaluated).

    Children are queued under an estimate of their heuristic; a build's transit paths are
    computed exactly when it is first taken from the queue, and it goes back when the exact
    value is worse than the estimate. Queued builds keep no paths (at GS 30-60 a thousand of
    them passed 1 GiB); one that comes out again has them computed again.
    """
    tie = itertools.count()
    frontier: list[tuple[float, int, int, Build, bool]] = [(0.0, 0, next(tie), start, False)]  # True: h is exact
    seen: dict[frozenset, int] = {start.key: start.steps}
    expanded = 0
    while frontier:
        h, _, _, build, exact = heapq.heappop(frontier)
        if seen.get(build.key, -1) < build.steps:
            continue
        if exact:
            options = Options.of(problem, moves, build)
        else:
            build, options = evaluated(problem, moves, goals, build, chained)
            value = estimate(build)
            if value > h + 1e-9:
                heapq.heappush(frontier, (value, build.steps, next(tie), build, True))
                continue
        clock.tick(build)
        clock.placed = max(clock.placed, build.delivered)
        expanded += 1
        if (budget is not None and expanded > budget) or build.delivered >= problem.robots:
            if budget is not None and expanded > budget:
                return None
            continue
        children = [c for c in successors(moves, goals, build, options)
                    if c.delivered + robots_needed(goals, c.missing) <= problem.robots
                    and (bound is None or c.steps < bound)]
        done = [c for c in children if reached(c)]
        if done:
            return min(done, key=lambda c: c.steps)
        for child in children:
            if seen.get(child.key, math.inf) <= child.steps:
                continue
            seen[child.key] = child.steps
            heapq.heappush(frontier, (estimate(child), child.steps, next(tie), child, False))
    return None


def focused(goals: Goals, group: int) -> Estimate:
    """The heuristic of one goal group alone: its missing parts and the gap to them."""
    members = goals.groups[group].parts

    def estimate(build: Build) -> float:
        missing = [i for i in members if i in build.missing]
        if not missing:
            return 0.0
        return sum(goals.parts[i].weight for i in missing) + max(0, build.distances[group] - 1) / ROBOT_LENGTH
    return estimate


def serialized(problem: Problem, moves: Moves, goals: Goals, root: Build, clock: Clock,
               bottom_up: bool) -> Build | None:
    """Goal groups one after another, each by a short focused search, backtracking when one cannot be.

    The next group is the lowest (when ``bottom_up``: structures stand on what is below
    them), then the nearest to what transit robots can reach. At most ``SUBGOAL_CHOICES``
    groups are tried after each placement before going back; None when all fail. A group
    that cannot be placed is usually cut off by an earlier placement (a post across the
    rail to the next cube), so it is first tried, briefly, at each earlier structure from
    the latest back: where it fits, the search jumps back there and places it first.
    """
    def options(build: Build) -> list[int]:
        level = (lambda g: goals.groups[g].floor) if bottom_up else (lambda g: 0)
        groups = sorted({goals.group_of[i] for i in build.missing}, key=lambda g: (level(g), build.distances[g]))
        return groups[:SUBGOAL_CHOICES]

    def place(build: Build, group: int, budget: int = SUBGOAL_BUDGET) -> Build | None:
        members = goals.groups[group].parts
        return best_first(problem, moves, goals, build, focused(goals, group),
                          lambda b: not any(i in b.missing for i in members), clock, budget, chained=False)

    def push(level: int, group: int, found: Build) -> None:
        del stack[level + 1:]
        stack[level][2].add(group)
        found, _ = evaluated(problem, moves, goals, found, False)
        stack.append((found, options(found), set()))

    root, _ = evaluated(problem, moves, goals, root, False)
    stack: list[tuple[Build, list[int], set[int]]] = [(root, options(root), set())]  # build, to try, tried
    while stack:
        build, untried, tried = stack[-1]
        if not build.missing:
            return build if _done(problem, build) else None
        if not untried:
            stack.pop()
            continue
        group = untried.pop(0)
        if group in tried:
            continue
        found = place(build, group)
        if found is not None:
            push(len(stack) - 1, group, found)
            continue
        tried.add(group)
        spent = 0
        for level in range(len(stack) - 2, -1, -1):
            if spent >= SUBGOAL_BUDGET:
                break
            if group in stack[level][2]:
                continue
            before = clock.explored
            found = place(stack[level][0], group, PROBE_BUDGET)
            spent += clock.explored - before
            if found is not None:
                push(level, group, found)
                break
    return None


def search(problem: Problem, moves: Moves, goals: Goals, deadline: float | None,
           report: Callable[[str], None] | None = None) -> Outcome:
    """The build order: goal groups one at a time first, then (when that fails) greedy best-first on the
    whole goal; then a search for a shorter plan. Raises NoPlanError when every build was tried,
    LimitError at the deadline before any plan."""
    clock = Clock(deadline, report)
    root = _root(problem, goals)
    if _done(problem, root):
        return Outcome([], 0, 0)
    found = None
    if len(goals.groups) > 1:
        found = serialized(problem, moves, goals, root, clock, True) or \
            serialized(problem, moves, goals, root, clock, False)
    if found is None:
        found = best_first(problem, moves, goals, root, lambda b: heuristic(goals, b),
                           lambda b: not b.missing and _done(problem, b), clock)
    if found is None:
        raise NoPlanError(f"assembly: no plan that delivers one robot at a time ({clock.explored} structures "
                          "explored); try --planner fd", proof=False)
    found = shorter(problem, moves, goals, root, found, clock) or found
    return Outcome(found.plan(), found.delivered, clock.explored)


def shorter(problem: Problem, moves: Moves, goals: Goals, root: Build, found: Build, clock: Clock) -> Build | None:
    """A second search that counts plan steps too, bounded by the plan found and by a share of the
    expansions the first took; None when it finds nothing shorter in that effort or before the deadline."""
    estimate = lambda b: heuristic(goals, b) + b.steps / STEPS_PER_ROBOT  # noqa: E731
    try:
        return best_first(problem, moves, goals, root, estimate, lambda b: not b.missing and _done(problem, b),
                          clock, budget=max(SHORTER_MIN_BUDGET, clock.explored // SHORTER_SHARE), bound=found.steps)
    except LimitError:
        return None


def _done(problem: Problem, build: Build) -> bool:
    return goal_reached(problem, State(build.robots, ()))

