"""The build order: a greedy best-first search over structures, one delivery per edge.

A node is the set of robots that stand still (structure, and transit robots parked on a
goal). Its successors deliver one more robot: inserted at an aperture, carried along a
shortest transit path, then placed as structure or parked where the goal wants it. The
heuristic counts the goal parts still missing and how far, in robot lengths, the nearest
connector is from each group of them (distance fields around obstacles).
"""

from __future__ import annotations

import heapq
import itertools
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from inchworm.errors import LimitError, NoPlanError
from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, pose_of
from inchworm.model.grounding import GroundAction
from inchworm.model.problem import Problem
from inchworm.planner.assembly.goals import FAR, Goals
from inchworm.planner.assembly.transit import Moves, placements, shortest_paths
from inchworm.simulator import Robot, State, goal_reached, initial_state

PROGRESS_EVERY = 1.0  # seconds between progress lines


@dataclass(frozen=True, eq=False)
class Build:
    """A structure as it stands between deliveries: a node of the build-order search."""

    robots: tuple[Robot, ...]  # the initial structure, then every delivered robot in order
    key: frozenset[tuple[Pose, bool]]
    steps: int  # plan steps so far
    delivered: int
    distances: tuple[int, ...]  # per goal group: the nearest connector's distance
    missing: frozenset[int]  # goal parts not yet satisfied
    parent: Build | None = field(default=None, repr=False)
    delivery: tuple[GroundAction, ...] = field(default=(), repr=False)

    def occupancy(self) -> dict[Cell, Robot]:
        return {cell: robot for robot in self.robots for cell in robot.cells}

    def plan(self) -> list[GroundAction]:
        deliveries: list[tuple[GroundAction, ...]] = []
        node: Build | None = self
        while node is not None:
            deliveries.append(node.delivery)
            node = node.parent
        return [action for delivery in reversed(deliveries) for action in delivery]


@dataclass(frozen=True)
class Outcome:
    actions: list[GroundAction]
    delivered: int
    explored: int


def heuristic(goals: Goals, build: Build) -> float:
    """Robots still needed, estimated: missing parts by weight, plus the gap to each group in robot lengths."""
    value = sum(goals.parts[i].weight for i in build.missing)
    groups = {goals.group_of[i] for i in build.missing}
    return value + sum(max(0, build.distances[g] - 1) / ROBOT_LENGTH for g in groups)


def robots_needed(goals: Goals, missing: frozenset[int]) -> int:
    """A lower bound on the deliveries still needed: disjoint poses, cells four to a robot, reach."""
    poses = sum(1 for i in missing if goals.parts[i].pose is not None)
    cells = sum(1 for i in missing if goals.parts[i].pose is None and goals.parts[i].weight)
    reach = any(goals.parts[i].pose is None and not goals.parts[i].weight for i in missing)
    return max(poses, math.ceil(cells / ROBOT_LENGTH), int(reach))


def _root(problem: Problem, goals: Goals) -> Build:
    robots = initial_state(problem).robots
    connectors = [c for r in robots for c in r.cells] + sorted(problem.anchors)
    distances = tuple(min(goals.distance(g, connectors), FAR) for g in range(len(goals.groups)))
    cells = set(connectors)
    poses = {r.pose for r in robots}
    missing = frozenset(i for i, p in enumerate(goals.parts) if not p.satisfied(cells, poses))
    return Build(robots, frozenset((r.pose, True) for r in robots), 0, 0, distances, missing)


def _blocks_goal(goals: Goals, missing: frozenset[int], pose: Pose) -> bool:
    """True when a robot at ``pose`` would overlap a missing goal pose it is not (structure never moves)."""
    cells = set(pose.cells())
    for i in missing:
        part = goals.parts[i]
        if part.pose is not None and part.pose != pose and not cells.isdisjoint(part.cells):
            return True
    return False


def _parks(goals: Goals, missing: frozenset[int], pose: Pose) -> bool:
    """A transit robot stays at ``pose`` only where that satisfies a missing goal part."""
    cells = set(pose.cells())
    return any(goals.parts[i].pose == pose if goals.parts[i].pose is not None
               else not goals.parts[i].cells.isdisjoint(cells) for i in missing)


def _child(goals: Goals, parent: Build, robot: Robot, delivery: tuple[GroundAction, ...]) -> Build:
    cells = robot.cells
    distances = tuple(min(d, goals.distance(g, cells)) for g, d in enumerate(parent.distances))
    pose = robot.pose
    missing = frozenset(i for i in parent.missing
                        if not goals.parts[i].satisfied(frozenset(cells), frozenset((pose,))))
    return Build(parent.robots + (robot,), parent.key | {(pose, robot.structure)}, parent.steps + len(delivery),
                 parent.delivered + 1, distances, missing, parent, delivery)


def successors(problem: Problem, moves: Moves, goals: Goals, build: Build) -> list[Build]:
    """Every structure one more delivery makes, the shortest delivery kept for each."""
    occupancy = build.occupancy()
    paths = shortest_paths(problem, moves, occupancy)
    name = f"d{build.delivered + 1}"
    best: dict[tuple[Pose, bool], Build] = {}

    def offer(robot: Robot, delivery: tuple[GroundAction, ...]) -> None:
        key = (robot.pose, robot.structure)
        known = best.get(key)
        if known is None or len(delivery) + build.steps < known.steps:
            best[key] = _child(goals, build, robot, delivery)

    for pose, action in placements(problem, moves, paths, occupancy):
        placed = pose_of(action.after)
        if not _blocks_goal(goals, build.missing, placed):
            path = tuple(paths.path(pose)) if pose is not None else ()
            offer(Robot(name, action.after, True), path + (action,))
    for pose in paths.poses():
        if _parks(goals, build.missing, pose) and not _blocks_goal(goals, build.missing, pose):
            offer(Robot(name, pose.cells(), False), tuple(paths.path(pose)))
    return list(best.values())


def search(problem: Problem, moves: Moves, goals: Goals, deadline: float | None,
           report: Callable[[str], None] | None = None) -> Outcome:
    """Greedy best-first over builds; raises NoPlanError when every build was tried, LimitError at the deadline."""
    start = time.monotonic()
    root = _root(problem, goals)
    if _done(problem, root):
        return Outcome([], 0, 0)
    tie = itertools.count()
    frontier: list[tuple[float, int, int, Build]] = [(heuristic(goals, root), 0, next(tie), root)]
    seen: dict[frozenset, int] = {root.key: 0}
    explored = 0
    best = root
    last_report = start
    while frontier:
        _, _, _, build = heapq.heappop(frontier)
        if seen.get(build.key, -1) < build.steps:
            continue
        explored += 1
        now = time.monotonic()
        if deadline is not None and now > deadline:
            raise LimitError(f"assembly: the time limit struck after {explored} structures explored "
                             f"({now - start:.1f} s)")
        if report is not None and now - last_report >= PROGRESS_EVERY:
            last_report = now
            report(f"assembly: {best.delivered} placements in the best structure, {explored} structures explored, "
                   f"{now - start:.0f} s")
        if build.delivered >= problem.robots:
            continue
        for child in successors(problem, moves, goals, build):
            if child.delivered + robots_needed(goals, child.missing) > problem.robots:
                continue
            if not child.missing and _done(problem, child):
                return Outcome(child.plan(), child.delivered, explored)
            if seen.get(child.key, math.inf) <= child.steps:
                continue
            seen[child.key] = child.steps
            h = heuristic(goals, child)
            if h < heuristic(goals, best):
                best = child
            heapq.heappush(frontier, (h, child.steps, next(tie), child))
    raise NoPlanError(f"assembly: no plan that delivers one robot at a time ({explored} structures explored); "
                      "try --planner fd")


def _done(problem: Problem, build: Build) -> bool:
    return goal_reached(problem, State(build.robots, ()))


def stderr_report(line: str) -> None:
    print(line, file=sys.stderr, flush=True)
