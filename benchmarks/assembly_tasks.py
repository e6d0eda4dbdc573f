"""The assembly benchmark's task set: what users build, as problem files.

Cubes (the pinwheel frame of examples/cube.yaml, by robot poses or by cells) far from the
aperture, several cubes, bridges over walls, high 3D reach targets and floor targets.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

import yaml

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


def mirrored(task: BenchTask) -> BenchTask:
    """``task`` mirrored in the plane x = y: every cell's x and y swapped, x axes made y axes and back."""
    swap = {"x": "y", "y": "x", "z": "z"}

    def cell(c: list[int]) -> list[int]:
        return [c[1], c[0], c[2]]

    def pose(p: dict) -> dict:
        return {"at": cell(p["at"]), "axis": swap[p["axis"]]}

    problem = dict(task.problem, apertures=[pose(a) for a in task.problem["apertures"]])
    if isinstance(problem["grid"], list):
        problem["grid"] = cell(problem["grid"])
    if "obstacles" in problem:
        problem["obstacles"] = [{"box": {"min": cell(o["box"]["min"]), "max": cell(o["box"]["max"])}}
                                for o in problem["obstacles"]]
    goal = dict(problem["goal"])
    goal.update({"reach": cell(goal["reach"])} if "reach" in goal else {})
    goal.update({"robots": [pose(p) for p in goal["robots"]]} if "robots" in goal else {})
    goal.update({"occupied": [cell(c) for c in goal["occupied"]]} if "occupied" in goal else {})
    return BenchTask(task.name + "-mirrored", task.family, task.gs, dict(problem, goal=goal), task.actions)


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
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{task.name}.yaml"
    path.write_text(f"# {task.family}, generated by benchmarks/assembly_tasks.py\n"
                    + yaml.safe_dump(task.problem, default_flow_style=None, sort_keys=False))
    return path
