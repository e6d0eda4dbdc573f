"""The goal as parts, and how far the structure is from each: lattice distance fields.

A part is one thing the goal asks for: a connector next to the reach target, a connector
on an ``occupied`` cell, or a robot at a ``robots`` pose. Parts are gathered in groups that
share one distance field: the number of face steps from every lattice point to the
group's cells, around obstacles (a breadth-first search over the grid, vectorised).
"""

from __future__ import annotations

from collections.abc import Container
from dataclasses import dataclass, field, replace

import numpy as np

from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, pose_of, poses_over, sub
from inchworm.model.grounding import GroundAction, Schema, WorldMasks, window
from inchworm.model.problem import Problem
from inchworm.planner.assembly.transit import Moves

FAR = np.iinfo(np.int32).max // 4
BLOCK = 4  # occupied cells are grouped by blocks of this many points a side, one field each
POSE_WEIGHT = 1.0  # robots a pose part needs
CELL_WEIGHT = 1.0 / ROBOT_LENGTH  # a robot covers up to four goal cells
CHAIN_BUDGET = 60_000  # poses the scaffold search behind the goal may label
GROUP_CHAIN_BUDGET = 20_000  # the same behind one goal group (a focused search that failed without it)
CHAIN_SLACK = 3  # layers labelled past the first that reaches the start's structure or rails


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
    """Goal parts searched as one (a pose alone, or the occupied cells of one block) and the distance field to them."""

    parts: tuple[int, ...]  # indices into Goals.parts
    field: np.ndarray  # int32 distances over the grid, FAR where unreachable
    floor: int  # the lowest z of its parts' cells


@dataclass(frozen=True)
class Arrivals:
    """The goal poses' ``arrivals`` by part, and the parts whose arrivals touch each cell."""

    bodies: dict[int, tuple[frozenset[Cell], ...]]
    by_cell: dict[Cell, tuple[int, ...]]


@dataclass(frozen=True)
class Goals:
    """The goal as the search reads it: its parts, their groups, and the scaffold chains to them."""

    parts: tuple[Part, ...]
    groups: tuple[Group, ...]
    group_of: tuple[int, ...]  # the group of each part
    chains: Chains | None  # scaffold lengths to the goal's parts; None without parts
    fields: np.ndarray  # (groups, X, Y, Z): every group's field, which is a view of its row
    by_group: dict[int, Goals] = field(default_factory=dict, compare=False, repr=False)  # of_group's, computed
    arriving: dict[int, Arrivals] = field(default_factory=dict, compare=False, repr=False)  # ``arrivals``, once

    def arrivals(self, problem: Problem, moves: Moves) -> Arrivals:
        """Every goal pose's arrivals (``arrivals``) and the poses whose arrivals touch each cell, computed once."""
        if not self.arriving:
            bodies = {i: arrivals(problem, moves, part.pose) for i, part in enumerate(self.parts)
                      if part.pose is not None}
            by_cell: dict[Cell, set[int]] = {}
            for i, found in bodies.items():
                for cell in frozenset().union(*found):
                    by_cell.setdefault(cell, set()).add(i)
            self.arriving[0] = Arrivals(bodies, {c: tuple(sorted(i)) for c, i in by_cell.items()})
        return self.arriving[0]

    def shut(self, problem: Problem, moves: Moves, missing: frozenset[int], structure: Container[Cell],
             pose: Pose) -> bool:
        """True when a robot placed as structure at ``pose`` beside ``structure`` leaves some other ``missing``
        goal pose with no action that could ever put a robot there: each needs a cell that one of them fills.
        Structure never moves, so no plan goes on from such a build."""
        known = self.arrivals(problem, moves)
        placed = pose.cells()
        for i in {i for c in placed for i in known.by_cell.get(c, ())}:
            if i in missing and self.parts[i].pose != pose and known.bodies[i] and \
                    all(any(c in structure or c in placed for c in body) for body in known.bodies[i]):
                return True
        return False

    def of_group(self, problem: Problem, moves: Moves, group: int) -> Goals:
        """These goals with the scaffold chains to ``group``'s parts alone, computed once per group."""
        if group not in self.by_group:
            parts = tuple(self.parts[i] for i in self.groups[group].parts)
            self.by_group[group] = replace(self, chains=chains_to(problem, moves, parts, GROUP_CHAIN_BUDGET),
                                           by_group={})
        return self.by_group[group]

    def unchained(self, problem: Problem, moves: Moves) -> list[int]:
        """The groups that no scaffold chain reaches from the rails or ``problem``'s structure (``of_group``)."""
        return [g for g in range(len(self.groups)) if site_chain(problem, self.of_group(problem, moves, g).chains) is None]

    def groups_of(self, parts: frozenset[int] | set[int]) -> set[int]:
        """The groups the goal ``parts`` belong to."""
        return {self.group_of[i] for i in parts}

    def distance(self, group: int, cells: tuple[Cell, ...] | list[Cell]) -> int:
        field = self.groups[group].field
        return min((int(field[c]) for c in cells), default=FAR)

    def nearest(self, cells: np.ndarray) -> np.ndarray:
        """(groups, n): every group's distance from the nearest cell of each of ``cells``' n rows ((n, k, 3),
        k > 0), read in one index."""
        n, k, _ = cells.shape
        flat = cells.reshape(-1, 3)
        return self.fields[:, flat[:, 0], flat[:, 1], flat[:, 2]].reshape(len(self.groups), n, k).min(axis=2)


def _sources(problem: Problem, moves: Moves, part: Part) -> frozenset[Cell]:
    if part.pose is None:
        return part.cells
    return achiever_cells(problem, moves, part.pose) or part.cells


def distance_field(problem: Problem, sources: frozenset[Cell], masks: WorldMasks | None = None) -> np.ndarray:
    """Face steps from every lattice point to the nearest source, through points that may hold a connector
    (in the grid, no obstacle). ``masks``: ``WorldMasks.of(problem, pad)`` for any pad of at least 1."""
    masks = WorldMasks.of(problem, 1) if masks is None else masks
    pad, shape = masks.pad, masks.grip_ok.shape
    flat_open = masks.grip_ok.ravel()  # the rails lie in the grid, so the padding is closed
    dist = np.full(flat_open.size, FAR, dtype=np.int32)
    slots = np.zeros(flat_open.size, dtype=np.int64)
    strides = np.array([1, -1, shape[2], -shape[2], shape[1] * shape[2], -shape[1] * shape[2]], dtype=np.int64)
    inside = [c for c in sources if problem.inside(c)]
    if inside:
        frontier = np.ravel_multi_index(tuple((np.array(inside, dtype=np.int64) + pad).T), shape)
        level = 0
        while frontier.size:
            dist[frontier] = level
            neighbours = (frontier[:, None] + strides[None, :]).ravel()
            neighbours = neighbours[flat_open[neighbours]]
            frontier = neighbours[dist[neighbours] == FAR]
            frontier = frontier[one_of_each(frontier, slots)]
            level += 1
    return window(dist.reshape(shape), pad, problem.size, (0, 0, 0)).copy()


def one_of_each(flat: np.ndarray, slots: np.ndarray) -> np.ndarray:
    """The indices of one occurrence of each value in ``flat``, without sorting (``slots``: scratch covering every
    value; the last occurrence wins)."""
    order = np.arange(flat.size)
    slots[flat] = order
    return order[slots[flat] == order]


def ending_at(by_axis: tuple[tuple[Schema, ...], ...], pose: Pose) -> list[GroundAction]:
    """The schemas of ``by_axis`` (``Moves.placements`` or ``Moves.transit``) grounded so that their mover ends at
    ``pose`` (wherever they may apply)."""
    return [GroundAction(s, sub(pose.origin, pose_of(s.after).origin))
            for schemas in by_axis for s in schemas if pose_of(s.after).axis == pose.axis]


def makers(moves: Moves, pose: Pose) -> list[GroundAction]:
    """The ground placements whose mover ends at ``pose`` (wherever they may apply)."""
    return ending_at(moves.placements, pose)


def _fits(problem: Problem, action: GroundAction) -> bool:
    """True when every cell ``action`` touches lies in the grid, clear of obstacles (and its mover of rails)."""
    blocked = problem.obstacles | problem.anchors
    return all(problem.inside(c) and c not in blocked for c in action.before + action.free + action.after) and \
        all(problem.inside(c) and c not in problem.obstacles for c in action.supported + action.occupied)


def achiever_cells(problem: Problem, moves: Moves, pose: Pose) -> frozenset[Cell]:
    """Where a rider must lie to place a robot at ``pose``: the movers' cells of the placements that make it.

    Only placements whose cells all lie in the grid clear of obstacles count; empty when none does.
    """
    return frozenset(c for action in makers(moves, pose) if _fits(problem, action) for c in action.before)


def arrivals(problem: Problem, moves: Moves, pose: Pose) -> tuple[frozenset[Cell], ...]:
    """The cells each action that leaves a robot at ``pose`` needs clear of structure (its mover's cells before and
    after, and the cells it sweeps): placements, transit moves and insertions, those that fit the grid."""
    found = [a for a in ending_at(moves.placements, pose) + ending_at(moves.transit, pose) if _fits(problem, a)]
    found += [a for a in moves.insertions if a.after_pose == pose]  # grounded only where they fit
    return tuple(frozenset(a.before + a.free + a.after) for a in found)


def goal_parts(problem: Problem) -> tuple[Part, ...]:
    goal = problem.goal
    parts: list[Part] = []
    if goal.reach is not None:
        parts.append(Part(frozenset(problem.reach_cells())))
    parts.extend(Part(frozenset([c]), weight=CELL_WEIGHT) for c in dict.fromkeys(goal.occupied))
    parts.extend(Part(frozenset(p.cells()), p, POSE_WEIGHT) for p in dict.fromkeys(goal.poses))
    return tuple(parts)


def goals_of(problem: Problem, moves: Moves) -> Goals:
    """The goal's parts and their fields: reach and each pose alone, occupied cells by blocks.

    A pose's field leads to where its placing riders lie (its own cells when no placement makes it).
    """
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
    masks = WorldMasks.of(problem, 1)
    fields = np.empty((len(keys),) + problem.size, dtype=np.int32)
    for members in keys.values():
        cells = frozenset().union(*(_sources(problem, moves, parts[i]) for i in members))
        for i in members:
            group_of[i] = len(groups)
        floor = min(c[2] for i in members for c in parts[i].cells) if cells else 0
        fields[len(groups)] = distance_field(problem, cells, masks)
        groups.append(Group(tuple(members), fields[len(groups)], floor))
    return Goals(parts, tuple(groups), tuple(group_of), chains_to(problem, moves, parts) if parts else None, fields)


@dataclass(frozen=True)
class _Carrying:
    """One placement seen from the robot it places: offsets from that robot's origin."""

    body: np.ndarray  # (n, 3) the rider's, swept and final cells: in the grid, no obstacle, no rail
    gripped: np.ndarray  # (m, 3) the cells gripped as supported

    def carriers(self, rail_bits: int) -> list[Pose]:
        """The robots (origins relative) holding every gripped cell the rails do not (bit k: cell k is rail)."""
        cells = tuple(tuple(int(v) for v in c) for k, c in enumerate(self.gripped) if not rail_bits >> k & 1)
        body = {tuple(int(v) for v in c) for c in self.body}
        return [q for q in poses_over(cells) if body.isdisjoint(q.cells())] if cells else []


def _carrying(moves: Moves, axis: int) -> list[_Carrying]:
    return [_Carrying(np.array(a.before + a.free + a.after, dtype=np.int64).reshape(-1, 3),
                      np.array(a.supported, dtype=np.int64).reshape(-1, 3)) for a in makers(moves, Pose((0, 0, 0), axis))]


@dataclass(frozen=True)
class Chains:
    """Scaffold lengths: how many robots, placed each from the last, lead from a pose to a goal part."""

    depths: np.ndarray  # (3, X, Y, Z) int32 by axis and origin, -1 where not labelled
    rails: int | None  # the length behind the rails, None when not reached
    horizon: int  # lengths beyond this were not explored

    def length(self, pose: Pose | None) -> int | None:
        """The chain behind ``pose`` (None: the rails), or None when it was not labelled."""
        if pose is None:
            return self.rails
        x, y, z = pose.origin
        sx, sy, sz = self.depths.shape[1:]
        depth = int(self.depths[pose.axis, x, y, z]) if 0 <= x < sx and 0 <= y < sy and 0 <= z < sz else -1
        return depth if depth >= 0 else None

    def labelled(self) -> dict[Pose, int]:
        """Every pose labelled, with its length."""
        return {Pose((int(x), int(y), int(z)), int(a)): int(self.depths[a, x, y, z])
                for a, x, y, z in np.argwhere(self.depths >= 0)}

    def gap(self, poses) -> int:
        return min((d for d in map(self.length, poses) if d is not None), default=self.horizon + 1)


def site_chain(problem: Problem, chains: Chains) -> int | None:
    """The chain that ``chains`` puts behind the rails or the nearest of ``problem``'s structure; None when none
    was labelled."""
    length = chains.gap([None, *problem.structure])
    return length if length <= chains.horizon else None


def pose_chain(problem: Problem, moves: Moves, pose: Pose) -> int | None:
    """How many robots, each placed from the last, lead from the rails or the structure to a placement of
    ``pose`` (``chains_to``, a relaxation); None when no chain was found."""
    part = Part(frozenset(pose.cells()), pose, POSE_WEIGHT)
    return site_chain(problem, chains_to(problem, moves, (part,), GROUP_CHAIN_BUDGET))


def chains_to(problem: Problem, moves: Moves, parts: tuple[Part, ...], budget: int = CHAIN_BUDGET) -> Chains:
    """Breadth-first backwards from the robots that could carry a goal part's placement.

    A robot X carries a placement of Y when one of Y's placements grips only cells of X (or
    of the rails) as supported, and its rider, swept and final cells lie in the grid clear
    of obstacles and rails: a relaxation (supports may span two robots, and robots may
    overlap along the chain) that only guides the search. Vectorised over each layer.

    It stops ``CHAIN_SLACK`` layers after the first that holds the rails or a robot of the start's
    structure: the search reads a structure's chain as the least over its robots and the rails,
    so longer chains only tell one far placement from another.
    """
    templates = tuple(_carrying(moves, axis) for axis in range(3))
    reach = max([int(np.abs(np.concatenate([t.body, t.gripped])).max(initial=0)) for ts in templates for t in ts]
                + [0]) + 2 * ROBOT_LENGTH
    search = _ChainSearch(_Padded.of(problem, reach), templates, np.full((3,) + problem.size, -1, dtype=np.int32))
    layer = np.array([list(p.origin) + [p.axis] for p in _target_poses(parts) if problem.inside(p.origin)],
                     dtype=np.int64).reshape(-1, 4)
    start = np.array([list(p.origin) + [p.axis] for p in problem.structure], dtype=np.int64).reshape(-1, 4)
    depth, labelled, reached = 0, 0, None
    while len(layer) and labelled < budget and (reached is None or depth <= reached + CHAIN_SLACK):
        layer = np.concatenate([search.carriers_of(layer[layer[:, 3] == a, :3], a, depth) for a in range(3)])
        labelled += len(layer)
        depth += 1
        reached = search.reached(start) if reached is None else reached
    return search.chains(depth if len(layer) else FAR)


def _target_poses(parts: tuple[Part, ...]) -> dict[Pose, None]:
    """The poses whose robot satisfies a part: its own pose, or any pose over one of its cells."""
    targets: dict[Pose, None] = {}
    for part in parts:
        if part.pose is not None:
            targets[part.pose] = None
        else:
            for cell in part.cells:
                targets.update(dict.fromkeys(poses_over((cell,))))
    return targets


@dataclass(frozen=True)
class _Padded:
    """The world masks of the scaffold search, padded by ``masks.pad`` and flattened, and where the rails are.

    Cells are flat indices into the padded grid, so an offset is one number to add."""

    masks: WorldMasks
    free: np.ndarray  # flat free_ok
    grip: np.ndarray  # flat grip_ok
    rails: np.ndarray  # flat: may be gripped, never entered
    strides: np.ndarray  # (3,) flat steps per axis

    @staticmethod
    def of(problem: Problem, pad: int) -> _Padded:
        masks = WorldMasks.of(problem, pad)
        _, y, z = masks.free_ok.shape
        free, grip = masks.free_ok.ravel(), masks.grip_ok.ravel()
        return _Padded(masks, free, grip, grip & ~free, np.array([y * z, z, 1], dtype=np.int64))

    def flat(self, cells: np.ndarray) -> np.ndarray:
        """Flat indices of (n, 3) padded cells or offsets."""
        return cells @ self.strides

    def fits(self, at: np.ndarray, template: _FlatCarrying) -> np.ndarray:
        """Which of the robots at flat origins ``at`` ``template`` may place: body clear, grips possible."""
        ok = self.free[at[:, None] + template.body[None]].all(axis=1)
        ok &= self.grip[at[:, None] + template.gripped[None]].all(axis=1)
        return ok

    def rail_bits(self, at: np.ndarray, template: _FlatCarrying) -> np.ndarray:
        """Per robot at flat ``at``: bit k set when ``template``'s gripped cell k is a rail."""
        on_rail = self.rails[at[:, None] + template.gripped[None]]
        return (on_rail * (1 << np.arange(len(template.gripped)))).sum(axis=1)

    def carriers(self, base: np.ndarray, at: np.ndarray, carriers: list[tuple[Pose, np.ndarray]]
                 ) -> list[np.ndarray]:
        """(origin, axis) rows of the robots that hold a template's other grips for the robots at padded ``base``
        (flat ``at``): ``carriers`` are the template's, each with its cells' flat offsets."""
        found = []
        for carrier, cells in carriers:
            good = self.free[at[:, None] + cells[None]].all(axis=1)
            if good.any():
                found.append(np.column_stack([base[good] + np.array(carrier.origin) - self.masks.pad,
                                              np.full(int(good.sum()), carrier.axis)]))
        return found


@dataclass(frozen=True)
class _FlatCarrying:
    """A ``_Carrying`` with its offsets as flat steps in one padded grid, and its carriers by rail bits."""

    body: np.ndarray
    gripped: np.ndarray
    carrying: _Carrying
    by_rails: dict[int, list[tuple[Pose, np.ndarray]]] = field(default_factory=dict, compare=False)

    def carriers(self, rail_bits: int, grid: _Padded) -> list[tuple[Pose, np.ndarray]]:
        if rail_bits not in self.by_rails:
            self.by_rails[rail_bits] = [(q, grid.flat(np.array(q.cells(), dtype=np.int64)))
                                        for q in self.carrying.carriers(rail_bits)]
        return self.by_rails[rail_bits]


@dataclass
class _ChainSearch:
    """The backward search's labels: the depth of every carrier pose found (-1: none yet), and of the rails."""

    grid: _Padded
    templates: tuple[list[_Carrying], ...]  # per axis of the placed robot
    seen: np.ndarray  # (3, X, Y, Z) int32
    rails: int | None = None  # the first depth at which the rails alone carried a placement
    slots: np.ndarray = field(init=False, repr=False)  # scratch for one_of_each, one per pose
    flat: tuple[list[_FlatCarrying], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.slots = np.zeros(self.seen.size, dtype=np.int64)
        self.flat = tuple([_FlatCarrying(self.grid.flat(t.body), self.grid.flat(t.gripped), t)
                           for t in ts] for ts in self.templates)

    def carriers_of(self, origins: np.ndarray, axis: int, depth: int) -> np.ndarray:
        """The new carriers (origin, axis) of the poses at ``origins`` along ``axis``, labelled ``depth``."""
        new = []
        padded = origins + self.grid.masks.pad
        at = self.grid.flat(padded)
        for t in self.flat[axis]:
            ok = self.grid.fits(at, t)
            if not ok.any():
                continue
            held, held_at = padded[ok], at[ok]
            bits = self.grid.rail_bits(held_at, t)
            for rail_bits in np.unique(bits):
                if rail_bits == (1 << len(t.gripped)) - 1 and self.rails is None:
                    self.rails = depth
                same = bits == rail_bits
                new += self.grid.carriers(held[same], held_at[same], t.carriers(int(rail_bits), self.grid))
        return self.label(new, depth)

    def label(self, new: list[np.ndarray], depth: int) -> np.ndarray:
        """The rows of ``new`` not labelled before (each once), now labelled ``depth``."""
        if not new:
            return np.zeros((0, 4), dtype=np.int64)
        found = np.concatenate(new)
        flat = np.ravel_multi_index((found[:, 3], found[:, 0], found[:, 1], found[:, 2]), self.seen.shape)
        labels = self.seen.reshape(-1)
        fresh = labels[flat] < 0
        found, flat = found[fresh], flat[fresh]
        once = one_of_each(flat, self.slots)
        labels[flat[once]] = depth
        return found[once]

    def reached(self, poses: np.ndarray) -> int | None:
        """The least depth labelled at the rails or at one of ``poses`` (origin, axis rows), or None."""
        depths = self.seen[poses[:, 3], poses[:, 0], poses[:, 1], poses[:, 2]] if len(poses) else np.zeros(0)
        found = [int(d) for d in depths if d >= 0] + ([] if self.rails is None else [self.rails])
        return min(found, default=None)

    def chains(self, horizon: int) -> Chains:
        return Chains(self.seen, self.rails, horizon)
