"""A site as a space frame: nodes at connectors, beams for robots' bodies and for the joints between them.

Structure robots are beams through their four connector nodes. Every pair of face-adjacent
connectors of two bodies (two robots, or a robot and a rail) is a joint: a beam one pitch
long whose forces are checked against the connector's capacities. Rails are fixed. A node
resting on the floor or on an obstacle is a contact, which carries it in compression only.
Transit and failed robots are loads on whatever they lie on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from inchworm.dsl.physics import Physics
from inchworm.model.geometry import Cell, neighbours
from inchworm.model.problem import Problem
from inchworm.model.state import Robot, State

BODY_SHARES = (1 / 6, 1 / 3, 1 / 3, 1 / 6)  # a uniform robot's weight lumped on its nodes, segment by segment


@dataclass(frozen=True)
class StaticModel:
    """Nodes (lattice points), beams as node pairs, supports and nodal loads (forces in N, z up, then moments in N·m)."""

    points: tuple[Cell, ...]
    owners: tuple[str, ...]  # the robot each node belongs to; "" for a rail
    fixed: np.ndarray  # bool per node: a rail connector
    resting: np.ndarray  # bool per node: floor or an obstacle just below
    bodies: np.ndarray  # (B, 2) node indices, the second one pitch along +axis from the first
    joints: np.ndarray  # (J, 2) likewise
    loads: np.ndarray  # (N, 6): forces, then moments

    @property
    def size(self) -> int:
        return len(self.points)

    def joint_cells(self, index: int) -> tuple[Cell, Cell]:
        a, b = self.joints[index]
        return self.points[a], self.points[b]


def on_ground(problem: Problem, cells: Sequence[Cell]) -> np.ndarray:
    """Which ``cells`` rest on the ground: on the floor (z = 0), or on a terrain obstacle just below."""
    resting = np.array([cell[2] == 0 for cell in cells], dtype=bool)
    if problem.terrain_obstacles:
        resting |= np.array([(x, y, z - 1) in problem.terrain_obstacles for x, y, z in cells], dtype=bool)
    return resting


def static_model(problem: Problem, state: State, physics: Physics) -> StaticModel:
    """The frame of the structure standing in ``state``, loaded by its weight and by the robots riding it."""
    skeleton = skeleton_of(problem, tuple(r for r in state.robots if r.structure), physics)
    return with_riders(problem, skeleton, state, physics)


def skeleton_of(problem: Problem, structure: tuple[Robot, ...], physics: Physics) -> StaticModel:
    """The frame of ``structure`` (the rails included) under its own weight."""
    rails = sorted(problem.anchors)
    points: list[Cell] = [c for r in structure for c in r.cells] + rails
    owners = [r.name for r in structure for _ in r.cells] + [""] * len(rails)
    count, placed = len(points), 4 * len(structure)
    cells = np.array(points, dtype=np.int64).reshape(-1, 3)
    fixed = np.zeros(count, dtype=bool)
    fixed[placed:] = True
    resting = ~fixed & on_ground(problem, points)
    first = (4 * np.arange(len(structure))[:, None] + np.arange(3)).ravel()  # a robot's segments, node k to k + 1
    up = cells[first + 1].sum(axis=1) > cells[first].sum(axis=1)
    bodies = np.column_stack([np.where(up, first, first + 1), np.where(up, first + 1, first)])
    loads = np.zeros((count, 6))
    loads[:placed, 2] = -np.tile(BODY_SHARES, len(structure)) * physics.weight
    return StaticModel(tuple(points), tuple(owners), fixed, resting, bodies.reshape(-1, 2),
                       _pairs(_joints(points, owners, fixed)), loads)


def with_riders(problem: Problem, skeleton: StaticModel, state: State, physics: Physics) -> StaticModel:
    """``skeleton`` loaded also by the transit robots of ``state`` and by the failed robots."""
    riders = [(r, physics.transit_factor) for r in state.robots if not r.structure]
    riders += [(Robot(f.name, f.cells, False), 1.0) for f in problem.failed]
    if not riders:
        return skeleton
    index = {cell: i for i, cell in enumerate(skeleton.points)}
    loads = skeleton.loads.copy()
    for robot, factor in riders:
        _carry(problem, robot, factor * physics.weight, physics.pitch, index, loads)
    return replace(skeleton, loads=loads)


def _pairs(pairs: list[tuple[int, int]]) -> np.ndarray:
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def _joints(points: list[Cell], owners: list[str], fixed: np.ndarray) -> list[tuple[int, int]]:
    """Face-adjacent nodes of two bodies, by node and then by direction (+x, -x, +y, -y, +z, -z)."""
    if not points:
        return []
    cells = np.array(points, dtype=np.int64)
    low = cells.min(axis=0) - 1
    span = cells.max(axis=0) - low + 2
    codes = ((cells[:, 0] - low[0]) * span[1] + cells[:, 1] - low[1]) * span[2] + cells[:, 2] - low[2]
    order = np.argsort(codes)
    names = {name: k for k, name in enumerate(dict.fromkeys(owners))}
    owner = np.array([-1 if name == "" else names[name] for name in owners], dtype=np.int64)
    found_i, found_j, found_d = [], [], []
    for d, step in enumerate(np.array(n, dtype=np.int64) for n in neighbours((0, 0, 0))):
        wanted = codes + (step[0] * span[1] + step[1]) * span[2] + step[2]
        place = np.minimum(np.searchsorted(codes[order], wanted), len(order) - 1)
        j = order[place]
        i = np.arange(len(points))
        keep = (codes[j] == wanted) & ~fixed & ((owner[j] != owner) | (owner == -1)) & (fixed[j] | (i < j))
        found_i.append(i[keep])
        found_j.append(j[keep])
        found_d.append(np.full(int(keep.sum()), d))
    i, j, d = (np.concatenate(parts) for parts in (found_i, found_j, found_d))
    rank = np.lexsort((d, i))
    i, j = i[rank], j[rank]
    up = cells[j].sum(axis=1) > cells[i].sum(axis=1)
    return list(zip(np.where(up, i, j).tolist(), np.where(up, j, i).tolist()))


def _carry(problem: Problem, robot: Robot, weight: float, pitch: float, index: dict[Cell, int],
           loads: np.ndarray) -> None:
    """A rider's weight, shared equally by the connectors it lies on or beside and the ground below it.

    Each share moves to its connector with the moment of its offset from the rider's centre, so
    that a robot climbing beside a column bends it as its weight, one pitch off the axis, does.
    """
    own = set(robot.cells)
    carriers = sorted({n for c in robot.cells for n in neighbours(c) if n in index and n not in own})
    ground = int(on_ground(problem, robot.cells).sum())
    share = weight / max(1, len(carriers) + ground)
    centre = np.mean(np.array(robot.cells, dtype=float), axis=0)
    for cell in carriers:
        node, offset = index[cell], (centre - np.array(cell, dtype=float)) * pitch
        loads[node, 2] -= share
        loads[node, 3] -= offset[1] * share
        loads[node, 4] += offset[0] * share
