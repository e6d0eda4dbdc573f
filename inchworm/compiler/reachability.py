"""Relaxed (delete-free) reachability of the ground actions, vectorized per lifted action.

Facts are cells that may hold a transit connector, cells an action may turn into
structure, and poses an action may put a robot at (``at_robot`` of the variant). Rails and
placed structure are ``fixed``: supported from the start and forever. The site's transit
robots start reached: their cells hold transit connectors and their poses ``at_robot``; each
of their cells is also a fact "may be empty", reached only when an action leaves it, and an
action that enters or sweeps such a cell needs it (every other cell is empty at the start,
so it needs no fact). Every ground action
counts its preconditions not yet reached. When a fact is first reached, the actions it may
enable are found by subtracting the precondition's offset from the fact's index (the grid
is padded, so no offset wraps); those whose count drops to zero fire and add their effects.
Actions and facts never reached are exactly what the FDR writer leaves out.

With a ``Budget`` of robots, placements (actions whose mover becomes structure) are held back
in stages: every other action fires at once, and the placements found ready fire together
when nothing else is left, one stage each. A fact first reached in stage k needs k placements
in a chain (h_max counting placements); the exploration stops after as many stages as there
are robots to place. Sound: docs/assembly.md, "Robots to place".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from inchworm.compiler.variants import LiftedAction, Variant, angle_names, robot_rep
from inchworm.model.geometry import FACE_STEPS, Cell, add
from inchworm.model.grounding import WorldMasks, fit_grid, ground_origins, window
from inchworm.model.problem import Problem

ORIGIN: Cell = (0, 0, 0)


@dataclass(frozen=True)
class Space:
    """Flat indices of cells in the padded grid, and of poses: cell index * angles + angle."""

    size: tuple[int, int, int]
    pad: int
    angles: int

    @cached_property
    def shape(self) -> tuple[int, int, int]:
        return (self.size[0] + 2 * self.pad, self.size[1] + 2 * self.pad, self.size[2] + 2 * self.pad)

    @cached_property
    def cells(self) -> int:
        x, y, z = self.shape
        return x * y * z

    @property
    def poses(self) -> int:
        return self.cells * self.angles

    def delta(self, offset: Cell) -> int:
        _, y, z = self.shape
        return (offset[0] * y + offset[1]) * z + offset[2]

    def flat(self, cells: np.ndarray) -> np.ndarray:
        """Padded flat indices of an (n, 3) array of grid coordinates."""
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 3) + self.pad
        _, y, z = self.shape
        return (c[:, 0] * y + c[:, 1]) * z + c[:, 2]

    def coords(self, flat: np.ndarray) -> np.ndarray:
        """Grid coordinates (n, 3) of padded flat indices."""
        _, y, z = self.shape
        xy, cz = np.divmod(np.asarray(flat, dtype=np.int64), z)
        cx, cy = np.divmod(xy, y)
        return np.stack([cx, cy, cz], axis=1) - self.pad


@dataclass(frozen=True)
class Layout:
    """The cells one lifted action reads and writes, by role, as offsets from its origin."""

    action: LiftedAction
    leave: tuple[Cell, ...]  # the mover's cells it leaves: transit -> empty
    enter: tuple[Cell, ...]  # cells it enters: empty -> transit or structure
    stay: tuple[Cell, ...]  # the mover's cells it keeps: transit -> structure when it becomes structure
    free: tuple[Cell, ...]  # swept cells that must be empty and are not entered
    supported: tuple[Cell, ...]
    occupied: tuple[Cell, ...]  # gripped connectors of either kind (not also required supported)
    before: tuple[Cell, int] | None  # the at_robot it needs: (offset, angle index); None for insertions
    after: tuple[Cell, int]

    @property
    def draws(self) -> bool:
        return self.action.schema.draws_robot

    @property
    def structure(self) -> bool:
        return self.action.schema.becomes_structure

    @property
    def mover(self) -> tuple[Cell, ...]:
        return self.action.schema.before

    @staticmethod
    def of(action: LiftedAction, angles: tuple[str, ...]) -> Layout | None:
        """None when the action can never apply (it needs one of the mover's own cells free)."""
        schema = action.schema
        before, after = set(schema.before), set(schema.after)
        if set(schema.free) & before:
            return None
        if schema.before and ORIGIN not in before:
            raise ValueError(f"schema {schema.name}: the origin is not one of the mover's cells")
        rep = action.before_rep()
        after_rep = action.after_rep()
        return Layout(
            action=action,
            leave=tuple(c for c in schema.before if c not in after),
            enter=tuple(c for c in schema.after if c not in before),
            stay=tuple(c for c in schema.before if c in after),
            free=tuple(c for c in schema.free if c not in after),
            supported=schema.supported,
            occupied=tuple(c for c in schema.occupied if c not in set(schema.supported)),
            before=None if rep is None else (rep[0], angles.index(rep[1])),
            after=(after_rep[0], angles.index(after_rep[1])),
        )

    def offsets(self) -> tuple[Cell, ...]:
        return self.mover + self.enter + self.free + self.supported + self.occupied


@dataclass(frozen=True)
class Reach:
    """What relaxed exploration reaches: the ground actions per layout and the facts."""

    space: Space
    layouts: tuple[Layout, ...]
    origins: tuple[np.ndarray, ...]  # per layout: sorted padded flat origins of the actions that may apply
    fixed: np.ndarray  # cells: rails and placed structure
    transit: np.ndarray  # cells that may hold a transit connector
    structure: np.ndarray  # cells an action may turn into structure
    poses: np.ndarray  # poses an action may put a robot at, and the transit robots' poses
    layers: int
    complete: bool = True  # False when ``stop`` ended the exploration early: the facts are then a subset
    start: np.ndarray | None = None  # cells the site's transit robots hold at the start (None: no site robots)
    vacated: np.ndarray | None = None  # of those, the cells some action may leave
    start_poses: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # per transit robot: its pose
    held_back: bool = False  # with a budget: placements were ready when the robots to place ran out
    entered: bool = False  # some robot from outside may enter
    fired: tuple[np.ndarray, ...] = ()  # per layer: the actions (layout * cells + origin) first ready in it

    @cached_property
    def held(self) -> np.ndarray:
        """Cells that hold a connector in every reachable state: rails, placed structure, transit cells never left."""
        if self.start is None:
            return self.fixed
        return self.fixed | (self.start & ~self.vacated)

    @cached_property
    def may_empty(self) -> np.ndarray:
        """Cells that may be empty: all but rails, placed structure and transit cells never left."""
        return ~self.held

    def count(self) -> int:
        return int(sum(len(o) for o in self.origins))

    def placed(self) -> list[np.ndarray]:
        """Per layer, the final cells (n, 4; padded flat) of the placements first ready in it."""
        after = after_deltas(self.layouts, self.space)
        structure = np.array([layout.structure for layout in self.layouts], dtype=bool)
        found = []
        for fired in self.fired:
            layout, origin = np.divmod(fired, self.space.cells)
            placing = structure[layout]
            found.append(origin[placing, None] + after[layout[placing]])
        return found


def after_deltas(layouts: tuple[Layout, ...], space: Space) -> np.ndarray:
    """(layouts, 4): the flat offsets from its origin of each layout's mover's final cells."""
    return np.array([[space.delta(c) for c in layout.action.schema.after] for layout in layouts],
                    dtype=np.int64).reshape(-1, 4)


def _padded(grid: np.ndarray, space: Space) -> np.ndarray:
    """A grid-shaped mask as a flat mask over padded cells."""
    out = np.zeros(space.shape, dtype=bool)
    window(out, space.pad, space.size, ORIGIN)[...] = grid
    return out.ravel()


def fit_mask(problem: Problem, layout: Layout, space: Space, masks: WorldMasks) -> np.ndarray:
    """Where the layout's schema fits (the grounding's own rule), as a mask over padded cells."""
    schema = layout.action.schema
    if schema.draws_robot:
        fit = np.zeros(space.cells, dtype=bool)
        fit[space.flat(ground_origins(problem, schema, masks))] = True
        return fit
    return _padded(fit_grid(problem, schema, masks), space)


def _fixed(problem: Problem, space: Space) -> np.ndarray:
    cells = list(problem.anchors) + [c for pose in problem.structure for c in pose.cells()]
    fixed = np.zeros(space.cells, dtype=bool)
    if cells:
        fixed[space.flat(np.array(cells))] = True
    return fixed


def site_start(problem: Problem, space: Space, variant: Variant) -> tuple[np.ndarray, np.ndarray]:
    """The transit robots' cells (padded flat, four per robot) and their at_robot facts (pose indices)."""
    if not problem.transit:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    cells = space.flat(np.array([c for robot in problem.transit for c in robot.cells]))
    angles = angle_names(variant)
    reps = [robot_rep(robot.cells, variant) for robot in problem.transit]
    poses = space.flat(np.array([cell for cell, _ in reps])) * space.angles + np.array([angles.index(a) for _, a in reps])
    return cells, poses


def layouts_of(actions: tuple[LiftedAction, ...], variant: Variant) -> tuple[Layout, ...]:
    angles = angle_names(variant)
    return tuple(layout for layout in (Layout.of(a, angles) for a in actions) if layout is not None)


def space_of(problem: Problem, layouts: tuple[Layout, ...], variant: Variant) -> Space:
    """Padding beyond the largest offset, so that no offset from a grid cell wraps."""
    reach = max((abs(c) for layout in layouts for o in layout.offsets() for c in o), default=0)
    return Space(problem.size, max(reach, 1), len(angle_names(variant)))


@dataclass(frozen=True)
class _Program:
    """All layouts' counters and needs stacked: index ``layout * cells + origin``."""

    space: Space
    fit: np.ndarray  # may apply: fits the grid, enters and sweeps no fixed cell
    needs: dict[str, np.ndarray]  # kind -> (layout * cells - delta) per precondition
    pose_needs: tuple[np.ndarray, ...]  # per angle: (layout * cells - cell delta) of the at_robot needed
    totals: np.ndarray  # preconditions per layout
    after: np.ndarray  # (layouts, 4) cell deltas of the mover's final cells
    leave: np.ndarray  # (layouts, 4) cell deltas of the cells the mover leaves, padded where ``leave_used`` is False
    leave_used: np.ndarray  # (layouts, 4) bool: which entries of ``leave`` are cells it leaves
    after_pose: np.ndarray  # (layouts, 2): cell delta and angle of its final at_robot
    structure: np.ndarray  # per layout: the mover becomes structure
    draws: np.ndarray  # per layout: a robot enters from outside
    after_open: np.ndarray  # (layouts, directions, 4) bool: the final cell's neighbour that way is not the mover's

    @staticmethod
    def of(problem: Problem, layouts: tuple[Layout, ...], space: Space, fixed: np.ndarray,
           open_support: bool = False) -> _Program:
        masks = WorldMasks.of(problem, space.pad)
        fits: dict[int, np.ndarray] = {}
        fit = np.zeros((len(layouts), space.cells), dtype=bool)
        needs: dict[str, list[int]] = {"transit": [], "support": [], "connector": [], "empty": []}
        if open_support:
            needs.update({_open(d): [] for d in range(len(FACE_STEPS))})
        totals = []
        pose_needs: list[list[int]] = [[] for _ in range(space.angles)]
        for i, layout in enumerate(layouts):
            key = id(layout.action.schema)
            if key not in fits:
                fits[key] = fit_mask(problem, layout, space, masks)
            fit[i] = fits[key]
            if layout.enter + layout.free and fixed.any():
                clear = np.ones(space.size, dtype=bool)
                for offset in layout.enter + layout.free:
                    clear &= ~window(fixed.reshape(space.shape), space.pad, space.size, offset)
                fit[i] &= _padded(clear, space)
            if layout.draws and problem.robots == 0:
                fit[i] = False
            base = i * space.cells
            supports = _support_needs(layout, open_support)
            for kind, cells in (("transit", layout.mover), ("connector", layout.occupied),
                                ("empty", layout.enter + layout.free), *supports):
                needs[kind].extend(base - space.delta(c) for c in cells)
            if layout.before is not None:
                pose_needs[layout.before[1]].append(base - space.delta(layout.before[0]))
            totals.append(len(layout.mover) + sum(len(cells) for _, cells in supports) + len(layout.occupied)
                          + (layout.before is not None))
        array = lambda v: np.array(v, dtype=np.int64)  # noqa: E731
        return _Program(
            space=space,
            fit=fit.ravel(),
            needs={k: array(v) for k, v in needs.items()},
            pose_needs=tuple(array(v) for v in pose_needs),
            totals=np.array(totals, dtype=np.int16),
            after=after_deltas(layouts, space),
            leave=array([[space.delta(c) for c in lay.leave] + [0] * (4 - len(lay.leave)) for lay in layouts]
                        ).reshape(-1, 4),
            leave_used=np.array([[k < len(lay.leave) for k in range(4)] for lay in layouts], dtype=bool).reshape(-1, 4),
            after_pose=array([[space.delta(lay.after[0]), lay.after[1]] for lay in layouts]).reshape(-1, 2),
            structure=np.array([lay.structure for lay in layouts], dtype=bool),
            draws=np.array([lay.draws for lay in layouts], dtype=bool),
            after_open=np.array([[[add(c, d) not in lay.action.schema.after for c in lay.action.schema.after]
                                  for d in FACE_STEPS] for lay in layouts], dtype=bool).reshape(-1, len(FACE_STEPS), 4),
        )


def _open(direction: int) -> str:
    return f"open{direction}"


def _support_needs(layout: Layout, open_support: bool) -> list[tuple[str, tuple[Cell, ...]]]:
    """The layout's supported cells as needs. With ``open_support``, a supported cell next to a cell the mover holds,
    enters or sweeps needs, for each such neighbour, structure that does not go on into it (``open`` toward it):
    a rider may lie on a post's top cell, never on a cell whose post rises through the rider's own cell."""
    if not open_support:
        return [("support", layout.supported)]
    near = set(layout.mover + layout.enter + layout.free)
    plain, opened = [], {d: [] for d in range(len(FACE_STEPS))}
    for cell in layout.supported:
        ways = [d for d, step in enumerate(FACE_STEPS) if add(cell, step) in near]
        if not ways:
            plain.append(cell)
        for d in ways:
            opened[d].append(cell)
    return [("support", tuple(plain))] + [(_open(d), tuple(cells)) for d, cells in opened.items() if cells]


def _distinct(values: np.ndarray, scratch: np.ndarray) -> np.ndarray:
    """A mask keeping one occurrence of each value, in linear time (the last write to ``scratch`` wins)."""
    position = np.arange(len(values), dtype=scratch.dtype)
    scratch[values] = position
    return scratch[values] == position


def _first(seen: np.ndarray, facts: np.ndarray, scratch: np.ndarray) -> np.ndarray:
    """The facts not seen before, each once; they are marked seen."""
    facts = facts[~seen[facts]]
    facts = facts[_distinct(facts, scratch)]
    seen[facts] = True
    return facts


def _count_down(missing: np.ndarray, hits: np.ndarray) -> np.ndarray:
    """Subtract one per hit (repeats included); return the distinct hits that reach zero.

    One sort (``np.unique``) of the layer's hits: an action hit by several new facts at once
    is common, and scattering the repeats pass by pass took twice as long.
    """
    distinct, repeats = np.unique(hits, return_counts=True)
    missing[distinct] -= repeats.astype(missing.dtype)
    return distinct[missing[distinct] == 0]


# (transit, supported, poses) so far, the padded cells of the layer's new facts, whether a robot may enter -> stop now
Stop = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool], bool]


@dataclass(frozen=True)
class Budget:
    """The robots a plan may still place: those in transit on site, and those outside once one can enter."""

    on_site: int
    outside: int

    def placements(self, entered: bool) -> int:
        return self.on_site + (self.outside if entered else 0)


def relaxed_reach(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant,
                  stop: Stop | None = None, budget: Budget | None = None, open_support: bool = False) -> Reach:
    """The fixpoint; ``stop`` is asked after every layer and may end the exploration early (``complete`` False);
    with a ``budget``, the fixpoint of at most its placements in a chain; with ``open_support``, a robot stands
    only on structure that does not go on into its cells (``_support_needs``), a tighter fixpoint."""
    layouts = layouts_of(actions, variant)
    space = space_of(problem, layouts, variant)
    fixed = _fixed(problem, space)
    program = _Program.of(problem, layouts, space, fixed, open_support)
    cells = space.cells
    missing = np.repeat(program.totals, cells)
    start_cells, start_poses = site_start(problem, space, variant)
    start = np.zeros(cells, dtype=bool)
    start[start_cells] = True
    site = len(start_cells) > 0
    if site:  # entering or sweeping a transit robot's cell waits until an action leaves it
        np.add.at(missing, (start_cells[:, None] + program.needs["empty"][None, :]).ravel(), 1)
    vacated = np.zeros(cells, dtype=bool)
    transit = start.copy()
    support = fixed.copy()
    # open toward each direction: rails and placed structure every way (the fit keeps movers off their cells)
    opened = [fixed.copy() for _ in FACE_STEPS] if open_support else []
    connector = fixed | start
    poses = np.zeros(space.poses, dtype=bool)
    poses[start_poses] = True
    scratch = np.zeros(max(len(missing), space.poses), dtype=np.int32)
    begin = np.flatnonzero(fixed)
    newly = {"transit": start_cells, "support": begin, "connector": np.concatenate([begin, start_cells]),
             "empty": np.zeros(0, np.int64), **{_open(d): begin for d in range(len(opened))}}
    new_poses = np.unique(start_poses)
    ready = np.flatnonzero(program.fit & (missing == 0))
    now = ready[:0]
    waiting: list[np.ndarray] = []  # placements ready, held back for the next stage
    fired = []
    layers = stages = 0
    complete, entered = True, False
    while True:
        touched = [(newly[kind][:, None] + needs[None, :]).ravel() for kind, needs in program.needs.items()]
        for angle, needs in enumerate(program.pose_needs):
            at = new_poses[new_poses % space.angles == angle] // space.angles
            touched.append((at[:, None] + needs[None, :]).ravel())
        hit = np.concatenate(touched)
        ready = np.concatenate([ready, _count_down(missing, hit[program.fit[hit]])])
        kinds = ready // cells
        entered = entered or bool(program.draws[kinds].any())
        if budget is not None:
            placing = program.structure[kinds]
            waiting.append(ready[placing])
            ready = ready[~placing]
        now = np.concatenate([now, ready])
        fired.append(now)
        layout, origin = np.divmod(now, cells)
        final = origin[:, None] + program.after[layout]
        becomes = program.structure[layout]
        new_t = _first(transit, final[~becomes].ravel(), scratch)
        new_s = _first(support, final[becomes].ravel(), scratch)
        new_e = newly["empty"][:0]
        if site:
            left = (origin[:, None] + program.leave[layout])[program.leave_used[layout]]
            new_e = _first(vacated, left[start[left]], scratch)
        newly = {"transit": new_t, "support": new_s,
                 "connector": _first(connector, np.concatenate([new_t, new_s]), scratch), "empty": new_e}
        placed, placed_layout = final[becomes], layout[becomes]
        for d, seen in enumerate(opened):
            newly[_open(d)] = _first(seen, placed[program.after_open[placed_layout, d]], scratch)
        new_o = sum(len(newly[_open(d)]) for d in range(len(opened)))
        pose = (origin + program.after_pose[layout, 0]) * space.angles + program.after_pose[layout, 1]
        new_poses = _first(poses, pose, scratch)
        now = ready = now[:0]
        if not (len(new_t) or len(new_s) or len(new_poses) or len(new_e) or new_o):
            held = np.concatenate(waiting) if waiting else now
            if budget is None or not len(held) or stages >= budget.placements(entered):
                break
            now, waiting, stages = held, [], stages + 1
            layers += 1
            continue
        if stop is not None and stop(transit, support, poses,
                                     np.concatenate([new_t, new_s, new_poses // space.angles]), entered):
            complete = False
            break
        layers += 1
    reached = np.sort(np.concatenate(fired))
    layout, origin = np.divmod(reached, cells)
    bounds = np.searchsorted(layout, np.arange(len(layouts) + 1))
    origins = tuple(origin[bounds[i]:bounds[i + 1]] for i in range(len(layouts)))
    held_back = any(len(w) for w in waiting)
    return Reach(space, layouts, origins, fixed, transit, support & ~fixed, poses, layers, complete,
                 start if site else None, vacated if site else None, start_poses, held_back, entered,
                 tuple(fired))
