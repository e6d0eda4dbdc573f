"""The goal as parts, and how far the structure is from each: lattice distance fields.

A part is one thing the goal asks for: a connector next to the reach target, a connector
on an ``occupied`` cell, or a robot at a ``robots`` pose. Parts are gathered in groups that
share one distance field: the number of face steps from every lattice point to the
group's cells, around obstacles (a breadth-first search over the grid, vectorised).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose
from inchworm.model.problem import Problem

FAR = np.iinfo(np.int32).max // 4
BLOCK = 4  # occupied cells are grouped by blocks of this many points a side, one field each
POSE_WEIGHT = 1.0  # robots a pose part needs
CELL_WEIGHT = 1.0 / ROBOT_LENGTH  # a robot covers up to four goal cells


@dataclass(frozen=True)
class Part:
    """One thing the goal asks for; ``cells`` are where a connector may satisfy it."""

    cells: frozenset[Cell]
    pose: Pose | None = None  # a robot must lie exactly here
    weight: float = 0.0

    def satisfied(self, connectors: set[Cell] | frozenset[Cell], poses: set[Pose] | frozenset[Pose]) -> bool:
        if self.pose is not None:
            return self.pose in poses
        return not self.cells.isdisjoint(connectors)


@dataclass(frozen=True)
class Group:
    parts: tuple[int, ...]  # indices into Goals.parts
    field: np.ndarray  # int32 distances over the grid, FAR where unreachable


@dataclass(frozen=True)
class Goals:
    parts: tuple[Part, ...]
    groups: tuple[Group, ...]
    group_of: tuple[int, ...]  # the group of each part

    def distance(self, group: int, cells: tuple[Cell, ...] | list[Cell]) -> int:
        field = self.groups[group].field
        return min((int(field[c]) for c in cells), default=FAR)


def distance_field(problem: Problem, sources: frozenset[Cell]) -> np.ndarray:
    """Face steps from every lattice point to the nearest source, through points that are not obstacles."""
    X, Y, Z = problem.size
    shape = (X + 2, Y + 2, Z + 2)
    open_ = np.zeros(shape, dtype=bool)
    open_[1:-1, 1:-1, 1:-1] = True
    if problem.obstacles:
        blocked = np.array(sorted(problem.obstacles), dtype=np.int64) + 1
        open_[blocked[:, 0], blocked[:, 1], blocked[:, 2]] = False
    flat_open = open_.ravel()
    dist = np.full(flat_open.size, FAR, dtype=np.int32)
    strides = np.array([1, -1, shape[2], -shape[2], shape[1] * shape[2], -shape[1] * shape[2]], dtype=np.int64)
    inside = [c for c in sources if problem.inside(c)]
    if not inside:
        return dist.reshape(shape)[1:-1, 1:-1, 1:-1].copy()
    frontier = np.ravel_multi_index(tuple((np.array(inside, dtype=np.int64) + 1).T), shape)
    level = 0
    while frontier.size:
        dist[frontier] = level
        neighbours = (frontier[:, None] + strides[None, :]).ravel()
        neighbours = neighbours[flat_open[neighbours]]
        frontier = np.unique(neighbours[dist[neighbours] == FAR])
        level += 1
    return dist.reshape(shape)[1:-1, 1:-1, 1:-1].copy()


def goal_parts(problem: Problem) -> tuple[Part, ...]:
    goal = problem.goal
    parts: list[Part] = []
    if goal.reach is not None:
        parts.append(Part(frozenset(problem.reach_cells())))
    parts.extend(Part(frozenset([c]), weight=CELL_WEIGHT) for c in dict.fromkeys(goal.occupied))
    parts.extend(Part(frozenset(p.cells()), p, POSE_WEIGHT) for p in dict.fromkeys(goal.poses))
    return tuple(parts)


def goals_of(problem: Problem) -> Goals:
    """The goal's parts and their fields: reach and each pose alone, occupied cells by blocks."""
    parts = goal_parts(problem)
    keys: dict[tuple, list[int]] = {}
    for index, part in enumerate(parts):
        if part.pose is None and part.weight:
            cell = next(iter(part.cells))
            key: tuple = ("block",) + tuple(c // BLOCK for c in cell)
        else:
            key = ("part", index)
        keys.setdefault(key, []).append(index)
    groups: list[Group] = []
    group_of = [0] * len(parts)
    for members in keys.values():
        cells = frozenset().union(*(parts[i].cells for i in members))
        for i in members:
            group_of[i] = len(groups)
        groups.append(Group(tuple(members), distance_field(problem, cells)))
    return Goals(parts, tuple(groups), tuple(group_of))
