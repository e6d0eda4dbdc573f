"""Robot paths: one robot in transit over a structure that stands still.

The transit graph of a structure has a node per pose a transit robot may lie at and an
edge per ground transit action whose local preconditions hold there. Insertions at the
apertures are its sources (checked by the simulator's ``local_failure``), so a breadth-first
search gives every pose's shortest path from outside; a robot already in transit on the site
is searched from its own pose instead, over the structure without its own cells.

The moves out of a whole layer of that search, and the placements from every pose reached,
are checked at once on a flat copy of the grid (``Lattice``): each cell holds three bits (it
may be entered, it is supported, it holds a connector), and each schema's cells, read from
the grounding (the one semantics), are offsets into it that ask for one bit each. These are
``local_failure``'s rules, cell for cell; ``tests/test_semantics.py`` checks that the two agree.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, field

import numpy as np

from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, pose_of
from inchworm.model.grounding import GroundAction, Schema, WorldMasks, ground
from inchworm.model.problem import Problem
from inchworm.model.state import Robot, State, Step, local_failure

_WAITING = State((), ("next",))  # what an insertion's check needs: a robot waiting outside
MOVER = "mover"
ENTER, GRIP, HOLD = 1, 2, 4  # a cell's bits: it may be entered (free), it is supported, it holds a connector


@dataclass(frozen=True)
class Moves:
    """A task's ground moves by role: insertions where they fit, the others by the axis of the mover's pose."""

    insertions: tuple[GroundAction, ...]
    transit: tuple[tuple[Schema, ...], tuple[Schema, ...], tuple[Schema, ...]]
    placements: tuple[tuple[Schema, ...], tuple[Schema, ...], tuple[Schema, ...]]
    grounded: dict[tuple[int, Cell], GroundAction] = field(default_factory=dict, compare=False, repr=False)
    lattices: dict[tuple, Lattice] = field(default_factory=dict, compare=False, repr=False)
    footprints: tuple[frozenset[Cell], ...] = ()  # each insertion's cells and free ones: one robot on each shuts all

    def lattice(self, problem: Problem) -> Lattice:
        """``problem``'s grid, obstacles and rails as a flat lattice with these moves' tables, made once."""
        key = (problem.size, problem.obstacles, problem.apertures)
        found = self.lattices.get(key)
        if found is None:
            found = self.lattices[key] = Lattice.of(problem, self)
        return found

    def at(self, schema: Schema, origin: Cell) -> GroundAction:
        """``schema`` grounded at ``origin``, made once per search (its cells are computed on first use, then kept)."""
        key = (id(schema), origin)  # the schemas live as long as the moves that hold them
        action = self.grounded.get(key)
        if action is None:
            action = self.grounded[key] = GroundAction(schema, origin)
        return action

    @staticmethod
    def of(problem: Problem, schemas: tuple[Schema, ...]) -> Moves:
        inserting = tuple(s for s in schemas if s.draws_robot)
        insertions = tuple(ground(problem, inserting).actions()) if inserting else ()
        by_axis: dict[tuple[bool, int], list[Schema]] = {}
        for schema in schemas:
            if not schema.draws_robot:
                by_axis.setdefault((schema.becomes_structure, pose_of(schema.before).axis), []).append(schema)
        role = lambda structure: tuple(tuple(by_axis.get((structure, a), ())) for a in range(3))  # noqa: E731
        footprints = tuple(frozenset(a.after + a.free) for a in insertions)
        return Moves(insertions, role(False), role(True), footprints=footprints)


def applies(problem: Problem, action: GroundAction, occupancy: Mapping[Cell, Robot]) -> bool:
    return local_failure(problem, _WAITING, Step(action), occupancy) is None


@contextmanager
def lifted(occupancy: dict[Cell, Robot], robot: Robot | None) -> Iterator[dict[Cell, Robot]]:
    """``occupancy`` without ``robot`` (None: unchanged) for the block's duration, restored in its order."""
    if robot is None:
        yield occupancy
        return
    saved = dict(occupancy)
    for cell in robot.cells:
        del occupancy[cell]
    try:
        yield occupancy
    finally:
        occupancy.clear()
        occupancy.update(saved)


@contextmanager
def lying(occupancy: dict[Cell, Robot], robot: Robot) -> Iterator[dict[Cell, Robot]]:
    """``occupancy`` with ``robot`` added for the block's duration (its cells must be empty)."""
    for cell in robot.cells:
        occupancy[cell] = robot
    try:
        yield occupancy
    finally:
        for cell in robot.cells:
            del occupancy[cell]


def carrying(pose: Pose, occupancy: dict[Cell, Robot]) -> AbstractContextManager[dict[Cell, Robot]]:
    """``occupancy`` with a transit robot lying at ``pose``, for the block's duration."""
    return lying(occupancy, Robot(MOVER, pose.cells(), False))


@dataclass(frozen=True)
class Paths:
    """Shortest transit paths from outside (or from ``start``, a robot's pose): how each pose was first reached."""

    parent: dict[Pose, tuple[Pose | None, GroundAction]]  # an insertion's pose has no parent pose
    depth: dict[Pose, int]  # steps from outside, the insertion included (from ``start``: its moves)
    codes: np.ndarray = field(compare=False, repr=False)  # Lattice.codes of the robots that stand still
    start: Pose | None = None  # None: robots come from outside

    def poses(self) -> Iterator[Pose]:
        """Reachable poses, nearest first."""
        return iter(self.depth)

    def path(self, pose: Pose) -> list[GroundAction]:
        actions: list[GroundAction] = []
        current: Pose | None = pose
        while current is not None and current != self.start:
            previous, action = self.parent[current]
            actions.append(action)
            current = previous
        return actions[::-1]


def _explore(problem: Problem, moves: Moves, codes: np.ndarray, layer: list[Pose], depth: dict[Pose, int],
             parent: dict[Pose, tuple[Pose | None, GroundAction]]) -> None:
    """Breadth-first from ``layer`` over transit moves, a layer at a time, recording every pose reached in the
    order a first-in first-out search would (``codes``: ``Lattice.codes`` of the robots that stand still)."""
    lattice = moves.lattice(problem)
    while layer:
        following: list[Pose] = []
        for pose, schema, reached in lattice.applicable(codes, layer, lattice.transit):
            if reached not in depth:
                depth[reached] = depth[pose] + 1
                parent[reached] = (pose, moves.at(schema, pose.origin))
                following.append(reached)
        layer = following


def entries(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot]) -> list[GroundAction]:
    """The insertions that bring a transit robot in over the robots in ``occupancy``."""
    return [a for a in moves.insertions if not a.schema.becomes_structure and applies(problem, a, occupancy)]


def shortest_paths(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot]) -> Paths:
    """Breadth-first over the transit graph of the robots in ``occupancy`` (which do not move)."""
    parent: dict[Pose, tuple[Pose | None, GroundAction]] = {}
    depth: dict[Pose, int] = {}
    layer: list[Pose] = []
    for action in entries(problem, moves, occupancy):
        pose = action.after_pose
        if pose not in depth:
            parent[pose], depth[pose] = (None, action), 1
            layer.append(pose)
    codes = moves.lattice(problem).codes(occupancy)
    _explore(problem, moves, codes, layer, depth, parent)
    return Paths(parent, depth, codes)


def paths_from(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot], start: Pose) -> Paths:
    """Breadth-first from a robot lying at ``start`` (not in ``occupancy``) over the robots in ``occupancy``."""
    parent: dict[Pose, tuple[Pose | None, GroundAction]] = {}
    depth = {start: 0}
    codes = moves.lattice(problem).codes(occupancy)
    _explore(problem, moves, codes, [start], depth, parent)
    return Paths(parent, depth, codes, start)


def transit_graph(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot], start: Pose | None = None
                  ) -> tuple[list[GroundAction], dict[Pose, list[GroundAction]]]:
    """The whole transit graph: the insertions a robot can make now, and the moves out of every pose they lead
    to; from ``start`` (a robot lying there, not in ``occupancy``) no insertion, the moves out of what it reaches."""
    starts = entries(problem, moves, occupancy) if start is None else []
    edges: dict[Pose, list[GroundAction]] = {}
    queue = deque(a.after_pose for a in starts) if start is None else deque([start])
    lattice = moves.lattice(problem)
    codes = lattice.codes(occupancy)
    while queue:
        pose = queue.popleft()
        if pose not in edges:
            edges[pose] = [moves.at(schema, pose.origin)
                           for _, schema, _ in lattice.applicable(codes, [pose], lattice.transit)]
            queue.extend(a.after_pose for a in edges[pose] if a.after_pose not in edges)
    return starts, edges


def placements(problem: Problem, moves: Moves, paths: Paths, occupancy: dict[Cell, Robot]
               ) -> Iterator[tuple[Pose | None, GroundAction]]:
    """Every placement a robot delivered along ``paths`` can make: (the pose it makes it from, the action);
    straight from outside too when ``paths`` start there."""
    if paths.start is None:
        for action in moves.insertions:
            if action.schema.becomes_structure and applies(problem, action, occupancy):
                yield None, action
    lattice = moves.lattice(problem)
    for pose, schema, _ in lattice.applicable(paths.codes, list(paths.poses()), lattice.placements):
        yield pose, moves.at(schema, pose.origin)


@dataclass(frozen=True)
class Table:
    """The schemas whose mover lies along one axis, their cells as flat offsets from the mover's origin, each
    with the bit it asks for."""

    schemas: tuple[Schema, ...]
    offsets: np.ndarray  # (schemas, cells) int64; a row's unused slots are 0 and ask for nothing
    wanted: np.ndarray  # (schemas, cells) uint8: ENTER, GRIP or HOLD; 0 in an unused slot
    after: tuple[Pose, ...]  # the pose each mover ends at, from the origin


@dataclass(frozen=True)
class Lattice:
    """A problem's grid as one flat array, padded past the farthest offset, and the moves' tables by axis."""

    pad: int
    strides: tuple[int, int, int]
    base: np.ndarray  # the empty grid's bits: ENTER where no obstacle or rail is, GRIP and HOLD on the rails
    transit: tuple[Table, ...]
    placements: tuple[Table, ...]

    @staticmethod
    def of(problem: Problem, moves: Moves) -> Lattice:
        schemas = [s for group in moves.transit + moves.placements for s in group]
        pad = max((abs(c) for s in schemas for o in s.all_offsets() for c in o), default=0) + ROBOT_LENGTH
        masks = WorldMasks.of(problem, pad)  # may be entered: free_ok; a rail: grip_ok alone
        _, y, z = masks.free_ok.shape
        strides = (y * z, z, 1)
        base = np.where(masks.free_ok, ENTER, np.where(masks.grip_ok, GRIP | HOLD, 0)).astype(np.uint8)
        table = lambda groups: tuple(_table(g, a, strides) for a, g in enumerate(groups))  # noqa: E731
        return Lattice(pad, strides, base.ravel(), table(moves.transit), table(moves.placements))

    def codes(self, occupancy: Mapping[Cell, Robot]) -> np.ndarray:
        """The grid's bits with the robots of ``occupancy`` on it: their cells hold a connector and cannot be
        entered; structure's cells are supported too."""
        codes = self.base.copy()
        if occupancy:
            flat = (np.array(list(occupancy), dtype=np.int64) + self.pad) @ np.array(self.strides, dtype=np.int64)
            codes[flat] = (codes[flat] & ~np.uint8(ENTER)) | HOLD
            structure = np.fromiter((r.structure for r in occupancy.values()), dtype=bool, count=len(occupancy))
            codes[flat[structure]] |= GRIP
        return codes

    def applicable(self, codes: np.ndarray, poses: list[Pose], tables: tuple[Table, ...]
                   ) -> Iterator[tuple[Pose, Schema, Pose]]:
        """(pose, schema, the pose its mover ends at) for every schema of ``tables`` that a transit robot lying at
        a pose of ``poses`` can apply over ``codes``: the poses in order, each one's schemas in its table's order."""
        by_axis: tuple[list[int], list[int], list[int]] = ([], [], [])
        for k, pose in enumerate(poses):
            by_axis[pose.axis].append(k)
        strides = np.array(self.strides, dtype=np.int64)
        found: list[tuple[int, int, int]] = []  # (index in poses, schema, axis)
        for axis, rows in enumerate(by_axis):
            table = tables[axis]
            if rows and table.schemas:
                flat = (np.array([poses[k].origin for k in rows], dtype=np.int64) + self.pad) @ strides
                cells = codes[flat[:, None, None] + table.offsets[None, :, :]]
                which, schema = np.nonzero(((cells & table.wanted) == table.wanted).all(axis=2))
                found += [(rows[w], k, axis) for w, k in zip(which.tolist(), schema.tolist())]
        if sum(1 for rows in by_axis if rows) > 1:
            found.sort(key=lambda f: f[0])  # stable: each pose's schemas stay in order
        for k, schema, axis in found:
            pose, table = poses[k], tables[axis]
            (x, y, z), after = pose.origin, table.after[schema]
            dx, dy, dz = after.origin
            yield pose, table.schemas[schema], Pose((x + dx, y + dy, z + dz), after.axis)


def _table(schemas: Sequence[Schema], axis: int, strides: tuple[int, int, int]) -> Table:
    """The schemas whose mover lies at the canonical pose along ``axis`` (the grounding makes every one so), each
    cell with the bit ``local_failure`` asks of it. The mover holds its own cells, so a schema with a free or
    supported cell among them never applies and is left out; an occupied one among them is had."""
    mover = set(Pose((0, 0, 0), axis).cells())
    flat = lambda c: c[0] * strides[0] + c[1] * strides[1] + c[2]  # noqa: E731
    rows, kept = [], []
    for schema in schemas:
        if set(schema.before) != mover or not mover.isdisjoint(schema.free + schema.supported):
            continue
        rows.append([(flat(c), ENTER) for c in schema.free] + [(flat(c), GRIP) for c in schema.supported]
                    + [(flat(c), HOLD) for c in schema.occupied if c not in mover])
        kept.append(schema)
    width = max((len(r) for r in rows), default=0)
    offsets = np.zeros((len(rows), width), dtype=np.int64)
    wanted = np.zeros((len(rows), width), dtype=np.uint8)
    for k, row in enumerate(rows):
        offsets[k, :len(row)] = [o for o, _ in row]
        wanted[k, :len(row)] = [w for _, w in row]
    return Table(tuple(kept), offsets, wanted, tuple(pose_of(s.after) for s in kept))
