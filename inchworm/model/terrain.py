"""Terrain: meshes and heightmaps named in a problem file, turned into obstacle and goal cells.

The problem loader calls this module; everything downstream sees plain cells. The rule a
lattice point follows is defined in ``docs/model.md`` ("Terrain"): a point is an obstacle
when it lies inside a watertight solid, or when the surface passes closer than half a cell.
Both tests are vectorised over (triangle, lattice point) pairs near each triangle.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from PIL import Image, UnidentifiedImageError

from inchworm.dsl.source import Node, mapping, number, sequence
from inchworm.errors import quote
from inchworm.model.geometry import Cell

if TYPE_CHECKING:
    import trimesh

MARGIN = 0.5  # a surface closer than this (lattice units) blocks a point
TOLERANCE = 1e-6  # distances within this of MARGIN count as touching, not blocking
PAIR_CHUNK = 1 << 20  # (triangle, point) pairs handled per numpy batch
MESH_KEYS = ("mesh", "scale", "offset")
HEIGHTMAP_KEYS = ("heightmap", "scale")
HEIGHTMAP_FORMATS = (".npy", ".png")


@dataclass(frozen=True, eq=False)
class Surface:
    """A mesh from the problem file in lattice units, kept so the viewer can draw it."""

    source: str  # the file as the problem names it
    role: str  # "obstacle" or "goal"
    vertices: np.ndarray  # (n, 3) float, lattice units
    faces: np.ndarray  # (m, 3) int


@dataclass(frozen=True, eq=False)
class Terrain:
    """What the problem's meshes and heightmaps left behind besides cells."""

    surfaces: tuple[Surface, ...] = ()
    load_seconds: float = 0.0  # reading mesh and heightmap files
    voxelise_seconds: float = 0.0  # turning them into cells


# --- voxelisation -------------------------------------------------------------------------


def _pairs(low: np.ndarray, high: np.ndarray) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Every (item, integer point) with ``low[item] <= point <= high[item]`` per axis, in batches.

    ``low`` and ``high`` are (n, d) integer arrays; yields item indices (k,) and points (k, d).
    """
    extent = np.maximum(high - low + 1, 0)
    counts = np.prod(extent, axis=1)
    ends = np.cumsum(counts)
    start = 0
    while start < len(counts):
        done = ends[start - 1] if start else 0
        stop = max(int(np.searchsorted(ends, done + PAIR_CHUNK, side="right")), start + 1)
        items = np.repeat(np.arange(start, stop), counts[start:stop])
        local = np.arange(len(items)) - np.repeat(ends[start:stop] - counts[start:stop] - done, counts[start:stop])
        points = np.empty((len(items), low.shape[1]), dtype=np.int64)
        for axis in range(low.shape[1] - 1, -1, -1):
            size = extent[items, axis]
            points[:, axis] = low[items, axis] + local % size
            local = local // size
        yield items, points
        start = stop


def _clip_box(low: np.ndarray, high: np.ndarray, size: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Integer point ranges covering ``[low, high]``, clipped to the grid."""
    top = np.array(size) - 1
    return np.maximum(np.ceil(low), 0).astype(np.int64), np.minimum(np.floor(high), top).astype(np.int64)


def shell(triangles: np.ndarray, size: tuple[int, int, int], margin: float = MARGIN) -> np.ndarray:
    """The points of the grid closer than ``margin`` to some triangle, as a boolean (X, Y, Z) grid."""
    import trimesh  # a second to import: loaded only when a problem holds a mesh

    grid = np.zeros(size, dtype=bool)
    if len(triangles) == 0:
        return grid
    low, high = _clip_box(triangles.min(axis=1) - margin, triangles.max(axis=1) + margin, size)
    for items, points in _pairs(low, high):
        nearest = trimesh.triangles.closest_point(triangles[items], points.astype(float))
        near = np.einsum("ij,ij->i", nearest - points, nearest - points) < (margin - TOLERANCE) ** 2
        hit = points[near]
        grid[hit[:, 0], hit[:, 1], hit[:, 2]] = True
    return grid


def _edge_function(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``cross(b - a, p - a)`` in 2D, computed along the edge's lexicographic direction so that
    the two triangles sharing an edge get exactly opposite values."""
    swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] > b[:, 1]))
    first, second = np.where(swap[:, None], b, a), np.where(swap[:, None], a, b)
    value = (second[:, 0] - first[:, 0]) * (p[:, 1] - first[:, 1]) - (second[:, 1] - first[:, 1]) * (p[:, 0] - first[:, 0])
    return np.where(swap, -value, value)


def _owns(a: np.ndarray, b: np.ndarray, value: np.ndarray) -> np.ndarray:
    """Inside edge ``a -> b`` of a counter-clockwise triangle, ties going to top and left edges."""
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    return (value > 0) | ((value == 0) & ((dy < 0) | ((dy == 0) & (dx < 0))))


def solid(triangles: np.ndarray, size: tuple[int, int, int]) -> np.ndarray:
    """The points of the grid inside a closed surface, by the winding number of a ray cast up (+z).

    Each triangle counts +1 (facing up) or -1 (facing down) for the points of every vertical
    lattice line it covers below it; a point with a non-zero sum is inside. Lines through an
    edge or vertex are given to exactly one of the triangles that share it (the top-left rule
    of rasterisers), so no crossing is counted twice or lost.
    """
    X, Y, Z = size
    xy = triangles[:, :, :2]
    area = _edge_function(xy[:, 0], xy[:, 1], xy[:, 2])
    keep = area != 0
    triangles, xy, area = triangles[keep], xy[keep], area[keep]
    flip = area < 0
    ordered = triangles.copy()
    ordered[flip, 1], ordered[flip, 2] = triangles[flip, 2], triangles[flip, 1]
    sign = np.where(flip, -1, 1)
    flat = ordered[:, :, :2]
    low, high = _clip_box(flat.min(axis=1), flat.max(axis=1), (X, Y))
    starts = np.zeros(X * Y * (Z + 1), dtype=np.int64)
    for items, points in _pairs(low, high):
        a, b, c = flat[items, 0], flat[items, 1], flat[items, 2]
        p = points.astype(float)
        wa, wb, wc = _edge_function(b, c, p), _edge_function(c, a, p), _edge_function(a, b, p)
        inside = _owns(b, c, wa) & _owns(c, a, wb) & _owns(a, b, wc)
        items, points = items[inside], points[inside]
        z = (wa[inside] * ordered[items, 0, 2] + wb[inside] * ordered[items, 1, 2]
             + wc[inside] * ordered[items, 2, 2]) / np.abs(area[items])
        top = np.clip(np.ceil(z), 0, Z).astype(np.int64)  # the crossing covers points k < z
        column = (points[:, 0] * Y + points[:, 1]) * (Z + 1)
        starts += np.bincount(column, weights=sign[items], minlength=len(starts)).astype(np.int64)
        starts -= np.bincount(column + top, weights=sign[items], minlength=len(starts)).astype(np.int64)
    winding = np.cumsum(starts.reshape(X, Y, Z + 1), axis=2)[:, :, :Z]
    return winding != 0


def voxelise(triangles: np.ndarray, size: tuple[int, int, int], watertight: bool) -> np.ndarray:
    """Obstacle points of a mesh given as (n, 3, 3) triangles in lattice units: docs/model.md's rule."""
    cells = shell(triangles, size)
    if watertight:
        cells |= solid(triangles, size)
    return cells


def heightmap_cells(heights: np.ndarray, size: tuple[int, int, int]) -> np.ndarray:
    """Points with ``z < heights[x][y]`` (heights in whole cells, the map at most the grid's X by Y)."""
    grid = np.zeros(size, dtype=bool)
    hx, hy = heights.shape
    grid[:hx, :hy] = np.arange(size[2])[None, None, :] < heights[:, :, None]
    return grid


def grid_cells(grid: np.ndarray) -> frozenset[Cell]:
    return frozenset(map(tuple, np.argwhere(grid).tolist()))


# --- reading the problem file's entries ---------------------------------------------------


def _scale(items: dict[str, Node]) -> float:
    if "scale" not in items:
        return 1.0
    scale = number(items["scale"], "scale")
    if scale <= 0:
        raise items["scale"].fail(f"scale must be positive, not {items['scale'].value!r}")
    return scale


def _offset(items: dict[str, Node]) -> np.ndarray:
    if "offset" not in items:
        return np.zeros(3)
    node = items["offset"]
    values = sequence(node, "offset")
    if len(values) != 3:
        raise node.fail("offset must be three numbers [x, y, z] (lattice units)")
    return np.array([number(v, "an offset") for v in values])


def _file(node: Node, what: str, formats: tuple[str, ...] = ()) -> tuple[Path, str]:
    """The file a ``mesh:`` or ``heightmap:`` value names, relative to the problem file."""
    if not isinstance(node.value, str) or not node.value.strip():
        raise node.fail(f"{what} must be a file name")
    name = node.value
    path = Path(node.pos.file).parent / name
    if formats and path.suffix.lower() not in formats:
        raise node.fail(f"{what} '{name}' must be a {' or '.join(formats)} file")
    try:
        found = path.is_file()
    except OSError as error:  # a name too long for the file system
        raise node.fail(f"cannot read {what} {quote(name)}: {error.strerror or error}") from None
    if not found:
        raise node.fail(f"cannot read {what} {quote(name)}: no such file")
    return path, name


def read_mesh(node: Node) -> tuple[trimesh.Trimesh, str]:
    """The mesh a ``mesh:`` value names, all of its parts in one, in the file's own units."""
    path, name = _file(node, "mesh")
    import trimesh

    try:
        loaded = trimesh.load(path, force="mesh")
    except Exception as error:  # trimesh raises many kinds for a damaged or unknown file
        raise node.fail(f"cannot read mesh '{name}': {error or type(error).__name__}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise node.fail(f"mesh '{name}' holds no triangles")
    if not np.all(np.isfinite(loaded.vertices)):
        raise node.fail(f"mesh '{name}' has vertices that are not finite numbers")
    return loaded, name


def _lattice(mesh: trimesh.Trimesh, items: dict[str, Node]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices in lattice units (``point * scale + offset``) and faces."""
    vertices = np.asarray(mesh.vertices, dtype=float) * _scale(items) + _offset(items)
    return vertices, np.asarray(mesh.faces, dtype=np.int64)


def _describe_bounds(vertices: np.ndarray) -> str:
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    return f"[{', '.join(f'{v:.3g}' for v in low)}] to [{', '.join(f'{v:.3g}' for v in high)}]"


def mesh_obstacle(items: dict[str, Node], size: tuple[int, int, int]) -> tuple[frozenset[Cell], Terrain]:
    """The obstacle cells of ``{mesh: FILE, scale: S, offset: [x, y, z]}``; points outside the grid are dropped."""
    node = items["mesh"]
    started = time.perf_counter()
    mesh, name = read_mesh(node)
    vertices, faces = _lattice(mesh, items)
    watertight = bool(mesh.is_watertight)
    loaded = time.perf_counter()
    grid = voxelise(vertices[faces], size, watertight)
    voxelised = time.perf_counter()
    if not grid.any():
        raise node.fail(f"mesh '{name}' misses the grid {list(size)}: in lattice units it spans "
                        f"{_describe_bounds(vertices)} (cell = point * scale + offset)")
    if not watertight:
        print(f"{node.pos}: warning: mesh '{name}' is not watertight: only its surface "
              "(points closer than half a cell) becomes obstacle", file=sys.stderr)
    surface = Surface(name, "obstacle", vertices, faces)
    return grid_cells(grid), Terrain((surface,), loaded - started, voxelised - loaded)


def goal_shape(node: Node, size: tuple[int, int, int]) -> tuple[tuple[Cell, ...], Terrain]:
    """The cells of ``occupied: {mesh: FILE, scale: S, offset: [...]}``: the points on the shape's surface."""
    items = mapping(node, required=("mesh",), optional=MESH_KEYS, what="a goal shape")
    started = time.perf_counter()
    mesh, name = read_mesh(items["mesh"])
    vertices, faces = _lattice(mesh, items)
    loaded = time.perf_counter()
    padded = shell(vertices[faces] + 1, tuple(s + 2 for s in size))  # one point more on every side
    voxelised = time.perf_counter()
    inner = padded[1:-1, 1:-1, 1:-1]
    if not inner.any():
        raise items["mesh"].fail(f"the goal shape '{name}' misses the grid {list(size)}: in lattice units it "
                                 f"spans {_describe_bounds(vertices)}")
    if padded.sum() != inner.sum():
        raise items["mesh"].fail(f"the goal shape '{name}' reaches outside the grid {list(size)}: in lattice "
                                 f"units it spans {_describe_bounds(vertices)}")
    cells = tuple(sorted(grid_cells(inner)))
    return cells, Terrain((Surface(name, "goal", vertices, faces),), loaded - started, voxelised - loaded)


def read_heightmap(node: Node, scale: float, scale_given: bool) -> tuple[np.ndarray, str]:
    """The map a ``heightmap:`` value names as floats in cells, indexed ``[x][y]``."""
    path, name = _file(node, "heightmap", HEIGHTMAP_FORMATS)
    if path.suffix.lower() == ".npy":
        try:
            values = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError) as error:
            raise node.fail(f"cannot read heightmap '{name}': {error}") from None
        if not isinstance(values, np.ndarray) or values.dtype.kind not in "biuf":
            raise node.fail(f"heightmap '{name}' must hold numbers, not {getattr(values, 'dtype', type(values))}")
    else:
        if not scale_given:
            raise node.fail("a PNG heightmap needs 'scale:', the height in cells of one grey level")
        try:
            with Image.open(path) as image:
                if image.mode not in ("1", "L", "I;16", "I"):
                    raise node.fail(f"heightmap '{name}' must be a grayscale PNG, not mode {image.mode}")
                pixels = np.asarray(image, dtype=np.int64)
        except (OSError, UnidentifiedImageError, ValueError) as error:
            raise node.fail(f"cannot read heightmap '{name}': {error}") from None
        values = pixels[::-1].T  # x along the image's columns, y up the image (its bottom row is y = 0)
    if values.ndim != 2 or 0 in values.shape:
        raise node.fail(f"heightmap '{name}' must be a 2D array indexed [x][y], not of shape {list(values.shape)}")
    heights = values.astype(float) * scale
    bad = ~np.isfinite(heights)
    if bad.any():
        x, y = np.argwhere(bad)[0]
        raise node.fail(f"heightmap '{name}' holds {values[x, y]} at [{x}][{y}]: heights must be finite numbers")
    if (heights < 0).any():
        x, y = np.argwhere(heights < 0)[0]
        raise node.fail(f"heightmap '{name}' holds a negative height {values[x, y]} at [{x}][{y}]")
    return heights, name


def heightmap_surface(heights: np.ndarray, size: tuple[int, int, int], name: str) -> Surface:
    """The ground a heightmap describes, at the top faces of its columns, for drawing."""
    hx, hy = heights.shape
    xs, ys = np.meshgrid(np.arange(hx, dtype=float), np.arange(hy, dtype=float), indexing="ij")
    vertices = np.stack([xs, ys, np.minimum(heights, size[2]) - 0.5], axis=-1).reshape(-1, 3)
    index = np.arange(hx * hy).reshape(hx, hy)
    a, b, c, d = index[:-1, :-1], index[1:, :-1], index[1:, 1:], index[:-1, 1:]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return Surface(name, "obstacle", vertices, faces)


def heightmap_obstacle(items: dict[str, Node], size: tuple[int, int, int]) -> tuple[frozenset[Cell], Terrain]:
    """The obstacle cells of ``{heightmap: FILE, scale: S}``: points with ``z < h[x][y]``, h rounded up."""
    node = items["heightmap"]
    started = time.perf_counter()
    heights, name = read_heightmap(node, _scale(items), "scale" in items)
    if heights.shape[0] > size[0] or heights.shape[1] > size[1]:
        raise node.fail(f"heightmap '{name}' is {heights.shape[0]} by {heights.shape[1]}, larger than the grid's "
                        f"{size[0]} by {size[1]} (X by Y)")
    loaded = time.perf_counter()
    cells = grid_cells(heightmap_cells(np.ceil(heights - TOLERANCE), size))
    voxelised = time.perf_counter()
    surfaces = (heightmap_surface(heights, size, name),) if min(heights.shape) > 1 else ()
    return cells, Terrain(surfaces, loaded - started, voxelised - loaded)


def join(terrains: list[Terrain]) -> Terrain:
    return Terrain(tuple(s for t in terrains for s in t.surfaces), sum(t.load_seconds for t in terrains),
                   sum(t.voxelise_seconds for t in terrains))
