"""The floor plan's eight symmetries, and the canonical frame a search runs in.

Gravity fixes z, so the symmetries of the lattice that keep physics are the eight of the
square: swap x and y, then mirror x, then mirror y. When the action schemas and every
aperture map onto themselves under one, a task and its image have the same plans, moved.
``canonical`` picks one image per class of tasks, so that a search run there behaves the
same on every rotated or mirrored copy; ``Canonical.back`` moves its actions to the task's
own coordinates. See docs/assembly.md ("One search for every copy").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from types import MappingProxyType

import numpy as np

from inchworm.model.geometry import Cell, Pose, pose_of
from inchworm.model.grounding import SCHEMA_SETS, GroundAction, Schema
from inchworm.model.problem import Aperture, Goal, Problem, SiteRobot


@dataclass(frozen=True)
class Symmetry:
    """Swap x and y, then mirror x, then mirror y (each when set), in a grid of a given size."""

    swap: bool = False
    flip_x: bool = False
    flip_y: bool = False

    @property
    def name(self) -> str:
        return "-".join(n for n, on in (("swap", self.swap), ("flipx", self.flip_x), ("flipy", self.flip_y)) if on)

    @property
    def inverse(self) -> Symmetry:
        return Symmetry(True, self.flip_y, self.flip_x) if self.swap else self

    def size(self, size: tuple[int, ...] | list[int]) -> tuple[int, int, int]:
        return (size[1], size[0], size[2]) if self.swap else (size[0], size[1], size[2])

    def points(self, points: np.ndarray, size: tuple[int, ...] | list[int]) -> np.ndarray:
        """Lattice points (n, 3), integer or not, of a grid of ``size``, moved; the array's dtype is kept."""
        out = np.array(points)
        x_size, y_size, _ = self.size(size)
        if self.swap:
            out[:, [0, 1]] = out[:, [1, 0]]
        if self.flip_x:
            out[:, 0] = x_size - 1 - out[:, 0]
        if self.flip_y:
            out[:, 1] = y_size - 1 - out[:, 1]
        return out

    def cell(self, cell: Cell, size: tuple[int, ...] | list[int]) -> Cell:
        """One lattice point, moved: ``offset``, then back into the grid along each mirrored axis."""
        x, y, z = self.offset(cell)
        x_size, y_size, _ = self.size(size)
        return (x + x_size - 1 if self.flip_x else x, y + y_size - 1 if self.flip_y else y, z)

    def offset(self, vector: Cell) -> Cell:
        """A difference of two cells, moved (no grid needed)."""
        x, y, z = vector
        if self.swap:
            x, y = y, x
        return (-x if self.flip_x else x, -y if self.flip_y else y, z)

    def pose(self, pose: Pose, size: tuple[int, ...] | list[int]) -> Pose:
        return pose_of([self.cell(c, size) for c in pose.cells()])


CELL_PARTS = ("before", "after", "free", "occupied", "supported")  # a schema's cells, as offsets
SYMMETRIES = tuple(Symmetry(s, x, y) for s in (False, True) for x in (False, True) for y in (False, True))
IDENTITY = SYMMETRIES[0]


def _schema_key(schema: Schema, symmetry: Symmetry) -> tuple:
    """``Schema.key`` of the schema moved by ``symmetry``, its offsets again from its mover's pose."""
    moved = {part: [symmetry.offset(c) for c in getattr(schema, part)] for part in CELL_PARTS}
    base = pose_of(moved["before"] or moved["after"]).origin
    shifted = {part: frozenset(tuple(a - b for a, b in zip(c, base)) for c in cells) for part, cells in moved.items()}
    return (schema.spec, schema.draws_robot, shifted["before"], shifted["after"], shifted["free"],
            shifted["occupied"], shifted["supported"], schema.becomes_structure)


@lru_cache(maxsize=SCHEMA_SETS)
def _keeping_schemas(schemas: tuple[Schema, ...], axes: frozenset[int]) -> tuple[Symmetry, ...]:
    """The symmetries under which every movement schema, and every insertion along one of ``axes`` (the
    apertures'), maps onto one of the set; kept for the last sets of schemas and axes."""
    keys = set(schema_index(schemas))
    used = [s for s in schemas if not s.draws_robot or s.aperture_axis in axes]
    return tuple(m for m in SYMMETRIES if all(_schema_key(s, m) in keys for s in used))


def _keeps_apertures(problem: Problem, symmetry: Symmetry) -> bool:
    """Each aperture's image is an aperture whose rail is the image of its rail."""
    for aperture in problem.apertures:
        moved = Aperture(symmetry.pose(aperture.pose, problem.size), aperture.closed)
        if set(moved.rail()) != {symmetry.cell(c, problem.size) for c in aperture.rail()}:
            return False
    return True


def _moved_obstacles(problem: Problem, symmetry: Symmetry) -> np.ndarray:
    """The obstacle cells under ``symmetry``, (n, 3), in the order of sorted cells (x, then y, then z)."""
    cells = symmetry.points(np.array(list(problem.obstacles), dtype=np.int64).reshape(-1, 3), problem.size)
    return cells[np.lexsort((cells[:, 2], cells[:, 1], cells[:, 0]))]


def moved(problem: Problem, symmetry: Symmetry, obstacles: bool = True) -> Problem:
    """``problem`` under ``symmetry``, every tuple sorted, so that equal images are equal to the last order
    (without ``obstacles``, the obstacles are left as they are: for comparing images by ``_key`` alone)."""
    size = problem.size
    cell = lambda c: symmetry.cell(c, size)
    pose = lambda p: symmetry.pose(p, size)
    robot = lambda r: SiteRobot(r.name, tuple(cell(c) for c in r.cells))
    named = sorted(zip(map(pose, problem.structure), problem.structure_names or [""] * len(problem.structure)))
    goal = problem.goal
    return replace(
        problem,
        size=symmetry.size(size),
        apertures=tuple(sorted((Aperture(pose(a.pose), a.closed) for a in problem.apertures),
                               key=lambda a: (a.pose, a.closed))),
        obstacles=frozenset(map(tuple, _moved_obstacles(problem, symmetry).tolist())) if obstacles
        else problem.obstacles,
        structure=tuple(p for p, _ in named),
        structure_names=tuple(n for _, n in named) if problem.structure_names else (),
        goal=Goal(None if goal.reach is None else cell(goal.reach), tuple(sorted(map(cell, goal.occupied))),
                  tuple(sorted(map(pose, goal.poses)))),
        transit=tuple(sorted(map(robot, problem.transit), key=lambda r: sorted(r.cells))),
        failed=tuple(sorted(map(robot, problem.failed), key=lambda r: sorted(r.cells))),
    )


def _key(problem: Problem) -> tuple:
    """An order on problems of one class by the parts a search reads, the apertures first (obstacles aside)."""
    goal = problem.goal
    return ([(a.pose, a.closed) for a in problem.apertures], problem.size, goal.reach or (), goal.poses, goal.occupied,
            problem.structure, [sorted(r.cells) for r in problem.transit], [sorted(r.cells) for r in problem.failed])


@dataclass(frozen=True)
class Canonical:
    """A problem moved into its canonical frame, and the symmetry that took it there."""

    problem: Problem
    symmetry: Symmetry

    def back(self, action: GroundAction, schemas: Mapping[tuple, Schema]) -> GroundAction:
        """``action`` (in the canonical frame) in the original coordinates; ``schemas`` from ``schema_index``."""
        if self.symmetry == IDENTITY:
            return action
        inverse = self.symmetry.inverse
        schema = schemas[_schema_key(action.schema, inverse)]
        at = pose_of([inverse.cell(c, self.problem.size) for c in action.before or action.after]).origin
        base = pose_of(schema.before or schema.after).origin
        found = GroundAction(schema, (at[0] - base[0], at[1] - base[1], at[2] - base[2]))
        for part in CELL_PARTS:
            if {inverse.cell(c, self.problem.size) for c in getattr(action, part)} != set(getattr(found, part)):
                raise ValueError(f"{action.schema.name} at {action.origin} has no image under {inverse.name}")
        return found


@lru_cache(maxsize=SCHEMA_SETS)
def schema_index(schemas: tuple[Schema, ...]) -> Mapping[tuple, Schema]:
    """Schemas by their key as ``_schema_key`` writes it, for ``Canonical.back`` (kept per set of schemas)."""
    return MappingProxyType({_schema_key(s, IDENTITY): s for s in schemas})


def symmetries_kept(problem: Problem, schemas: tuple[Schema, ...]) -> list[Symmetry]:
    """The symmetries under which ``problem``'s image has the same plans, moved: they keep its schemas and apertures."""
    axes = frozenset(a.pose.axis for a in problem.apertures)
    return [s for s in _keeping_schemas(schemas, axes) if _keeps_apertures(problem, s)]


def canonical(problem: Problem, schemas: tuple[Schema, ...]) -> Canonical:
    """The least image of ``problem`` (by ``_key``, then its obstacles) under the symmetries that keep its schemas
    and apertures; the identity first among equals."""
    keys = [(_key(moved(problem, s, obstacles=False)), s) for s in symmetries_kept(problem, schemas)]
    least = min(key for key, _ in keys)
    tied = [s for key, s in keys if key == least]
    symmetry = min(tied, key=lambda s: _moved_obstacles(problem, s).tolist()) if len(tied) > 1 else tied[0]
    return Canonical(moved(problem, symmetry), symmetry)
