"""``inchworm repair``: faults after step K, the rest of the build planned from the site, every repaired plan
accepted by the simulator, unified-planning and VAL; a repair that cannot succeed says why; bad faults exit 2."""

from __future__ import annotations

import json
import os
import textwrap
import time

import pytest
from unified_planning.engines.results import ValidationResultStatus

import inchworm
from conftest import assert_refused, child_processes
from inchworm.errors import ExitCode, LimitError, NoPlanError
from test_assembly import val_accepts
from test_planning import up_validate
from test_robustness import _wait_for

# Two apertures, each in line with a gap in the wall at x = 6; the goal past the wall. Robots to spare.
TWO_DOORS = """\
grid: [12, 6, 4]
robots: 10
apertures:
  - {at: [0, 0, 1], axis: x}
  - {at: [0, 5, 1], axis: x}
obstacles:
  - {box: {min: [6, 1, 0], max: [6, 4, 3]}}
goal: {reach: [10, 2, 0]}
"""


@pytest.fixture(scope="module")
def two_doors(tmp_path_factory):
    root = tmp_path_factory.mktemp("two_doors")
    problem = root / "problem.yaml"
    problem.write_text(TWO_DOORS)
    task = inchworm.load(problem, ("paper",))
    result = task.plan(planner="assembly", time_limit=60)
    plan = root / "plan.txt"
    plan.write_text(result.text())
    return problem, plan, task, result


def test_bad_faults_exit_2_with_one_line_each(two_doors, cli, tmp_path):
    problem, plan, task, result = two_doors
    steps = result.length
    cases = [
        (["--at", str(steps + 1), "--fail", "r1"], "<--at>:1:1", f"step {steps + 1} is past the plan"),
        (["--at", "1", "--fail", "r99"], "<--fail>:1:1", "robot 'r99' is not a robot of this plan"),
        (["--at", "0", "--fail", "r1"], "<--fail>:1:1", "robot 'r1' is waiting outside after step 0"),
        (["--at", "1", "--fail-at", "9,5,4"], "<--fail-at>:1:1", "no robot holds (9,5,4) after step 1"),
        (["--at", "1", "--jam", "3"], "<--jam>:1:1", "there is no aperture 3"),
        (["--at", "1", "--jam", "4,4,1"], "<--jam>:1:1", "no aperture is at (4,4,1)"),
        (["--at", "1", "--fail-at", "1,2"], "inchworm repair: error", "expected a cell X,Y,Z"),
        (["--at", "-1"], "inchworm repair: error", "expected a step number"),
    ]
    for args, where, fragment in cases:
        run = cli("repair", problem, plan, "--actions", "paper", *args, "-o", tmp_path / "out")
        assert_refused(run, where, fragment)
        assert not (tmp_path / "out" / "plan.txt").exists()


def test_jamming_an_aperture_twice_is_refused(two_doors, tmp_path):
    problem, plan, task, result = two_doors
    closed = tmp_path / "closed.yaml"
    closed.write_text(TWO_DOORS.replace("axis: x}\nobstacles", "axis: x, closed: true}\nobstacles"))
    jammed = inchworm.load(closed, ("paper",))
    with pytest.raises(inchworm.errors.InputError, match="aperture 2 at .* is closed already"):
        jammed.repair(result, at=1, jam=[2], planner="assembly", time_limit=30)


def transit_robot(result, k: int) -> str | None:
    moving = [r.name for r in result.states[k].robots if not r.structure]
    return moving[0] if moving else None


@pytest.mark.slow
def test_a_fault_at_every_step_gives_a_valid_repair_or_a_reason_that_holds(two_doors, cli, tmp_path):
    """Every step of the build: the robot in transit there dies; the repair is checked by three validators."""
    problem, plan, task, result = two_doors
    repaired = 0
    for k in range(1, result.length):
        robot = transit_robot(result, k)
        if robot is None:
            continue
        out = tmp_path / f"at{k}"
        run = cli("repair", problem, plan, "--actions", "paper", "--at", str(k), "--fail", robot, "-o", out,
                  "--time-limit", "60")
        assert run.returncode == ExitCode.OK, (k, run.stderr)
        assert f"robots lost: {robot}" in run.stdout and "accepted by the simulator" in run.stdout
        record = json.loads((out / "repair.json").read_text())
        assert record["at"] == k and record["failed"] == [robot]
        checked = cli("validate", out / "site.yaml", out / "plan.txt", "--actions", "paper")
        assert checked.returncode == ExitCode.OK, checked.stderr
        assert up_validate(out) == ValidationResultStatus.VALID
        assert val_accepts(out)
        repaired += 1
    assert repaired >= result.length // 2


@pytest.mark.slow
def test_kept_steps_come_from_the_plan_and_the_site_keeps_what_stands(two_doors):
    problem, plan, task, result = two_doors
    k = next(k for k in range(1, result.length) if transit_robot(result, k)
             and any(r.structure for r in result.states[k].robots))
    fixed = task.repair(result, at=k, fail=[transit_robot(result, k)], planner="assembly", time_limit=60)
    site = task.at_site(fixed.site)
    assert site.validate(fixed.steps).ok
    standing = {r.pose for r in result.states[k].robots if r.structure}
    assert standing <= {r.pose for r in fixed.states[-1].robots if r.structure}
    assert fixed.kept + fixed.replanned == len(fixed.steps)
    assert [s.label for s in fixed.steps[:fixed.kept]] == \
        [label for label in result.labels[k:] if label in {s.label for s in fixed.steps[:fixed.kept]}]


def test_the_planner_and_the_proof_race_and_leave_no_process(two_doors):
    """Planned in a child beside the relaxation's child: a plan, a limit and a proof each stop both."""
    problem, plan, task, result = two_doors
    before = set(child_processes(os.getpid()))
    k = next(k for k in range(1, result.length) if transit_robot(result, k))
    fixed = task.repair(result, at=k, fail=[transit_robot(result, k)], planner="assembly", time_limit=60)
    assert task.at_site(fixed.site).validate(fixed.steps).ok
    with pytest.raises(LimitError):
        task.repair(result, at=k, fail=[transit_robot(result, k)], planner="assembly", time_limit=0.001)
    assert _wait_for(lambda: not set(child_processes(os.getpid())) - before, 5), child_processes(os.getpid())


def test_a_failed_robot_in_the_only_gap_is_a_reasoned_no_plan(tmp_path, cli):
    """One aperture, a gap two cells high in the wall: a robot that dies in it blocks every way to the goal."""
    problem = tmp_path / "gap.yaml"
    problem.write_text(textwrap.dedent("""\
        grid: [12, 4, 4]
        robots: 8
        apertures:
          - {at: [0, 0, 1], axis: x}
        obstacles:
          - {box: {min: [6, 1, 0], max: [6, 3, 3]}}
          - {box: {min: [6, 0, 2], max: [6, 0, 3]}}
        goal: {reach: [10, 0, 0]}
        """))
    task = inchworm.load(problem, ("paper",))
    result = task.plan(planner="assembly", time_limit=60)
    gap = next(k for k in range(1, result.length)
               if any(not r.structure and (6, 0, 1) in r.cells for r in result.states[k].robots))
    robot = next(r.name for r in result.states[gap].robots if (6, 0, 1) in r.cells)
    with pytest.raises(NoPlanError, match="no repair after step .*: no plan: no connector can reach") as raised:
        task.repair(result, at=gap, fail=[robot], planner="assembly", time_limit=30)
    assert raised.value.proof
    (tmp_path / "plan.txt").write_text(result.text())
    run = cli("repair", problem, tmp_path / "plan.txt", "--at", str(gap), "--fail", robot, "-o", tmp_path / "out")
    assert run.returncode == ExitCode.NO_PLAN, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "no repair after step" in run.stderr


@pytest.mark.slow
@pytest.mark.fd
def test_the_readme_commands_state_repair_and_view(cli, tmp_path):
    """README's "On site" commands, as a user types them."""
    from conftest import EXAMPLES

    example = EXAMPLES / "reach10.yaml"
    assert cli("plan", example, "-o", "out", cwd=tmp_path).returncode == ExitCode.OK
    state = cli("state", example, "out/plan.txt", "--at", "8", "-o", "site.yaml", cwd=tmp_path)
    assert state.returncode == ExitCode.OK, state.stderr
    assert "name: r3" in (tmp_path / "site.yaml").read_text().split("transit:")[1]
    fixed = cli("repair", example, "out/plan.txt", "--at", "8", "--fail", "r3", "-o", "fixed", cwd=tmp_path)
    assert fixed.returncode == ExitCode.OK, fixed.stderr
    assert fixed.stdout.startswith("repair after step 8: ") and "robots lost: r3" in fixed.stdout
    assert sorted(p.name for p in (tmp_path / "fixed").iterdir()) == \
        ["domain.pddl", "plan.txt", "problem.pddl", "repair.json", "site.yaml"]
    page = cli("view", "fixed", "--html", "repair.html", "--no-serve", cwd=tmp_path)
    assert page.returncode == ExitCode.OK, page.stderr
    assert (tmp_path / "repair.html").stat().st_size > 100_000


# A placement that failed at the end of the floor line, 25 cells from the cube: nothing rides past the dead robot.
DEAD_BEFORE_THE_CUBE = """
grid: [40, 40, 40]
robots: 59
apertures:
  - {at: [0, 0, 1], axis: x}
structure:
  - {name: r1, at: [4, 0, 0], axis: x}
  - {name: r2, at: [8, 0, 0], axis: x}
failed:
  - {name: r3, at: [8, 0, 1], axis: x}
goal:
  robots:
""" + "".join(f"    - {{at: {list(at)}, axis: {axis}}}\n" for at, axis in (
    ((29, 0, 0), "x"), ((33, 0, 0), "y"), ((30, 4, 0), "x"), ((29, 1, 0), "y"), ((29, 0, 1), "z"), ((33, 0, 1), "z"),
    ((33, 4, 1), "z"), ((29, 4, 1), "z"), ((29, 0, 5), "x"), ((33, 0, 5), "y"), ((30, 4, 5), "x"), ((29, 1, 5), "y")))


def test_the_proof_beside_the_planner_takes_the_time_left_not_the_pre_checks_share(tmp_path):
    """The relaxation needs seconds of CPU time to prove this GS 40 site; a pre-check may take a tenth of the
    time left, which proves nothing here, while repair's proof, racing the planner, may take all of it."""
    from inchworm.planner import PlanOptions, proof_reason, start_proof

    path = tmp_path / "dead.yaml"
    path.write_text(DEAD_BEFORE_THE_CUBE)
    task = inchworm.load(path, ["paper", "bridge"])
    options = PlanOptions(time_limit=5.0, started=time.monotonic())
    assert proof_reason(start_proof(task, options)) is None
    options = PlanOptions(time_limit=60.0, started=time.monotonic())
    assert proof_reason(start_proof(task, options, beside=True)) == (
        "no plan: no robot can lie at the goal pose (29, 0, 0) along x (and 3 more goal parts) with paper+bridge "
        "from the aperture at (0, 0, 1); nearest reachable pose along x: (29, 0, 3) (3 steps away)")
