"""Sites part-way through a plan, and repairs: the rest of the build from where the site is after faults.

A repair replays the plan's first K steps, applies the faults (robots that die where they
stand, apertures that jam), then keeps what it can of the plan's remaining steps: every
step whose robot is still sound and that the simulator still accepts, in plan order, while
the steps of a robot that failed, or whose step was refused, are dropped with the rest of
that robot's steps. The robots dropped leave their places in the build empty: each is
**redelivered**, in the plan's order, by a robot still in transit or a new one from
outside, along a shortest transit path to the same cells. When a place cannot be reached
that way, the planner completes the build from the state the kept steps leave, and when
that fails, it plans from the site itself (nothing kept). The planner runs in a forked
child beside the relaxation's proof: a plan or a proof of no plan, whichever comes first,
settles the repair. docs/repair.md.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from multiprocessing.connection import wait

from inchworm.compiler.naming import name_steps
from inchworm.compiler.task import CompiledTask
from inchworm.errors import InchwormError, InputError, LimitError, NoPlanError, PlanRejected, Position
from inchworm.model.geometry import Cell, Pose, parse_cell, pose_of
from inchworm.model.grounding import GroundAction, build_schemas, canonical_schemas
from inchworm.model.problem import Problem, site_conflict
from inchworm.model.site import site_after
from inchworm.model.state import State, Step, StepError, cell_text, goal_reached, initial_state, successor
from inchworm.planner import children, find_plan, start_proof
from inchworm.planner.assembly.transit import Moves, applies, carrying, lifted, paths_from, shortest_paths
from inchworm.planner.base import Found, PlanOptions
from inchworm.planner.children import Child
from inchworm.planner.portfolio import Failure
from inchworm.simulator.lattice import Replay, replay


@dataclass(frozen=True)
class Faults:
    """What went wrong after step K: robots that died (by name, or by a cell they hold) and apertures jammed."""

    fail: tuple[str, ...] = ()
    fail_at: tuple[Cell, ...] = ()
    jam: tuple[int | str, ...] = ()  # an aperture's 1-based number in the problem file, or its 'x,y,z'


@dataclass(frozen=True)
class Repair:
    """A repaired build: the site after step K with the faults, and a plan valid from it."""

    site: Problem
    at: int
    failed: tuple[str, ...]  # the robots lost
    jammed: tuple[int, ...]  # 0-based aperture indices closed by the faults
    steps: tuple[Step, ...]
    states: tuple[State, ...]
    kept: int  # the plan's own steps kept, in order
    replanned: int  # steps the planner added after them
    seconds: float
    planner: str  # who planned the rest ("" when the kept steps reach the goal)
    detail: str = ""

    def summary(self) -> str:
        """What changed, in one line."""
        lost = ", ".join(self.failed) if self.failed else "none"
        jammed = f", apertures closed: {', '.join(str(j + 1) for j in self.jammed)}" if self.jammed else ""
        how = f", the rest by {self.detail}" if self.planner else ""
        return (f"repair after step {self.at}: {self.kept} steps kept, {self.replanned} replanned, "
                f"robots lost: {lost}{jammed} ({len(self.steps)} steps in {self.seconds:.2f} s{how})")


KEPT_SHARE = 0.5  # of the time left: planning on from the kept steps, before planning from the site itself
KEPT_SECONDS = 30.0  # the same without a time limit
RACE_GRACE_SECONDS = 2.0  # past the limit, how long the planner's child gets to report


def _where(option: str) -> Position:
    return Position(f"<{option}>", 1, 1)


def states_until(task: CompiledTask, steps: Sequence[Step], at: int, option: str = "--at") -> tuple[State, ...]:
    """The states before and after each of the first ``at`` steps; refuses a step past the plan or a bad step."""
    if not 0 <= at <= len(steps):
        raise InputError(_where(option), f"step {at} is past the plan: it has {len(steps)} steps (use 0 to "
                                         f"{len(steps)})")
    checked = replay(task.problem, list(steps[:at]), require_goal=False)
    if not checked.ok:
        raise PlanRejected(checked, [s.label for s in steps], "the plan")
    return checked.states


def state_at(task: CompiledTask, steps: Sequence[Step], at: int, path: str = "") -> Problem:
    """The site after the first ``at`` steps, as a problem whose start it is (every robot named)."""
    return site_after(task.problem, states_until(task, steps, at)[-1], path=path or f"<site after step {at}>")


def _jammed(problem: Problem, jam: Sequence[int | str]) -> tuple[int, ...]:
    indices = []
    for given in jam:
        text = str(given)
        parts = text.replace(" ", "").split(",")
        if len(parts) == 1 and parts[0].isdigit():
            number = int(parts[0])
            if not 1 <= number <= len(problem.apertures):
                raise InputError(_where("--jam"), f"there is no aperture {number}: the problem has "
                                                  f"{len(problem.apertures)} (number them from 1, or give x,y,z)")
            indices.append(number - 1)
            continue
        cell = parse_cell(text)
        if cell is None:
            raise InputError(_where("--jam"), f"expected an aperture's number or its cell X,Y,Z, not {text!r}")
        found = [i for i, a in enumerate(problem.apertures) if a.pose.origin == cell]
        if not found:
            known = ", ".join(cell_text(a.pose.origin) for a in problem.apertures)
            raise InputError(_where("--jam"), f"no aperture is at {cell_text(cell)} (apertures at {known})")
        indices.append(found[0])
    for index in indices:
        if problem.apertures[index].closed:
            raise InputError(_where("--jam"), f"aperture {index + 1} at {cell_text(problem.apertures[index].pose.origin)}"
                                              " is closed already")
    return tuple(dict.fromkeys(indices))


def _failed(state: State, faults: Faults, at: int) -> tuple[str, ...]:
    """The names of the robots that fail, checked against the state after step ``at``."""
    on_site = {r.name for r in state.robots}
    names = []
    for name in faults.fail:
        if name not in on_site:
            where = "is waiting outside" if name in state.outside else "is not a robot of this plan"
            known = ", ".join(sorted(on_site)) or "none"
            raise InputError(_where("--fail"), f"robot {name!r} {where} after step {at}: only robots on the "
                                               f"lattice can fail (there: {known})")
        names.append(name)
    occupancy = state.occupancy()
    for cell in faults.fail_at:
        robot = occupancy.get(cell)
        if robot is None:
            raise InputError(_where("--fail-at"), f"no robot holds {cell_text(cell)} after step {at}")
        names.append(robot.name)
    return tuple(dict.fromkeys(names))


def site_with_faults(task: CompiledTask, steps: Sequence[Step], at: int, faults: Faults
                     ) -> tuple[Problem, tuple[State, ...], tuple[str, ...], tuple[int, ...]]:
    """The site after step ``at`` with the faults applied, the states up to it, the robots lost and apertures jammed."""
    states = states_until(task, steps, at)
    failed = _failed(states[-1], faults, at)
    jammed = _jammed(task.problem, faults.jam)
    site = site_after(task.problem, states[-1], failed, jammed, path=f"<site after step {at}>")
    return site, states, failed, jammed


def _robot_of(state: State, step: Step) -> str:
    """The robot that takes ``step`` in ``state``: the mover, or the robot that enters."""
    if step.action.schema.draws_robot:
        return step.robot if step.robot is not None else (state.outside[0] if state.outside else "")
    robot = state.occupancy().get(step.action.before[0])
    return robot.name if robot is not None else ""


@dataclass(frozen=True)
class Kept:
    """The plan's steps kept from the site, the states they pass through, and the places the dropped robots leave."""

    steps: tuple[Step, ...]
    states: tuple[State, ...]
    places: tuple[tuple[tuple[Cell, ...], bool], ...]  # each dropped robot's final cells and whether structure


def _trajectory(problem: Problem, steps: Sequence[Step]) -> list[State]:
    """The plan's states by the steps' local effects, up to its first step that does not apply."""
    state = initial_state(problem)
    states = [state]
    for step in steps:
        try:
            state = successor(problem, state, step)
        except StepError:
            break
        states.append(state)
    return states


def keep_steps(task: CompiledTask, steps: Sequence[Step], at: int, site: Problem) -> Kept:
    """The plan's steps after ``at`` that still apply on the site, in order, robot by robot: a robot one of
    whose steps is refused keeps none of them (half a delivery would leave it in the others' way)."""
    original = _trajectory(task.problem, steps)
    owner = [_robot_of(original[n], steps[n]) if n + 1 < len(original) else "" for n in range(len(steps))]
    dropped = {r.name for r in site.failed}
    while True:
        state = initial_state(site)
        kept: list[Step] = []
        states = [state]
        refused = ""
        for number in range(at, len(steps)):
            robot = owner[number]
            if not robot or robot in dropped:
                continue
            try:
                state = successor(site, state, steps[number])
            except StepError:
                refused = robot
                break
            kept.append(steps[number])
            states.append(state)
        if not refused:
            return Kept(tuple(kept), tuple(states), _places(original, dropped))
        dropped.add(refused)


def _places(original: Sequence[State], dropped: set[str]) -> tuple[tuple[tuple[Cell, ...], bool], ...]:
    """Where the dropped robots stand at the end of the plan, in the order they got there."""
    final = {r.name: r for r in original[-1].robots}
    arrival: dict[str, int] = {}
    for number in range(1, len(original)):
        before = {r.name: r.cells for r in original[number - 1].robots}
        for robot in original[number].robots:
            if robot.name in dropped and before.get(robot.name) != robot.cells:
                arrival[robot.name] = number
    order = sorted((n for n in arrival if n in final), key=arrival.__getitem__)
    return tuple((final[n].cells, final[n].structure) for n in order)


def redeliver(task: CompiledTask, site: Problem, state: State, places: Sequence[tuple[tuple[Cell, ...], bool]]
              ) -> list[Step] | None:
    """A robot for each place in turn, along a shortest transit path: one waiting in transit on the site (not on
    a goal pose) when one reaches the place, else one from outside. None when some place cannot be reached."""
    moves = Moves.of(site, canonical_schemas(build_schemas(task.specs)))
    goal_poses = set(site.goal.poses)
    actions: list[GroundAction] = []
    current = state
    for cells, structure in places:
        delivery = _delivery(site, moves, current, cells, structure, goal_poses)
        if delivery is None:
            return None
        for action in delivery:
            current = successor(site, current, Step(action))
        actions += delivery
    return name_steps(task.actions, task.variant, site_after(site, state, path=site.path), actions)


def _delivery(site: Problem, moves: Moves, state: State, cells: tuple[Cell, ...], structure: bool, goal_poses: set[Pose]
              ) -> list[GroundAction] | None:
    """The shortest trip that puts a robot on ``cells`` (as structure, or parked there), or None."""
    occupancy = state.occupancy()
    if any(c in occupancy or site.forbidden(c) for c in cells):
        return None
    target = pose_of(cells)
    finals = _placing(moves, cells) if structure else []
    sources = [r for r in state.robots if not r.structure and r.pose not in goal_poses] + [None]
    best: list[GroundAction] | None = None
    for robot in sources:
        if robot is None and not state.outside:
            continue
        with lifted(occupancy, robot) as view:
            paths = shortest_paths(site, moves, view) if robot is None else paths_from(site, moves, view, robot.pose)
            if not structure:
                trip = paths.path(target) if target in paths.depth else None
            else:
                trip = None
                for action in finals:
                    start = pose_of(action.before) if action.before else None
                    if start is None:
                        if robot is None and applies(site, action, view):
                            trip = [action]
                    elif start in paths.depth:
                        with carrying(start, view) as carried:
                            if applies(site, action, carried):
                                candidate = paths.path(start) + [action]
                                trip = candidate if trip is None or len(candidate) < len(trip) else trip
            if trip is not None and (best is None or len(trip) < len(best)):
                best = trip
        if best is not None and robot is not None:
            break  # a robot already on site is used before a new one
    return best


def _placing(moves: Moves, cells: tuple[Cell, ...]) -> list[GroundAction]:
    """Every ground placement (an insertion that places, or a move that places) whose mover ends on ``cells``."""
    wanted = sorted(cells)
    found = [a for a in moves.insertions if a.schema.becomes_structure and sorted(a.after) == wanted]
    for schemas in moves.placements:
        for schema in schemas:
            offsets = sorted(schema.after)
            origin = tuple(wanted[0][i] - offsets[0][i] for i in range(3))
            action = GroundAction(schema, origin)
            if sorted(action.after) == wanted:
                found.append(action)
    return found


@dataclass(frozen=True)
class Rest:
    """The rest of a build as it crosses the pipe from the planner's child: its steps' labels, and whether the
    kept steps come before them (else they start from the site itself)."""

    after_kept: bool
    labels: tuple[str, ...]
    planner: str
    detail: str

    @staticmethod
    def of(after_kept: bool, found: Found) -> Rest:
        return Rest(after_kept, tuple(s.label for s in found.steps), found.planner, found.detail)


def _rest(after_kept: CompiledTask | None, at_site: CompiledTask, options: PlanOptions) -> Rest | Failure:
    """The rest of the build, planned from where the kept steps leave the site (in a share of the time), else
    from the site itself."""
    try:
        if after_kept is not None:
            left = options.remaining()
            share = KEPT_SHARE * left if left is not None else KEPT_SECONDS
            try:
                found = find_plan(after_kept, replace(options, time_limit=max(1.0, share), started=time.monotonic()),
                                  precheck=False)
                return Rest.of(True, found)
            except (NoPlanError, LimitError):
                pass  # the kept steps may have built round the gap: plan from the site itself
        found = find_plan(at_site, options, precheck=False)
        return Rest.of(False, found)
    except InchwormError as error:
        return Failure.of(error)


def _race(planning: Child, proof: Child, options: PlanOptions) -> Rest | Failure | str:
    """The planner's answer or the relaxation's reason (a str), whichever settles the repair first.

    A plan ends the race at once; so does a proof of no plan. When the planner fails, the proof is awaited."""
    pending = {planning.reader: "planning", proof.reader: "proof"}
    planned: Rest | Failure | None = None
    left = options.remaining()
    until = None if left is None else time.monotonic() + left + RACE_GRACE_SECONDS
    while pending:
        ready = wait(list(pending), None if until is None else max(0.0, until - time.monotonic()))
        if not ready:
            break
        for reader in ready:
            which = pending.pop(reader)
            try:
                value = reader.recv()
            except (EOFError, OSError):
                value = None if which == "proof" else Failure("error", "the planner's process ended "
                                                                        f"without a report ({children.ending(planning)})")
            if which == "proof" and value is not None:
                return value
            if which == "planning":
                planned = value
                if not isinstance(value, Failure):
                    return value
    return planned if planned is not None else Failure("limit", "the time limit struck")


def repair(task: CompiledTask, steps: Sequence[Step], at: int, faults: Faults, options: PlanOptions) -> Repair:
    """Apply the faults after step ``at`` and plan the rest of the build; raises NoPlanError with the reason.

    What the plan's own steps and redelivery cannot finish, the planner plans in a forked child while the
    relaxation's proof runs in another: a plan or a proof of no plan, whichever comes first, settles it."""
    start = time.monotonic()
    options = replace(options, started=options.started or start, pipeline=False, improve=False)  # the first plan
    site, _, failed, jammed = site_with_faults(task, steps, at, faults)
    conflict = site_conflict(site)
    if conflict is not None:
        raise NoPlanError(f"no repair: after the faults, {conflict}")
    at_site = replace(task, problem=site)
    proof = start_proof(at_site, options, beside=True)
    try:
        kept = keep_steps(task, steps, at, site)

        def done(prefix: Sequence[Step], more: Sequence[Step], planner: str, detail: str = "",
                 checked: Replay | None = None) -> Repair:
            plan = tuple(prefix) + tuple(more)
            checked = checked or replay(site, list(plan))
            if not checked.ok:
                raise PlanRejected(checked, [s.label for s in plan], f"the repaired plan ({planner or 'kept steps'})")
            return Repair(site, at, failed, jammed, plan, checked.states, len(prefix), len(more),
                          time.monotonic() - start, planner, detail)

        if goal_reached(site, kept.states[-1]):
            return done(kept.steps, (), "")
        if kept.places:
            more = redeliver(task, site, kept.states[-1], kept.places)
            checked = None if more is None else replay(site, list(kept.steps) + more)
            if checked is not None and checked.ok:  # else a place was filled but the goal still wants more
                return done(kept.steps, more, "redelivery",
                            f"redelivery of {len(kept.places)} robots in {time.monotonic() - start:.2f} s", checked)
        after_kept = replace(task, problem=site_after(site, kept.states[-1], path=site.path)) if kept.steps else None
        planning = children.start(lambda: _rest(after_kept, at_site, options), Failure("limit", "out of memory"))
        try:
            answer = _race(planning, proof, options)
        finally:
            children.stop(planning)
    finally:
        children.stop(proof, grace=0.0)  # it holds nothing to clean up: killed at once
    if isinstance(answer, str):
        raise NoPlanError(f"no repair after step {at}: {answer}")
    if isinstance(answer, Failure):
        if answer.kind == "no plan":
            raise NoPlanError(f"no repair after step {at}: {answer.message}", answer.proof)
        raise LimitError(answer.message) if answer.kind == "limit" else answer.error()
    more = [task.reader().step(label, Position("<repair plan>", n, 1)) for n, label in enumerate(answer.labels, 1)]
    return done(kept.steps if answer.after_kept else (), more, answer.planner, answer.detail)
