"""Occupied goal cells tiled by robot poses: a pose goal the search guides better, tried first.

An ``occupied`` goal asks only that each cell hold a connector; any robots may do it. The
search reads a goal of poses far better (a robot that would overlap a missing goal pose is
pruned, and each pose has its placing riders' distance field), so when the cells can be
cut into straight runs of four, the planner first plans for those poses: every plan for
them covers every cell, so it is a plan for the cells. Only an exact tiling is used: a
partial one fixes poses that no rider may reach, and its cells left over guide nothing.
When the tiled goal finds no plan in its share of the time, the cells are planned as given
(docs/assembly.md, "Cells tiled by poses").
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose
from inchworm.model.problem import Problem

TILING_BUDGET = 2_000  # decisions of the exact-cover search, backtracking included, before it settles


@dataclass
class _Choice:
    """One decision of the search: the lowest cell left (at ``position`` in the order), the runs of four
    that start there, and which of them is taken (None: the cell is left over)."""

    position: int
    runs: list[Pose | None]
    taken: int = 0


def tile(cells: frozenset[Cell], budget: int = TILING_BUDGET) -> tuple[list[Pose], frozenset[Cell]]:
    """Poses covering ``cells`` without overlap, and the cells left over: an exact tiling when the search
    finds one within ``budget`` decisions, else the tiling met that leaves the fewest.

    Cells are decided lowest first (z, then y, then x). A run of four goal cells over the lowest cell
    left must start at it (any other run holds a lower cell, already decided), so a decision weighs at
    most three runs, along x, y, then z; a cell no run starts at is left over. The search backtracks
    with an explicit stack, so goals of any size are tiled in time linear in their cells when no
    backtracking is needed.
    """
    order = sorted(cells, key=lambda c: (c[2], c[1], c[0]))
    left = set(cells)
    chosen: list[Pose] = []
    skipped: list[Cell] = []
    best: tuple[list[Pose], frozenset[Cell]] = ([], cells)
    stack: list[_Choice] = []
    position, decisions = 0, 0

    def apply(choice: _Choice, sign: int) -> None:
        run = choice.runs[choice.taken]
        covered = run.cells() if run is not None else (order[choice.position],)
        if sign > 0:
            left.difference_update(covered)
            chosen.append(run) if run is not None else skipped.append(covered[0])
        else:
            left.update(covered)
            chosen.pop() if run is not None else skipped.pop()

    while True:
        while position < len(order) and order[position] not in left:
            position += 1
        if position == len(order) or len(skipped) >= len(best[1]):
            if position == len(order) and len(skipped) < len(best[1]):
                best = (list(chosen), frozenset(skipped))
            if not best[1] or decisions >= budget:
                return best
            while stack:  # back to the latest decision with a run not yet tried
                choice = stack[-1]
                apply(choice, -1)
                choice.taken += 1
                if choice.taken < len(choice.runs):
                    apply(choice, 1)
                    position = choice.position
                    break
                stack.pop()
            else:
                return best
            continue
        cell = order[position]
        runs: list[Pose | None] = [pose for pose in (Pose(cell, axis) for axis in range(3))
                                   if all(c in left for c in pose.cells())]
        stack.append(_Choice(position, runs or [None]))
        apply(stack[-1], 1)
        decisions += 1


def tiled(problem: Problem) -> Problem | None:
    """``problem`` with its occupied cells replaced by the poses of an exact tiling; None when the search
    finds none. Cells the goal's own poses cover are not tiled again (nor kept: those poses hold them)."""
    posed = {c for pose in problem.goal.poses for c in pose.cells()}
    cells = frozenset(problem.goal.occupied) - posed
    if not cells or len(cells) % ROBOT_LENGTH:
        return None
    poses, left = tile(cells)
    if left:
        return None
    return replace(problem, goal=replace(problem.goal, occupied=(), poses=problem.goal.poses + tuple(poses)))
