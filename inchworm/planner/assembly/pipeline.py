"""Pipelined deliveries: each robot's path re-chosen so that it finishes earliest in the parallel schedule.

A one-at-a-time plan is a sequence of deliveries; the schedule layers it ASAP
(``inchworm.simulator.schedule``), so the next robot enters while the previous one still
travels wherever their footprints do not meet. Given the robots before it, ``earliest_trip``
picks, among a robot's shortest paths to the pose it places itself from, the one whose last
step comes earliest: a step's time only grows with the time its robot is ready, so one pass
over the shortest-path layers finds it exactly. ``pipelined`` then moves single deliveries
earlier or later in the order where every robot can still make its trip and the makespan
shrinks, and ``best_order`` runs a branch and bound over every order in the time left. The
plan is never made longer; each delivery is checked over the structure it meets, and the
simulator replays the result like any plan. A robot already in transit on the site starts
its delivery from where it lies, ready at time 0 (it waits for no insertion), and frees its
cells when it leaves. See docs/schedules.md.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field, replace
from typing import Any

from inchworm.model.geometry import Cell, Pose
from inchworm.model.grounding import GroundAction
from inchworm.model.problem import Problem
from inchworm.planner.assembly.transit import Moves, applies, carrying, lifted, transit_graph
from inchworm.model.state import Robot, Step, initial_state
from inchworm.simulator import replay
from inchworm.simulator.schedule import Latest, asap_times, footprint, ready, record

def deliveries(actions: Sequence[GroundAction]) -> Iterator[list[GroundAction]]:
    """A one-at-a-time plan cut into its deliveries: each starts with an insertion, or with the first move of
    a robot that was already in transit (its mover is not where the previous step left a robot)."""
    current: list[GroundAction] = []
    for action in actions:
        if current and (action.schema.draws_robot or action.before_pose != current[-1].after_pose):
            yield current
            current = []
        current.append(action)
    if current:
        yield current


def _steps_to(goal: Pose, edges: dict[Pose, list[GroundAction]]) -> dict[Pose, int]:
    """Fewest transit moves from each pose to ``goal``."""
    into: dict[Pose, list[Pose]] = {}
    for pose, actions in edges.items():
        for action in actions:
            into.setdefault(action.after_pose, []).append(pose)
    togo = {goal: 0}
    queue = deque([goal])
    while queue:
        pose = queue.popleft()
        for previous in into.get(pose, ()):
            if previous not in togo:
                togo[previous] = togo[pose] + 1
                queue.append(previous)
    return togo


def earliest_trip(problem: Problem, moves: Moves, occupancy: dict[Cell, Robot], latest: Latest, goal: Pose,
                  last: GroundAction | None, start: Pose | None = None) -> list[GroundAction] | None:
    """Among the shortest trips to ``goal`` (insertion first; from ``start`` when the robot lies there already,
    out of ``occupancy``), the one whose final step (``last``, or the arrival when the robot parks) comes
    earliest in the schedule; None when ``goal`` cannot be reached."""
    entries, edges = transit_graph(problem, moves, occupancy, start)
    togo = _steps_to(goal, edges)
    label: dict[Pose, tuple[int, GroundAction | None, Pose | None]] = {}  # earliest time, the step, the pose before
    layer: set[Pose] = set()
    if start is not None:
        if start not in togo:
            return None
        length, first = togo[start], 0
        label[start] = (0, None, None)
        layer.add(start)
    else:
        starts = [a for a in entries if a.after_pose in togo]
        if not starts:
            return None
        length, first = 1 + min(togo[a.after_pose] for a in starts), 1
        for action in starts:
            pose, at = action.after_pose, ready(latest, Step(action))
            if 1 + togo[pose] == length and (pose not in label or at < label[pose][0]):
                label[pose] = (at, action, None)
                layer.add(pose)
    for steps in range(first, length):
        following: set[Pose] = set()
        for pose in layer:
            for action in edges[pose]:
                reached = action.after_pose
                if togo.get(reached) != length - steps - 1:
                    continue
                at = ready(latest, Step(action), label[pose][0])
                if reached not in following or at < label[reached][0]:
                    label[reached] = (at, action, pose)
                    following.add(reached)
        layer = following
    trip: list[GroundAction] = []
    current: Pose | None = goal
    while current is not None:
        _, action, current = label[current]
        if action is not None:
            trip.append(action)
    return trip[::-1]


@dataclass(frozen=True)
class Leg:
    """One delivery as the build order fixed it: where its trip ends and how it ends there."""

    goal: Pose | None  # the pose the trip ends at; None when the robot is placed straight from outside
    last: GroundAction | None  # the placement; None when the robot parks at ``goal``
    robot: tuple[tuple[Cell, ...], bool]  # its cells at the end, and whether it is structure
    source: Pose | None = None  # where the robot lay in transit on the site before it; None: it comes from outside

    @staticmethod
    def of(delivery: Sequence[GroundAction]) -> Leg:
        last = delivery[-1] if delivery[-1].schema.becomes_structure else None
        trip = delivery[:-1] if last is not None else delivery
        source = None if delivery[0].schema.draws_robot else delivery[0].before_pose
        goal = trip[-1].after_pose if trip else source
        return Leg(goal, last, ((last or trip[-1]).after, last is not None), source)


@dataclass
class Site:
    """The structure and the schedule as they stand after some deliveries."""

    occupancy: dict[Cell, Robot]
    latest: Latest
    makespan: int = 0
    plan: list[GroundAction] = field(default_factory=list)

    def copy(self) -> Site:
        return Site(dict(self.occupancy), dict(self.latest), self.makespan, list(self.plan))


def deliver(problem: Problem, moves: Moves, site: Site, leg: Leg, number: int) -> bool:
    """Add ``leg`` to ``site`` along its earliest trip; False (site unusable) when it cannot be made there."""
    steps = leg_steps(problem, moves, site, leg)
    if steps is None:
        return False
    add(site, leg, steps, number)
    return True


def leg_steps(problem: Problem, moves: Moves, site: Site, leg: Leg) -> list[GroundAction] | None:
    """``leg``'s steps from ``site``: its earliest trip, then its placement; None when it cannot be made there."""
    waiting = _waiting(site, leg)
    if leg.source is not None and waiting is None:
        return None
    steps: list[GroundAction] = []
    with lifted(site.occupancy, waiting) as occupancy:
        if leg.goal is not None:
            found = earliest_trip(problem, moves, occupancy, site.latest, leg.goal, leg.last, leg.source)
            if found is None:
                return None
            steps = found
        if leg.last is not None:
            with carrying(leg.goal, occupancy) if leg.goal is not None else nullcontext(occupancy) as view:
                if not applies(problem, leg.last, view):
                    return None
            steps.append(leg.last)
    return steps


def _waiting(site: Site, leg: Leg) -> Robot | None:
    """The transit robot lying at ``leg.source`` on ``site`` (None when the leg comes from outside, or when
    no transit robot lies exactly there)."""
    if leg.source is None:
        return None
    robot = site.occupancy.get(leg.source.origin)
    return robot if robot is not None and not robot.structure and robot.pose == leg.source else None


def add(site: Site, leg: Leg, steps: Sequence[GroundAction], number: int) -> None:
    """``steps`` (``leg``'s, from ``leg_steps``) scheduled ASAP on ``site``, and its robot standing there."""
    at = 0
    for action in steps:
        at = ready(site.latest, Step(action), at)
        record(site.latest, Step(action), at)
        site.plan.append(action)
    site.makespan = max(site.makespan, at)
    if leg.source is not None:
        for cell in leg.source.cells():
            del site.occupancy[cell]
    robot = Robot(f"p{number}", *leg.robot)
    for cell in robot.cells:
        site.occupancy[cell] = robot


@dataclass(frozen=True)
class Change:
    """One delivery added to a site by the search over orders: its leg, and what it overwrote (None: absent)."""

    leg: int
    makespan: int
    steps: int  # the plan's length before it
    occupancy: dict[Cell, Robot | None]
    latest: dict[Any, int | None]

    @staticmethod
    def of(site: Site, index: int, leg: Leg, steps: Sequence[GroundAction]) -> Change:
        """What adding ``steps`` of ``leg`` (``legs[index]``) to ``site`` will overwrite."""
        cells = leg.robot[0] + (leg.source.cells() if leg.source is not None else ())
        return Change(index, site.makespan, len(site.plan), {c: site.occupancy.get(c) for c in cells},
                      {key: site.latest.get(key) for a in steps for key in footprint(Step(a))})

    def undo(self, site: Site) -> None:
        """``site`` as it was before the delivery (its tables in their order too)."""
        site.makespan = self.makespan
        del site.plan[self.steps:]
        for table, old in ((site.occupancy, self.occupancy), (site.latest, self.latest)):
            for key, value in old.items():
                if value is None:
                    del table[key]
                else:
                    table[key] = value


def _sites(problem: Problem, moves: Moves, legs: Sequence[Leg], start: Site, first: int = 0,
           deadline: float | None = None) -> list[Site] | None:
    """The site after each of ``legs[first:]``, from ``start`` (the site after ``legs[:first]``); None when
    a leg cannot be made or the deadline passes."""
    sites = []
    site = start.copy()
    for number, leg in enumerate(legs[first:], first + 1):
        if (deadline is not None and time.monotonic() > deadline) or not deliver(problem, moves, site, leg, number):
            return None
        sites.append(site.copy())
    return sites


def _score(site: Site) -> tuple[int, int]:
    return site.makespan, len(site.plan)


@dataclass(frozen=True)
class Pipelined:
    """The plan re-timed for the schedule: its actions, its makespan, and whether no order beats it."""

    actions: list[GroundAction]
    makespan: int
    optimal: bool  # no order of the deliveries, each on its earliest shortest trip, has a shorter makespan


def pipelined(problem: Problem, moves: Moves, actions: Sequence[GroundAction], deadline: float) -> Pipelined:
    """The plan's deliveries re-timed for the schedule until ``deadline``: each robot's path re-chosen to
    finish earliest; a branch and bound over every order of the deliveries in half the time; when that
    does not finish, single deliveries moved where that shortens the makespan. Never longer than
    ``actions``, which come back unchanged when time runs out first or nothing is gained."""
    original = Pipelined(list(actions), max(asap_times([Step(a) for a in actions]), default=0), False)
    legs = [Leg.of(d) for d in deliveries(actions)]
    root = Site(initial_state(problem).occupancy(), {})
    sites = _sites(problem, moves, legs, root, deadline=deadline)
    if not sites:
        return original
    now = time.monotonic()
    legs, best, optimal = best_order(problem, moves, legs, root, sites[-1], len(actions), now + (deadline - now) / 2)
    if not optimal:
        sites = _sites(problem, moves, legs, root, deadline=deadline)
        if sites:
            best = _climbed(problem, moves, legs, root, sites, len(actions), deadline)
    if len(best.plan) > len(actions) or _score(best) >= (original.makespan, len(actions)):
        return replace(original, optimal=optimal)
    plan = _accepted(problem, best.plan, actions)
    return Pipelined(plan, best.makespan, optimal) if plan is best.plan else original


def _climbed(problem: Problem, moves: Moves, legs: list[Leg], root: Site, sites: list[Site], longest: int,
             deadline: float) -> Site:
    """First-improvement hill climbing from ``legs`` (``sites`` after each): one delivery moved at a time."""
    improved = True
    while improved and time.monotonic() < deadline:
        improved = False
        for i, j in _moves(len(legs)):
            if time.monotonic() > deadline:
                break
            order = legs[:]
            order.insert(i, order.pop(j))
            first = min(i, j)
            tail = _sites(problem, moves, order, sites[first - 1] if first else root, first, deadline)
            if tail is not None and len(tail[-1].plan) <= longest and _score(tail[-1]) < _score(sites[-1]):
                legs, sites, improved = order, sites[:first] + tail, True
                break
    return sites[-1]


def best_order(problem: Problem, moves: Moves, legs: Sequence[Leg], root: Site, best: Site, longest: int,
               deadline: float) -> tuple[list[Leg], Site, bool]:
    """Depth first over the orders of ``legs``, each delivery on its earliest trip: the order with the
    shortest schedule (then plan) of at most ``longest`` steps, better than ``best`` (else ``legs`` and
    ``best``), and True when every order was ruled out before the deadline.

    A prefix's makespan and length only grow as deliveries are added, so a prefix no better than the
    best complete order is cut. The orders are walked without recursion on one site, each delivery
    taken back on the way up, so that thousands of deliveries need neither a deep stack nor a site each.
    """
    found, order = best, list(legs)
    site, path, taken = root.copy(), [], set()  # path: the deliveries on ``site``, in order
    k = 0  # the first leg to try next after ``path``
    while True:
        if len(path) == len(legs):
            found, order = site.copy(), [legs[change.leg] for change in path]
            if not path:
                return order, found, True
            k = _back(site, path, taken)
            continue
        k = next((i for i in range(k, len(legs)) if i not in taken), -1)
        if k < 0:
            if not path:
                return order, found, True
            k = _back(site, path, taken)
            continue
        if time.monotonic() > deadline:
            return order, found, False
        steps = leg_steps(problem, moves, site, legs[k])
        if steps is not None:
            change = Change.of(site, k, legs[k], steps)
            add(site, legs[k], steps, len(path) + 1)
            if len(site.plan) <= longest and _score(site) < _score(found):
                path.append(change)
                taken.add(k)
                k = 0
                continue
            change.undo(site)
        k += 1


def _back(site: Site, path: list[Change], taken: set[int]) -> int:
    """Take the last delivery of ``path`` back from ``site``; the next leg to try in its place."""
    change = path.pop()
    change.undo(site)
    taken.discard(change.leg)
    return change.leg + 1


def _moves(count: int) -> Iterator[tuple[int, int]]:
    """(to, from) for moving one delivery in an order of ``count``: the shortest moves first."""
    for gap in range(1, count):
        for j in range(count):
            for i in (j - gap, j + gap):
                if 0 <= i < count:
                    yield i, j


def _accepted(problem: Problem, plan: list[GroundAction], original: Sequence[GroundAction]) -> list[GroundAction]:
    """``plan`` when the simulator replays it to the goal, else ``original`` (a pack's local checks may miss a
    global rule that the new order breaks)."""
    return plan if replay(problem, [Step(a) for a in plan]).ok else list(original)
