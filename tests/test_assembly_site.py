"""The assembly planner plans from a site as it stands: robots in transit are delivered from where they lie,
failed robots are obstacles, closed apertures let no robot in. Sites are states part-way through the
planner's own plans (``site_after``), written as problem files and read back; every plan replays in the
simulator to the goal, in the variants named."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import inchworm
from conftest import ROOT
from inchworm.errors import NoPlanError
from inchworm.model.grounding import build_schemas, canonical_schemas
from inchworm.model.problem import Problem, load_problem
from inchworm.model.site import site_after, site_text
from inchworm.planner import PlanOptions, find_plan
from inchworm.planner.assembly.goals import goals_of
from inchworm.planner.assembly.order import search
from inchworm.planner.assembly.pipeline import Leg, deliveries
from inchworm.planner.assembly.transit import Moves, paths_from, placements
from inchworm.simulator import initial_state, replay
from inchworm.task import PlanResult, Task

sys.path.insert(0, str(ROOT / "benchmarks"))
from assembly_tasks import BenchTask, cube, reach, write  # noqa: E402

FLOOR = reach(12, (8, 10, 0), "floor target", ("paper",))  # 14 steps from scratch
TWO_DOORS = reach(12, (10, 6, 0), "floor target", ("paper",))
TWO_DOORS.problem["apertures"].append({"at": [0, 8, 1], "axis": "x"})  # the planner enters here
AGENT = "canco"

BRIDGE_FAILED = """\
# A bridge over a wall 5 high, a robot failed on the aperture's line (the site after step 40 of a plan).
grid: [13, 5, 8]
robots: 4
apertures: [{at: [0, 0, 1], axis: x}]
obstacles: [{box: {min: [6, 0, 0], max: [8, 4, 4]}}]
structure:
  - {name: r1, at: [4, 0, 0], axis: y}
  - {name: r2, at: [5, 0, 0], axis: y}
  - {name: r3, at: [2, 4, 0], axis: x}
  - {name: r4, at: [1, 1, 0], axis: y}
  - {name: r5, at: [0, 1, 0], axis: y}
  - {name: r6, at: [5, 4, 1], axis: z}
  - {name: r7, at: [5, 1, 5], axis: y}
  - {name: r8, at: [5, 0, 5], axis: x}
failed: [{name: r9, at: [0, 4, 1], axis: x}]
goal: {reach: [9, 3, 0]}
"""

CORRIDOR = """\
# One connector wide: nothing passes a robot in transit on the floor line.
grid: [20, 1, 3]
robots: 4
apertures: [{at: [0, 0, 1], axis: x}]
structure:
  - {at: [4, 0, 0], axis: x}
  - {at: [8, 0, 0], axis: x}
KIND:
  - {name: stuck, at: [5, 0, 1], axis: x}
goal: {reach: [17, 0, 0]}
"""


@pytest.fixture(scope="module")
def floor(tmp_path_factory) -> tuple[Task, PlanResult]:
    return _planned(FLOOR, tmp_path_factory.mktemp("floor"))


@pytest.fixture(scope="module")
def two_doors(tmp_path_factory) -> tuple[Task, PlanResult]:
    return _planned(TWO_DOORS, tmp_path_factory.mktemp("two"))


def _planned(bench: BenchTask, directory: Path) -> tuple[Task, PlanResult]:
    task = inchworm.load(write(bench, directory), bench.actions)
    return task, task.plan(planner="assembly", pipeline=False)


def _site(task: Task, result: PlanResult, k: int, path: Path, fail: bool = False,
          jammed: tuple[int, ...] = ()) -> Path:
    """The site after step ``k`` as a problem file: the robots in transit there failed when ``fail``."""
    state = result.states[k]
    moving = [r.name for r in state.robots if not r.structure]
    assert moving, f"no robot is in transit after step {k}"
    path.write_text(site_text(site_after(task.problem, state, failed=moving if fail else (), jammed=jammed)))
    return path


def _plans(path: Path, packs: tuple[str, ...], variants: tuple[str, ...] = ("caco", AGENT)
           ) -> list[tuple[Task, PlanResult]]:
    """The site's task and a plan from the site in each variant, each replayed to the goal; in agent variants
    the robots from outside enter in the order the site names them."""
    found = []
    for variant in variants:
        task = inchworm.load(path, packs, variant)
        result = task.plan(planner="assembly", time_limit=60)
        checked = replay(task.problem, list(result.steps))
        assert checked.ok, checked.reason
        if not task.variant.countable:
            entered = [s.robot for s in result.steps if s.action.schema.draws_robot]
            assert entered == list(initial_state(task.problem).outside[:len(entered)])
        found.append((task, result))
    return found


def _moved(problem: Problem, result: PlanResult, name: str) -> list:
    """The steps that move the site's transit robot ``name`` (followed through the replayed states)."""
    steps = []
    for step, before in zip(result.steps, result.states):
        mover = before.occupancy().get(step.action.before[0]) if step.action.before else None
        if mover is not None and mover.name == name:
            steps.append(step)
    return steps


def test_a_robot_left_mid_path_is_delivered_from_where_it_lies(floor, tmp_path):
    task, result = floor
    path = _site(task, result, 8, tmp_path / "site.yaml")
    site = load_problem(path)
    (robot,) = site.transit
    plans = _plans(path, FLOOR.actions)
    for _, found in plans:
        assert _moved(site, found, robot.name), "the robot in transit is delivered"
        assert {r.pose for r in found.states[0].robots if r.structure} <= {r.pose for r in found.states[-1].robots}
    agent, planned = plans[1]
    assert all(s.robot == robot.name for s in _moved(site, planned, robot.name))
    timelines = {t.robot: t for t in agent.schedule(planned).timelines()}
    assert timelines[robot.name].first == 1, "its first move waits for no insertion"


def test_a_robot_failed_mid_path_is_an_obstacle(floor, tmp_path):
    task, result = floor
    path = _site(task, result, 8, tmp_path / "site.yaml", fail=True)
    site = load_problem(path)
    assert not site.transit and len(site.failed) == 1
    dead = set(site.failed[0].cells)
    for _, found in _plans(path, FLOOR.actions):
        assert all(dead.isdisjoint(s.action.after + s.action.free) for s in found.steps)


def test_one_of_two_apertures_closed(two_doors, tmp_path):
    task, result = two_doors
    door, other = (a.pose.origin for a in task.problem.apertures)
    assert {s.action.origin for s in result.steps if s.action.schema.draws_robot} == {other}
    path = _site(task, result, 3, tmp_path / "site.yaml", jammed=(1,))
    site = load_problem(path)
    assert [a.closed for a in site.apertures] == [False, True]
    for _, found in _plans(path, TWO_DOORS.actions):
        entered = {s.action.origin for s in found.steps if s.action.schema.draws_robot}
        assert entered == {door}
        assert _moved(site, found, site.transit[0].name), "the robot in transit takes part"


def test_every_aperture_closed_a_robot_in_transit_finishes_the_reach(floor, tmp_path):
    task, result = floor
    path = _site(task, result, 10, tmp_path / "site.yaml", jammed=(0,))
    site = load_problem(path)
    for _, found in _plans(path, FLOOR.actions):
        assert not any(s.action.schema.draws_robot for s in found.steps)
        assert len(_moved(site, found, site.transit[0].name)) == len(found) > 0


def test_every_aperture_closed_and_the_robot_in_transit_cannot_reach_says_so(floor, tmp_path):
    """The reason holds: the one robot that can move never touches a point next to the target. The pre-check's
    robot count says so first; the assembly planner's own search, asked alone, ends exhausted."""
    task, result = floor
    path = _site(task, result, 4, tmp_path / "site.yaml", jammed=(0,))
    site_task = inchworm.load(path, FLOOR.actions)
    with pytest.raises(NoPlanError) as proven:
        site_task.plan(planner="assembly")
    assert proven.value.proof
    assert "takes more than 1 robot placed as structure, and only 1 robot can be placed" in str(proven.value)
    with pytest.raises(NoPlanError) as failure:
        find_plan(site_task, PlanOptions(planner="assembly"), precheck=False)
    assert str(failure.value).startswith("assembly: no plan that delivers one robot at a time from the site as it "
                                         "stands (1 robot in transit, 1 of 1 apertures closed) (")
    site = site_task.problem
    robot = initial_state(site).robots[-1]
    occupancy = {c: r for r in initial_state(site).robots if r is not robot for c in r.cells}
    moves = Moves.of(site, canonical_schemas(build_schemas(site_task.specs)))
    paths = paths_from(site, moves, occupancy, robot.pose)
    touched = {c for pose in paths.poses() for c in pose.cells()}
    touched |= {c for _, action in placements(site, moves, paths, occupancy) for c in action.after}
    assert touched and touched.isdisjoint(site.reach_cells())


def test_no_robot_that_can_move_is_a_proof(floor, tmp_path):
    task, result = floor
    state = result.states[2]
    assert all(r.structure for r in state.robots)
    site = site_after(task.problem, state, jammed=(0,))
    moves = Moves.of(site, canonical_schemas(build_schemas(task.specs)))
    with pytest.raises(NoPlanError) as failure:
        search(site, moves, goals_of(site, moves), None)
    assert failure.value.proof
    assert str(failure.value) == ("assembly: no robot can move, so the goal cannot be reached: every aperture is "
                                  "closed and no robot is in transit")


@pytest.mark.parametrize("variant", ["caco", "ncanco"])
def test_a_robot_blocking_the_only_corridor_is_moved_out_of_the_way(variant, tmp_path):
    failed = tmp_path / "failed.yaml"
    failed.write_text(CORRIDOR.replace("KIND", "failed"))
    with pytest.raises(NoPlanError):
        inchworm.load(failed, ("paper",), variant).plan(planner="assembly")
    path = tmp_path / "site.yaml"
    path.write_text(CORRIDOR.replace("KIND", "transit").replace("axis: x}\ngoal", "axis: x, connector1: [8, 0, 1]}\ngoal"))
    ((task, found),) = _plans(path, ("paper",), (variant,))
    moves = _moved(task.problem, found, "stuck")
    assert moves and moves[-1].action.schema.becomes_structure, "it is placed as structure, out of the way"
    assert {t.robot: t.first for t in task.schedule(found).timelines()}["stuck"] == 1


def test_deliveries_of_robots_in_transit_start_at_their_first_move(floor, tmp_path):
    task, result = floor
    site = load_problem(_site(task, result, 8, tmp_path / "site.yaml"))
    found = inchworm.load(tmp_path / "site.yaml", FLOOR.actions).plan(planner="assembly")
    sources = [Leg.of(d).source for d in deliveries([s.action for s in found.steps])]
    assert sources.count(site.transit[0].pose) == 1 and set(sources) <= {site.transit[0].pose, None}


@pytest.mark.slow
def test_cube_from_a_robot_left_mid_path_in_three_variants(tmp_path):
    task, result = _planned(cube(10, 0), tmp_path)
    path = _site(task, result, 30, tmp_path / "site.yaml")
    site = load_problem(path)
    for _, found in _plans(path, ("paper", "bridge"), ("caco", AGENT, "ncanco")):
        assert _moved(site, found, site.transit[0].name)
        assert {r.pose for r in found.states[-1].robots} >= set(site.goal.poses)


@pytest.mark.slow
def test_bridge_with_a_robot_failed_mid_path(tmp_path):
    path = tmp_path / "site.yaml"
    path.write_text(BRIDGE_FAILED)
    _plans(path, ("paper", "bridge"))
