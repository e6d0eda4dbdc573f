"""Geometry of the lattice as plain trimesh meshes and line segments, in lattice units.

A connector point ``(x, y, z)`` is the centre of a unit cell; a robot is four connector
cubes joined by three short bridges, with connector 1 drawn as a separate cube so its end
can be coloured. Every function takes arrays of cells and returns one merged mesh (or an
``(n, 2, 3)`` array of segments), so a whole state costs a handful of buffers.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import trimesh

from inchworm.model.geometry import DIRECTIONS, ROBOT_LENGTH, Cell, Pose, add
from inchworm.model.terrain import Surface
from inchworm.viewer import palette

VIEW_DIRECTION = (0.55, -1.0, 0.85)  # from the framed centre towards the camera, z up
FOV = 50.0  # vertical field of view set on meshcat's camera (its default, 75, distorts a lot)

CONNECTOR = 0.84  # edge of a connector cube; the gap between two cubes is 1 - CONNECTOR
BRIDGE = 0.6  # cross-section of the bridge joining two connectors of one robot

_UNIT = trimesh.creation.box()
_BOX_VERTICES = np.asarray(_UNIT.vertices, dtype=float)
_BOX_FACES = np.asarray(_UNIT.faces, dtype=np.int64)


def empty() -> trimesh.Trimesh:
    return trimesh.Trimesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), process=False)


def boxes(centres: np.ndarray, extents: np.ndarray) -> trimesh.Trimesh:
    """Axis-aligned boxes, one per row of ``centres`` (n, 3) and ``extents`` (n, 3) or (3,)."""
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    if len(centres) == 0:
        return empty()
    extents = np.broadcast_to(np.asarray(extents, dtype=float), centres.shape)
    vertices = _BOX_VERTICES[None] * extents[:, None] + centres[:, None]
    faces = _BOX_FACES[None] + 8 * np.arange(len(centres))[:, None, None]
    return trimesh.Trimesh(vertices.reshape(-1, 3), faces.reshape(-1, 3), process=False)


def merge(meshes: Iterable[trimesh.Trimesh]) -> trimesh.Trimesh:
    parts = [m for m in meshes if len(m.faces)]
    if not parts:
        return empty()
    vertices = np.concatenate([m.vertices for m in parts])
    offsets = np.cumsum([0] + [len(m.vertices) for m in parts[:-1]])
    faces = np.concatenate([m.faces + o for m, o in zip(parts, offsets)])
    return trimesh.Trimesh(vertices, faces, process=False)


def _bars(robots: Sequence[Sequence[Cell]]) -> np.ndarray:
    return np.asarray(robots, dtype=float).reshape(-1, ROBOT_LENGTH, 3)


def robot_bodies(robots: Sequence[Sequence[Cell]]) -> trimesh.Trimesh:
    """Connectors 2 to 4 of each robot and the three bridges; cells are given connector 1 first."""
    bars = _bars(robots)
    if len(bars) == 0:
        return empty()
    cubes = boxes(bars[:, 1:].reshape(-1, 3), (CONNECTOR,) * 3)
    middles = (bars[:, 1:] + bars[:, :-1]) / 2
    along = np.abs(bars[:, 1:] - bars[:, :-1])
    bridge = along * (1 - CONNECTOR) + (1 - along) * BRIDGE
    return merge([cubes, boxes(middles.reshape(-1, 3), bridge.reshape(-1, 3))])


def robot_heads(robots: Sequence[Sequence[Cell]]) -> trimesh.Trimesh:
    """The cube of connector 1 of each robot: it marks which end the robot's orientation starts at."""
    bars = _bars(robots)
    return boxes(bars[:, 0], (CONNECTOR,) * 3)


def coloured_bars(robots: Sequence[Sequence[Cell]], connectors: np.ndarray,
                  bridges: np.ndarray) -> tuple[trimesh.Trimesh, np.ndarray]:
    """Whole robots in one mesh and an rgb per vertex: each connector cube in ``connectors`` (n, 4, 3), each
    bridge in ``bridges`` (n, 3, 3)."""
    bars = _bars(robots)
    if len(bars) == 0:
        return empty(), np.zeros((0, 3))
    cubes = boxes(bars.reshape(-1, 3), (CONNECTOR,) * 3)
    middles = (bars[:, 1:] + bars[:, :-1]) / 2
    along = np.abs(bars[:, 1:] - bars[:, :-1])
    bridge = along * (1 - CONNECTOR) + (1 - along) * BRIDGE
    mesh = merge([cubes, boxes(middles.reshape(-1, 3), bridge.reshape(-1, 3))])
    per_box = len(_BOX_VERTICES)
    colours = np.concatenate([np.repeat(np.asarray(connectors, dtype=float).reshape(-1, 3), per_box, axis=0),
                              np.repeat(np.asarray(bridges, dtype=float).reshape(-1, 3), per_box, axis=0)])
    return mesh, colours


def robot_volume() -> float:
    """The volume of one robot as drawn: four connector cubes and three bridges."""
    return ROBOT_LENGTH * CONNECTOR**3 + (ROBOT_LENGTH - 1) * (1 - CONNECTOR) * BRIDGE**2


def robots_mesh(robots: Sequence[Sequence[Cell]]) -> trimesh.Trimesh:
    """Whole robots (or rails, which are drawn like robots) in one mesh."""
    return merge([robot_bodies(robots), robot_heads(robots)])


def cubes(cells: Iterable[Cell], edge: float) -> trimesh.Trimesh:
    """A cube of ``edge`` centred on each cell."""
    return boxes(np.asarray(list(cells), dtype=float).reshape(-1, 3), (edge,) * 3)


def _pose_extents(poses: Iterable[Pose], thickness: float) -> tuple[np.ndarray, np.ndarray]:
    poses = list(poses)
    centres = np.array([np.mean(p.cells(), axis=0) for p in poses], dtype=float).reshape(-1, 3)
    extents = np.full((len(poses), 3), thickness)
    extents[np.arange(len(poses)), [p.axis for p in poses]] = ROBOT_LENGTH - (1 - thickness)
    return centres, extents


def pose_boxes(poses: Iterable[Pose], thickness: float) -> trimesh.Trimesh:
    """One box around the four cells of each pose, ``thickness`` wide across the axis."""
    return boxes(*_pose_extents(poses, thickness))


def pose_edges(poses: Iterable[Pose], thickness: float) -> np.ndarray:
    """The edges of ``pose_boxes`` as (12 n, 2, 3) segments."""
    centres, extents = _pose_extents(poses, thickness)
    edges = [wire_box(c - e / 2, c + e / 2) for c, e in zip(centres, extents)]
    return np.concatenate(edges) if edges else np.zeros((0, 2, 3))


def pose_crosses(poses: Iterable[Pose], thickness: float) -> np.ndarray:
    """Both diagonals of the four long faces of each pose box, as (8 n, 2, 3) segments: the pose crossed out."""
    poses = list(poses)
    centres, extents = _pose_extents(poses, thickness)
    segments = []
    for pose, centre, extent in zip(poses, centres, extents):
        corners = box_corners(centre - extent / 2, centre + extent / 2)
        for axis in (a for a in range(3) if a != pose.axis):
            across = 7 ^ 1 << axis
            segments += [[corners[i], corners[i ^ across]] for i in range(8) if i < i ^ across]
    return np.array(segments, dtype=float).reshape(-1, 2, 3)


def cell_surface(cells: Iterable[Cell]) -> trimesh.Trimesh:
    """The outer faces of a set of unit cells: faces shared by two cells are left out."""
    filled = set(cells)
    quads: list[np.ndarray] = []
    for direction in DIRECTIONS:
        exposed = [c for c in filled if add(c, direction.vector) not in filled]
        if not exposed:
            continue
        normal = np.array(direction.vector, dtype=float)
        a, b = np.eye(3)[[axis for axis in range(3) if axis != direction.axis]]
        square = (normal + np.array([-a - b, a - b, a + b, b - a])) / 2
        if np.dot(np.cross(a, b), normal) < 0:
            square = square[::-1]
        quads.append(np.asarray(exposed, dtype=float)[:, None] + square[None])
    if not quads:
        return empty()
    vertices = np.concatenate(quads).reshape(-1, 3)
    base = 4 * np.arange(len(vertices) // 4)[:, None]
    faces = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]])
    return trimesh.Trimesh(vertices, faces, process=False)


def surface_mesh(surface: Surface) -> trimesh.Trimesh:
    """A terrain or goal mesh from the problem file, in lattice units."""
    return trimesh.Trimesh(surface.vertices, surface.faces, process=False)


def coloured_surfaces(surfaces: Sequence[Surface]) -> list[trimesh.Trimesh]:
    """The problem's meshes with translucent face colours, as the viewer draws them."""
    styles = {"obstacle": palette.TERRAIN, "goal": palette.GOAL_SHAPE}
    return [coloured(surface_mesh(s), styles[s.role].rgb, styles[s.role].opacity) for s in surfaces]


def box_corners(low: Sequence[float], high: Sequence[float]) -> np.ndarray:
    """The 8 corners of an axis-aligned box; bit ``k`` of a corner's index picks ``high`` on axis ``k``."""
    return np.array([[(low, high)[i >> k & 1][k] for k in range(3)] for i in range(8)], dtype=float)


def wire_box(low: Sequence[float], high: Sequence[float]) -> np.ndarray:
    """The 12 edges of an axis-aligned box as (12, 2, 3) segments."""
    corners = box_corners(low, high)
    edges = [(i, i | 1 << k) for i in range(8) for k in range(3) if not i >> k & 1]
    return np.array([[corners[i], corners[j]] for i, j in edges])


def grid_bounds(size: Sequence[int]) -> np.ndarray:
    """The wire box around all connector points of a grid of ``size``."""
    return wire_box([-0.5] * 3, [s - 0.5 for s in size])


def floor_lines(size: Sequence[int]) -> np.ndarray:
    """The cell lines of the floor ``z = -0.5`` under the grid."""
    x_size, y_size = size[0], size[1]
    xs = [[[x - 0.5, -0.5, -0.5], [x - 0.5, y_size - 0.5, -0.5]] for x in range(1, x_size)]
    ys = [[[-0.5, y - 0.5, -0.5], [x_size - 0.5, y - 0.5, -0.5]] for y in range(1, y_size)]
    return np.array(xs + ys, dtype=float).reshape(-1, 2, 3)


def coloured(mesh: trimesh.Trimesh, rgb: Sequence[float], opacity: float = 1.0) -> trimesh.Trimesh:
    """A copy of ``mesh`` with every face in one colour (components in 0..1)."""
    result = mesh.copy()
    if len(result.faces):
        rgba = np.array([*(round(255 * c) for c in rgb), round(255 * opacity)], dtype=np.uint8)
        result.visual.face_colors = np.tile(rgba, (len(result.faces), 1))
    return result


def coloured_robots(structure: Sequence[Sequence[Cell]], transit: Sequence[Sequence[Cell]],
                    failed: Sequence[Sequence[Cell]] = ()) -> trimesh.Trimesh:
    """Structure and transit robots in one mesh with face colours, connector 1 marked; failed robots whole in theirs."""
    parts = [
        coloured(robot_bodies(structure), palette.STRUCTURE.rgb),
        coloured(robot_bodies(transit), palette.TRANSIT.rgb),
        coloured(robot_heads(list(structure) + list(transit)), palette.CONNECTOR1.rgb),
        coloured(robots_mesh(failed), palette.FAILED.rgb),
    ]
    parts = [p for p in parts if len(p.faces)]
    return trimesh.util.concatenate(parts) if parts else empty()


def frame_camera(cells: np.ndarray, hud_fraction: float,
                 direction: Sequence[float] = VIEW_DIRECTION) -> tuple[np.ndarray, np.ndarray]:
    """The target and camera offset that show every cell above the HUD band of the view.

    The view ``direction`` points from the target towards the camera; the distance is the
    smallest at which each corner of the cells' box projects inside the view (aspect 1.25 or
    wider), and the target is lowered so the box sits in the part of the view the HUD leaves free.
    """
    low, high = cells.min(axis=0) - 0.5, cells.max(axis=0) + 0.5
    centre = (low + high) / 2
    back = np.array(direction, dtype=float) / np.linalg.norm(direction)
    forward = -back
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    corners = box_corners(low, high) - centre
    tan_v = math.tan(math.radians(FOV / 2))
    tan_h = tan_v * 1.25
    free = (1 - hud_fraction) * 0.92
    depth = corners @ forward
    distance = float(max(np.max(np.abs(corners @ right) / tan_h - depth),
                         np.max(np.abs(corners @ up) / (tan_v * free) - depth), 1.0))
    target = centre - up * hud_fraction * tan_v * distance
    return target, back * distance
