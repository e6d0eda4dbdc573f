"""The assembly benchmark's task set: what users build, as problem files.

Cubes (the pinwheel frame of examples/cube.yaml, by robot poses or by cells) far from the
aperture, several cubes, bridges over walls, high 3D reach targets and floor targets; the
eight symmetries of the floor plan (``transformed``), which the action packs share, so a
copy has a plan exactly when its original has; and seeded draws of the classes users build
(``fresh_tasks``), each class drawing its own room, apertures, obstacles and goal at any
position and under a random symmetry. Nothing in a class is tuned to a position:
acceptance draws other seeds.

    python benchmarks/assembly_tasks.py --seed 3 --per-class 2 -o /tmp/fresh   # write problem files
"""

from __future__ import annotations

import argparse
import random
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from inchworm.model.geometry import Pose
from inchworm.model.symmetry import SYMMETRIES, Symmetry

# The pinwheel cube of examples/cube.yaml: 12 canonical poses around a 5 x 5 x 6 box.
CUBE_POSES = [
    ((0, 0, 0), "x"), ((4, 0, 0), "y"), ((1, 4, 0), "x"), ((0, 1, 0), "y"),
    ((0, 0, 1), "z"), ((4, 0, 1), "z"), ((4, 4, 1), "z"), ((0, 4, 1), "z"),
    ((0, 0, 5), "x"), ((4, 0, 5), "y"), ((1, 4, 5), "x"), ((0, 1, 5), "y"),
]
AXIS = {"x": 0, "y": 1, "z": 2}
CUBE_SIZE = (5, 5, 6)


@dataclass(frozen=True)
class BenchTask:
    name: str
    family: str
    gs: int
    problem: dict
    actions: tuple[str, ...] = ("paper", "bridge")
    files: dict = field(default_factory=dict, compare=False)  # name: heights [x][y] (.npy) or a trimesh mesh


def _pose(symmetry: Symmetry, pose: dict, size: list[int]) -> dict:
    """A pose ``{at, axis}`` of a problem file, moved and named again canonically."""
    moved = symmetry.pose(Pose(tuple(pose["at"]), AXIS[pose["axis"]]), size)
    return dict(pose, at=list(moved.origin), axis="xyz"[moved.axis])


def _cell(symmetry: Symmetry, cell: list[int], size: list[int]) -> list[int]:
    return list(symmetry.cell(tuple(cell), size))


def _moved_box(symmetry: Symmetry, box: dict, size: list[int]) -> dict:
    corners = symmetry.points(np.array([box["min"], box["max"]]), size)
    return {"min": [int(v) for v in corners.min(axis=0)], "max": [int(v) for v in corners.max(axis=0)]}


def _heights(symmetry: Symmetry, heights: np.ndarray, size: list[int]) -> np.ndarray:
    full = np.zeros(size[:2], dtype=float)
    full[:heights.shape[0], :heights.shape[1]] = heights
    full = full.T if symmetry.swap else full
    full = full[::-1] if symmetry.flip_x else full
    return np.ascontiguousarray(full[:, ::-1] if symmetry.flip_y else full)




def _aperture() -> list[dict]:
    return [{"at": [0, 0, 1], "axis": "x"}]


def cube_poses(corner: tuple[int, int, int]) -> list[dict]:
    return [{"at": [corner[0] + o[0], corner[1] + o[1], corner[2] + o[2]], "axis": a} for o, a in CUBE_POSES]


def cube_cells(corner: tuple[int, int, int]) -> list[list[int]]:
    cells: dict[tuple[int, int, int], None] = {}
    for offset, axis in CUBE_POSES:
        for k in range(4):
            cell = [corner[i] + offset[i] for i in range(3)]
            cell[AXIS[axis]] += k
            cells[tuple(cell)] = None
    return [list(c) for c in cells]


def cube(gs: int, distance: int, by: str = "poses") -> BenchTask:
    """One cube whose near face is ``distance`` cells past the aperture's rail (x = 4 is adjacent)."""
    corner = (4 + distance, 0, 0)
    goal = {"robots": cube_poses(corner)} if by == "poses" else {"occupied": cube_cells(corner)}
    problem = {"grid": gs, "robots": 12 + 2 * distance, "apertures": _aperture(), "goal": goal}
    return BenchTask(f"cube-{by}-gs{gs}-d{distance}", f"cube by {by}", gs, problem)


def cubes(gs: int, count: int, gap: int = 1, distance: int = 0) -> BenchTask:
    """``count`` cubes side by side along x, ``gap`` cells apart."""
    poses: list[dict] = []
    for k in range(count):
        poses += cube_poses((4 + distance + k * (CUBE_SIZE[0] + gap), 0, 0))
    problem = {"grid": gs, "robots": 12 * count + 2 * distance + 4 * count, "apertures": _aperture(),
               "goal": {"robots": poses}}
    return BenchTask(f"cubes{count}-gs{gs}-d{distance}", "several cubes", gs, problem)


def bridge(gs: int, height: int, length: int | None = None) -> BenchTask:
    """A wall 3 thick and ``height`` high across the room; the target past it, on the floor for walls up to
    5 high (a hung post reaches four connectors down from the beam), otherwise on the wall's far face."""
    length = gs if length is None else length
    wall = length // 2
    size = [length, min(gs, 5), max(height + 3, 7)] if gs <= 20 else [length, gs, gs]
    problem = {
        "grid": size, "robots": gs, "apertures": _aperture(),
        "obstacles": [{"box": {"min": [wall, 0, 0], "max": [wall + 2, size[1] - 1, height - 1]}}],
        "goal": {"reach": [wall + 3, min(size[1] - 1, gs // 4), max(0, height - 5)]},
    }
    return BenchTask(f"bridge-gs{gs}-h{height}", "bridge over a wall", gs, problem)


def reach(gs: int, target: tuple[int, int, int], family: str, actions: tuple[str, ...]) -> BenchTask:
    problem = {"grid": gs, "robots": gs, "apertures": _aperture(), "goal": {"reach": list(target)}}
    x, y, z = target
    return BenchTask(f"{family.split()[0]}-gs{gs}-{x}-{y}-{z}", family, gs, problem, actions)


def high(gs: int, rng: random.Random) -> BenchTask:
    target = (rng.randrange(gs // 3, gs - 1), rng.randrange(gs // 3, gs - 1), rng.randrange(gs // 2, gs - 1))
    return reach(gs, target, "high 3D target", ("paper", "bridge"))


def floor(gs: int, rng: random.Random) -> BenchTask:
    target = (rng.randrange(gs // 2, gs), rng.randrange(gs // 2, gs), 0)
    return reach(gs, target, "floor target", ("paper",))


def _grid_size(grid: int | list[int]) -> list[int]:
    return [grid] * 3 if isinstance(grid, int) else list(grid)


def transformed(task: BenchTask, symmetry: Symmetry) -> BenchTask:
    """``task`` under ``symmetry``: grid, apertures, obstacles (boxes, cells, heightmaps), goal and meshes."""
    size = _grid_size(task.problem["grid"])
    problem = dict(task.problem)
    if isinstance(problem["grid"], list):
        problem["grid"] = list(symmetry.size(size))
    problem["apertures"] = [_pose(symmetry, a, size) for a in problem["apertures"]]
    obstacles = []
    for obstacle in problem.get("obstacles", []):
        if "box" in obstacle:
            obstacles.append({"box": _moved_box(symmetry, obstacle["box"], size)})
        elif "cells" in obstacle:
            obstacles.append({"cells": [_cell(symmetry, c, size) for c in obstacle["cells"]]})
        else:
            obstacles.append(obstacle)
    if obstacles:
        problem["obstacles"] = obstacles
    goal = dict(problem["goal"])
    if "reach" in goal:
        goal["reach"] = _cell(symmetry, goal["reach"], size)
    if "robots" in goal:
        goal["robots"] = [_pose(symmetry, p, size) for p in goal["robots"]]
    if isinstance(goal.get("occupied"), list):
        goal["occupied"] = [_cell(symmetry, c, size) for c in goal["occupied"]]
    problem["goal"] = goal
    files = {}
    for name, content in task.files.items():
        if isinstance(content, np.ndarray):
            files[name] = _heights(symmetry, content, size)
        else:
            files[name] = content.copy()
            files[name].vertices = symmetry.points(np.asarray(content.vertices, dtype=float), size)
            if symmetry.swap ^ symmetry.flip_x ^ symmetry.flip_y:
                files[name].invert()  # a reflection turns the faces inside out
    suffix = f"-{symmetry.name}" if symmetry.name else ""
    return BenchTask(task.name + suffix, task.family, task.gs, problem, task.actions, files)


def mirrored(task: BenchTask) -> BenchTask:
    """``task`` mirrored in the plane x = y."""
    return replace(transformed(task, Symmetry(swap=True)), name=task.name + "-mirrored")


def task_set(scale: str = "full", seed: int = 7) -> list[BenchTask]:
    """The benchmark's tasks; ``small`` keeps the sizes Fast Downward may still solve."""
    rng = random.Random(seed)
    if scale == "small":
        return [cube(10, 0), cube(10, 0, "cells"), cube(14, 4), bridge(13, 5), high(10, rng), high(12, rng),
                floor(10, rng), floor(12, rng), floor(15, rng)]
    tasks = [cube(10, 0), cube(10, 0, "cells"), cube(20, 10), cube(20, 10, "cells"), cube(40, 25),
             cubes(20, 2), cubes(40, 3, distance=5)]
    tasks += [bridge(20, 5), bridge(20, 3), bridge(30, 8), bridge(60, 5), bridge(60, 8)]
    tasks += [high(15, rng), high(30, rng), high(30, rng), high(60, rng)]
    tasks += [floor(30, rng), floor(50, rng), floor(100, rng), floor(100, rng)]
    return tasks


def write(task: BenchTask, directory: Path) -> Path:
    """The problem file, and beside it the heightmaps and meshes it names (``files``)."""
    directory.mkdir(parents=True, exist_ok=True)
    for name, content in task.files.items():
        if isinstance(content, np.ndarray):
            np.save(directory / name, content)
        else:
            content.export(directory / name)
    path = directory / f"{task.name}.yaml"
    path.write_text(f"# {task.family}, generated by benchmarks/assembly_tasks.py\n"
                    + yaml.safe_dump(task.problem, default_flow_style=None, sort_keys=False))
    return path


# --- the classes users build, drawn fresh --------------------------------------------------

Box = tuple[tuple[int, int, int], tuple[int, int, int]]  # inclusive min and max corners
PLATFORM = 5  # the height of the platform a drawn cube stands on
MARGIN = 2  # free cells a drawn goal keeps from the room's walls, and a drawn obstacle from the goal


def _box(low: tuple[int, int, int], high: tuple[int, int, int]) -> dict:
    return {"box": {"min": list(low), "max": list(high)}}


def _overlaps(a: Box, b: Box, margin: int = 0) -> bool:
    return all(a[0][i] - margin <= b[1][i] and b[0][i] - margin <= a[1][i] for i in range(3))


def _random_aperture(rng: random.Random, width: int) -> tuple[dict, Box]:
    """An aperture on the x = 0 wall at a random y, and the box its pose and rail keep clear (one cell around)."""
    y = rng.randrange(width)
    return {"at": [0, y, 1], "axis": "x"}, ((0, y - 1, 0), (4, y + 1, 2))


def _distance(point: tuple[int, int, int], aperture: dict) -> int:
    return sum(abs(point[i] - aperture["at"][i]) for i in range(2)) + point[2]


def _cube_box(corner: tuple[int, int, int]) -> Box:
    return corner, (corner[0] + 4, corner[1] + 4, corner[2] + 5)


def _table(corner: tuple[int, int, int]) -> list[dict]:
    """The cube's ring and its four posts, without the top ring."""
    return cube_poses(corner)[:8]


def pose_goal(rng: random.Random, index: int) -> BenchTask:
    """A cube (by poses or by cells) or a table (the cube without its top ring) anywhere on the floor of a
    room GS 14-28. (Not a post standing on the floor itself: ``place_post`` raises a post from a line,
    and neither planner found a plan for one such post in a GS 10 room in 60 s; the reach relaxation
    cannot tell whether one exists.)"""
    gs = rng.randint(14, 28)
    aperture, clear = _random_aperture(rng, gs)
    kind = rng.choice(("poses", "cells", "table"))
    while True:
        corner = (rng.randrange(MARGIN, gs - 4 - MARGIN), rng.randrange(MARGIN, gs - 4 - MARGIN), 0)
        if not _overlaps(_cube_box(corner), clear, margin=1):
            break
    goal = {"robots": _table(corner)} if kind == "table" else (
        {"robots": cube_poses(corner)} if kind == "poses" else {"occupied": cube_cells(corner)})
    problem = {"grid": gs, "robots": 14 + 2 * _distance(corner, aperture) // 3, "apertures": [aperture],
               "goal": goal}
    return BenchTask(f"pose-{kind}-{index}", "pose goal on the floor", gs, problem)


def by_obstacle(rng: random.Random, index: int) -> BenchTask:
    """A cube behind a low wall, beside a block, or on a platform 5 high (GS 16-26).

    The platform is 5 high because with ``paper`` and ``bridge`` horizontal robots lie only at
    z = 0 or on top of posts, z = 5a + 4b (docs/assembly.md, "Where it fails"): a cube's ring on a
    platform 1 or 2 high has no plan at all, a ring at z = 5 may.
    """
    gs = rng.randint(16, 26)
    aperture, clear = _random_aperture(rng, gs)
    where = rng.choice(("behind", "beside", "on"))
    while True:
        height = PLATFORM if where == "on" else rng.randint(1, 3)
        corner = (rng.randrange(9, gs - 4 - MARGIN), rng.randrange(MARGIN, gs - 4 - MARGIN),
                  height if where == "on" else 0)
        cx, cy, _ = corner
        if where == "behind":
            obstacle: Box = ((cx - 1 - MARGIN, max(0, cy - 2), 0), (cx - 1 - MARGIN, min(gs - 1, cy + 6), height - 1))
        elif where == "beside":
            y0 = cy + 4 + MARGIN if rng.random() < 0.5 else cy - MARGIN - 2
            obstacle = ((cx, max(0, y0), 0), (cx + 4, min(gs - 1, y0 + 1), rng.randint(2, 5)))
        else:
            obstacle = ((cx - 1, max(0, cy - 1), 0), (cx + 5, min(gs - 1, cy + 5), height - 1))
        if obstacle[0][1] <= obstacle[1][1] and not _overlaps(obstacle, clear) and not (
                where != "on" and _overlaps(obstacle, _cube_box(corner))):
            break
    problem = {"grid": gs, "robots": 20 + 2 * _distance(corner, aperture) // 3, "apertures": [aperture],
               "obstacles": [_box(*obstacle)], "goal": {"robots": cube_poses(corner)}}
    return BenchTask(f"obstacle-{where}-{index}", "shape by an obstacle", gs, problem)


def bridge_any(rng: random.Random, index: int) -> BenchTask:
    """A wall across a room, 3-6 high and 1-3 thick; the target anywhere past it, on the floor or higher."""
    length, width, height, thick = rng.randint(16, 28), rng.randint(5, 12), rng.randint(3, 6), rng.randint(1, 3)
    size = [length, width, max(height + 4, 8)]
    aperture, _ = _random_aperture(rng, width)
    wall = rng.randint(6, length - thick - 4)
    target = [rng.randrange(wall + thick, length), rng.randrange(width),
              0 if rng.random() < 0.5 else rng.randint(1, height + 1)]
    problem = {"grid": size, "robots": length + width, "apertures": [aperture],
               "obstacles": [_box((wall, 0, 0), (wall + thick - 1, width - 1, height - 1))], "goal": {"reach": target}}
    return BenchTask(f"bridge-h{height}-{index}", "bridge over a wall", length, problem)


def terrain(rng: random.Random, index: int) -> BenchTask:
    """A heightmap ridge (with or without a pass) or a crater; the target on the floor beyond or inside."""
    size = [rng.randint(14, 22), rng.randint(10, 16), 8]
    heights = np.zeros(size[:2])
    aperture, _ = _random_aperture(rng, size[1])
    kind = rng.choice(("pass", "ridge", "crater"))
    if kind == "crater":
        centre = (rng.randint(9, size[0] - 5), rng.randint(4, size[1] - 5))
        radius = rng.choice((3, 4))
        x, y = np.meshgrid(np.arange(size[0]), np.arange(size[1]), indexing="ij")
        r = np.hypot(x - centre[0], y - centre[1])
        heights[(r > radius - 0.7) & (r < radius + 0.7)] = rng.randint(2, 3)
        target = [centre[0], centre[1], 0]
    else:
        ridge, width = rng.randint(6, size[0] - 5), rng.randint(1, 2)
        heights[ridge:ridge + width, :] = rng.randint(3, 4) if kind == "pass" else rng.randint(2, 3)
        if kind == "pass":
            gap = rng.randrange(size[1] - 2)
            heights[ridge:ridge + width, gap:gap + rng.randint(2, 3)] = 0
        target = [rng.randrange(ridge + width + 1, size[0]), rng.randrange(size[1]), 0]
    name = f"terrain-{kind}-{index}"
    problem = {"grid": size, "robots": size[0] + size[1], "apertures": [aperture],
               "obstacles": [{"heightmap": f"{name}.npy"}], "goal": {"reach": target}}
    return BenchTask(name, "heightmap ridges, passes and craters", size[0], problem, files={f"{name}.npy": heights})


def _slab(low: tuple[float, float, float], high: tuple[float, float, float]):
    """A box mesh whose surface passes through the lattice points from ``low`` to ``high`` (lattice units)."""
    import trimesh

    extents = [max(h - l, 0.02) for l, h in zip(low, high)]
    centre = [(l + h) / 2 for l, h in zip(low, high)]
    return trimesh.creation.box(extents=extents, transform=trimesh.transformations.translation_matrix(centre))


def _shape(kind: str, at: tuple[int, int], rng: random.Random):
    """A goal mesh standing or lying at ``at`` on the floor: a wall, a ring, an arch or a letter."""
    import trimesh

    x, y = at
    if kind == "wall":
        return _slab((x, y, 0), (x + rng.randint(3, 6), y, rng.randint(2, 4)))
    if kind == "ring":
        ring = trimesh.creation.annulus(r_min=1.8, r_max=2.2, height=0.02, sections=48)
        ring.apply_translation([x + 2, y + 2, 0])
        return ring
    if kind == "arch":
        angles = np.linspace(0, np.pi, 25)
        line = np.stack([x + 3 + 3 * np.cos(angles), np.full_like(angles, y), 3 * np.sin(angles)], axis=1)
        vertices = np.concatenate([line - [0, 0.01, 0], line + [0, 0.01, 0]])
        n = len(angles)
        faces = [f for k in range(n - 1) for f in ((k, k + 1, n + k), (k + 1, n + k + 1, n + k))]
        return trimesh.Trimesh(vertices, faces)  # a ribbon along a half circle of radius 3, standing
    width, height = 4, 5
    strokes = {"L": [((0, 0), (0, height)), ((0, 0), (width, 0))],
               "T": [((width // 2, 0), (width // 2, height)), ((0, height), (width, height))],
               "U": [((0, 0), (0, height)), ((width, 0), (width, height)), ((0, 0), (width, 0))],
               "H": [((0, 0), (0, height)), ((width, 0), (width, height)), ((0, 2), (width, 2))]}[kind]
    return trimesh.util.concatenate([_slab((x + a[0], y, a[1]), (x + b[0], y, b[1])) for a, b in strokes])


def mesh_goal(rng: random.Random, index: int) -> BenchTask:
    """``goal: occupied: {mesh: ...}``: a wall, a ring, an arch or a letter somewhere in a room GS 15-22,
    clear of the aperture's rail by a cell."""
    gs = rng.randint(15, 22)
    aperture, _ = _random_aperture(rng, gs)
    kind = rng.choice(("wall", "ring", "arch", "L", "T", "U", "H"))
    at = (rng.randrange(6, gs - 6 - MARGIN), rng.randrange(MARGIN, gs - 6 - MARGIN))
    name = f"mesh-{kind}-{index}"
    problem = {"grid": gs, "robots": 40, "apertures": [aperture], "goal": {"occupied": {"mesh": f"{name}.stl"}}}
    return BenchTask(name, "mesh goal", gs, problem, files={f"{name}.stl": _shape(kind, at, rng)})


def apertures(rng: random.Random, index: int) -> BenchTask:
    """Two or three apertures on different walls; a cube or a reach target (GS 14-24)."""
    gs = rng.randint(14, 24)
    first, clear = _random_aperture(rng, gs)
    chosen, keep = [first], [clear]
    for _ in range(rng.randint(1, 2)):
        x = rng.randrange(5, gs - 4)
        pose, box = {"at": [x, 0, 1], "axis": "x"}, ((x - 1, 0, 0), (x + 4, 1, 2))
        if rng.random() < 0.5:
            pose, box = {"at": [x, gs - 1, 1], "axis": "x"}, ((x - 1, gs - 2, 0), (x + 4, gs - 1, 2))
        if not any(_overlaps(box, other) for other in keep):
            chosen.append(pose)
            keep.append(box)
    if rng.random() < 0.5:
        while True:
            corner = (rng.randrange(MARGIN, gs - 4 - MARGIN), rng.randrange(MARGIN, gs - 4 - MARGIN), 0)
            if not any(_overlaps(_cube_box(corner), box, margin=1) for box in keep):
                break
        goal, robots = {"robots": cube_poses(corner)}, 14 + gs
    else:
        goal, robots = {"reach": [rng.randrange(gs // 3, gs), rng.randrange(gs), rng.randrange(gs // 2)]}, gs
    problem = {"grid": gs, "robots": robots, "apertures": chosen, "goal": goal}
    return BenchTask(f"apertures{len(chosen)}-{index}", "several apertures", gs, problem)


def clutter(rng: random.Random, index: int) -> BenchTask:
    """A room of GS 50 with 20-40 pillars and blocks; a floor or a high target among them."""
    gs = 50
    aperture, clear = _random_aperture(rng, gs)
    target = (rng.randrange(gs // 3, gs), rng.randrange(gs), 0 if rng.random() < 0.5 else rng.randrange(5, gs // 2))
    keep_target: Box = ((target[0] - 1, target[1] - 1, 0), (target[0] + 1, target[1] + 1, target[2] + 1))
    boxes: list[Box] = []
    while len(boxes) < rng.randint(20, 40):
        low = (rng.randrange(gs - 2), rng.randrange(gs - 2), 0)
        high = (min(gs - 1, low[0] + rng.randint(0, 3)), min(gs - 1, low[1] + rng.randint(0, 3)), rng.randint(0, gs // 3))
        if not _overlaps((low, high), clear, margin=2) and not _overlaps((low, high), keep_target):
            boxes.append((low, high))
    problem = {"grid": gs, "robots": gs, "apertures": [aperture], "obstacles": [_box(*b) for b in boxes],
               "goal": {"reach": list(target)}}
    return BenchTask(f"clutter-{'floor' if target[2] == 0 else 'high'}-{index}", "clutter at GS 50", gs, problem)


def big_floor(rng: random.Random, index: int) -> BenchTask:
    """A floor target far across a room of GS 60-150 (8 high: a floor needs no more), with the floor actions alone."""
    gs = rng.randrange(60, 151, 10)
    aperture, _ = _random_aperture(rng, gs)
    target = [rng.randrange(gs // 2, gs), rng.randrange(gs), 0]
    problem = {"grid": [gs, gs, 8], "robots": gs, "apertures": [aperture], "goal": {"reach": target}}
    return BenchTask(f"floor-gs{gs}-{index}", "floor up to GS 150", gs, problem, ("paper",))


CLASSES: dict[str, Callable[[random.Random, int], BenchTask]] = {
    "pose goal on the floor": pose_goal, "shape by an obstacle": by_obstacle, "bridge over a wall": bridge_any,
    "heightmap ridges, passes and craters": terrain, "mesh goal": mesh_goal, "several apertures": apertures,
    "clutter at GS 50": clutter, "floor up to GS 150": big_floor,
}


def fresh_tasks(seed: int, per_class: int = 4, classes: tuple[str, ...] | None = None) -> list[BenchTask]:
    """``per_class`` draws of each class, each under a random one of the eight symmetries."""
    rng = random.Random(seed)
    tasks = []
    for family in classes or tuple(CLASSES):
        for index in range(per_class):
            task = CLASSES[family](rng, seed * 100 + index)
            tasks.append(transformed(task, rng.choice(SYMMETRIES)))
    return tasks


def symmetric_copies(tasks: list[BenchTask], seed: int) -> list[BenchTask]:
    """Each task under one symmetry other than the identity, drawn from ``seed``."""
    rng = random.Random(seed)
    return [transformed(task, rng.choice(SYMMETRIES[1:])) for task in tasks]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--per-class", type=int, default=4)
    parser.add_argument("--copies", action="store_true", help="also the benchmark's tasks, rotated and mirrored")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    tasks = fresh_tasks(args.seed, args.per_class)
    tasks += symmetric_copies(task_set(), args.seed) if args.copies else []
    for task in tasks:
        print(write(task, args.output))
    return 0


if __name__ == "__main__":
    sys.exit(main())
