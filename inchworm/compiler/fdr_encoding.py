"""The direct FDR's encoding: which variables and values the task has, from relaxed reachability.

One variable per cell that may change (empty / transit connector / structure connector),
the ``at_robot`` variables of the variant, the robot counter, and the derived variables
that stand for disjunctions (docs/fdr.md). ``compiler/fdr.py`` writes the operators over it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from inchworm.compiler.naming import coord_name
from inchworm.compiler.reachability import Reach, relaxed_reach
from inchworm.compiler.variants import LiftedAction, Variant, angle_names, pose_reps
from inchworm.model.geometry import Pose
from inchworm.model.problem import Problem

Fact = tuple[int, int]

@dataclass(frozen=True)
class FdrStats:
    """Sizes of a written task."""

    variables: int
    derived: int
    facts: int
    operators: int
    axioms: int
    layers: int  # of the relaxed exploration

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class Derived:
    """A derived variable, true when any of its conditions holds (one axiom each)."""

    name: str
    conditions: tuple[Fact, ...]


@dataclass(frozen=True)
class Encoding:
    """Variable numbering: robot counter or robots, cells, poses, derived variables."""

    problem: Problem
    variant: Variant
    reach: Reach
    heads: int  # the counter variable (countable, robots > 0) or one variable per robot
    cells: np.ndarray  # padded flat indices of the cells with a variable, in variable order
    cell_var: np.ndarray  # per padded cell: its variable, or -1 when it never changes
    transit_value: np.ndarray  # per cell: the value 'transit connector', or -1
    structure_value: np.ndarray
    poses: np.ndarray  # pose indices with a binary variable (countable) or a value (agents)
    pose_id: np.ndarray  # per pose: its variable (countable) or its value in every robot's variable, or -1
    connector_var: np.ndarray  # per cell: derived 'a connector of either kind', or -1
    derived: tuple[Derived, ...]
    goal: tuple[Fact, ...] | None  # None: the goal can never hold

    @property
    def agents(self) -> bool:
        return not self.variant.countable

    @property
    def first_derived(self) -> int:
        return self.heads + len(self.cells) + (0 if self.agents else len(self.poses))

    @property
    def variables(self) -> int:
        return self.first_derived + len(self.derived)

    @property
    def facts(self) -> int:
        """The sum of the variables' domain sizes."""
        counter = self.problem.robots + 1 if self.heads and not self.agents else 0
        poses = self.heads * (1 + len(self.poses)) if self.agents else 2 * len(self.poses)
        cells = len(self.cells) + int((self.transit_value[self.cells] >= 0).sum())
        cells += int((self.structure_value[self.cells] >= 0).sum())
        return counter + poses + cells + 2 * len(self.derived)


def _pose_reps(pose: Pose, variant: Variant) -> list[tuple[tuple[int, int, int], int]]:
    """How at_robot names a robot lying at a canonical pose: (cell, angle index) per end."""
    angles = angle_names(variant)
    return [(cell, angles.index(angle)) for cell, angle in pose_reps(pose, variant)]


@dataclass(frozen=True)
class _Goal:
    """Goal parts before numbering: each a list of alternatives, or True when it always holds."""

    cells: tuple[tuple[str, tuple[int, ...]] | bool, ...]  # (name, padded cells: any holds a connector), or True
    poses: tuple[tuple[str, tuple[int, ...]] | bool, ...]  # (name, pose indices: any holds at_robot), or True

    @staticmethod
    def of(problem: Problem, reach: Reach, variant: Variant) -> _Goal:
        space = reach.space
        flat = lambda c: int(space.flat(np.array([c]))[0])  # noqa: E731
        cells: list = []
        goal = problem.goal
        if goal.reach is not None:
            targets = [flat(c) for c in problem.reach_cells()]
            if any(reach.fixed[t] for t in targets):
                cells.append(True)
            else:
                cells.append(("reach_goal()", tuple(targets)))
        for cell in goal.occupied:
            c = flat(cell)
            cells.append(True if reach.fixed[c] else (f"occupied_goal({_args(cell)})", (c,)))
        poses: list = []
        for pose in goal.poses:
            if pose in problem.structure:
                poses.append(True)
                continue
            reps = tuple(flat(cell) * space.angles + angle for cell, angle in _pose_reps(pose, variant))
            poses.append((f"pose_goal({_args(pose.origin)}, {'xyz'[pose.axis]})", reps))
        return _Goal(tuple(cells), tuple(poses))

    def pose_indices(self) -> list[int]:
        return [p for part in self.poses if part is not True for p in part[1]]


def _args(cell) -> str:
    return ", ".join(coord_name(i, int(cell[i])) for i in range(3))


def many_args(coords: np.ndarray, size: tuple[int, int, int]) -> list[str]:
    """``_args`` of every row of an (n, 3) coordinate array."""
    names = [[coord_name(i, v) for v in range(size[i])] for i in range(3)]
    xs, ys, zs = names
    return [f"{xs[x]}, {ys[y]}, {zs[z]}" for x, y, z in coords.tolist()]


def _relevant_poses(reach: Reach, goal: _Goal) -> np.ndarray:
    """Poses some reachable move starts from, or a goal names."""
    space = reach.space
    relevant = np.zeros(space.poses, dtype=bool)
    for layout, origins in zip(reach.layouts, reach.origins):
        if layout.before is not None:
            relevant[(origins + space.delta(layout.before[0])) * space.angles + layout.before[1]] = True
    relevant[goal.pose_indices()] = True
    return relevant


def _connectors(reach: Reach, first: int, cell_var: np.ndarray, values: tuple[np.ndarray, np.ndarray]
                ) -> tuple[np.ndarray, list[Derived]]:
    """Derived 'a connector of either kind' for gripped cells that may hold both kinds."""
    space = reach.space
    var = np.full(space.cells, -1, dtype=np.int64)
    gripped = [at + space.delta(o) for layout, at in zip(reach.layouts, reach.origins) for o in layout.occupied]
    both = np.unique(np.concatenate(gripped)) if gripped else np.zeros(0, np.int64)
    both = both[reach.transit[both] & reach.structure[both]]
    var[both] = first + np.arange(len(both))
    derived = [Derived(f"dyn_at({_args(cell)})", tuple((int(cell_var[c]), int(v[c])) for v in values))
               for c, cell in zip(both.tolist(), space.coords(both).tolist())]
    return var, derived


def _goal_facts(goal: _Goal, enc: Encoding) -> tuple[tuple[Fact, ...] | None, list[Derived]]:
    """The goal's facts, with a derived variable per part that has alternatives; None if it never holds."""
    def cell_facts(c: int) -> list[Fact]:
        v = int(enc.cell_var[c])
        return [(v, int(x)) for x in (enc.transit_value[c], enc.structure_value[c]) if v >= 0 and x >= 0]

    def pose_facts(p: int) -> list[Fact]:
        if enc.pose_id[p] < 0:
            return []
        return [(r, int(enc.pose_id[p])) for r in range(enc.heads)] if enc.agents else [(int(enc.pose_id[p]), 1)]

    facts: dict[int, int] = {}
    derived: list[Derived] = []
    possible = True
    parts = [(part, cell_facts) for part in goal.cells] + [(part, pose_facts) for part in goal.poses]
    for part, facts_of in parts:
        if part is True:
            continue
        name, indices = part
        alternatives = list(dict.fromkeys(f for i in indices for f in facts_of(i)))
        if len(alternatives) > 1:
            derived.append(Derived(name, tuple(alternatives)))
            alternatives = [(enc.variables + len(derived) - 1, 1)]
        for var, value in alternatives[:1]:
            possible &= facts.setdefault(var, value) == value
        possible &= bool(alternatives)
    return (tuple(sorted(facts.items())) if possible else None), derived


def encode(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant) -> Encoding:
    reach = relaxed_reach(problem, actions, variant)
    space = reach.space
    goal = _Goal.of(problem, reach, variant)
    agents = not variant.countable
    heads = problem.robots if agents else int(problem.robots > 0)
    cells = np.flatnonzero(reach.transit | reach.structure)
    cell_var = np.full(space.cells, -1, dtype=np.int64)
    cell_var[cells] = heads + np.arange(len(cells))
    values = (np.where(reach.transit, 1, -1), np.where(reach.structure, 1 + reach.transit, -1))
    poses = np.flatnonzero(reach.poses if agents else reach.poses & _relevant_poses(reach, goal))
    pose_id = np.full(space.poses, -1, dtype=np.int64)
    pose_id[poses] = (1 if agents else heads + len(cells)) + np.arange(len(poses))
    first_derived = heads + len(cells) + (0 if agents else len(poses))
    connector_var, derived = _connectors(reach, first_derived, cell_var, values)
    enc = Encoding(problem, variant, reach, heads, cells, cell_var, values[0], values[1], poses, pose_id,
                   connector_var, tuple(derived), ())
    facts, more = _goal_facts(goal, enc)
    return replace(enc, derived=enc.derived + tuple(more), goal=facts)
