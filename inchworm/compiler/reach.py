"""The reach map: the lattice points some build with these packs could ever touch, and why a goal never holds.

One module behind ``plan``'s "no plan" reasons, ``inchworm reach``, ``stats`` and the API's
``Task.reach_map()``. It reads the delete-free fixpoint of ``compiler/reachability.py`` (unlimited
robots, free-cell preconditions dropped except for cells never freed and the site's transit robots'
cells until an action leaves them; the transit robots' cells and poses are reached from the start,
closed apertures insert nothing, failed robots are obstacles) and adds two things:

- the fixpoint is computed in a box around the apertures that grows until no reached fact lies
  within two action reaches of a side of the box inside the grid: the same fixpoint as on the
  whole grid (docs/assembly.md, "Why an unreachable goal has no plan"), at the cost of the
  box the reach spans rather than of the whole grid (a floor slab for ``paper``);
- ``unreachable_reason``: one line when the relaxation proves that a goal part never holds, with
  the robots the site has left to place (``Budget``): a goal part that no chain of that many
  placements reaches never holds either.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from inchworm.compiler.reachability import Budget, Layout, Reach, Space, layouts_of, relaxed_reach, space_of
from inchworm.compiler.variants import (
    DIRECTED_ANGLES, VARIANTS, LiftedAction, Variant, angle_names, lifted_actions, pose_reps,
)
from inchworm.dsl.spec import ActionSpec
from inchworm.model.geometry import ROBOT_LENGTH, Cell, Pose, pose_of, robots_to_hold
from inchworm.model.problem import Aperture, Goal, Problem, SiteRobot

PRECHECK = VARIANTS["caco"]  # every variant reaches the same configurations; caco has the fewest actions
NEAREST_SHOWN = 3


@dataclass(frozen=True)
class ReachMap:
    """Grid-shaped masks of what the relaxation reaches, and the canonical poses a robot may lie at."""

    size: tuple[int, int, int]
    transit: np.ndarray  # (X, Y, Z) bool: a transit connector may be there
    structure: np.ndarray  # a structure connector may be there (the initial structure included)
    poses: np.ndarray  # (n, 4) int: x, y, z, axis of every canonical pose a robot may lie at
    layers: int  # of the exploration (in its last box)
    complete: bool  # False when the exploration stopped early: then the masks are a subset of the fixpoint

    @cached_property
    def points(self) -> np.ndarray:
        """Where a connector of either kind may be: the reach map."""
        return self.transit | self.structure

    @property
    def count(self) -> int:
        return int(self.points.sum())

    def coords(self) -> np.ndarray:
        """The reachable points, (n, 3)."""
        return np.argwhere(self.points)

    def holds(self, cell: Cell) -> bool:
        return bool(self.points[cell])

    def has_pose(self, pose: Pose) -> bool:
        hit = (self.poses[:, :3] == np.array(pose.origin)).all(axis=1) & (self.poses[:, 3] == pose.axis)
        return bool(hit.any())


def _shifted(cells, low: np.ndarray) -> list[Cell]:
    return [(int(c[0] - low[0]), int(c[1] - low[1]), int(c[2] - low[2])) for c in cells]


def crop(problem: Problem, low: np.ndarray, high: np.ndarray) -> Problem:
    """The problem inside the box ``low..high`` (inclusive), moved to the origin; no goal.

    The box holds every aperture, rail, structure and transit robot (``_seed_cells``); of a failed
    robot only the cells inside remain, as obstacles."""
    inside = lambda c: all(low[i] <= c[i] <= high[i] for i in range(3))  # noqa: E731
    apertures = tuple(Aperture(Pose(_shifted([a.pose.origin], low)[0], a.pose.axis), a.closed)
                      for a in problem.apertures)
    structure = tuple(Pose(_shifted([p.origin], low)[0], p.axis) for p in problem.structure)
    transit = tuple(SiteRobot(r.name, tuple(_shifted(r.cells, low))) for r in problem.transit)
    failed = tuple(SiteRobot(r.name, tuple(_shifted(r.cells, low))) for r in problem.failed
                   if all(inside(c) for c in r.cells))
    obstacles = frozenset(_shifted([c for c in problem.obstacles if inside(c)], low))
    size = tuple(int(h - lo + 1) for lo, h in zip(low, high))
    return replace(problem, size=size, apertures=apertures, obstacles=obstacles, structure=structure, goal=Goal(),
                   transit=transit, failed=failed)


def _seed_cells(problem: Problem) -> np.ndarray:
    cells = [c for a in problem.apertures for c in a.pose.cells() + a.rail()]
    cells += [c for p in problem.structure for c in p.cells()]
    cells += [c for r in problem.transit for c in r.cells]
    return np.array(cells, dtype=np.int64).reshape(-1, 3)


def _fact_bounds(reach: Reach) -> tuple[np.ndarray, np.ndarray]:
    space = reach.space
    cells = np.flatnonzero(reach.transit | reach.structure | reach.fixed)
    cells = np.concatenate([cells, np.flatnonzero(reach.poses) // space.angles])
    coords = space.coords(cells)
    return coords.min(axis=0), coords.max(axis=0)


def _near_sides(size: np.ndarray, low: np.ndarray, high: np.ndarray, first: np.ndarray, last: np.ndarray,
                margin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per axis: whether box coordinates ``first`` / ``last`` come within ``margin`` of a side inside the grid."""
    extent = high - low + 1
    return (low > 0) & (first <= margin), (high < size - 1) & (last >= extent - 1 - margin)


def _reach_per_axis(layouts: tuple[Layout, ...]) -> np.ndarray:
    """Per axis, the largest distance of any cell an action touches from its origin."""
    offsets = np.array([o for lay in layouts for o in lay.offsets() + lay.action.schema.after], dtype=np.int64)
    return np.abs(offsets.reshape(-1, 3)).max(axis=0, initial=0)


def _needs_nothing(layouts: tuple[Layout, ...]) -> bool:
    """Some action needs no fact at all: it may apply anywhere it fits, so the box cannot start small."""
    return any(not (lay.mover or lay.supported or lay.occupied or lay.before) for lay in layouts)


BoxStop = Callable[[np.ndarray, np.ndarray, np.ndarray, Space, np.ndarray, bool], bool]


def _box_watch(space: Space, size: np.ndarray, low: np.ndarray, high: np.ndarray, margin: np.ndarray,
               stop: BoxStop | None, touched: list[bool]):
    """relaxed_reach's ``stop`` in a box: a new fact near a side inside the grid (noted in ``touched``),
    or the caller's ``stop``."""
    def ask(transit: np.ndarray, support: np.ndarray, poses: np.ndarray, fresh: np.ndarray, entered: bool) -> bool:
        coords = space.coords(fresh)
        near_low, near_high = _near_sides(size, low, high, coords, coords, margin)
        if (near_low | near_high).any():
            touched.append(True)
            return True
        return stop is not None and stop(transit, support, poses, space, low, entered)

    return ask


def boxed_reach(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant,
                stop: BoxStop | None = None, max_actions: int | None = None, budget: Budget | None = None,
                open_support: bool = False) -> tuple[Reach | None, np.ndarray]:
    """``relaxed_reach`` in a box that gives the same fixpoint as the whole grid; and the box's low corner.

    The box starts around the apertures and the structure; when a fact comes within two action
    reaches (per axis) of one of its sides inside the grid, the exploration is abandoned and
    the box extended to the grid's end on that side. ``stop(transit, supported, poses, space,
    low, entered)`` may end the exploration early; its masks are over the box's padded ``space``, whose
    cell (0, 0, 0) is the grid's ``low``. None instead of a Reach when a box would hold more than
    ``max_actions`` candidate ground actions (lifted actions x cells): the memory it would take.
    ``budget``, ``open_support``: relaxed_reach's.
    """
    layouts = layouts_of(actions, variant)
    margin = 2 * _reach_per_axis(layouts) + ROBOT_LENGTH
    size = np.array(problem.size)
    seeds = _seed_cells(problem)
    if _needs_nothing(layouts):
        low, high = np.zeros(3, np.int64), size - 1
    else:
        low = np.maximum(seeds.min(axis=0) - margin - 1, 0)
        high = np.minimum(seeds.max(axis=0) + margin + 1, size - 1)
    while True:
        if max_actions is not None and len(layouts) * int(np.prod(high - low + 1)) > max_actions:
            return None, low
        boxed = problem if (low == 0).all() and (high == size - 1).all() else crop(problem, low, high)
        touched: list[bool] = []
        ask = _box_watch(space_of(boxed, layouts, variant), size, low, high, margin, stop, touched)
        reach = relaxed_reach(boxed, actions, variant, ask, budget, open_support)
        if not touched:
            return reach, low
        first, last = _fact_bounds(reach)
        near_low, near_high = _near_sides(size, low, high, first, last, margin)
        low = np.where(near_low, 0, low)
        high = np.where(near_high, size - 1, high)


def _grid(mask: np.ndarray, space: Space) -> np.ndarray:
    """A flat padded cell mask as a grid-shaped array of the (boxed) problem."""
    p = space.pad
    x, y, z = space.size
    return mask.reshape(space.shape)[p:p + x, p:p + y, p:p + z]


def canonical_poses(reach: Reach, variant: Variant) -> np.ndarray:
    """The reached at_robot facts as canonical poses (x, y, z, axis), in the boxed problem's coordinates."""
    space = reach.space
    flat = np.flatnonzero(reach.poses)
    cells, angle = space.coords(flat // space.angles), flat % space.angles
    if variant.canonical:
        return np.unique(np.column_stack([cells, angle]), axis=0).reshape(-1, 4)
    directions = {name: d for d, name in DIRECTED_ANGLES.items()}
    names = angle_names(variant)
    axis = np.array([directions[n].axis for n in names])[angle]
    sign = np.array([directions[n].sign for n in names])[angle]
    origin = cells.copy()
    back = sign < 0
    origin[back, axis[back]] -= ROBOT_LENGTH - 1
    return np.unique(np.column_stack([origin, axis]), axis=0).reshape(-1, 4)


def _reach_map(problem: Problem, reach: Reach, low: np.ndarray, variant: Variant) -> ReachMap:
    transit = np.zeros(problem.size, dtype=bool)
    structure = np.zeros(problem.size, dtype=bool)
    x, y, z = reach.space.size
    box = (slice(low[0], low[0] + x), slice(low[1], low[1] + y), slice(low[2], low[2] + z))
    transit[box] = _grid(reach.transit, reach.space)
    structure[box] = _grid(reach.structure, reach.space)
    for pose in problem.structure:
        for cell in pose.cells():
            structure[cell] = True
    poses = canonical_poses(reach, variant)
    poses[:, :3] += low
    initial = np.array([[*p.origin, p.axis] for p in problem.structure], dtype=np.int64).reshape(-1, 4)
    poses = np.unique(np.concatenate([poses, initial]), axis=0).reshape(-1, 4)
    return ReachMap(problem.size, transit, structure, poses, reach.layers, reach.complete)


def reach_map(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant) -> ReachMap:
    """What some build from the apertures could ever touch with these actions (unlimited robots): the pre-check's
    fixpoint, open supports included, so the map never shows a goal part that ``plan`` proves unreachable."""
    reach, low = boxed_reach(problem, actions, variant, open_support=True)
    assert reach is not None
    return _reach_map(problem, reach, low, variant)


# --- goals: which parts the relaxation never reaches, and the one-line reason -----------------


@dataclass(frozen=True)
class Part:
    """One goal part: it holds when a connector is on any of ``cells`` (or a robot at any of ``poses``)."""

    name: str  # "any point next to (2, 13, 0)", "the goal cell (3, 3, 0)", "the goal pose (3, 0, 0) along x"
    cells: tuple[Cell, ...] = ()
    poses: tuple[Pose, ...] = ()
    near: tuple[Cell, ...] = ()  # what "nearest reachable" is measured from

    def holds(self, found: ReachMap) -> bool:
        return any(found.holds(c) for c in self.cells) or any(found.has_pose(p) for p in self.poses)


def point(cell) -> str:
    return "(" + ", ".join(str(int(v)) for v in cell) + ")"


def goal_parts(problem: Problem) -> list[Part]:
    goal = problem.goal
    parts = []
    if goal.reach is not None:
        parts.append(Part(f"any point next to {point(goal.reach)}", problem.reach_cells(), near=(goal.reach,)))
    parts += [Part(f"the goal cell {point(c)}", (c,), near=(c,)) for c in dict.fromkeys(goal.occupied)]
    parts += [Part(f"the goal pose {point(p.origin)} along {'xyz'[p.axis]}", poses=(p,), near=p.cells())
              for p in dict.fromkeys(goal.poses) if p not in problem.structure]
    return parts


def _flat(space: Space, low: np.ndarray, cells) -> np.ndarray:
    """Padded flat indices in a box of the grid's cells, -1 for those outside the box."""
    c = np.array(cells, dtype=np.int64).reshape(-1, 3) - low
    inside = ((c >= 0) & (c < np.array(space.size))).all(axis=1)
    out = np.full(len(c), -1, dtype=np.int64)
    out[inside] = space.flat(c[inside])
    return out


def _part_holds(part: Part, variant: Variant, masks: tuple[np.ndarray, np.ndarray, np.ndarray],
                space: Space, low: np.ndarray) -> bool:
    transit, support, poses = masks
    cells = _flat(space, low, part.cells) if part.cells else np.zeros(0, np.int64)
    cells = cells[cells >= 0]
    if (transit[cells] | support[cells]).any():
        return True
    angles = angle_names(variant)
    for pose in part.poses:
        reps = pose_reps(pose, variant)
        flat = _flat(space, low, [c for c, _ in reps])
        if any(f >= 0 and poses[f * space.angles + angles.index(a)] for f, (_, a) in zip(flat.tolist(), reps)):
            return True
    return False


def nearest(found: ReachMap, part: Part) -> tuple[list[str], int]:
    """The reachable points (or, for a pose, poses along its axis) closest in lattice steps to the part,
    and that distance (-1: none)."""
    if part.poses:
        pose = part.poses[0]
        same = found.poses[found.poses[:, 3] == pose.axis]
        coords, near = same[:, :3], np.array([pose.origin])
    else:
        coords, near = found.coords(), np.array(part.near)
    if not len(coords):
        return [], -1
    steps = np.abs(coords[:, None, :] - near[None, :, :]).sum(axis=2).min(axis=1)
    best = int(steps.min())
    return [point(c) for c in coords[steps == best]], best


def pack_label(specs: tuple[ActionSpec, ...]) -> str:
    """``paper+bridge``: the packs the specs come from, by their directory's (or file's) name."""
    names = []
    for spec in specs:
        path = Path(spec.source.file)
        names.append(path.parent.name or path.stem)
    return "+".join(dict.fromkeys(names)) or "no actions"


def _apertures(problem: Problem) -> str:
    """Where the robots start: the apertures (closed ones said so) and the transit robots on site."""
    where = [point(a.pose.origin) + (" (closed)" if a.closed else "") for a in problem.apertures]
    text = "the aperture at " + where[0] if len(where) == 1 else \
        "the apertures at " + ", ".join(where[:-1]) + " and " + where[-1]
    text += " (no robot is outside to enter)" if problem.robots == 0 and problem.open_apertures else ""
    if problem.transit:
        text += f" and {_transit_robots(problem)}"
    return text


def _some(items: list[str]) -> str:
    """``a, b, c and 2 more``: the first NEAREST_SHOWN items, and how many are left out."""
    left = len(items) - NEAREST_SHOWN
    return ", ".join(items[:NEAREST_SHOWN]) + (f" and {left} more" if left > 0 else "")


def _transit_robots(problem: Problem) -> str:
    """``transit robots r5, r6, r7 and 2 more``."""
    return f"transit robot{'s' * (len(problem.transit) > 1)} {_some([r.name for r in problem.transit])}"


def _more_parts(missing: list[Part]) -> str:
    """`` (and 2 more goal parts)`` after the first part named, when more are missing."""
    return f" (and {len(missing) - 1} more goal part{'s' * (len(missing) > 2)})" if len(missing) > 1 else ""


def reason(problem: Problem, found: ReachMap, missing: list[Part], packs: str) -> str:
    """The one line: the first part no build reaches, the packs, the apertures, the nearest reachable points."""
    first = missing[0]
    more = _more_parts(missing)
    subject = "no robot can lie at" if first.poses else "no connector can reach"
    closest, steps = nearest(found, first)
    shown = _some(closest)
    what = f"nearest reachable pose along {'xyz'[first.poses[0].axis]}" if first.poses else "nearest reachable"
    tail = f"{what}: {shown} ({steps} step{'s' * (steps != 1)} away)" if closest else \
        f"{what}: none"
    return f"no plan: {subject} {first.name}{more} with {packs} from {_apertures(problem)}; {tail}"


def _robots_left(problem: Problem, placements: int, entered: bool) -> str:
    """Who the robots a site has left to place are, and why no more come."""
    who = [_transit_robots(problem)] if problem.transit else []
    if entered:
        who.append(f"{problem.robots} outside")
    elif problem.robots == 0:
        who.append("no robot is outside")
    else:
        where = [point(a.pose.origin) for a in problem.apertures]
        who.append(f"none of the {problem.robots} outside can enter by the aperture{'s' * (len(where) > 1)} at "
                   + ", ".join(where))
    return f"only {placements} robot{'s' * (placements != 1)} can be placed ({'; '.join(who)})"


def budget_reason(problem: Problem, found: ReachMap, missing: list[Part], packs: str, placements: int,
                  entered: bool) -> str:
    """The one line when the goal part takes more placements in a chain than the site has robots for."""
    first = missing[0]
    more = _more_parts(missing)
    what = f"putting a robot at {first.name}" if first.poses else f"reaching {first.name}"
    closest, steps = nearest(found, first)
    tail = ""
    if closest:
        tail = f"; nearest reachable with them: {_some(closest)} ({steps} step{'s' * (steps != 1)} away)"
    return (f"no plan: {what}{more} with {packs} takes more than {placements} robot{'s' * (placements != 1)} "
            f"placed as structure, and {_robots_left(problem, placements, entered)}{tail}")


def missing_parts(problem: Problem, found: ReachMap) -> list[Part]:
    """The goal parts that hold in no state the relaxation reaches (meaningful when ``found.complete``)."""
    return [part for part in goal_parts(problem) if not part.holds(found)]


PRECHECK_SECONDS = 5.0  # of CPU time at most (a loaded machine must not lose the answer), and
PRECHECK_SHARE = 0.1  # at most this share of the wall-clock time left
PRECHECK_ACTIONS = 60_000_000  # candidate ground actions in a box at most: about 500 MB
BESIDE_SECONDS = 30.0  # of CPU time for a proof beside a planner (repair's race) when there is no time limit


def unreachable_reason(problem: Problem, specs: tuple[ActionSpec, ...], time_left: float | None = None,
                       seconds: float | None = PRECHECK_SECONDS, open_support: bool = True) -> str | None:
    """``no plan: ...`` when failed robots block the goal (``Problem.failed_goal``), or when the relaxation proves
    some goal part never holds; None when it may hold.

    The exploration stops as soon as every goal part holds, after ``seconds`` of CPU time
    (``None``: no limit), after a tenth of the wall-clock ``time_left``, and before a box of
    more than PRECHECK_ACTIONS candidate actions (with ``seconds``); then it returns None:
    nothing proven. ``open_support``: relaxed_reach's (False: the looser fixpoint that prunes the FDR). Sound:
    docs/assembly.md, "Why an unreachable goal has no plan".
    """
    failed = problem.failed_goal()
    if failed is not None:
        return f"no plan: {failed}"
    parts = goal_parts(problem)
    if not parts:
        return None
    budget = Budget(len(problem.transit), problem.robots)
    empty = goal_left(problem)
    if empty.robots > budget.placements(entered=True):
        return f"no plan: {empty.text}, and {_robots_left(problem, budget.placements(entered=True), True)}"
    cpu_deadline = None if seconds is None else time.process_time() + seconds
    wall_deadline = None if time_left is None else time.monotonic() + max(time_left, 0.0) * PRECHECK_SHARE

    def stop(transit, support, poses, space, low, entered) -> bool:
        if cpu_deadline is not None and time.process_time() > cpu_deadline:
            return True
        if wall_deadline is not None and time.monotonic() > wall_deadline:
            return True
        if not entered and empty.robots > budget.on_site:  # only the fixpoint can say whether robots enter
            return False
        return all(_part_holds(p, PRECHECK, (transit, support, poses), space, low) for p in parts)

    actions = lifted_actions(specs, PRECHECK)
    reach, low = boxed_reach(problem, actions, PRECHECK, stop, None if seconds is None else PRECHECK_ACTIONS,
                             budget, open_support)
    if reach is None or not reach.complete:
        return None
    found = _reach_map(problem, reach, low, PRECHECK)
    missing = missing_parts(problem, found)
    robots = budget.placements(reach.entered)
    if missing and reach.held_back:
        return budget_reason(problem, found, missing, pack_label(specs), robots, reach.entered)
    if missing:
        return reason(problem, found, missing, pack_label(specs))
    if empty.robots > robots:
        return f"no plan: {empty.text}, and {_robots_left(problem, robots, reach.entered)}"
    return None


@dataclass(frozen=True)
class GoalLeft:
    """The robots the goal still needs at least: one per goal pose the structure does not hold, and one per
    ROBOT_LENGTH goal cells it does not hold."""

    robots: int
    text: str


def goal_left(problem: Problem) -> GoalLeft:
    held = {c for pose in problem.structure for c in pose.cells()}
    poses = [p for p in dict.fromkeys(problem.goal.poses) if p not in problem.structure]
    cells = [c for c in dict.fromkeys(problem.goal.occupied) if c not in held]
    by_cells = robots_to_hold(0, len(cells))
    if len(poses) >= by_cells:
        return GoalLeft(len(poses), f"{len(poses)} goal pose{'s' * (len(poses) != 1)} "
                                    f"{'are' if len(poses) != 1 else 'is'} not held by the structure")
    return GoalLeft(by_cells, f"{len(cells)} goal cells are not held by the structure, {by_cells} robots' worth")


REACH_LAYERS = 2  # layers explored past the first that places a robot next to the reach target
REACH_POSES = 8  # poses returned at most


def first_reach_poses(problem: Problem, specs: tuple[ActionSpec, ...], seconds: float | None = PRECHECK_SECONDS
                      ) -> list[Pose]:
    """The poses next to the reach target where the relaxation first places a robot, in the layer order of its
    fixpoint (fewest steps first; up to REACH_POSES, from REACH_LAYERS layers); empty without a reach goal, or when
    none is placed within ``seconds`` of CPU time. A guide for the planner: none need be buildable."""
    targets = problem.reach_cells()
    if not targets:
        return []
    cpu_deadline = None if seconds is None else time.process_time() + seconds
    since = -1  # layers since the first that placed a robot on a target cell

    def stop(transit, support, poses, space, low, entered) -> bool:
        nonlocal since
        if cpu_deadline is not None and time.process_time() > cpu_deadline:
            return True
        if since >= 0:
            since += 1
        else:
            cells = _flat(space, low, targets)
            since = 0 if support[cells[cells >= 0]].any() else -1
        return since >= REACH_LAYERS

    actions = lifted_actions(specs, PRECHECK)
    reach, low = boxed_reach(problem, actions, PRECHECK, stop, PRECHECK_ACTIONS, open_support=True)
    if reach is None or not reach.fired:
        return []
    return _placed_on(reach, low, targets)[:REACH_POSES]


def _placed_on(reach: Reach, low: np.ndarray, cells: tuple[Cell, ...]) -> list[Pose]:
    """The poses of the placements ``reach`` fired that hold one of ``cells``, in the order they first fired."""
    space = reach.space
    wanted = np.zeros(space.cells, dtype=bool)
    flat = _flat(space, low, cells)
    wanted[flat[flat >= 0]] = True
    found: dict[Pose, None] = {}
    for final in reach.placed():
        for row in final[wanted[final].any(axis=1)]:
            found.setdefault(pose_of([tuple(int(v) for v in c) for c in space.coords(row) + low]))
    return list(found)
