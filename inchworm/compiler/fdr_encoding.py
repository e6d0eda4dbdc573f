"""The direct FDR's encoding: which variables and values the task has, from relaxed reachability.

One variable per cell that may change (empty / transit connector / structure connector),
the ``at_robot`` variables of the variant, the robot counter, and the derived variables
that stand for disjunctions (docs/fdr.md). ``compiler/fdr.py`` writes the operators over it.

In the agent variants the robots fall into classes that reach the same poses: the robots
outside (they all enter by the same apertures) and each transit robot of the site on its
own. A robot's variable takes only the poses its class reaches, so no operator moves a
robot where it could never be.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from inchworm.compiler.naming import coord_name
from inchworm.compiler.reachability import Reach, relaxed_reach
from inchworm.compiler.variants import LiftedAction, Variant, angle_names, pose_reps
from inchworm.model.geometry import Pose
from inchworm.model.problem import Problem
from inchworm.model.state import initial_state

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
    empty_value: np.ndarray  # per cell: the value 'empty', or -1 (a transit robot's cell no action leaves)
    transit_value: np.ndarray  # per cell: the value 'transit connector', or -1
    structure_value: np.ndarray
    poses: np.ndarray  # pose indices with a binary variable (countable) or a value (agents)
    pose_id: np.ndarray  # countable, per pose: its variable, or -1
    connector_var: np.ndarray  # per cell: derived 'a connector of either kind', or -1
    derived: tuple[Derived, ...]
    goal: tuple[Fact, ...] | None  # None: the goal can never hold
    robots: tuple[str, ...] = ()  # agents: the robots with a variable, in variable order (transit, then outside)
    robot_class: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # per robot variable
    class_value: np.ndarray = field(default_factory=lambda: np.zeros((0, 1), np.int64))  # (class, pose rank): value or -1
    robot_start: tuple[int, ...] = ()  # agents: each robot variable's initial value
    outside: tuple[int, ...] = ()  # agents: the variables of the robots outside (value 0: is_outside)
    start_cells: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # transit robots' cells
    start_poses: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # their poses (countable)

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
        if self.agents:
            poses = int((self.class_value[self.robot_class] >= 0).sum()) + len(self.outside)
        else:
            poses = 2 * len(self.poses)
        cells = sum(int((values[self.cells] >= 0).sum())
                    for values in (self.empty_value, self.transit_value, self.structure_value))
        return counter + poses + cells + 2 * len(self.derived)

    def domain(self, robot: int) -> np.ndarray:
        """The pose ranks (into ``poses``) a robot variable takes, in value order."""
        return np.flatnonzero(self.class_value[self.robot_class[robot], :-1] >= 0)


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
    def of(problem: Problem, reach: Reach, variant: Variant, kept: np.ndarray) -> _Goal:
        """``kept``: per pose, a transit robot lies there at the start and no move leaves it."""
        space = reach.space
        held = reach.held
        flat = lambda c: int(space.flat(np.array([c]))[0])  # noqa: E731
        cells: list = []
        goal = problem.goal
        if goal.reach is not None:
            targets = [flat(c) for c in problem.reach_cells()]
            if any(held[t] for t in targets):
                cells.append(True)
            else:
                cells.append(("reach_goal()", tuple(targets)))
        for cell in goal.occupied:
            c = flat(cell)
            cells.append(True if held[c] else (f"occupied_goal({_args(cell)})", (c,)))
        poses: list = []
        for pose in goal.poses:
            if pose in problem.structure:
                poses.append(True)
                continue
            reps = tuple(flat(cell) * space.angles + angle for cell, angle in _pose_reps(pose, variant))
            if any(kept[r] for r in reps):
                poses.append(True)
                continue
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


def _moves(reach: Reach) -> tuple[np.ndarray, np.ndarray]:
    """Every reached move as an edge between poses: (before, after) pose indices."""
    space = reach.space
    before, after = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
    for layout, origins in zip(reach.layouts, reach.origins):
        if layout.before is not None:
            before.append((origins + space.delta(layout.before[0])) * space.angles + layout.before[1])
            after.append((origins + space.delta(layout.after[0])) * space.angles + layout.after[1])
    return np.concatenate(before), np.concatenate(after)


def _entries(reach: Reach) -> np.ndarray:
    """The poses reached insertions put a robot at."""
    space = reach.space
    found = [np.zeros(0, np.int64)]
    for layout, origins in zip(reach.layouts, reach.origins):
        if layout.before is None:
            found.append((origins + space.delta(layout.after[0])) * space.angles + layout.after[1])
    return np.unique(np.concatenate(found))


def _class_reach(reach: Reach, moves: tuple[np.ndarray, np.ndarray], starts: list[np.ndarray]) -> np.ndarray:
    """(classes, poses): the poses each class of robots reaches from its start poses along reached moves."""
    ids = np.flatnonzero(reach.poses)
    before, after = (np.searchsorted(ids, m) for m in moves)
    order = np.argsort(before, kind="stable")
    before, after = before[order], after[order]
    bounds = np.searchsorted(before, np.arange(len(ids) + 1))
    reached = np.zeros((len(ids), len(starts)), dtype=bool)
    for c, start in enumerate(starts):
        reached[np.searchsorted(ids, start), c] = True
    frontier = np.flatnonzero(reached.any(axis=1))
    while len(frontier):
        counts = bounds[frontier + 1] - bounds[frontier]
        edges = np.repeat(bounds[frontier] - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
        fresh = reached[before[edges]] & ~reached[after[edges]]
        grows = fresh.any(axis=1)
        np.logical_or.at(reached, after[edges][grows], fresh[grows])
        frontier = np.unique(after[edges][grows])
    out = np.zeros((len(starts), reach.space.poses), dtype=bool)
    out[:, ids] = reached.T
    return out


@dataclass(frozen=True)
class _Robots:
    """The agent variants' robot variables: names, classes and the values each class takes."""

    names: tuple[str, ...]
    robot_class: np.ndarray
    class_value: np.ndarray  # (class, rank in ``poses``; the last column for poses without one): value or -1
    start: tuple[int, ...]
    outside: tuple[int, ...]
    poses: np.ndarray

    @staticmethod
    def of(problem: Problem, reach: Reach, kept: np.ndarray) -> _Robots:
        """Transit robots (by the site's order) then the robots outside; a robot that can never move has none."""
        state = initial_state(problem)
        transit = [r.name for r in state.robots if not r.structure]
        entries = _entries(reach)
        if transit:
            domains = _class_reach(reach, _moves(reach), [entries] + [reach.start_poses[i:i + 1]
                                                                      for i in range(len(transit))])
        else:
            domains = reach.poses[None, :]
        classes: list[int] = []
        names: list[str] = []
        for i, name in enumerate(transit):
            if not kept[reach.start_poses[i]]:
                classes.append(1 + i)
                names.append(name)
        outside = tuple(range(len(names), len(names) + len(state.outside))) if len(entries) else ()
        if outside:
            classes += [0] * len(outside)
            names += list(state.outside)
        used = sorted(set(classes))
        poses = np.flatnonzero(domains[used].any(axis=0)) if used else np.zeros(0, np.int64)
        class_value = np.full((len(domains), len(poses) + 1), -1, dtype=np.int64)
        for c in used:
            ranks = np.flatnonzero(domains[c][poses])
            class_value[c, ranks] = np.arange(len(ranks)) + (1 if c == 0 else 0)
        rank = {int(p): r for r, p in enumerate(poses.tolist())}
        start = [0 if c == 0 else int(class_value[c, rank[int(reach.start_poses[c - 1])]]) for c in classes]
        return _Robots(tuple(names), np.array(classes, dtype=np.int64), class_value, tuple(start), outside, poses)


def _relevant_poses(reach: Reach, goal: _Goal, moves: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Poses some reachable move starts from, or a goal names."""
    relevant = np.zeros(reach.space.poses, dtype=bool)
    relevant[moves[0]] = True
    relevant[goal.pose_indices()] = True
    return relevant


def _connectors(reach: Reach, first: int, cell_var: np.ndarray, values: tuple[np.ndarray, np.ndarray]
                ) -> tuple[np.ndarray, list[Derived]]:
    """Derived 'a connector of either kind' for gripped cells that may hold both kinds, or be empty."""
    space = reach.space
    var = np.full(space.cells, -1, dtype=np.int64)
    gripped = [at + space.delta(o) for layout, at in zip(reach.layouts, reach.origins) for o in layout.occupied]
    both = np.unique(np.concatenate(gripped)) if gripped else np.zeros(0, np.int64)
    both = both[reach.transit[both] & reach.structure[both] & reach.may_empty[both]]
    var[both] = first + np.arange(len(both))
    derived = [Derived(f"dyn_at({_args(cell)})", tuple((int(cell_var[c]), int(v[c])) for v in values))
               for c, cell in zip(both.tolist(), space.coords(both).tolist())]
    return var, derived


def _goal_facts(goal: _Goal, enc: Encoding) -> tuple[tuple[Fact, ...] | None, list[Derived]]:
    """The goal's facts, with a derived variable per part that has alternatives; None if it never holds."""
    def cell_facts(c: int) -> list[Fact]:
        v = int(enc.cell_var[c])
        return [(v, int(x)) for x in (enc.transit_value[c], enc.structure_value[c]) if v >= 0 and x >= 0]

    rank = {int(p): r for r, p in enumerate(enc.poses.tolist())} if enc.agents else {}

    def pose_facts(p: int) -> list[Fact]:
        if not enc.agents:
            return [(int(enc.pose_id[p]), 1)] if enc.pose_id[p] >= 0 else []
        if p not in rank:
            return []
        values = enc.class_value[enc.robot_class, rank[p]]
        return [(r, int(v)) for r, v in enumerate(values.tolist()) if v >= 0]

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


def _cell_values(reach: Reach) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per cell: the values empty, transit, structure (or -1, in that order), and how many it takes."""
    empty = reach.may_empty
    transit = np.where(reach.transit, empty.astype(np.int64), -1)
    structure = np.where(reach.structure, empty.astype(np.int64) + reach.transit, -1)
    count = empty.astype(np.int64) + reach.transit + reach.structure
    return np.where(empty, 0, -1), transit, structure, count


def _read(reach: Reach, goal: _Goal) -> np.ndarray:
    """Cells whose content some operator or the goal reads beyond what the mover's pose implies: cells it
    enters or sweeps, grips, or its origin where structure may stand (the PDDL's ``not supported``).

    Only a transit robot's cell on the site can be left out: every other cell that may change was entered.
    """
    space = reach.space
    if reach.start is None:
        return np.ones(space.cells, dtype=bool)
    read = np.zeros(space.cells, dtype=bool)
    for layout, origins in zip(reach.layouts, reach.origins):
        for offset in layout.enter + layout.free + layout.supported + layout.occupied:
            read[origins + space.delta(offset)] = True
        if layout.before is not None:
            read[origins[reach.structure[origins]]] = True
    for part in goal.cells:
        if part is not True:
            read[list(part[1])] = True
    return read


def encode(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant) -> Encoding:
    reach = relaxed_reach(problem, actions, variant)
    space = reach.space
    moves = _moves(reach)
    left = np.zeros(space.poses, dtype=bool)
    left[moves[0]] = True
    kept = np.zeros(space.poses, dtype=bool)
    kept[reach.start_poses] = ~left[reach.start_poses]
    goal = _Goal.of(problem, reach, variant, kept)
    agents = not variant.countable
    robots = _Robots.of(problem, reach, kept) if agents else None
    heads = len(robots.names) if robots is not None else int(problem.robots > 0)
    empty, transit, structure, count = _cell_values(reach)
    cells = np.flatnonzero((reach.transit | reach.structure) & (count >= 2) & _read(reach, goal))
    cell_var = np.full(space.cells, -1, dtype=np.int64)
    cell_var[cells] = heads + np.arange(len(cells))
    pose_id = np.full(space.poses, -1, dtype=np.int64)
    if robots is not None:
        poses = robots.poses
    else:
        poses = np.flatnonzero(reach.poses & _relevant_poses(reach, goal, moves))
        pose_id[poses] = heads + len(cells) + np.arange(len(poses))
    first_derived = heads + len(cells) + (0 if agents else len(poses))
    connector_var, derived = _connectors(reach, first_derived, cell_var, (transit, structure))
    start_cells = np.flatnonzero(reach.start) if reach.start is not None else np.zeros(0, np.int64)
    enc = Encoding(problem, variant, reach, heads, cells, cell_var, empty, transit, structure, poses, pose_id,
                   connector_var, tuple(derived), (), start_cells=start_cells, start_poses=reach.start_poses)
    if robots is not None:
        enc = replace(enc, robots=robots.names, robot_class=robots.robot_class, class_value=robots.class_value,
                      robot_start=robots.start, outside=robots.outside)
    facts, more = _goal_facts(goal, enc)
    return replace(enc, derived=enc.derived + tuple(more), goal=facts)
