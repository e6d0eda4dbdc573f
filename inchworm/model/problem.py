"""Problem files: the grid, robots, apertures, obstacles, initial structure and goal."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from inchworm import limits
from inchworm.dsl.expressions import AXES
from inchworm.dsl.source import Node, boolean, integer, load_yaml, mapping, sequence, text
from inchworm.errors import InputError, quote
from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, add, aperture_frame, box, neighbours, pose_of, unpowered_bar
from inchworm.dsl.physics import Overrides, parse_physics
from inchworm.model.terrain import HEIGHTMAP_KEYS, MESH_KEYS, Terrain, goal_shape, heightmap_obstacle, join, mesh_obstacle

PROBLEM_FIELDS = ("grid", "robots", "apertures", "obstacles", "structure", "transit", "failed", "goal", "physics")
SITE_KINDS = ("structure", "transit", "failed")
DEFAULT_PREFIX = {"structure": "s", "transit": "t", "failed": "f", "outside": "r"}
NAME = re.compile(r"[a-z][a-z0-9_]{0,63}")
RESERVED_NAME = re.compile(r"([xyzn][0-9]+|ang[0-9]+)")  # the PDDL objects and constants robots would clash with


@dataclass(frozen=True)
class Aperture:
    """Where robots enter: their pose there, and the powered rail under it; a closed (jammed) one lets none in."""

    pose: Pose
    closed: bool = False

    def rail(self) -> tuple[Cell, ...]:
        frame = aperture_frame(self.pose.axis)
        below = tuple(-c for c in frame.w.vector)
        return tuple(add(cell, below) for cell in self.pose.cells())


@dataclass(frozen=True)
class SiteRobot:
    """A robot the problem places on the lattice: its name and its four connectors, connector 1 first."""

    name: str
    cells: tuple[Cell, ...]

    @property
    def pose(self) -> Pose:
        return pose_of(self.cells)


def site_robot(name: str, pose: Pose, connector1: Cell | None = None) -> SiteRobot:
    """The robot at ``pose`` with connector 1 at ``connector1`` (either end; the lowest by default)."""
    cells = pose.cells()
    return SiteRobot(name, cells[::-1] if connector1 is not None and connector1 == cells[-1] else cells)


@dataclass(frozen=True)
class Goal:
    """All parts must hold: a connector next to ``reach``, connectors on ``occupied``, robots at ``poses``."""

    reach: Cell | None = None
    occupied: tuple[Cell, ...] = ()
    poses: tuple[Pose, ...] = ()


@dataclass(frozen=True)
class Problem:
    """A problem file read and checked: the grid, the robots outside, apertures, obstacles, the site and the goal.

    The site is what stands on the lattice at the start: ``structure``, robots in ``transit``
    and ``failed`` robots. A failed robot is an obstacle (it conducts no power and carries no
    rider), so its cells are in ``obstacles`` too; ``terrain_obstacles`` leaves them out.
    """

    path: str
    size: tuple[int, int, int]
    robots: int
    apertures: tuple[Aperture, ...]
    obstacles: frozenset[Cell]
    structure: tuple[Pose, ...]
    goal: Goal
    terrain: Terrain = field(default_factory=Terrain, compare=False)  # meshes to draw, voxelisation time
    structure_names: tuple[str, ...] = ()  # one per structure robot; s1, s2... when the file names none
    transit: tuple[SiteRobot, ...] = ()
    failed: tuple[SiteRobot, ...] = ()
    physics: Overrides = field(default=(), compare=False)  # what ``physics:`` sets (dsl/physics.py)

    def inside(self, cell: Cell) -> bool:
        x, y, z = cell
        sx, sy, sz = self.size
        return 0 <= x < sx and 0 <= y < sy and 0 <= z < sz

    def forbidden(self, cell: Cell) -> str:
        """Why no robot may ever stand on ``cell`` whatever the robots do, or '' when one may."""
        x, y, z = cell
        sx, sy, sz = self.size
        if not (0 <= x < sx and 0 <= y < sy and 0 <= z < sz):
            return "outside the grid"
        return self.blocked.get(cell, "")

    @cached_property
    def blocked(self) -> dict[Cell, str]:
        """The cells inside the grid no robot may stand on, each with why: failed robots, obstacles, rails."""
        found = dict.fromkeys(self.anchors, "an aperture's rail")
        found.update(dict.fromkeys(self.obstacles, "an obstacle"))
        found.update((cell, f"failed robot {name}") for cell, name in self.failed_cells.items())
        return found

    @cached_property
    def failed_cells(self) -> dict[Cell, str]:
        """The failed robots' cells, each with the robot's name."""
        return {cell: robot.name for robot in self.failed for cell in robot.cells}

    @property
    def terrain_obstacles(self) -> frozenset[Cell]:
        """The obstacles that are not failed robots: terrain, walls, boxes."""
        return self.obstacles - self.failed_cells.keys() if self.failed else self.obstacles

    @property
    def open_apertures(self) -> tuple[Aperture, ...]:
        """The apertures robots may enter by (not closed)."""
        return tuple(a for a in self.apertures if not a.closed)

    @property
    def robot_count(self) -> int:
        """The robots that can still work: outside, structure and in transit (failed ones not)."""
        return self.robots + len(self.structure) + len(self.transit)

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

    def failed_goal(self) -> str | None:
        """Why failed robots make the goal unreachable (they hold a goal cell, or every point next to it), or None."""
        goal = self.goal
        if not self.failed:
            return None
        for cell in goal.occupied:
            if cell in self.failed_cells:
                return f"goal cell {list(cell)} is held by failed robot {self.failed_cells[cell]}"
        for pose in goal.poses:
            for cell in pose.cells():
                if cell in self.failed_cells:
                    return f"goal robot {pose} overlaps failed robot {self.failed_cells[cell]} at {list(cell)}"
        lost = ", ".join(r.name for r in self.failed)
        needed = len(set(goal.poses))
        if needed > self.robot_count:
            return (f"the goal needs {needed} robots at its poses, and {self.robot_count} are left "
                    f"(structure, in transit and outside) after failed robots {lost}")
        if len(set(goal.occupied)) > ROBOT_LENGTH * self.robot_count:
            return (f"the goal's {len(set(goal.occupied))} cells need more than the {self.robot_count} robots left "
                    f"after failed robots {lost}")
        if goal.reach is not None and not self.reach_cells():
            return (f"every point next to the reach target {list(goal.reach)} is blocked, by failed robots "
                    + ", ".join(sorted({self.failed_cells[c] for c in neighbours(goal.reach) if c in self.failed_cells})))
        return None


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


def _aperture(node: Node) -> Aperture:
    items = mapping(node, required=("at", "axis"), optional=("closed",), what="an aperture")
    closed = boolean(items["closed"], "closed") if "closed" in items else False
    return Aperture(Pose(_cell(items["at"], "at"), _axis(items["axis"])), closed)


def _name(node: Node) -> str:
    name = text(node, "a robot's name")
    if not NAME.fullmatch(name):
        raise node.fail(f"a robot's name is a lowercase letter, then letters, digits or '_' (64 at most), "
                        f"not {quote(name)}")
    if RESERVED_NAME.fullmatch(name):
        raise node.fail(f"the robot name {quote(name)} is taken by the planning task's coordinates, counters or "
                        "angles: choose another")
    return name


def _site_robots(items: dict[str, Node]) -> dict[str, list[tuple[Pose, str | None, Cell | None, Node]]]:
    """The structure, transit and failed entries: pose, name if given, connector 1 if given, and the node."""
    found: dict[str, list[tuple[Pose, str | None, Cell | None, Node]]] = {}
    for kind in SITE_KINDS:
        entries = []
        for node in sequence(items[kind], kind) if kind in items else []:
            optional = ("name", "connector1") if kind == "transit" else ("name",)
            fields = mapping(node, required=("at", "axis"), optional=optional, what=f"a {kind} robot")
            pose = Pose(_cell(fields["at"], "at"), _axis(fields["axis"]))
            name = _name(fields["name"]) if "name" in fields else None
            first = None
            if "connector1" in fields:
                first = _cell(fields["connector1"], "connector1")
                if first not in (pose.cells()[0], pose.cells()[-1]):
                    raise fields["connector1"].fail(f"connector1 {list(first)} is not an end of the robot at {pose}")
            entries.append((pose, name, first, node))
        found[kind] = entries
    return found


def _names(site: dict[str, list[tuple[Pose, str | None, Cell | None, Node]]]) -> dict[str, list[str]]:
    """Every site robot's name: as given, or the kind's letter and the lowest number not yet taken."""
    given: dict[str, Node] = {}
    for kind in SITE_KINDS:
        for _, name, _, node in site[kind]:
            if name is not None:
                if name in given:
                    raise node.fail(f"two robots are named {quote(name)}")
                given[name] = node
    names: dict[str, list[str]] = {}
    taken = set(given)
    for kind in SITE_KINDS:
        names[kind] = []
        number = 0
        for _, name, _, _ in site[kind]:
            if name is None:
                number += 1
                while f"{DEFAULT_PREFIX[kind]}{number}" in taken:
                    number += 1
                name = f"{DEFAULT_PREFIX[kind]}{number}"
                taken.add(name)
            names[kind].append(name)
    return names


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
    apertures = tuple(_aperture(n) for n in sequence(items["apertures"], "apertures"))
    site = _site_robots(items)
    names = _names(site)
    structure = tuple(pose for pose, _, _, _ in site["structure"])
    transit = tuple(site_robot(n, pose, first) for n, (pose, _, first, _) in zip(names["transit"], site["transit"]))
    failed = tuple(site_robot(n, pose) for n, (pose, _, _, _) in zip(names["failed"], site["failed"]))
    goal, shape = _goal(items["goal"], size)
    failed_cells = frozenset(c for r in failed for c in r.cells)
    problem = Problem(file, size, robots, apertures, obstacles | failed_cells, structure, goal, join([terrain, shape]),
                      tuple(names["structure"]), transit, failed,
                      parse_physics(items["physics"]) if "physics" in items else ())
    nodes = {kind: [entry[3] for entry in site[kind]] for kind in SITE_KINDS}
    _check_layout(problem, items, nodes)
    _check_site(problem, nodes)
    _check_goal(problem, items["goal"])
    return problem


def _check_layout(problem: Problem, items: dict[str, Node], nodes: dict[str, list[Node]]) -> None:
    if not problem.apertures:
        raise items["apertures"].fail("a problem needs at least one aperture")
    taken: dict[Cell, str] = {}
    terrain = problem.terrain_obstacles
    for aperture, node in zip(problem.apertures, sequence(items["apertures"], "apertures")):
        for cell in aperture.pose.cells():
            if not problem.inside(cell):
                raise node.fail(f"the aperture pose reaches {list(cell)}, outside the grid {list(problem.size)}")
            if cell in terrain:
                raise node.fail(f"the aperture pose meets an obstacle at {list(cell)}")
            if cell in problem.anchors:
                raise node.fail(f"the aperture pose lies on an aperture's rail at {list(cell)}")
        for cell in aperture.rail():
            if not problem.inside(cell):
                raise node.fail(
                    f"the aperture's rail would lie at {list(cell)}, outside the grid: robots enter lying on a "
                    "powered rail one cell below the aperture pose, so raise the aperture by one"
                )
            if cell in terrain:
                raise node.fail(f"the aperture's rail meets an obstacle at {list(cell)}")
            taken[cell] = "an aperture's rail"
    placed = [("structure", name, pose.cells()) for name, pose in zip(problem.structure_names, problem.structure)]
    placed += [(kind, r.name, r.cells) for kind in ("transit", "failed") for r in getattr(problem, kind)]
    for (kind, name, cells), node in zip(placed, nodes["structure"] + nodes["transit"] + nodes["failed"]):
        label = f"{kind} robot {name} at {pose_of(cells)}"
        for cell in cells:
            if not problem.inside(cell):
                raise node.fail(f"{label} reaches {list(cell)}, outside the grid {list(problem.size)}")
            if cell in terrain:
                raise node.fail(f"{label} meets an obstacle at {list(cell)}")
            if cell in taken:
                raise node.fail(f"{label} overlaps {taken[cell]} at {list(cell)}")
            taken[cell] = label
    for cell in problem.anchors:
        if problem.inside(cell) and cell in taken and taken[cell] != "an aperture's rail":
            raise items["apertures"].fail(f"an aperture's rail overlaps {taken[cell]}")


def unpowered_structure(problem: Problem) -> tuple[int, str] | None:
    """The first structure robot cut off from every powered rail (failed robots conduct none), with why, or None."""
    index = unpowered_bar(problem.anchors, [pose.cells() for pose in problem.structure])
    if index is None:
        return None
    name = problem.structure_names[index] if problem.structure_names else f"s{index + 1}"
    return index, (f"structure robot {name} at {problem.structure[index]} is not connected to a powered rail, "
                   "through other structure robots or directly (failed robots conduct no power; every robot "
                   "must be connected at all times)")


def ungripped_transit(problem: Problem) -> tuple[int, str] | None:
    """The first transit robot touching no rail or structure connector (nothing would hold it), with why, or None."""
    supported = problem.anchors | {c for pose in problem.structure for c in pose.cells()}
    for index, robot in enumerate(problem.transit):
        if not any(n in supported for c in robot.cells for n in neighbours(c)):
            return index, (f"transit robot {robot.name} at {robot.pose} has nothing to grip: none of its connectors "
                           "touches a rail or a structure connector (failed and transit robots hold no one)")
    return None


def site_conflict(problem: Problem) -> str | None:
    """Why the site cannot stand as stated (the loader's checks on a problem built in memory), or None."""
    for found in (unpowered_structure(problem), ungripped_transit(problem)):
        if found is not None:
            return found[1]
    return None


def _check_site(problem: Problem, nodes: dict[str, list[Node]]) -> None:
    for found, kind in ((unpowered_structure(problem), "structure"), (ungripped_transit(problem), "transit")):
        if found is not None:
            raise nodes[kind][found[0]].fail(found[1])


def _check_goal(problem: Problem, node: Node) -> None:
    """Refuse goals that no plan can reach, on which the simulator and the planning task would disagree."""
    goal = problem.goal
    items = node.value
    if goal.reach is not None and not problem.reach_cells() and problem.failed_goal() is None:
        raise items["reach"].fail(f"no point next to the reach target {list(goal.reach)} can hold a robot: "
                                  "each is outside the grid, an obstacle or an aperture's rail")
    occupied = items.get("occupied")
    cell_nodes = occupied.value if occupied is not None and isinstance(occupied.value, list) else None
    for index, cell in enumerate(goal.occupied):
        why = problem.forbidden(cell) if cell not in problem.failed_cells else ""  # a failed robot: no plan, not bad input
        if why:
            where = cell_nodes[index] if cell_nodes is not None else occupied
            raise where.fail(f"goal cell {list(cell)} is {why}: a robot's connector can never be there")
    robots = problem.robot_count
    if len(set(goal.occupied)) > ROBOT_LENGTH * robots:
        raise occupied.fail(f"{len(set(goal.occupied))} goal cells need more than the {robots} robots there are")
    pose_nodes = items["robots"].value if "robots" in items else []
    claimed: dict[Cell, Pose] = {}
    for pose, pose_node in zip(goal.poses, pose_nodes):
        for cell in pose.cells():
            why = problem.forbidden(cell) if cell not in problem.failed_cells else ""
            if why:
                raise pose_node.fail(f"goal robot {pose} reaches {list(cell)}, which is {why}")
            other = claimed.setdefault(cell, pose)
            if other != pose:
                raise pose_node.fail(f"goal robot {pose} overlaps goal robot {other} at {list(cell)}")
    if len(set(goal.poses)) > robots:
        raise items["robots"].fail(f"{len(set(goal.poses))} goal robots, but only {robots} robots")


def load_problem(path: Path | str) -> Problem:
    return parse_problem(load_yaml(path))
