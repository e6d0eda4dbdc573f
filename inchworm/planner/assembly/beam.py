"""A shorter plan by beam search over deliveries, priced in plan steps (after ``order.search``).

The build-order search counts robots; the steps a plan takes are mostly transit, so two
builds of as many robots can differ twofold in length: scaffold laid as right angles by the
aperture lets each later robot turn onto the work in one move, where a line makes it walk.
Level k of the beam holds the ``width`` builds of k deliveries with the lowest price

    steps so far + robots left x (approach + 1)

where the robots left are those of the plan in hand still to deliver (at least the
heuristic's count) and the approach is the next robot's cheapest way to the work: over its
reachable poses, transit depth plus half the distance to the nearest missing goal part.
Children are priced first by a guess (the approach their new robot opens, from its cells and
its delivery), and only ``EVALUATED`` times ``width`` of them get exact transit paths. Every
level compares builds of the same size, so an estimate that is low early and high late (the
greedy searches' trouble with steps) costs nothing. See docs/assembly.md.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from inchworm.model.problem import Problem
from inchworm.planner.assembly.builds import Build, Options, evaluated, successors
from inchworm.planner.assembly.goals import Goals
from inchworm.planner.assembly.transit import Moves

if TYPE_CHECKING:
    from inchworm.planner.assembly.capacity import Capacity

WIDTHS = (5, 10, 20)  # beams tried in turn, each bounded by the shortest plan so far
EVALUATED = 3  # children given exact paths per build kept
DISTANCE_WEIGHT = 0.5  # steps per cell of distance to the goal in the approach


def _to_missing(goals: Goals, build: Build, cells: np.ndarray) -> np.ndarray | None:
    """Per row of ``cells`` ((n, k, 3)), the distance to the nearest part ``build`` still misses; None when none is."""
    groups = sorted(goals.groups_of(build.missing))
    return goals.nearest(cells)[groups].min(axis=0) if groups else None


def approach(goals: Goals, build: Build, options: Options) -> float:
    """The next robot's cheapest way to the work: transit depth plus ``DISTANCE_WEIGHT`` times the distance to
    the nearest missing goal part, over every pose it can reach."""
    best = np.inf
    for source in options.sources:
        poses = list(source.paths.depth)
        distance = _to_missing(goals, build, np.array([pose.cells() for pose in poses], dtype=np.int64)) \
            if poses else None
        if distance is not None:
            depth = np.fromiter(source.paths.depth.values(), dtype=np.float64, count=len(poses))
            best = min(best, float((depth + DISTANCE_WEIGHT * distance).min()))
    return 0.0 if best == np.inf else best


def _opened(goals: Goals, parent: float, child: Build) -> float:
    """A child's approach guessed without its paths: the parent's, or the new robot's delivery and distance."""
    distance = _to_missing(goals, child, np.array([child.robots[-1].cells], dtype=np.int64))
    return parent if distance is None else min(parent, child.delivery.length + DISTANCE_WEIGHT * float(distance[0]))


Needed = Callable[[Build], float]  # the robots a build still needs (the build order's heuristic)
Dead = Callable[[Build], bool]  # true when no plan goes on from a build (a goal pose shut)


def beam_shorter(problem: Problem, moves: Moves, goals: Goals, root: Build, found: Build, needed: Needed,
                 dead: Dead, until: float, capacity: Capacity | None = None) -> Build | None:
    """A build that reaches the goal in fewer steps than ``found``, by the beams of ``WIDTHS`` in turn, each
    until ``until`` (``time.monotonic``); None when none is shorter."""
    start, options = evaluated(problem, moves, goals, root)
    first = [(start, options, approach(goals, start, options))]
    best = found
    for width in WIDTHS:
        best = _beam(problem, moves, goals, first, best, needed, dead, width, until, capacity) or best
        if time.monotonic() >= until:
            break
    return best if best is not found else None


def _beam(problem: Problem, moves: Moves, goals: Goals, level: list[tuple[Build, Options, float]], best: Build,
          needed: Needed, dead: Dead, width: int, until: float, capacity: Capacity | None) -> Build | None:
    robots = best.delivered

    def price(build: Build, near: float) -> float:
        return build.steps + max(robots - build.delivered, needed(build)) * (near + 1)

    shorter = None
    while level and time.monotonic() < until:
        guessed: list[tuple[float, int, Build]] = []
        seen: set = set()
        for build, options, near in level:
            if not build.can_deliver(problem):
                continue
            for child in successors(problem, moves, goals, build, options):
                if child.key in seen or child.steps >= best.steps:
                    continue
                seen.add(child.key)
                if not child.missing and child.reaches_goal(problem):
                    if capacity is None or capacity.holds(child):
                        best = shorter = child
                    continue
                if dead(child):
                    continue
                guessed.append((price(child, _opened(goals, near, child)), len(guessed), child))
        guessed.sort(key=lambda entry: entry[:2])
        priced = []
        for _, order, child in guessed[:EVALUATED * width]:
            if time.monotonic() >= until:
                break
            if child.steps >= best.steps or (capacity is not None and not capacity.holds(child)):
                continue
            child, options = evaluated(problem, moves, goals, child, chained=False)
            near = approach(goals, child, options)
            priced.append((price(child, near), order, child, options, near))
        priced.sort(key=lambda entry: entry[:2])
        level = _distinct(priced, width)
    return shorter


def _distinct(priced: list[tuple[float, int, Build, Options, float]], width: int) -> list[tuple[Build, Options, float]]:
    """The ``width`` cheapest of ``priced`` (sorted), one per look: builds alike in price, steps, frontier and
    missing parts are mostly mirror images of one another, and a beam of copies explores nothing new."""
    kept, looks = [], set()
    for price, _, child, options, near in priced:
        look = (round(price, 6), child.steps, child.distances, child.missing)
        if look not in looks:
            looks.add(look)
            kept.append((child, options, near))
            if len(kept) == width:
                break
    return kept
