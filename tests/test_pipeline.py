"""Pipelined deliveries: each robot's trip is the earliest-finishing shortest one, the plan is never
longer, the simulator accepts it, and the makespan shrinks where the order allows."""

from __future__ import annotations

import itertools
import random
import sys
import time

import pytest
from conftest import EXAMPLES

import inchworm
from inchworm.model.geometry import Pose, pose_of
from inchworm.model.grounding import build_schemas, canonical_schemas
from inchworm.model.symmetry import canonical, schema_index
from inchworm.planner.assembly.goals import goals_of
from inchworm.planner.assembly.order import search
from inchworm.planner.assembly.pipeline import (
    Leg, Site, _score, _sites, best_order, deliver, deliveries, earliest_trip, pipelined,
)
from inchworm.planner.assembly.transit import Moves, transit_graph
from inchworm.simulator import Step, initial_state, replay
from inchworm.simulator.schedule import asap_times, footprint, ready

PACKS = ("paper", "bridge")
LADDER = """
grid: [17, 7, 6]
robots: 4
apertures: [{at: [0, 0, 1], axis: x}]
structure:
  - {at: [4, 0, 0], axis: x}
  - {at: [8, 0, 0], axis: x}
  - {at: [12, 0, 0], axis: x}
  - {at: [4, 5, 0], axis: x}
  - {at: [8, 5, 0], axis: x}
  - {at: [12, 5, 0], axis: x}
  - {at: [4, 1, 0], axis: y}
  - {at: [9, 1, 0], axis: y}
  - {at: [14, 1, 0], axis: y}
goal: {robots: [{at: [14, 5, 1], axis: z}]}
"""


@pytest.fixture(scope="module")
def cube():
    """The cube's task, its moves and the search's plan, searched as the planner does: in the canonical frame."""
    task = inchworm.load(EXAMPLES / "cube.yaml", PACKS)
    schemas = canonical_schemas(build_schemas(task.specs))
    frame = canonical(task.problem, schemas)
    searched = Moves.of(frame.problem, schemas)
    outcome = search(frame.problem, searched, goals_of(frame.problem, searched), None)
    index = schema_index(schemas)
    return task, Moves.of(task.problem, schemas), [frame.back(a, index) for a in outcome.actions]


def makespan(actions) -> int:
    return max(asap_times([Step(a) for a in actions]), default=0)


def root(problem) -> Site:
    return Site(initial_state(problem).occupancy(), {})


def finish(latest, trip, last) -> int:
    time_step = 0
    for action in list(trip) + ([last] if last is not None else []):
        time_step = ready(latest, Step(action), time_step)
    return time_step


def every_shortest_trip(problem, moves, occupancy, goal):
    """All shortest trips to ``goal`` by brute force: every insertion, then every move, depth first."""
    entries, edges = transit_graph(problem, moves, occupancy)
    best: list[list] = []

    def walk(trip, seen):
        pose = pose_of(trip[-1].after)
        if pose == goal:
            if not best or len(trip) < len(best[0]):
                best.clear()
            if not best or len(trip) == len(best[0]):
                best.append(list(trip))
            return
        if best and len(trip) >= len(best[0]):
            return
        for action in edges.get(pose, ()):
            reached = pose_of(action.after)
            if reached not in seen:
                walk(trip + [action], seen | {reached})

    for entry in entries:
        walk([entry], {pose_of(entry.after)})
    return best


@pytest.mark.slow
def test_each_trip_is_the_earliest_finishing_of_all_shortest_trips(tmp_path):
    """Over a ladder of two squares, where robots can go round either way, and with the cells made busy
    until random time steps: the trip chosen finishes as early as the best of every shortest trip."""
    path = tmp_path / "ladder.yaml"
    path.write_text(LADDER)
    task = inchworm.load(path, PACKS)
    moves = Moves.of(task.problem, canonical_schemas(build_schemas(task.specs)))
    occupancy = root(task.problem).occupancy
    _, edges = transit_graph(task.problem, moves, occupancy)
    rng = random.Random(5)
    cells = sorted({cell for actions in edges.values() for a in actions for cell in footprint(Step(a))}, key=str)
    with_choice = 0
    for _ in range(20):
        latest = {cell: rng.randrange(12) for cell in rng.sample(cells, len(cells) // 3)}
        for goal in sorted(edges, key=str):
            trips = every_shortest_trip(task.problem, moves, occupancy, goal)
            chosen = earliest_trip(task.problem, moves, occupancy, latest, goal, None)
            assert len(chosen) == len(trips[0])
            assert finish(latest, chosen, None) == min(finish(latest, t, None) for t in trips)
            with_choice += len({finish(latest, t, None) for t in trips}) > 1
    assert with_choice >= 10  # goals where the choice of trip mattered


def test_the_plan_is_never_longer_and_the_simulator_accepts_it(cube):
    task, moves, actions = cube
    plan = pipelined(task.problem, moves, actions, time.monotonic() + 30).actions
    assert len(plan) <= len(actions)
    assert makespan(plan) <= makespan(actions)
    assert replay(task.problem, [Step(a) for a in plan]).ok
    assert sorted(tuple(d[-1].after) for d in deliveries(plan)) == sorted(tuple(d[-1].after) for d in deliveries(actions))


def test_a_delivery_put_late_is_moved_back_and_the_makespan_shrinks(cube):
    """From an order one move worse than the planner's, the pass finds a shorter schedule again."""
    task, moves, actions = cube
    legs = [Leg.of(d) for d in deliveries(actions)]
    start = root(task.problem)
    worse = None
    for j in range(len(legs)):
        for i in range(j + 1, len(legs)):
            order = legs[:]
            order.insert(i, order.pop(j))
            sites = _sites(task.problem, moves, order, start)
            if sites is not None and sites[-1].makespan > makespan(actions):
                worse = sites[-1].plan
                break
        if worse is not None:
            break
    assert worse is not None and replay(task.problem, [Step(a) for a in worse]).ok
    better = pipelined(task.problem, moves, worse, time.monotonic() + 60).actions
    assert makespan(better) < makespan(worse) and len(better) <= len(worse)
    assert replay(task.problem, [Step(a) for a in better]).ok


@pytest.mark.slow
def test_branch_and_bound_finds_the_best_of_every_delivery_order(cube):
    task, moves, actions = cube
    legs = [Leg.of(d) for d in deliveries(actions)]
    every: list[tuple[int, int]] = []

    def orders(site, left):
        if not left:
            every.append((site.makespan, len(site.plan)))
        for k in left:
            following = site.copy()
            if deliver(task.problem, moves, following, legs[k], len(legs) - len(left) + 1):
                orders(following, [i for i in left if i != k])

    orders(root(task.problem), list(range(len(legs))))
    assert len(every) > 1
    first = _sites(task.problem, moves, legs, root(task.problem))[-1]
    _, best, finished = best_order(task.problem, moves, legs, root(task.problem), first, 10**6, time.monotonic() + 60)
    assert finished and (best.makespan, len(best.plan)) == min(every)
    piped = pipelined(task.problem, moves, actions, time.monotonic() + 60)
    assert piped.optimal and piped.makespan == min(m for m, n in every if n <= len(actions))


def test_no_time_left_gives_the_plan_back_unchanged(cube):
    task, moves, actions = cube
    piped = pipelined(task.problem, moves, actions, time.monotonic() - 1)
    assert piped.actions == list(actions) and not piped.optimal


def test_the_planner_pipelines_what_it_returns(cube):
    """``plan`` with the assembly planner returns the pipelined plan: its schedule is no longer than the
    search's own plan, and no longer in steps."""
    task, _, actions = cube
    result = task.plan(planner="assembly", time_limit=120)
    schedule = task.schedule(result)
    assert f"makespan {schedule.makespan}" in result.detail
    assert schedule.plan_length <= len(actions)
    assert schedule.makespan <= makespan(actions)


def test_pipeline_false_returns_the_search_plan_as_found(cube):
    task, _, actions = cube
    plain = task.plan(planner="assembly", time_limit=120, pipeline=False)
    assert [s.action for s in plain.steps] == list(actions)


def recursive_best_order(problem, moves, legs, start, best, longest, deadline):
    """``best_order`` as it was written before it walked the orders without recursion: the reference."""
    found, order = best, list(legs)

    def worse(site):
        return len(site.plan) > longest or _score(site) >= _score(found)

    def extend(site, taken):
        nonlocal found, order
        if len(taken) == len(legs):
            found, order = site, [legs[k] for k in taken]
            return True
        for k in range(len(legs)):
            if k in taken:
                continue
            if time.monotonic() > deadline:
                return False
            following = site.copy()
            if deliver(problem, moves, following, legs[k], len(taken) + 1) and not worse(following) \
                    and not extend(following, (*taken, k)):
                return False
        return True

    finished = extend(start, ())
    return order, found, finished


def test_the_search_over_orders_gives_what_the_recursion_gave(cube):
    """On the cube's first deliveries, in the planner's order and from a worse one: the same order, site
    (schedule, plan, occupancy in its order) and verdict as the recursive search."""
    task, moves, actions = cube
    legs = [Leg.of(d) for d in deliveries(actions)][:8]
    for order in (legs, legs[1:5] + legs[:1] + legs[5:]):
        first = _sites(task.problem, moves, order, root(task.problem))
        best = first[-1] if first else Site({}, {}, 10**6)
        got = best_order(task.problem, moves, order, root(task.problem), best, 10**6, time.monotonic() + 60)
        want = recursive_best_order(task.problem, moves, order, root(task.problem), best, 10**6,
                                    time.monotonic() + 60)
        assert got[0] == want[0] and got[2] and want[2]
        assert (got[1].makespan, got[1].plan, got[1].latest) == (want[1].makespan, want[1].plan, want[1].latest)
        assert list(got[1].occupancy.items()) == list(want[1].occupancy.items())


CUBE_TALL = (EXAMPLES / "cube.yaml").read_text().replace("grid: [9, 5, 7]", "grid: [9, 5, 520]")


@pytest.mark.slow
def test_an_order_of_thousands_of_deliveries(cube, tmp_path):
    """More deliveries than Python's recursion limit: 2,025 robots that stand where they park (no steps),
    far above the cube, then the cube's 12 deliveries, against a worse order of the cube. The search
    reaches the end of the first order and keeps it: a permutation of every delivery, no longer in
    schedule or steps than the cube's own, and the simulator accepts its plan."""
    _, _, actions = cube
    path = tmp_path / "tall.yaml"
    path.write_text(CUBE_TALL)
    tall = inchworm.load(path, PACKS)
    tall_moves = Moves.of(tall.problem, canonical_schemas(build_schemas(tall.specs)))
    cube_legs = [Leg.of(d) for d in deliveries(actions)]
    planned = _sites(tall.problem, tall_moves, cube_legs, root(tall.problem))[-1]
    worse = None
    for j, i in itertools.combinations(range(len(cube_legs)), 2):
        order = cube_legs[:]
        order.insert(i, order.pop(j))
        sites = _sites(tall.problem, tall_moves, order, root(tall.problem))
        if sites is not None and _score(sites[-1]) > _score(planned):
            worse = sites[-1]
            break
    assert worse is not None
    standing = [Leg(None, None, (Pose((x, y, z), 2).cells(), False))
                for z in range(12, 512, 4) for x in range(9) for y in range(5)][:2025]
    legs = standing + cube_legs
    assert len(legs) > 2000 and len(legs) > sys.getrecursionlimit()
    order, found, _ = best_order(tall.problem, tall_moves, legs, root(tall.problem), worse, 10**6,
                                 time.monotonic() + 2)
    assert sorted(map(id, order)) == sorted(map(id, legs))
    assert _score(found) <= _score(planned) < _score(worse)
    assert len(found.occupancy) == 4 * len(legs)
    assert replay(tall.problem, [Step(a) for a in found.plan]).ok
