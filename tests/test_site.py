"""The site as it stands: transit, failed and named robots and closed apertures in the problem file,
refused when contradictory, and ``inchworm state`` writing the site after step K as a file ``plan`` reads."""

from __future__ import annotations

import textwrap

import pytest

import inchworm
from conftest import EXAMPLES, assert_refused
from inchworm.errors import ExitCode, InputError
from inchworm.model.problem import load_problem
from inchworm.model.site import boxes, site_after, site_text
from inchworm.model.state import initial_state
from inchworm.simulator import replay

PACKS = ("paper", "bridge")
ROOM = """\
grid: [10, 5, 5]
robots: 3
apertures:
  - {at: [0, 0, 1], axis: x}
  - {at: [0, 3, 1], axis: x, closed: true}
"""


def site_file(write_file, body: str, goal: str = "goal: {reach: [9, 4, 0]}\n"):
    return write_file("site.yaml", ROOM + textwrap.dedent(body) + goal)


def test_site_fields_load_with_names_and_connector_1(write_file):
    problem = load_problem(site_file(write_file, """\
        structure:
          - {at: [4, 0, 0], axis: x, name: base}
        transit:
          - {at: [4, 0, 1], axis: x, name: r2, connector1: [7, 0, 1]}
          - {at: [0, 0, 1], axis: x}
        failed:
          - {at: [0, 2, 0], axis: x}
        """))
    assert problem.structure_names == ("base",)
    assert [r.name for r in problem.transit] == ["r2", "t1"]
    assert problem.transit[0].cells[0] == (7, 0, 1)
    assert problem.failed[0].name == "f1" and (1, 2, 0) in problem.obstacles
    assert problem.forbidden((1, 2, 0)) == "failed robot f1"
    assert [a.closed for a in problem.apertures] == [False, True] and len(problem.open_apertures) == 1
    state = initial_state(problem)
    assert state.outside == ("r1", "r3", "r4")  # r2 is taken on the lattice
    assert {r.name: r.structure for r in state.robots} == {"base": True, "r2": False, "t1": False}


@pytest.mark.parametrize("body, where, fragment", [
    ("transit:\n  - {at: [4, 0, 2], axis: x}\n", "7:5", "transit robot t1 at (4,0,2) along x has nothing to grip"),
    ("structure:\n  - {at: [4, 0, 0], axis: x}\ntransit:\n  - {at: [5, 0, 0], axis: x}\n", "9:5",
     "overlaps structure robot s1"),
    ("failed:\n  - {at: [4, 0, 0], axis: x}\nstructure:\n  - {at: [4, 1, 0], axis: x}\n", "9:5",
     "structure robot s1 at (4,1,0) along x is not connected to a powered rail"),
    ("failed:\n  - {at: [0, 0, 0], axis: x}\n", "7:5", "overlaps an aperture's rail"),
    ("transit:\n  - {at: [0, 0, 1], axis: x, name: x3}\n", "7:36", "taken by the planning task's coordinates"),
    ("transit:\n  - {at: [0, 0, 1], axis: x, name: a}\nfailed:\n  - {at: [5, 0, 0], axis: x, name: a}\n", "9:5",
     "two robots are named 'a'"),
    ("transit:\n  - {at: [0, 0, 1], axis: x, connector1: [1, 0, 1]}\n", "7:42", "is not an end of the robot"),
    ("failed:\n  - {at: [4, 0, 0], axis: x, connector1: [4, 0, 0]}\n", "7:30", "unknown field 'connector1'"),
])
def test_contradictory_sites_are_refused_at_the_entry(write_file, cli, body, where, fragment):
    path = site_file(write_file, body)
    assert_refused(cli("compile", path), f"{path}:{where}", fragment)


def test_the_structure_a_failed_robot_cut_off_is_refused_in_the_failed_robots_place(write_file):
    """Failed robots conduct no power: structure that rests only on one is cut off."""
    path = site_file(write_file, """\
        structure:
          - {at: [4, 1, 0], axis: x}
        failed:
          - {at: [4, 0, 0], axis: x}
        """)
    with pytest.raises(InputError, match="not connected to a powered rail"):
        load_problem(path)


def test_a_goal_held_by_a_failed_robot_is_a_reasoned_no_plan(write_file, cli, tmp_path):
    path = site_file(write_file, "failed:\n  - {at: [4, 0, 0], axis: x}\n", "goal: {occupied: [[5, 0, 0]]}\n")
    result = cli("plan", path, "-o", tmp_path / "out", "--time-limit", "30")
    assert result.returncode == ExitCode.NO_PLAN, result.stderr
    assert "goal cell [5, 0, 0] is held by failed robot f1" in result.stderr


def test_boxes_cover_exactly_the_cells():
    cells = {(x, y, z) for x in range(3, 6) for y in range(4) for z in range(2)} | {(0, 0, 0), (9, 9, 9)}
    found = boxes(cells)
    covered = {(x, y, z) for low, high in found for x in range(low[0], high[0] + 1)
               for y in range(low[1], high[1] + 1) for z in range(low[2], high[2] + 1)}
    assert covered == cells and len(found) == 3


@pytest.fixture(scope="module")
def bridge_plan():
    task = inchworm.load(EXAMPLES / "bridge.yaml", PACKS)
    return task, task.plan(planner="assembly", time_limit=120)


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["caco", "ncanco"])
def test_the_site_after_every_step_round_trips_and_the_rest_of_the_plan_runs_from_it(bridge_plan, tmp_path, variant):
    """The written site loads back equal, and the plan's remaining steps reach the goal from it, named alike."""
    task, result = bridge_plan
    if variant != "caco":
        task = inchworm.load(EXAMPLES / "bridge.yaml", PACKS, variant)
        result = task.plan(planner="assembly", time_limit=120)
    for k in range(result.length + 1):
        site = task.state_at(result, k)
        path = tmp_path / f"site{k}.yaml"
        path.write_text(site_text(site))
        loaded = load_problem(path)
        assert loaded == site.__class__(**{**site.__dict__, "path": str(path)})
        rest = inchworm.load(path, PACKS, variant)
        labels = result.labels[k:]
        checked = rest.validate(list(labels))
        assert checked.ok, (k, checked.reason)
        assert {r.name for r in checked.states[0].robots} == {r.name for r in result.states[k].robots}


@pytest.mark.slow
def test_state_command_writes_a_site_plan_reads_and_counts_time_steps_of_a_schedule(cli, tmp_path):
    out = tmp_path / "out"
    planned = cli("plan", EXAMPLES / "bridge.yaml", "--actions", *PACKS, "--planner", "assembly", "--schedule",
                  "-o", out)
    assert planned.returncode == ExitCode.OK, planned.stderr
    written = cli("state", EXAMPLES / "bridge.yaml", out / "plan.txt", "--actions", *PACKS, "--at", "9",
                  "-o", tmp_path / "site.yaml")
    assert written.returncode == ExitCode.OK, written.stderr
    assert "in transit" in written.stdout
    site = load_problem(tmp_path / "site.yaml")
    assert len(site.structure) + len(site.transit) >= 1
    rest = (out / "plan.txt").read_text().splitlines()[9:]
    (tmp_path / "rest.txt").write_text("\n".join(rest) + "\n")
    checked = cli("validate", tmp_path / "site.yaml", tmp_path / "rest.txt", "--actions", *PACKS)
    assert checked.returncode == ExitCode.OK, checked.stderr
    by_time = cli("state", EXAMPLES / "bridge.yaml", out / "schedule.json", "--actions", *PACKS, "--at", "3")
    assert by_time.returncode == ExitCode.OK, by_time.stderr
    schedule = inchworm.load(EXAMPLES / "bridge.yaml", PACKS).schedule(out / "plan.txt")
    first = sum(len(t) for t in schedule.time_steps[:3])
    expected = inchworm.load(EXAMPLES / "bridge.yaml", PACKS).state_at(out / "plan.txt", first)
    assert site_text(expected).splitlines() == [line for line in by_time.stdout.splitlines()
                                                if not line.startswith("#")]
    past = cli("state", EXAMPLES / "bridge.yaml", out / "schedule.json", "--actions", *PACKS, "--at", "999")
    assert_refused(past, "<--at>:1:1", "past the schedule")


@pytest.mark.slow
def test_site_after_names_failed_robots_and_closes_apertures(bridge_plan):
    task, result = bridge_plan
    state = result.states[10]
    mover = next(r for r in state.robots if not r.structure)
    site = site_after(task.problem, state, failed=[mover.name], jammed=[0])
    assert [r.name for r in site.failed] == [mover.name] and site.apertures[0].closed
    assert mover.name not in {r.name for r in initial_state(site).robots}
    assert replay(site, []).ok is False  # the goal is not reached, but the start is sound
    assert replay(site, [], require_goal=False).ok
