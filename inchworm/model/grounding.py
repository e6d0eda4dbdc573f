"""The one semantics: which cells each ground action reads and writes.

A spec instantiated in one world frame is a ``Schema``: every cell it touches as an offset
from the mover's canonical origin (or from the aperture, for insertions). Grounding finds
the origins where a schema fits the grid. The simulator, the PDDL writer and the FDR writer
all read cells from here and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from inchworm.dsl.spec import ActionSpec
from inchworm.model.geometry import Cell, Frame, Pose, add, aperture_frame, frames_for, pose_of, sub
from inchworm.model.problem import Problem

SCHEMA_SETS = 256  # sets of specs whose schemas a process keeps (bounded: the fuzz tests draw thousands)


@dataclass(frozen=True)
class Schema:
    """A spec in one world frame; cells are offsets from the origin (see module doc)."""

    name: str
    spec: str
    frame: Frame
    draws_robot: bool
    aperture_axis: int | None
    before: tuple[Cell, ...]  # the mover's cells in connector order; () for insertions
    after: tuple[Cell, ...]  # where each of those connectors ends, in the same order
    free: tuple[Cell, ...]
    occupied: tuple[Cell, ...]
    supported: tuple[Cell, ...]
    becomes_structure: bool

    def grid_offsets(self) -> tuple[Cell, ...]:
        """Offsets that must lie inside the grid (the mover's cells and the free ones)."""
        return tuple(dict.fromkeys(self.before + self.after + self.free))

    def grip_offsets(self) -> tuple[Cell, ...]:
        return tuple(dict.fromkeys(self.supported + self.occupied))

    def all_offsets(self) -> tuple[Cell, ...]:
        return tuple(dict.fromkeys(self.grid_offsets() + self.grip_offsets()))

    def key(self) -> tuple:
        """Equal keys mean equal ground actions in the canonical model."""
        return (self.spec, self.draws_robot, self.aperture_axis, frozenset(self.before), frozenset(self.after),
                frozenset(self.free), frozenset(self.occupied), frozenset(self.supported), self.becomes_structure)


@dataclass(frozen=True)
class GroundAction:
    """A schema at an origin: the cells one ground action reads and writes, in world coordinates."""

    schema: Schema
    origin: Cell

    def cells(self, offsets: tuple[Cell, ...]) -> tuple[Cell, ...]:
        x, y, z = self.origin
        return tuple((x + dx, y + dy, z + dz) for dx, dy, dz in offsets)

    @cached_property
    def before(self) -> tuple[Cell, ...]:
        return self.cells(self.schema.before)

    @cached_property
    def after(self) -> tuple[Cell, ...]:
        return self.cells(self.schema.after)

    @cached_property
    def free(self) -> tuple[Cell, ...]:
        return self.cells(self.schema.free)

    @cached_property
    def occupied(self) -> tuple[Cell, ...]:
        return self.cells(self.schema.occupied)

    @cached_property
    def supported(self) -> tuple[Cell, ...]:
        return self.cells(self.schema.supported)

    @property
    def before_pose(self) -> Pose | None:
        return pose_of(self.before) if self.schema.before else None

    @cached_property
    def after_pose(self) -> Pose:
        """The pose the mover (or the robot inserted) lies at afterwards."""
        return pose_of(self.after)


def _uses_v(spec: ActionSpec) -> bool:
    cells = spec.after_cells() + spec.free + spec.occupied + spec.supported
    return spec.axis.unit == "v" or any(c.v != 0 for c in cells)


def _instantiate(spec: ActionSpec, frame: Frame, aperture_axis: int | None) -> Schema:
    world = lambda vecs: tuple(frame.to_world(v) for v in vecs)  # noqa: E731
    before = world(spec.before_cells())
    base = pose_of(before).origin if before else (0, 0, 0)
    shift = lambda cells: tuple(sub(c, base) for c in cells)  # noqa: E731
    tag = frame.tag(_uses_v(spec)) if aperture_axis is None else frame.u.tag
    return Schema(
        name=f"{spec.name}_{tag}",
        spec=spec.name,
        frame=frame,
        draws_robot=spec.draws_robot,
        aperture_axis=aperture_axis,
        before=shift(before),
        after=shift(world(spec.after_cells())),
        free=shift(world(spec.required_free())),
        occupied=shift(world(spec.occupied)),
        supported=shift(world(spec.supported)),
        becomes_structure=spec.becomes_structure,
    )


@lru_cache(maxsize=SCHEMA_SETS)
def build_schemas(specs: tuple[ActionSpec, ...]) -> tuple[Schema, ...]:
    """Every spec in every frame it is employable in, identical ground behaviour merged.

    Two frames that differ only in a direction the spec never uses (say v, for a
    traverse) give one schema: this is where the canonical folding of frames happens.
    Kept for the last ``SCHEMA_SETS`` sets of specs: a task's planning, proof and repair share it.
    """
    schemas: dict[tuple, Schema] = {}
    for spec in specs:
        if spec.draws_robot:
            candidates = [_instantiate(spec, aperture_frame(axis), axis) for axis in range(3)]
        else:
            candidates = [_instantiate(spec, frame, None) for frame in frames_for(spec.employable)]
        for schema in candidates:
            ordered = (schema.key(), schema.before, schema.after)
            schemas.setdefault(ordered, schema)
    return tuple(schemas.values())


@lru_cache(maxsize=SCHEMA_SETS)
def canonical_schemas(schemas: tuple[Schema, ...]) -> tuple[Schema, ...]:
    """One schema per canonical ground behaviour (the order of connectors forgotten)."""
    merged: dict[tuple, Schema] = {}
    for schema in schemas:
        merged.setdefault(schema.key(), schema)
    return tuple(merged.values())


@dataclass(frozen=True)
class WorldMasks:
    """Per-cell facts of a problem as boolean arrays, padded so offsets may look outside."""

    pad: int
    free_ok: np.ndarray  # inside the grid, no obstacle, no rail
    grip_ok: np.ndarray  # may ever hold a connector: free_ok or a rail anchor

    @staticmethod
    def of(problem: Problem, pad: int) -> WorldMasks:
        shape = tuple(s + 2 * pad for s in problem.size)
        free_ok = np.zeros(shape, dtype=bool)
        X, Y, Z = problem.size
        free_ok[pad:pad + X, pad:pad + Y, pad:pad + Z] = True
        grip_ok = free_ok.copy()
        for x, y, z in problem.obstacles:
            free_ok[x + pad, y + pad, z + pad] = False
            grip_ok[x + pad, y + pad, z + pad] = False
        for x, y, z in problem.anchors:
            if all(0 <= c + pad < s for c, s in zip((x, y, z), shape)):
                free_ok[x + pad, y + pad, z + pad] = False
                grip_ok[x + pad, y + pad, z + pad] = True
        return WorldMasks(pad, free_ok, grip_ok)


def _max_offset(schemas: tuple[Schema, ...]) -> int:
    return max((abs(c) for s in schemas for o in s.all_offsets() for c in o), default=0) + 1


def window(mask: np.ndarray, pad: int, size: tuple[int, int, int], offset: Cell) -> np.ndarray:
    """A padded per-cell mask seen from every grid cell moved by ``offset`` (a view, shaped like the grid)."""
    low = [pad + o for o in offset]
    return mask[low[0]:low[0] + size[0], low[1]:low[1] + size[1], low[2]:low[2] + size[2]]


def fit_grid(problem: Problem, schema: Schema, masks: WorldMasks) -> np.ndarray:
    """Where a mover schema fits, over the grid: every cell it touches may take its part."""
    if max((abs(c) for o in schema.all_offsets() for c in o), default=0) > masks.pad:
        raise ValueError("the masks' padding is smaller than the schema's reach")
    fit = np.ones(problem.size, dtype=bool)
    for offset in schema.grid_offsets():
        fit &= window(masks.free_ok, masks.pad, problem.size, offset)
    for offset in schema.grip_offsets():
        fit &= window(masks.grip_ok, masks.pad, problem.size, offset)
    return fit


def ground_origins(problem: Problem, schema: Schema, masks: WorldMasks) -> np.ndarray:
    """The origins (n x 3 int array) where the schema fits: cells in the grid, grips possible."""
    if not schema.draws_robot:
        return np.argwhere(fit_grid(problem, schema, masks)).astype(np.int64)
    origins = np.array([a.pose.origin for a in problem.open_apertures if a.pose.axis == schema.aperture_axis],
                       dtype=np.int64).reshape(-1, 3)
    keep = np.ones(len(origins), dtype=bool)
    for offset, mask in [(o, masks.free_ok) for o in schema.grid_offsets()] + \
                        [(o, masks.grip_ok) for o in schema.grip_offsets()]:
        c = origins + np.array(offset) + masks.pad
        inside = np.all((c >= 0) & (c < np.array(mask.shape)), axis=1)
        ok = np.zeros(len(origins), dtype=bool)
        ok[inside] = mask[c[inside, 0], c[inside, 1], c[inside, 2]]
        keep &= ok
    return origins[keep]


@dataclass(frozen=True)
class Grounding:
    """All schemas of a problem with the origins where each may apply."""

    problem: Problem
    schemas: tuple[Schema, ...]
    origins: tuple[np.ndarray, ...]

    def actions(self):
        for schema, origins in zip(self.schemas, self.origins):
            for origin in origins:
                yield GroundAction(schema, (int(origin[0]), int(origin[1]), int(origin[2])))

    @cached_property
    def by_mover(self) -> dict[Pose | None, tuple[GroundAction, ...]]:
        """Ground actions by the canonical pose of their mover (None: insertions)."""
        index: dict[Pose | None, list[GroundAction]] = {}
        for schema, origins in zip(self.schemas, self.origins):
            mover = pose_of(schema.before) if schema.before else None  # its pose at the origin (0, 0, 0)
            for x, y, z in origins.tolist():
                pose = None if mover is None else Pose(add(mover.origin, (x, y, z)), mover.axis)
                index.setdefault(pose, []).append(GroundAction(schema, (x, y, z)))
        return {pose: tuple(actions) for pose, actions in index.items()}

    def candidates(self, poses) -> list[GroundAction]:
        """The ground actions that could move a robot at one of ``poses``, and the insertions."""
        index = self.by_mover
        found = list(index.get(None, ()))
        for pose in poses:
            found.extend(index.get(pose, ()))
        return found


def ground(problem: Problem, schemas: tuple[Schema, ...]) -> Grounding:
    masks = WorldMasks.of(problem, _max_offset(schemas))
    return Grounding(problem, schemas, tuple(ground_origins(problem, s, masks) for s in schemas))
