"""Robot paths: one robot in transit over a structure that stands still.

The transit graph of a structure has a node per pose a transit robot may lie at and an
edge per ground transit action whose local preconditions hold there, checked by the
simulator's ``local_failure`` (the one semantics). Insertions at the apertures are its
sources, so a breadth-first search gives every pose's shortest path from outside; a robot
already in transit on the site is searched from its own pose instead, over the structure
without its own cells.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Collection, Iterator, Mapping
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, field

from inchworm.model.geometry import Cell, Pose, pose_of
from inchworm.model.grounding import GroundAction, Schema, ground
from inchworm.model.problem import Problem
from inchworm.model.state import Robot, State, Step, local_failure

_WAITING = State((), ("next",))  # what an insertion's check needs: a robot waiting outside
MOVER = "mover"


@dataclass(frozen=True)
class Moves:
    """A task's ground moves by role: insertions where they fit, the others by the axis of the mover's pose."""

    insertions: tuple[GroundAction, ...]
    transit: tuple[tuple[Schema, ...], tuple[Schema, ...], tuple[Schema, ...]]
    placements: tuple[tuple[Schema, ...], tuple[Schema, ...], tuple[Schema, ...]]
    grounded: dict[tuple[int, Cell], GroundAction] = field(default_factory=dict, compare=False, repr=False)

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
        return Moves(insertions, role(False), role(True))


def applies(problem: Problem, action: GroundAction, occupancy: Mapping[Cell, Robot]) -> bool:
    return local_failure(problem, _WAITING, Step(action), occupancy) is None


def held(problem: Problem, schema: Schema, origin: Cell, occupancy: Mapping[Cell, Robot]) -> bool:
    """A quick necessary condition, before ``applies`` decides: every cell gripped as supported is."""
    ox, oy, oz = origin
    anchors = problem.anchors
    for dx, dy, dz in schema.supported:
        cell = (ox + dx, oy + dy, oz + dz)
        if cell not in anchors:
            robot = occupancy.get(cell)
            if robot is None or not robot.structure:
                return False
    return True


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


def _explore(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot], queue: deque[Pose],
             depth: dict[Pose, int], parent: dict[Pose, tuple[Pose | None, GroundAction]] | None = None,
             known: Collection[Pose] = (), horizon: int | None = None) -> None:
    """Breadth-first from ``queue`` over transit moves, recording every pose reached (not in ``known``).

    With a ``horizon``, poses deeper than that are recorded but not explored further.
    """
    while queue:
        pose = queue.popleft()
        if horizon is not None and depth[pose] > horizon:
            continue
        for action in moves_from(problem, moves, pose, occupancy):
            reached = action.after_pose
            if reached not in depth and reached not in known:
                depth[reached] = depth[pose] + 1
                if parent is not None:
                    parent[reached] = (pose, action)
                queue.append(reached)


def moves_from(problem: Problem, moves: Moves, pose: Pose, occupancy: dict[Cell, Robot]) -> list[GroundAction]:
    """The transit moves a robot lying at ``pose`` can make over the robots in ``occupancy``."""
    return _applicable(problem, moves, moves.transit[pose.axis], pose, occupancy)


def _applicable(problem: Problem, moves: Moves, schemas: tuple[Schema, ...], pose: Pose,
                occupancy: dict[Cell, Robot]) -> list[GroundAction]:
    """The ground ``schemas`` a transit robot lying at ``pose`` can apply over the robots in ``occupancy``."""
    found = []
    with carrying(pose, occupancy) as view:
        for schema in schemas:
            if held(problem, schema, pose.origin, view):
                action = moves.at(schema, pose.origin)
                if applies(problem, action, view):
                    found.append(action)
    return found


def entries(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot]) -> list[GroundAction]:
    """The insertions that bring a transit robot in over the robots in ``occupancy``."""
    return [a for a in moves.insertions if not a.schema.becomes_structure and applies(problem, a, occupancy)]


def shortest_paths(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot]) -> Paths:
    """Breadth-first over the transit graph of the robots in ``occupancy`` (which do not move)."""
    parent: dict[Pose, tuple[Pose | None, GroundAction]] = {}
    depth: dict[Pose, int] = {}
    queue: deque[Pose] = deque()
    for action in entries(problem, moves, occupancy):
        pose = action.after_pose
        if pose not in depth:
            parent[pose], depth[pose] = (None, action), 1
            queue.append(pose)
    _explore(problem, moves, occupancy, queue, depth, parent)
    return Paths(parent, depth)


def paths_from(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot], start: Pose) -> Paths:
    """Breadth-first from a robot lying at ``start`` (not in ``occupancy``) over the robots in ``occupancy``."""
    parent: dict[Pose, tuple[Pose | None, GroundAction]] = {}
    depth = {start: 0}
    _explore(problem, moves, occupancy, deque([start]), depth, parent)
    return Paths(parent, depth, start)


def transit_graph(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot], start: Pose | None = None
                  ) -> tuple[list[GroundAction], dict[Pose, list[GroundAction]]]:
    """The whole transit graph: the insertions a robot can make now, and the moves out of every pose they lead
    to; from ``start`` (a robot lying there, not in ``occupancy``) no insertion, the moves out of what it reaches."""
    starts = entries(problem, moves, occupancy) if start is None else []
    edges: dict[Pose, list[GroundAction]] = {}
    queue = deque(a.after_pose for a in starts) if start is None else deque([start])
    while queue:
        pose = queue.popleft()
        if pose not in edges:
            edges[pose] = moves_from(problem, moves, pose, occupancy)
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
    for pose in paths.poses():
        yield from ((pose, action) for action in _applicable(problem, moves, moves.placements[pose.axis], pose, occupancy))
