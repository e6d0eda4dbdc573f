"""The search's nodes: a structure as it stands between deliveries, and the structures one more makes.

A node is the set of robots that stand still (structure, transit robots parked on a
goal, and the site's robots in transit that have not moved yet: they ``wait``). Its
successors deliver one more robot: inserted at an aperture, or a waiting robot from where
it lies, carried along a shortest transit path, then placed as structure or parked where
the goal wants it. Each node carries what the heuristic reads: the goal parts still
missing, the distances from what transit robots reach to every goal group, and the
scaffold still needed (``goals.Chains``). ``order`` searches over them.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from inchworm.model.geometry import Cell, Pose
from inchworm.model.grounding import GroundAction
from inchworm.model.problem import Problem
from inchworm.planner.assembly.goals import FAR, Goals
from inchworm.planner.assembly.transit import Moves, Paths, paths_from, placements, shortest_paths
from inchworm.model.state import Robot, State, goal_reached, initial_state


Key = int  # the standing robots, hashed: ``standing`` of each, summed by exclusive or (``key_of``)
MASK = (1 << 64) - 1
_KIND = {True: 1, False: 0, None: 2}  # structure, parked in transit, waiting in transit


def _mixed(value: int) -> int:
    """A 64-bit value mixed so that every input bit moves half of the output bits (splitmix64's finaliser)."""
    value = (value ^ (value >> 30)) * 0xBF58476D1CE4E5B9 & MASK
    value = (value ^ (value >> 27)) * 0x94D049BB133111EB & MASK
    return value ^ (value >> 31)


def standing(pose: Pose, structure: bool | None) -> Key:
    """One standing robot's share of a build's key (None: a robot waiting in transit), 128 bits.

    Keys are Zobrist hashes: a child's is its parent's with one share added (or swapped), so a build holds
    one number where a set of its robots took a hash table of them (half a build's memory at GS 30-60).
    Two distinct builds share a key with odds of 2^-128 a pair: at worst one build is taken for another
    already seen and left out, which could cost a plan, never admit a wrong one (every plan is replayed)."""
    base = hash((pose.origin, pose.axis, _KIND[structure])) & MASK  # hash(None) is its address before 3.12
    return _mixed(base) << 64 | _mixed(base ^ 0x5851F42D4C957F2D)


def key_of(robots: Iterable[tuple[Pose, bool | None]]) -> Key:
    key = 0
    for pose, structure in robots:
        key ^= standing(pose, structure)
    return key


@dataclass(frozen=True, slots=True)
class Delivery:
    """One robot's trip: its transit moves (the insertion first, unless it was waiting), then ``last``
    (None: it parks)."""

    trip: tuple[GroundAction, ...] = ()
    last: GroundAction | None = None
    waited: Robot | None = None  # the waiting robot it moves; None: a robot from outside

    @staticmethod
    def along(paths: Paths, pose: Pose | None, last: GroundAction | None = None,
              waited: Robot | None = None) -> Delivery:
        """The trip to ``pose`` (None: placed straight from outside); the paths themselves are not kept."""
        return Delivery(tuple(paths.path(pose)) if pose is not None else (), last, waited)

    @property
    def length(self) -> int:
        return len(self.trip) + (self.last is not None)

    def actions(self) -> tuple[GroundAction, ...]:
        return self.trip + ((self.last,) if self.last is not None else ())


@dataclass(frozen=True, eq=False, slots=True)
class Build:
    """A structure as it stands between deliveries: a node of the build-order search."""

    robots: tuple[Robot, ...]  # the site (structure, robots in transit), then every delivered robot in order
    key: Key
    steps: int  # plan steps so far
    delivered: int
    distances: tuple[int, ...]  # per goal group: from the nearest cell a transit robot can reach
    missing: frozenset[int]  # goal parts not yet satisfied
    chain: int  # scaffold robots still to place before a goal part can be (goals.Chains)
    parent: Build | None = field(default=None, repr=False)
    delivery: Delivery = field(default=Delivery(), repr=False)
    waiting: tuple[Robot, ...] = ()  # the site's robots in transit that have not moved (they are in ``robots``)
    inserted: int = 0  # robots delivered from outside

    def can_deliver(self, problem: Problem) -> bool:
        """True while a robot waits outside or in transit on the lattice."""
        return self.inserted < problem.robots or bool(self.waiting)

    def occupancy(self) -> dict[Cell, Robot]:
        return State(self.robots, ()).occupancy()

    def reaches_goal(self, problem: Problem) -> bool:
        return goal_reached(problem, State(self.robots, ()))

    def plan(self) -> list[GroundAction]:
        deliveries: list[Delivery] = []
        node: Build | None = self
        while node is not None:
            deliveries.append(node.delivery)
            node = node.parent
        return [action for delivery in reversed(deliveries) for action in delivery.actions()]


@dataclass(frozen=True)
class Source:
    """Where one more delivery's robot starts, and its transit paths: outside, or a waiting robot's pose."""

    waited: Robot | None  # None: a robot from outside
    occupancy: dict[Cell, Robot]  # the robots that stand still while it travels
    paths: Paths


@dataclass(frozen=True)
class Options:
    """What one more delivery can do from a build: the transit paths from each source and every placement
    along them."""

    problem: Problem
    moves: Moves
    occupancy: dict[Cell, Robot]
    sources: tuple[Source, ...]

    @staticmethod
    def of(problem: Problem, moves: Moves, build: Build) -> Options:
        occupancy = build.occupancy()
        sources = [Source(None, occupancy, shortest_paths(problem, moves, occupancy))] \
            if build.inserted < problem.robots else []
        for robot in build.waiting:
            others = {c: r for c, r in occupancy.items() if r is not robot}
            sources.append(Source(robot, others, paths_from(problem, moves, others, robot.pose)))
        return Options(problem, moves, occupancy, tuple(sources))

    def poses(self) -> Iterator[Pose]:
        """Every pose a robot of some source can reach, the sources in turn."""
        return (pose for source in self.sources for pose in source.paths.poses())

    @cached_property
    def placements(self) -> tuple[tuple[Source, Pose | None, GroundAction], ...]:
        """(the source, the pose it is made from, the action), computed when first asked for."""
        return tuple((source, pose, action) for source in self.sources
                     for pose, action in placements(self.problem, self.moves, source.paths, source.occupancy))


def frontier_distances(goals: Goals, poses: Iterable[Pose], known: tuple[int, ...] | None = None) -> tuple[int, ...]:
    """Per goal group, the distance from the nearest cell of ``poses`` (or ``known``, when nearer)."""
    cells = np.array([c for pose in poses for c in pose.cells()], dtype=np.int64).reshape(1, -1, 3)
    found = goals.nearest(cells)[:, 0].tolist() if cells.shape[1] else [FAR] * len(goals.groups)
    return tuple(found) if known is None else tuple(map(min, found, known))


def placed_chain(goals: Goals, build: Build, options: Options) -> int:
    """The scaffold still needed, one placement looked ahead: 0 when a delivery now can satisfy a missing
    part, else one more than the shortest chain behind a robot that a delivery now can place."""
    if goals.chains is None:
        return 0
    wanted = Wanted.of(goals, build.missing)
    best = FAR
    for _, _, action in options.placements:
        pose = action.after_pose
        if wanted.blocks(pose):
            continue
        if wanted.parked(pose):
            return 0
        best = min(best, 1 + goals.chains.gap([pose]))
    if any(wanted.parked(pose) for pose in options.poses()):
        return 0
    return best


def unsatisfied(problem: Problem, goals: Goals, robots: Iterable[Robot]) -> frozenset[int]:
    """The goal parts ``robots`` do not satisfy."""
    robots = tuple(robots)
    cells = {c for r in robots for c in r.cells} | problem.anchors
    poses = {r.pose for r in robots}
    return frozenset(i for i, p in enumerate(goals.parts) if not p.satisfied(cells, poses))


def root_build(problem: Problem, goals: Goals) -> Build:
    """The build before any delivery: the site as it stands (structure, and robots in transit waiting)."""
    robots = initial_state(problem).robots
    far = tuple(FAR for _ in goals.groups)
    chain = goals.chains.gap([None] + [r.pose for r in robots if r.structure]) if goals.chains is not None else 0
    waiting = tuple(r for r in robots if not r.structure)
    key = key_of((r.pose, True if r.structure else None) for r in robots)
    return Build(robots, key, 0, 0, far, unsatisfied(problem, goals, robots), chain, waiting=waiting)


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
        return pose in self.poses or (bool(self.cells) and any(c in self.cells for c in pose.cells()))

    def blocks(self, pose: Pose) -> bool:
        """True when a robot at ``pose`` would overlap a missing goal pose it is not (structure never moves)."""
        return any(c in self.covering and self.covering[c] != {pose} for c in pose.cells())


def _child(problem: Problem, goals: Goals, parent: Build, robot: Robot, delivery: Delivery,
           distances: tuple[int, ...], chain: int) -> Build:
    pose = robot.pose
    waited = delivery.waited
    if waited is None:
        cells = frozenset(robot.cells)
        missing = frozenset(i for i in parent.missing if not goals.parts[i].satisfied(cells, frozenset((pose,))))
        missing = parent.missing if len(missing) == len(parent.missing) else missing  # the parent's, shared
        return Build(parent.robots + (robot,), parent.key ^ standing(pose, robot.structure),
                     parent.steps + delivery.length, parent.delivered + 1, distances, missing, chain, parent,
                     delivery, parent.waiting, parent.inserted + 1)
    robots = tuple(r for r in parent.robots if r is not waited) + (robot,)
    return Build(robots, parent.key ^ standing(waited.pose, None) ^ standing(pose, robot.structure),
                 parent.steps + delivery.length, parent.delivered + 1, distances,
                 unsatisfied(problem, goals, robots), chain, parent, delivery,
                 tuple(r for r in parent.waiting if r is not waited), parent.inserted)


def _estimates(moves: Moves, goals: Goals, build: Build, robots: list[Robot], deliveries: list[Delivery]
               ) -> list[tuple[tuple[int, ...], int]]:
    """The frontier distances and the scaffold once each of ``robots`` stands, guessed before its paths are: the
    parent's, or one move short of a structure robot's own cells where that is nearer (the exact values come
    when the build is taken from the queue); the distances of every robot are read in one index.

    FAR when a robot blocks every aperture and no other robot waits in transit (no robot could move again).
    """
    placed = [k for k, robot in enumerate(robots) if robot.structure]
    near: list[list[int]] = []
    if placed:
        cells = np.array([robots[k].cells for k in placed], dtype=np.int64)
        parent = np.array(build.distances, dtype=np.int64)[:, None]
        near = np.minimum(parent, np.maximum(0, goals.nearest(cells) - 1)).T.tolist()
    by_robot = dict(zip(placed, near))
    blocking = moves.footprints
    far = tuple(FAR for _ in goals.groups), FAR
    found = []
    for k, (robot, delivery) in enumerate(zip(robots, deliveries)):
        if blocking and all(not footprint.isdisjoint(robot.cells) for footprint in blocking) and \
                not any(r is not delivery.waited for r in build.waiting):
            found.append(far)
        elif not robot.structure:
            found.append((build.distances, build.chain))
        else:
            chain = build.chain if goals.chains is None else min(build.chain, goals.chains.gap([robot.pose]))
            found.append((tuple(by_robot[k]), chain))
    return found


def successors(problem: Problem, moves: Moves, goals: Goals, build: Build, options: Options) -> list[Build]:
    """Every structure one more delivery makes, from each source, the shortest delivery kept for each."""
    number = build.delivered + 1
    best: dict[tuple[str | None, Pose, bool], tuple[Robot, Source, Pose | None, GroundAction | None, int]] = {}
    wanted = Wanted.of(goals, build.missing)

    def offer(source: Source, robot: Robot, pose: Pose | None, last: GroundAction | None) -> None:
        key = (None if source.waited is None else source.waited.name, robot.pose, robot.structure)
        length = (source.paths.depth[pose] if pose is not None else 0) + (last is not None)
        known = best.get(key)
        if known is None or length < known[4]:
            best[key] = (robot, source, pose, last, length)

    delivered = f"d{number}"

    def name(source: Source) -> str:
        return delivered if source.waited is None else source.waited.name

    for source, pose, action in options.placements:
        if not wanted.blocks(action.after_pose):
            offer(source, Robot(name(source), action.after, True), pose, action)
    for source in options.sources:
        for pose in source.paths.poses():
            if pose != source.paths.start and wanted.parked(pose) and not wanted.blocks(pose):
                offer(source, Robot(name(source), pose.cells(), False), pose, None)
    robots = [robot for robot, *_ in best.values()]
    deliveries = [Delivery.along(source.paths, pose, last, source.waited) for _, source, pose, last, _ in best.values()]
    return [_child(problem, goals, build, robot, delivery, *estimate) for robot, delivery, estimate
            in zip(robots, deliveries, _estimates(moves, goals, build, robots, deliveries))]


def evaluated(problem: Problem, moves: Moves, goals: Goals, build: Build,
              chained: bool = True) -> tuple[Build, Options]:
    """The build with its exact frontier distances and (when ``chained``) scaffold length, and what it offers
    the next delivery."""
    options = Options.of(problem, moves, build)
    chain = placed_chain(goals, build, options) if chained else build.chain
    return replace(build, distances=frontier_distances(goals, options.poses()), chain=chain), options
