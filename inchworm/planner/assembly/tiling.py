"""Occupied goal cells held by robot poses: a pose goal the search guides better, tried first.

An ``occupied`` goal asks only that each cell hold a connector; any robots may do it. The
search reads a goal of poses far better (a robot that would overlap a missing goal pose is
pruned, and each pose has its placing riders' distance field), so when the cells can be
cut into straight runs of four, the planner first plans for those poses: every plan for
them covers every cell, so it is a plan for the cells. Only an exact tiling is used: a
partial one fixes poses that no rider may reach, and its cells left over guide nothing.
Where no exact tiling serves, a cover may stick out of the goal: poses that each have a
scaffold chain, the shortest chains first (``cover``). When the guided goal finds no plan
in its share of the time, the cells are planned as given (docs/assembly.md, "Cells tiled
by poses").
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache

from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, poses_over
from inchworm.model.problem import Problem

TILING_BUDGET = 2_000  # decisions of the exact-cover search, backtracking included, before it settles
COVER_BUDGET = 2_000  # the same for the cover that may stick out of the goal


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


def cover(cells: frozenset[Cell], fits: Callable[[Pose], bool], chain: Callable[[Pose], int | None],
          budget: int = COVER_BUDGET, deadline: float | None = None) -> list[Pose] | None:
    """Poses without overlap that hold every cell of ``cells``, each with a scaffold chain (``chain`` not None);
    None when the search finds none within ``budget`` decisions or by ``deadline``.

    Unlike ``tile``'s runs, a pose may stick out of the goal into cells ``fits`` allows. Cells are decided
    lowest first; of the runs of four over the lowest cell left, the one with the shortest chain is taken
    first, then the one holding more goal cells. A wall is so covered by bars on the floor across it and posts
    on their ends, a structure the search builds, where its exact tiling stacks bars in its plane that
    nothing can carry, or stands posts on the floor at the end of chains three times as long.
    """
    order = sorted(cells, key=lambda c: (c[2], c[1], c[0]))
    used: set[Cell] = set()
    chosen: list[Pose] = []
    stack: list[_Choice] = []
    position, decisions = 0, 0

    def take(choice: _Choice) -> None:
        run = choice.runs[choice.taken]
        used.update(run.cells())
        chosen.append(run)

    def undo(choice: _Choice) -> None:
        used.difference_update(choice.runs[choice.taken].cells())
        chosen.pop()

    while True:
        while position < len(order) and order[position] in used:
            position += 1
        if position == len(order):
            return chosen
        if decisions >= budget or (deadline is not None and time.monotonic() > deadline):
            return None
        decisions += 1
        runs = _runs_over(order[position], cells, used, fits, chain)
        if runs:
            stack.append(_Choice(position, runs))
            take(stack[-1])
            continue
        while stack:  # back to the latest decision with a run not yet tried
            choice = stack[-1]
            undo(choice)
            choice.taken += 1
            if choice.taken < len(choice.runs):
                take(choice)
                position = choice.position
                break
            stack.pop()
        else:
            return None


def _runs_over(cell: Cell, cells: frozenset[Cell], used: set[Cell], fits: Callable[[Pose], bool],
               chain: Callable[[Pose], int | None]) -> list[Pose]:
    """The poses over ``cell`` clear of ``used`` that ``fits`` allows and some chain reaches: the shortest chain
    first, then the most goal cells held, then along x, y, z."""
    runs = []
    for order, pose in enumerate(poses_over((cell,))):
        body = pose.cells()
        if any(c in used for c in body) or not fits(pose):
            continue
        length = chain(pose)
        if length is not None:
            runs.append((length, -sum(c in cells for c in body), order, pose))
    return [run[-1] for run in sorted(runs, key=lambda run: run[:3])]


def covered(problem: Problem, chain: Callable[[Pose], int | None], deadline: float | None = None) -> Problem | None:
    """``problem`` with its occupied cells replaced by the poses of a ``cover``; None when none is found. Cells its
    structure or goal poses hold need none; cells under a robot in transit stay goal cells (it may move off)."""
    held = {c for pose in problem.structure + problem.goal.poses for c in pose.cells()}
    waiting = {c for robot in problem.transit for c in robot.cells}
    cells = frozenset(problem.goal.occupied) - held - waiting
    if not cells:
        return None
    poses = cover(cells, lambda pose: all(not problem.forbidden(c) and c not in held and c not in waiting
                                          for c in pose.cells()), lru_cache(maxsize=None)(chain), deadline=deadline)
    if poses is None:
        return None
    goal = replace(problem.goal, occupied=tuple(c for c in problem.goal.occupied if c in waiting),
                   poses=problem.goal.poses + tuple(poses))
    return replace(problem, goal=goal)
