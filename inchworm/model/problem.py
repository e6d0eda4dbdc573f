"""Problem files: the grid, robots, apertures, obstacles, initial structure and goal."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from inchworm.dsl.expressions import AXES
from inchworm.dsl.source import Node, integer, load_yaml, mapping, sequence, text
from inchworm.errors import InputError
from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, add, aperture_frame, box, neighbours
from inchworm.model.terrain import HEIGHTMAP_KEYS, MESH_KEYS, Terrain, goal_shape, heightmap_obstacle, join, mesh_obstacle

PROBLEM_FIELDS = ("grid", "robots", "apertures", "obstacles", "structure", "goal")
MAX_ROBOTS = 10_000


@dataclass(frozen=True)
class Aperture:
    """Where robots enter: their pose there, and the powered rail under it."""

    pose: Pose

    def rail(self) -> tuple[Cell, ...]:
        frame = aperture_frame(self.pose.axis)
        below = tuple(-c for c in frame.w.vector)
        return tuple(add(cell, below) for cell in self.pose.cells())


@dataclass(frozen=True)
class Goal:
    """All parts must hold: a connector next to ``reach``, connectors on ``occupied``, robots at ``poses``."""

    reach: Cell | None = None
    occupied: tuple[Cell, ...] = ()
    poses: tuple[Pose, ...] = ()


@dataclass(frozen=True)
class Problem:
    path: str
    size: tuple[int, int, int]
    robots: int
    apertures: tuple[Aperture, ...]
    obstacles: frozenset[Cell]
    structure: tuple[Pose, ...]
    goal: Goal
    terrain: Terrain = field(default_factory=Terrain, compare=False)  # meshes to draw, voxelisation time

    def inside(self, cell: Cell) -> bool:
        return all(0 <= cell[i] < self.size[i] for i in range(3))

    @cached_property
    def anchors(self) -> frozenset[Cell]:
        """The rails' powered connectors: static, always supported, never free."""
        return frozenset(c for a in self.apertures for c in a.rail())

    def reach_cells(self) -> tuple[Cell, ...]:
        """The points face-adjacent to the reach target where a robot's connector may stand."""
        if self.goal.reach is None:
            return ()
        blocked = self.obstacles | self.anchors
        return tuple(c for c in neighbours(self.goal.reach) if self.inside(c) and c not in blocked)


def _cell(node: Node, what: str) -> Cell:
    items = sequence(node, what)
    if len(items) != 3:
        raise node.fail(f"{what} must be three coordinates [x, y, z]")
    x, y, z = (integer(i, "a coordinate") for i in items)
    return (x, y, z)


def _axis(node: Node) -> int:
    name = text(node, "axis")
    if name not in AXES:
        raise node.fail(f"axis must be x, y or z, not '{name}'")
    return AXES.index(name)


def _pose(node: Node, what: str) -> Pose:
    items = mapping(node, required=("at", "axis"), what=what)
    return Pose(_cell(items["at"], "at"), _axis(items["axis"]))


def _size(node: Node) -> tuple[int, int, int]:
    if isinstance(node.value, list):
        values = [integer(n, "a grid size", minimum=1) for n in sequence(node, "grid")]
        if len(values) != 3:
            raise node.fail("grid must be one size or three sizes [X, Y, Z]")
        size = (values[0], values[1], values[2])
    else:
        n = integer(node, "grid", minimum=1)
        size = (n, n, n)
    if max(size) < ROBOT_LENGTH:
        raise node.fail(f"grid must be at least {ROBOT_LENGTH} long along some axis to hold a robot")
    return size


OBSTACLE_KINDS = ("cells", "box", "mesh", "heightmap")


def _obstacles(node: Node, size: tuple[int, int, int]) -> tuple[frozenset[Cell], Terrain]:
    cells: set[Cell] = set()
    terrains: list[Terrain] = []
    for entry in sequence(node, "obstacles"):
        items = mapping(entry, optional=OBSTACLE_KINDS + ("scale", "offset"), what="an obstacle")
        kinds = [k for k in items if k in OBSTACLE_KINDS]
        if len(kinds) != 1:
            raise entry.fail("an obstacle is one of 'cells: [...]', 'box: {min, max}', 'mesh: FILE' or 'heightmap: FILE'")
        allowed = {"mesh": MESH_KEYS, "heightmap": HEIGHTMAP_KEYS}.get(kinds[0], kinds)
        for key in items:
            if key not in allowed:
                raise InputError(entry.at(key), f"'{key}' does not apply to a '{kinds[0]}' obstacle")
        if kinds[0] in ("mesh", "heightmap"):
            found, terrain = (mesh_obstacle if kinds[0] == "mesh" else heightmap_obstacle)(items, size)
            cells.update(found)
            terrains.append(terrain)
        elif "cells" in items:
            for c in sequence(items["cells"], "cells"):
                cells.add(_inside(_cell(c, "a cell"), c, size, "obstacle cell"))
        else:
            corners = mapping(items["box"], required=("min", "max"), what="a box")
            low = _inside(_cell(corners["min"], "min"), corners["min"], size, "box corner")
            high = _inside(_cell(corners["max"], "max"), corners["max"], size, "box corner")
            if any(low[i] > high[i] for i in range(3)):
                raise corners["max"].fail("box max must not be below min on any axis")
            cells.update(box(low, high))
    return frozenset(cells), join(terrains)


def _inside(cell: Cell, node: Node, size: tuple[int, int, int], what: str) -> Cell:
    if not all(0 <= cell[i] < size[i] for i in range(3)):
        raise node.fail(f"{what} {list(cell)} is outside the grid {list(size)}")
    return cell


def _goal(node: Node, size: tuple[int, int, int]) -> tuple[Goal, Terrain]:
    items = mapping(node, optional=("reach", "occupied", "robots"), what="the goal")
    if not items:
        raise node.fail("the goal needs 'reach', 'occupied' or 'robots'")
    reach = _inside(_cell(items["reach"], "reach"), items["reach"], size, "reach target") if "reach" in items else None
    occupied_node = items.get("occupied", Node([], node.pos))
    if isinstance(occupied_node.value, dict):
        occupied, shape = goal_shape(occupied_node, size)
    else:
        cells = sequence(occupied_node, "occupied")
        occupied, shape = tuple(_inside(_cell(c, "a cell"), c, size, "goal cell") for c in cells), Terrain()
    poses = tuple(_pose(p, "a goal robot") for p in sequence(items.get("robots", Node([], node.pos)), "robots"))
    return Goal(reach, occupied, poses), shape


def parse_problem(root: Node) -> Problem:
    items = mapping(root, required=("grid", "robots", "apertures", "goal"), optional=PROBLEM_FIELDS, what="a problem")
    file = root.pos.file
    size = _size(items["grid"])
    robots = integer(items["robots"], "robots", minimum=0)
    if robots > MAX_ROBOTS:
        raise items["robots"].fail(f"robots must be at most {MAX_ROBOTS}")
    obstacles, terrain = _obstacles(items["obstacles"], size) if "obstacles" in items else (frozenset(), Terrain())
    apertures = tuple(Aperture(_pose(n, "an aperture")) for n in sequence(items["apertures"], "apertures"))
    structure_nodes = sequence(items["structure"], "structure") if "structure" in items else []
    structure = tuple(_pose(n, "a structure robot") for n in structure_nodes)
    goal, shape = _goal(items["goal"], size)
    problem = Problem(file, size, robots, apertures, obstacles, structure, goal, join([terrain, shape]))
    _check_layout(problem, items, structure_nodes)
    return problem


def _check_layout(problem: Problem, items: dict[str, Node], structure_nodes: list[Node]) -> None:
    if not problem.apertures:
        raise items["apertures"].fail("a problem needs at least one aperture")
    taken: dict[Cell, str] = {}
    for aperture, node in zip(problem.apertures, sequence(items["apertures"], "apertures")):
        for cell in aperture.pose.cells():
            if not problem.inside(cell):
                raise node.fail(f"the aperture pose reaches {list(cell)}, outside the grid {list(problem.size)}")
            if cell in problem.obstacles:
                raise node.fail(f"the aperture pose meets an obstacle at {list(cell)}")
        for cell in aperture.rail():
            if not problem.inside(cell):
                raise node.fail(
                    f"the aperture's rail would lie at {list(cell)}, outside the grid: robots enter lying on a "
                    "powered rail one cell below the aperture pose, so raise the aperture by one"
                )
            if cell in problem.obstacles:
                raise node.fail(f"the aperture's rail meets an obstacle at {list(cell)}")
            taken[cell] = "an aperture's rail"
    for pose, node in zip(problem.structure, structure_nodes):
        for cell in pose.cells():
            if not problem.inside(cell):
                raise node.fail(f"robot {pose} reaches {list(cell)}, outside the grid {list(problem.size)}")
            if cell in problem.obstacles:
                raise node.fail(f"robot {pose} meets an obstacle at {list(cell)}")
            if cell in taken:
                raise node.fail(f"robot {pose} overlaps {taken[cell]} at {list(cell)}")
            taken[cell] = f"robot {pose}"
    for cell in problem.anchors:
        if problem.inside(cell) and cell in taken and taken[cell] != "an aperture's rail":
            raise items["apertures"].fail(f"an aperture's rail overlaps {taken[cell]}")


def load_problem(path: Path | str) -> Problem:
    return parse_problem(load_yaml(path))
