"""A site as it stands: the problem after some steps and faults, and the problem file that states it.

``site_after`` turns a state of a problem into a new problem whose start is that state:
structure stays structure, robots on the lattice are in transit, robots named as failed
become obstacles, and jammed apertures are closed. ``site_text`` writes any problem as a
problem file that ``load_problem`` reads back to an equal problem.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import replace

from inchworm.dsl.expressions import AXES
from inchworm.model.geometry import Cell, Pose
from inchworm.model.problem import Aperture, Problem, SiteRobot
from inchworm.model.state import State


def site_after(problem: Problem, state: State, failed: Collection[str] = (), jammed: Collection[int] = (),
               path: str = "") -> Problem:
    """The problem that starts from ``state``; ``failed`` robots (by name) die where they stand, ``jammed``
    apertures (by index) close."""
    on_site = {r.name for r in state.robots}
    unknown = [name for name in failed if name not in on_site]
    if unknown:
        raise ValueError(f"no robot named {unknown[0]} is on the lattice")
    structure = [r for r in state.robots if r.structure and r.name not in failed]
    transit = tuple(SiteRobot(r.name, r.cells) for r in state.robots if not r.structure and r.name not in failed)
    dead = problem.failed + tuple(SiteRobot(r.name, r.cells) for r in state.robots if r.name in failed)
    apertures = tuple(Aperture(a.pose, a.closed or index in jammed) for index, a in enumerate(problem.apertures))
    obstacles = problem.obstacles | {c for r in dead for c in r.cells}
    return replace(problem, path=path or problem.path, robots=len(state.outside), apertures=apertures,
                   obstacles=obstacles, structure=tuple(r.pose for r in structure),
                   structure_names=tuple(r.name for r in structure), transit=transit, failed=dead)


def _list(cell: Cell) -> str:
    return f"[{cell[0]}, {cell[1]}, {cell[2]}]"


def _pose(pose: Pose) -> str:
    return f"at: {_list(pose.origin)}, axis: {AXES[pose.axis]}"


Box = tuple[Cell, Cell]


def _merge(boxes: list[Box], axis: int) -> list[Box]:
    """Join boxes that differ only by being next to each other along ``axis``."""
    others = [a for a in range(3) if a != axis]
    key = lambda b: tuple(b[k][a] for a in others for k in (0, 1)) + (b[0][axis],)  # noqa: E731
    merged: list[Box] = []
    for low, high in sorted(boxes, key=key):
        if merged:
            last_low, last_high = merged[-1]
            if all(last_low[a] == low[a] and last_high[a] == high[a] for a in others) and \
                    last_high[axis] + 1 == low[axis]:
                merged[-1] = (last_low, high)
                continue
        merged.append((low, high))
    return merged


def boxes(cells: Collection[Cell]) -> list[Box]:
    """The cells as inclusive boxes (runs along x, joined along y, then z), so a wall stays a few lines."""
    found: list[Box] = [(c, c) for c in cells]
    for axis in range(3):
        found = _merge(found, axis)
    return sorted(found)


def site_text(problem: Problem, comment: str = "") -> str:
    """The problem file of ``problem``: every robot named, obstacles as boxes, the goal as cells and poses."""
    lines = [f"# {line}" for line in comment.splitlines()]
    size = problem.size
    lines += [f"grid: [{size[0]}, {size[1]}, {size[2]}]", f"robots: {problem.robots}", "apertures:"]
    lines += [f"  - {{{_pose(a.pose)}" + (", closed: true}" if a.closed else "}") for a in problem.apertures]
    obstacles = problem.terrain_obstacles
    if obstacles:
        lines.append("obstacles:")
        lines += [f"  - {{box: {{min: {_list(low)}, max: {_list(high)}}}}}" for low, high in boxes(obstacles)]
    names = problem.structure_names or tuple(f"s{i}" for i in range(1, len(problem.structure) + 1))
    for kind, robots in (("structure", [(n, pose, None) for n, pose in zip(names, problem.structure)]),
                         ("transit", [(r.name, r.pose, r.cells[0]) for r in problem.transit]),
                         ("failed", [(r.name, r.pose, None) for r in problem.failed])):
        if robots:
            lines.append(f"{kind}:")
            for name, pose, first in robots:
                end = f", connector1: {_list(first)}" if first is not None and first != pose.origin else ""
                lines.append(f"  - {{name: {name}, {_pose(pose)}{end}}}")
    goal = problem.goal
    lines.append("goal:")
    if goal.reach is not None:
        lines.append(f"  reach: {_list(goal.reach)}")
    if goal.occupied:
        lines.append("  occupied:")
        lines += [f"    - {_list(c)}" for c in goal.occupied]
    if goal.poses:
        lines.append("  robots:")
        lines += [f"    - {{{_pose(p)}}}" for p in goal.poses]
    if problem.physics:
        lines.append("physics:")
        lines += [f"  {key}: {value!r}" for key, value in dict((k, v) for k, v, _ in problem.physics).items()]
    return "\n".join(lines) + "\n"
