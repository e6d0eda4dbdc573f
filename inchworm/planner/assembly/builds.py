"""The search's nodes: a structure as it stands between deliveries, and the structures one more makes.

A node is the set of robots that stand still (structure, and transit robots parked on a
goal). Its successors deliver one more robot: inserted at an aperture, carried along a
shortest transit path, then placed as structure or parked where the goal wants it. Each
node carries what the heuristic reads: the goal parts still missing, the distances from
what transit robots reach to every goal group, and the scaffold still needed
(``goals.Chains``). ``order`` searches over them.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from inchworm.model.geometry import Cell, Pose, pose_of
from inchworm.model.grounding import GroundAction
from inchworm.model.problem import Problem
from inchworm.planner.assembly.goals import FAR, Goals
from inchworm.planner.assembly.transit import Moves, Paths, placements, shortest_paths
from inchworm.model.state import Robot, State, initial_state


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
        return State(self.robots, ()).occupancy()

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


def root_build(problem: Problem, goals: Goals) -> Build:
    """The build before any delivery: the problem's initial structure."""
    state = initial_state(problem)
    robots = state.robots
    cells = set(state.occupancy()) | problem.anchors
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


def evaluated(problem: Problem, moves: Moves, goals: Goals, build: Build,
              chained: bool = True) -> tuple[Build, Options]:
    """The build with its exact frontier distances and (when ``chained``) scaffold length, and what it offers
    the next delivery."""
    options = Options.of(problem, moves, build)
    chain = placed_chain(goals, build, options) if chained else build.chain
    return replace(build, distances=frontier_distances(goals, options.paths.poses()), chain=chain), options
