"""Occupied goal cells tiled by robot poses: a pose goal the search guides better, tried first.

An ``occupied`` goal asks only that each cell hold a connector; any robots may do it. The
search reads a goal of poses far better (a robot that would overlap a missing goal pose is
pruned, and each pose has its placing riders' distance field), so when the cells can be
cut into straight runs of four, the planner first plans for those poses: every plan for
them covers every cell, so it is a plan for the cells. Cells no exact tiling covers stay
cells. When the tiled goal finds no plan in its share of the time, the cells are planned
as given (docs/assembly.md, "Cells tiled by poses").
"""

from __future__ import annotations

from dataclasses import replace

from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose
from inchworm.model.problem import Problem

TILING_BUDGET = 2_000  # steps of the exact-cover search before it settles for the best partial tiling met
MAX_CELLS = 2_000  # goals of more cells are planned as cells (the search recurses once per pose)


def _lines(cell: Cell, cells: frozenset[Cell]) -> list[Pose]:
    """The poses over ``cell`` whose four cells are all goal cells: horizontal first, lowest origin first."""
    found = []
    for axis in (0, 1, 2):
        for k in range(ROBOT_LENGTH):
            origin = list(cell)
            origin[axis] -= k
            pose = Pose((origin[0], origin[1], origin[2]), axis)
            if all(c in cells for c in pose.cells()):
                found.append(pose)
    return found


def tile(cells: frozenset[Cell], budget: int = TILING_BUDGET) -> tuple[list[Pose], frozenset[Cell]]:
    """Poses covering ``cells`` without overlap, and the cells left over: the first tiling found of every
    cell some run of four goal cells covers, within ``budget`` steps; else the best partial one met."""
    best: tuple[list[Pose], frozenset[Cell]] = ([], cells)
    steps = 0

    def cover(left: frozenset[Cell], chosen: list[Pose], skipped: frozenset[Cell]) -> bool:
        nonlocal best, steps
        if len(left) + len(skipped) < len(best[1]):
            best = (list(chosen), left | skipped)
        steps += 1
        if not left or steps > budget:
            return not left
        lines = {c: _lines(c, left) for c in left}
        cell = min(left, key=lambda c: (len(lines[c]), c[2], c))  # the most constrained cell first
        if not lines[cell]:
            return cover(left - {cell}, chosen, skipped | {cell})
        return any(cover(left - frozenset(pose.cells()), [*chosen, pose], skipped) for pose in lines[cell])

    cover(cells, [], frozenset())
    return best


def tiled(problem: Problem) -> Problem | None:
    """``problem`` with its occupied cells replaced by the poses of a tiling (and the cells it leaves);
    None when no pose can be cut from them."""
    cells = frozenset(problem.goal.occupied)
    if not ROBOT_LENGTH <= len(cells) <= MAX_CELLS:
        return None
    poses, left = tile(cells)
    if not poses:
        return None
    taken = set(problem.goal.poses)
    poses = [p for p in poses if p not in taken]
    goal = replace(problem.goal, occupied=tuple(c for c in problem.goal.occupied if c in left),
                   poses=problem.goal.poses + tuple(poses))
    return replace(problem, goal=goal)
