"""Problem files: the grid, robots, apertures, obstacles, initial structure and goal."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from inchworm.dsl.expressions import AXES
from inchworm.dsl.source import Node, integer, load_yaml, mapping, sequence, text
from inchworm import limits
from inchworm.errors import InputError, quote
from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, add, aperture_frame, box, neighbours, unpowered_bar
from inchworm.model.terrain import HEIGHTMAP_KEYS, MESH_KEYS, Terrain, goal_shape, heightmap_obstacle, join, mesh_obstacle

PROBLEM_FIELDS = ("grid", "robots", "apertures", "obstacles", "structure", "goal")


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
    """A problem file read and checked: the grid, the robots outside, apertures, obstacles, structure and goal."""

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

    def forbidden(self, cell: Cell) -> str:
        """Why no robot may ever stand on ``cell`` whatever the robots do, or '' when one may."""
        if not self.inside(cell):
            return "outside the grid"
        if cell in self.obstacles:
            return "an obstacle"
        if cell in self.anchors:
            return "an aperture's rail"
        return ""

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
        raise node.fail(f"axis must be x, y or z, not {quote(name)}")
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
    limits.active().check("grid_cells", size[0] * size[1] * size[2], node.pos,
                          f"the number of cells of the grid {size[0]}x{size[1]}x{size[2]}")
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
            volume = (high[0] - low[0] + 1) * (high[1] - low[1] + 1) * (high[2] - low[2] + 1)
            limits.active().check("obstacle_cells", len(cells) + volume, items["box"].pos,
                                  "the number of obstacle cells with this box")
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
    limits.active().check("robots", robots, items["robots"].pos, "the number of robots")
    obstacles, terrain = _obstacles(items["obstacles"], size) if "obstacles" in items else (frozenset(), Terrain())
    apertures = tuple(Aperture(_pose(n, "an aperture")) for n in sequence(items["apertures"], "apertures"))
    structure_nodes = sequence(items["structure"], "structure") if "structure" in items else []
    structure = tuple(_pose(n, "a structure robot") for n in structure_nodes)
    goal, shape = _goal(items["goal"], size)
    problem = Problem(file, size, robots, apertures, obstacles, structure, goal, join([terrain, shape]))
    _check_layout(problem, items, structure_nodes)
    _check_powered(problem, structure_nodes)
    _check_goal(problem, items["goal"])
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
            if cell in problem.anchors:
                raise node.fail(f"the aperture pose lies on an aperture's rail at {list(cell)}")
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


def _check_powered(problem: Problem, structure_nodes: list[Node]) -> None:
    """Refuse an initial structure that the simulator would find cut off from every powered rail."""
    index = unpowered_bar(problem.anchors, [pose.cells() for pose in problem.structure])
    if index is not None:
        node = structure_nodes[index]
        raise node.fail(f"robot {problem.structure[index]} is not connected to a powered rail, through other structure "
                        "robots or directly (every robot must be, at all times)")


def _check_goal(problem: Problem, node: Node) -> None:
    """Refuse goals that no plan can reach, on which the simulator and the planning task would disagree."""
    goal = problem.goal
    items = node.value
    if goal.reach is not None and not problem.reach_cells():
        raise items["reach"].fail(f"no point next to the reach target {list(goal.reach)} can hold a robot: "
                                  "each is outside the grid, an obstacle or an aperture's rail")
    occupied = items.get("occupied")
    cell_nodes = occupied.value if occupied is not None and isinstance(occupied.value, list) else None
    for index, cell in enumerate(goal.occupied):
        why = problem.forbidden(cell)
        if why:
            where = cell_nodes[index] if cell_nodes is not None else occupied
            raise where.fail(f"goal cell {list(cell)} is {why}: a robot's connector can never be there")
    robots = problem.robots + len(problem.structure)
    if len(set(goal.occupied)) > ROBOT_LENGTH * robots:
        raise occupied.fail(f"{len(set(goal.occupied))} goal cells need more than the {robots} robots there are")
    pose_nodes = items["robots"].value if "robots" in items else []
    claimed: dict[Cell, Pose] = {}
    for pose, pose_node in zip(goal.poses, pose_nodes):
        for cell in pose.cells():
            why = problem.forbidden(cell)
            if why:
                raise pose_node.fail(f"goal robot {pose} reaches {list(cell)}, which is {why}")
            other = claimed.setdefault(cell, pose)
            if other != pose:
                raise pose_node.fail(f"goal robot {pose} overlaps goal robot {other} at {list(cell)}")
    if len(set(goal.poses)) > robots:
        raise items["robots"].fail(f"{len(set(goal.poses))} goal robots, but only {robots} robots")


def load_problem(path: Path | str) -> Problem:
    return parse_problem(load_yaml(path))
