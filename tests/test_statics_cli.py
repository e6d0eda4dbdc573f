"""``validate --statics``, ``stats --plan`` and ``physics:``: a plan's frame after every step, from the command line."""

from __future__ import annotations

import json
import textwrap

import pytest

import inchworm
from conftest import assert_refused
from inchworm.dsl.physics import DEFAULT_PHYSICS
from inchworm.errors import ExitCode, InputError
from inchworm.model.problem import load_problem
from inchworm.model.site import site_text

# A rail under (0..3, 0, 2) and three robots end to end from its last connector: a cantilever
# at 88 % of its root joint's moment capacity; a robot riding out along it breaks the root.
CANTILEVER = """\
grid: [24, 3, 5]
robots: 1
apertures: [{at: [0, 0, 2], axis: x}]
structure:
  - {at: [4, 0, 1], axis: x}
  - {at: [8, 0, 1], axis: x}
  - {at: [12, 0, 1], axis: x}
goal: {reach: [14, 0, 3]}
"""
ROOT_MOMENT = sum(DEFAULT_PHYSICS.weight * (4 * k - 2) * DEFAULT_PHYSICS.pitch for k in (1, 2, 3))


pytestmark = pytest.mark.filterwarnings("error")


@pytest.fixture
def ride(tmp_path, cli):
    """The cantilever problem and the assembly planner's plan that rides a robot out along it."""
    problem = tmp_path / "ride.yaml"
    problem.write_text(CANTILEVER)
    result = cli("plan", problem, "--planner", "assembly", "-o", tmp_path / "out", "-q")
    assert result.returncode == 0, result.stderr
    return problem, tmp_path / "out" / "plan.txt"


@pytest.mark.slow
def test_validate_statics_names_the_first_overloaded_step_and_connector(ride, cli):
    problem, plan = ride
    plain = cli("validate", problem, plan)
    assert plain.returncode == 0, plain.stderr
    result = cli("validate", problem, plan, "--statics")
    assert result.returncode == ExitCode.PLAN_REJECTED
    assert "Traceback" not in result.stderr
    line, = result.stderr.strip().splitlines()
    task = inchworm.load(problem)
    report = task.statics(plan)
    assert report.failed_step is not None and report.failed_step > 0
    label = task.steps(plan)[report.failed_step - 1].label
    assert line.startswith(f"{plan}: step {report.failed_step} {label}: connector (4,0,1) of robot s1 at 1")
    assert "% of its moment capacity (the joint with (3,0,1))" in line
    assert report.peaks[0] == pytest.approx(ROOT_MOMENT / DEFAULT_PHYSICS.moment_capacity, rel=1e-9)
    assert all(p <= 1.0 for p in report.peaks[:report.failed_step])
    assert report.peaks[report.failed_step] > 1.0


@pytest.mark.slow
def test_a_schedule_is_checked_step_by_step_in_time_order(ride, cli, tmp_path):
    problem, plan = ride
    schedule = tmp_path / "schedule.json"
    assert cli("schedule", problem, plan, "-o", schedule).returncode == 0
    result = cli("validate", problem, schedule, "--statics")
    assert result.returncode == ExitCode.PLAN_REJECTED
    step = inchworm.load(problem).statics(plan).failed_step
    assert result.stderr.startswith(f"{schedule}: step {step} ")


@pytest.mark.slow
def test_a_pack_physics_file_and_the_problem_override_the_defaults_in_order(ride, cli, tmp_path):
    problem, plan = ride
    pack = tmp_path / "strong"
    pack.mkdir()
    for spec in (inchworm.dsl.packs.load_pack("paper").path).iterdir():
        (pack / spec.name).write_text(spec.read_text())
    (pack / "physics.yaml").write_text("physics:\n  moment_capacity: 500\n  robot_mass: 3\n")
    result = cli("validate", problem, plan, "--statics", "--actions", pack)
    assert result.returncode == 0, result.stderr
    assert "statics: peak utilisation" in result.stdout and "of its moment capacity" in result.stdout
    task = inchworm.load(problem, actions=[str(pack)])
    assert (task.physics.moment_capacity, task.physics.robot_mass) == (500, 3)
    weaker = tmp_path / "weaker.yaml"
    weaker.write_text(CANTILEVER + "physics: {moment_capacity: 40}\n")
    assert inchworm.load(weaker, actions=[str(pack)]).physics.moment_capacity == 40
    result = cli("validate", weaker, plan, "--statics", "--actions", pack)
    assert result.returncode == ExitCode.PLAN_REJECTED
    assert result.stderr.startswith(f"{plan}: the start: connector (4,0,1)")


@pytest.mark.slow
def test_stats_reports_the_plans_peak_utilisation(ride, cli):
    problem, plan = ride
    result = cli("stats", problem, "--plan", plan, "--json")
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    report = inchworm.load(problem).statics(plan)
    assert figures["plan_steps"] == len(report.peaks) - 1
    assert figures["peak_utilisation"] == round(report.peak, 4) and figures["peak_utilisation"] > 1
    assert figures["first_overloaded_step"] == report.failed_step
    assert figures["peak_connector"] == [4, 0, 1] and figures["peak_capacity"] == "moment"


@pytest.mark.slow
def test_a_service_load_checks_the_finished_structure(tmp_path, cli, ride):
    _, plan = ride
    problem = tmp_path / "served.yaml"
    problem.write_text(CANTILEVER + "physics: {moment_capacity: 500, service_load: 400}\n")
    result = cli("validate", problem, plan, "--statics")
    assert result.returncode == ExitCode.PLAN_REJECTED
    assert "the finished structure under a service load of 400 N at (15, 0, 1)" in result.stderr


@pytest.mark.parametrize("physics, column, fragment", [
    ("{robot_mass: -2}", 23, "physics 'robot_mass' must be more than zero, not -2"),
    ("{moment_capacity: 0}", 28, "physics 'moment_capacity' must be more than zero, not 0"),
    ("{shear_capacity: .nan}", 27, "physics 'shear_capacity' must be finite"),
    ("{colour: 3}", 11, "unknown field 'colour' in physics (known: gravity,"),
    ("{pitch: yes}", 18, "physics 'pitch' must be a number, not 'True'"),
    ("{pitch: '0.1'}", 19, "physics 'pitch' must be a number"),
    ("{transit_factor: -1}", 27, "physics 'transit_factor' must be zero or more"),
    ("{section_wall: 0.05}", 25, "physics 'section_wall' 0.05 must be less than half of 'section_side' 0.1"),
    ("[1, 2]", 10, "physics must be a mapping"),
])
def test_bad_physics_is_refused_at_its_value(tmp_path, physics, column, fragment):
    problem = tmp_path / "bad.yaml"
    problem.write_text(CANTILEVER + f"physics: {physics}\n")
    with pytest.raises(InputError) as error:
        load_problem(problem)
    assert str(error.value).startswith(f"{problem}:9:{column}: {fragment}")


def test_bad_physics_exits_2_in_one_line(tmp_path, cli):
    problem = tmp_path / "bad.yaml"
    problem.write_text(CANTILEVER + "physics: {robot_mass: -2}\n")
    assert_refused(cli("validate", problem, problem, "--statics"), f"{problem}:9:23", "must be more than zero")


def test_bad_physics_in_a_pack_is_refused_at_its_file(tmp_path, cli):
    pack = tmp_path / "pack"
    pack.mkdir()
    (pack / "physics.yaml").write_text("physics:\n  robot_mass: 2\n  gripper: 4\n")
    problem = tmp_path / "p.yaml"
    problem.write_text(CANTILEVER)
    assert_refused(cli("stats", problem, "--actions", "paper", pack), f"{pack / 'physics.yaml'}:3:3",
                   "unknown field 'gripper' in physics")


def test_a_written_site_keeps_the_problems_physics(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(CANTILEVER + "physics: {moment_capacity: 75.5, transit_factor: 0}\n")
    again = tmp_path / "again.yaml"
    again.write_text(site_text(load_problem(path)))
    loaded = inchworm.load(again)
    assert (loaded.physics.moment_capacity, loaded.physics.transit_factor) == (75.5, 0)
    assert textwrap.dedent(site_text(loaded.problem)) == again.read_text()


@pytest.mark.slow
def test_plan_statics_answers_with_a_plan_that_stands_or_a_reason(tmp_path, cli):
    problem = tmp_path / "ride.yaml"
    problem.write_text(CANTILEVER)
    refused = cli("plan", problem, "--planner", "assembly", "--statics", "-o", tmp_path / "out", "-q")
    assert refused.returncode == ExitCode.NO_PLAN, refused.stdout + refused.stderr
    line, = refused.stderr.strip().splitlines()
    assert line.startswith("assembly: no plan within capacity") and "of its moment capacity" in line
    assert not (tmp_path / "out" / "plan.txt").exists()
    strong = tmp_path / "strong.yaml"
    strong.write_text(CANTILEVER + "physics: {moment_capacity: 100}\n")
    done = cli("plan", strong, "--planner", "assembly", "--statics", "-o", tmp_path / "out", "-q")
    assert done.returncode == 0, done.stderr
    assert "within capacity at every step" in done.stdout
    checked = cli("validate", strong, tmp_path / "out" / "plan.txt", "--statics")
    assert checked.returncode == 0 and "statics: peak utilisation" in checked.stdout
