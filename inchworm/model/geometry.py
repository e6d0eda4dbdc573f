"""Lattice geometry: world directions, local frames, robot poses and canonical folding."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass
from itertools import product

from inchworm.dsl.expressions import AXES, Vec, WorldAxis

Cell = tuple[int, int, int]
ROBOT_LENGTH = 4


@dataclass(frozen=True, order=True)
class Direction:
    """A signed world axis: axis 0, 1, 2 for x, y, z and sign +1 or -1."""

    axis: int
    sign: int

    @property
    def vector(self) -> Cell:
        v = [0, 0, 0]
        v[self.axis] = self.sign
        return (v[0], v[1], v[2])

    @property
    def tag(self) -> str:
        return ("p" if self.sign > 0 else "n") + AXES[self.axis]

    def __neg__(self) -> Direction:
        return Direction(self.axis, -self.sign)

    def __str__(self) -> str:
        return ("+" if self.sign > 0 else "-") + AXES[self.axis]


DIRECTIONS = tuple(Direction(a, s) for a in range(3) for s in (1, -1))
UP = Direction(2, 1)
FACE_STEPS = tuple(d.vector for d in DIRECTIONS)  # the six face neighbours' offsets
AXIS_STEPS = tuple(Direction(a, 1).vector for a in range(3))  # one cell along x, y, z


def add(a: Cell, b: Cell) -> Cell:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Cell, b: Cell) -> Cell:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def parse_cell(text: str) -> Cell | None:
    """``X,Y,Z`` as typed on a command line (three whole numbers), or None."""
    parts = text.replace(" ", "").split(",")
    if len(parts) != 3 or not all(p.lstrip("-").isdigit() and len(p) < 12 for p in parts):
        return None
    return (int(parts[0]), int(parts[1]), int(parts[2]))


def neighbours(cell: Cell) -> list[Cell]:
    x, y, z = cell
    return [(x + dx, y + dy, z + dz) for dx, dy, dz in FACE_STEPS]


@dataclass(frozen=True)
class Frame:
    """Where the local axes u (forward), v (lateral) and w (up) point in the world."""

    u: Direction
    v: Direction
    w: Direction

    def to_world(self, vec: Vec) -> Cell:
        result = [0, 0, 0]
        for coefficient, direction in ((vec.u, self.u), (vec.v, self.v), (vec.w, self.w)):
            result[direction.axis] += coefficient * direction.sign
        return (result[0], result[1], result[2])

    def tag(self, uses_v: bool) -> str:
        parts = [self.u.tag]
        if self.w != UP:
            parts.append(self.w.tag)
        if uses_v:
            parts.append(self.v.tag)
        return "_".join(parts)


def up_directions(u: Direction) -> list[Direction]:
    """The gravity rule: horizontal movers ride on top (w = +z); vertical ones beside a column."""
    if u.axis != 2:
        return [UP]
    return [d for d in DIRECTIONS if d.axis != 2]


def frames_for(employable: tuple[WorldAxis, ...]) -> list[Frame]:
    """Every frame an action may be employed in: u along an allowed axis, w by the gravity rule."""
    frames: list[Frame] = []
    for entry in employable:
        axis = AXES.index(entry.axis)
        signs = (1, -1) if entry.sign is None else (entry.sign,)
        for sign in signs:
            u = Direction(axis, sign)
            for w in up_directions(u):
                for v in DIRECTIONS:
                    if v.axis not in (u.axis, w.axis):
                        frame = Frame(u, v, w)
                        if frame not in frames:
                            frames.append(frame)
    return frames


def aperture_frame(axis: int) -> Frame:
    """The frame of robots entering along +axis: up is +z, or +x for a vertical aperture."""
    u = Direction(axis, 1)
    w = UP if axis != 2 else Direction(0, 1)
    v_axis = ({0, 1, 2} - {u.axis, w.axis}).pop()
    return Frame(u, Direction(v_axis, 1), w)


@dataclass(frozen=True, order=True)
class Pose:
    """A canonical robot pose: the connector with the lowest coordinates, and the axis."""

    origin: Cell
    axis: int

    def cells(self) -> tuple[Cell, ...]:
        x, y, z = self.origin
        dx, dy, dz = AXIS_STEPS[self.axis]
        return tuple((x + k * dx, y + k * dy, z + k * dz) for k in range(ROBOT_LENGTH))

    def __str__(self) -> str:
        x, y, z = self.origin
        return f"({x},{y},{z}) along {AXES[self.axis]}"


def pose_of(cells: tuple[Cell, ...] | list[Cell]) -> Pose:
    """The canonical pose of four collinear consecutive cells (in any order)."""
    low = min(cells)
    high = max(cells)
    axis = next(i for i in range(3) if high[i] != low[i])
    return Pose(low, axis)


def poses_over(cells: tuple[Cell, ...] | list[Cell]) -> list[Pose]:
    """The robot poses whose four connectors include every one of ``cells`` (non-empty), along x, y, z, each from
    the one that starts at the first cell back."""
    first = cells[0]
    found = []
    for axis in range(3):
        for back in range(ROBOT_LENGTH):
            origin = list(first)
            origin[axis] -= back
            pose = Pose((origin[0], origin[1], origin[2]), axis)
            if set(cells) <= set(pose.cells()):
                found.append(pose)
    return found


def is_bar(cells: tuple[Cell, ...]) -> bool:
    """True when the cells are four consecutive connectors along one axis, in order."""
    if len(cells) != ROBOT_LENGTH:
        return False
    (x, y, z), (x1, y1, z1) = cells[0], cells[1]
    dx, dy, dz = x1 - x, y1 - y, z1 - z
    if abs(dx) + abs(dy) + abs(dz) != 1:
        return False
    return all(tuple(cells[k]) == (x + k * dx, y + k * dy, z + k * dz) for k in range(2, ROBOT_LENGTH))


def box(low: Cell, high: Cell) -> list[Cell]:
    return list(product(range(low[0], high[0] + 1), range(low[1], high[1] + 1), range(low[2], high[2] + 1)))


def unpowered_bar(anchors: Collection[Cell], bars: Sequence[Sequence[Cell]]) -> int | None:
    """The index of the first bar with no chain of face-adjacent connectors to an anchor (a powered rail), or None."""
    owner = {cell: k for k, bar in enumerate(bars) for cell in bar}
    # each bar's face neighbours (neighbours(), inline: every replayed step runs this)
    touching = [[(x + dx, y + dy, z + dz) for x, y, z in bar for dx, dy, dz in FACE_STEPS] for bar in bars]
    anchored = anchors if isinstance(anchors, (set, frozenset)) else set(anchors)
    queue = [k for k, near in enumerate(touching) if not anchored.isdisjoint(near)]
    powered = set(queue)
    while queue:
        for n in touching[queue.pop()]:
            other = owner.get(n)
            if other is not None and other not in powered:
                powered.add(other)
                queue.append(other)
    return next((k for k in range(len(bars)) if k not in powered), None)


def robots_to_hold(poses: int, cells: int) -> int:
    """The fewest robots that hold ``poses`` distinct goal poses and ``cells`` goal cells: one per pose, and one per
    ROBOT_LENGTH cells."""
    return max(poses, -(-cells // ROBOT_LENGTH))
