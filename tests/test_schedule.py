"""Parallel schedules: every interleaving of a time step is valid, dependent steps are refused, the file round-trips."""

from __future__ import annotations

import csv
import io
import json
import random
from itertools import permutations

import pytest
from conftest import EXAMPLES, assert_refused, run_cli
from inchworm.authoring.differential import random_walk
from test_viewer import REACH10_PLAN, SIZE, colour_pixels, page10, plan10  # noqa: F401 (fixtures)

import inchworm
from inchworm.compiler.variants import VARIANTS
from inchworm.errors import ExitCode
from inchworm.simulator import apply, initial_state, replay
from inchworm.simulator.schedule import OUTSIDE, build_schedule, conflict, footprint, schedule_plan
from inchworm.simulator.schedule_file import dumps, from_json, read_schedule, to_csv, validate_schedule
from inchworm.viewer.browser import Browser

REACH10 = EXAMPLES / "reach10.yaml"
# Two apertures with a line and a pillar each side: random walks move robots in both halves
# at once, and every paper action can apply somewhere.
WORLD = """
grid: [9, 8, 7]
robots: 8
apertures: [{at: [0, 1, 1], axis: x}, {at: [0, 6, 1], axis: x}]
obstacles: [{cells: [[7, 2, 1], [2, 3, 0]]}]
structure:
  - {at: [4, 1, 0], axis: x}
  - {at: [5, 1, 1], axis: z}
  - {at: [4, 6, 0], axis: x}
goal: {reach: [8, 3, 0]}
"""


def _walks(problem, specs, variant, seed: int, count: int, length: int):
    rng = random.Random(seed)
    for _ in range(count):
        yield [step for step, _ in random_walk(problem, specs, initial_state(problem), length, rng, variant)]


def _every_order(layer, rng: random.Random):
    """The orders of a time step to replay: all of them for up to 4 steps, else 24 random ones."""
    if len(layer) <= 4:
        return list(permutations(layer))
    return [rng.sample(layer, len(layer)) for _ in range(24)]


@pytest.mark.slow
@pytest.mark.parametrize("variant_name", ["caco", "ncaco", "canco", "ncanco"])
def test_random_plans_schedules_validate_in_every_interleaving(variant_name, make_problem, paper_specs):
    problem = make_problem(WORLD)
    variant = VARIANTS[variant_name]
    rng = random.Random(3)
    parallel, widest = 0, 0
    for steps in _walks(problem, paper_specs, variant, seed=11, count=12, length=40):
        schedule, checked = schedule_plan(problem, steps, variant_name, require_goal=False)
        assert checked.ok, checked.reason
        assert schedule.plan_length == len(steps)
        plan_end = replay(problem, steps, require_goal=False).states[-1]
        assert set(checked.states[-1].robots) == set(plan_end.robots)  # same robots, names and cells
        state = initial_state(problem)
        for time, layer in enumerate(schedule.time_steps, 1):
            plan_steps = [steps[e.step - 1] for e in layer]
            ends = set()
            for order in _every_order(plan_steps, rng):
                reached = state
                for step in order:
                    reached = apply(problem, reached, step)  # raises on a local or global failure
                ends.add((frozenset(reached.robots), reached.outside))
            assert len(ends) == 1, f"time step {time}: interleavings end in different states"
            for entry, step in zip(layer, plan_steps):
                assert entry.time == time and entry.action == step.label
                if step.robot is not None:  # agents: the schedule's robot is the plan's
                    assert entry.robot == step.robot
                if step.connector1 is not None:  # non-canonical: connector 1 first in the cells
                    assert entry.before[0] == step.connector1
            state = reached
            parallel += len(layer) > 1
            widest = max(widest, len(layer))
    assert parallel > 60 and widest >= 3, "the walks seldom put several steps in one time step"


@pytest.mark.slow
def test_asap_is_tight_and_each_step_moved_earlier_is_refused(make_problem, paper_specs):
    """Every step after the first time step conflicts with one just before it, and joining it there fails the check."""
    problem = make_problem(WORLD)
    refused = 0
    for steps in _walks(problem, paper_specs, VARIANTS["caco"], seed=5, count=4, length=30):
        schedule, checked = schedule_plan(problem, steps, require_goal=False)
        assert checked.ok
        layers = [[steps[e.step - 1] for e in layer] for layer in schedule.time_steps]
        for t in range(1, len(layers)):
            for k, step in enumerate(layers[t]):
                assert any(conflict(other, step) for other in layers[t - 1]), "ASAP left a step late"
                joined = [list(layer) for layer in layers]
                joined[t - 1].append(joined[t].pop(k))
                joined = [layer for layer in joined if layer]
                _, rejected = build_schedule(problem, joined, require_goal=False)
                assert not rejected.ok and f"time step {t}: step" in rejected.reason
                refused += 1
    assert refused > 30


def test_conflicts_name_what_the_two_steps_share(make_problem):
    task = inchworm.load(REACH10)
    steps = task.steps(REACH10_PLAN.splitlines())
    insert, place = steps[0], steps[1]  # the robot inserted is the one that places itself
    assert conflict(insert, place) == "the second reads cell (0,0,1), which the first changes"
    assert conflict(steps[4], steps[5]) is None  # a placement far away and the next insertion
    two = inchworm.load(make_problem(WORLD).path)
    first, second = [two.steps([line])[0] for line in ("(insert_px x0 x1 x2 x3 y1 z0 z1 n8 n7)",
                                                       "(insert_px x0 x1 x2 x3 y6 z0 z1 n7 n6)")]
    assert not (footprint(first) & footprint(second)) - {OUTSIDE}  # two apertures: only the robots outside
    assert conflict(first, second) == "the second reads the robots outside, which the first changes"


@pytest.fixture(scope="module")
def reach10_schedule(tmp_path_factory):
    """The schedule ``inchworm schedule`` writes for the reach10 plan, and what it printed."""
    work = tmp_path_factory.mktemp("schedule")
    plan = work / "plan.txt"
    plan.write_text(REACH10_PLAN)
    out = work / "schedule.json"
    done = run_cli("schedule", REACH10, plan, "-o", out)
    assert done.returncode == 0, done.stderr
    return out, done.stdout


@pytest.mark.slow
def test_schedule_command_writes_the_json_and_prints_its_figures(reach10_schedule):
    out, stdout = reach10_schedule
    lines = stdout.splitlines()
    assert lines[0] == f"wrote {out}"
    figures = dict(line.split(None, 1) for line in lines[1:])
    data = json.loads(out.read_text())
    assert figures["makespan"] == str(data["makespan"]) == str(len(data["time_steps"]))
    assert figures["plan_length"] == "12" and int(figures["makespan"]) < 12
    assert float(figures["utilisation"]) == pytest.approx(12 / (3 * data["makespan"]), abs=1e-4)
    assert list(data["timelines"]) == ["r1", "r2", "r3"]
    r3 = data["timelines"]["r3"]
    assert [a["step"] for a in r3["actions"]] == list(range(6, 13)) and r3["busy"] == 7
    joint = [t for t in data["time_steps"] if len(t["actions"]) == 2][0]["actions"]
    assert [(a["step"], a["robot"]) for a in joint] == [(5, "r2"), (6, "r3")]  # r3 enters while r2 places
    assert joint[1]["before"] == [] and joint[1]["after"] == [[0, 0, 1], [1, 0, 1], [2, 0, 1], [3, 0, 1]]


def test_json_round_trips_and_reads_back_into_the_plans_steps(tmp_path):
    task = inchworm.load(REACH10)
    steps = task.steps(REACH10_PLAN.splitlines())
    schedule, checked = schedule_plan(task.problem, steps, "caco")
    assert checked.ok and task.schedule(REACH10_PLAN.splitlines()) == schedule
    text = dumps(schedule)
    assert from_json(json.loads(text)) == schedule
    path = tmp_path / "schedule.json"
    path.write_text(text)
    read = read_schedule(path, task.reader())
    assert [[s.label for s in layer] for layer in read.layers] == [[e.action for e in t] for t in schedule.time_steps]
    again, rechecked = validate_schedule(task.problem, read, "caco")
    assert rechecked.ok and again == schedule and dumps(again) == text
    rows = list(csv.DictReader(io.StringIO(to_csv(schedule))))
    assert [int(r["step"]) for r in rows] == [e.step for e in schedule.entries()]
    assert rows[1]["after"] == "4 3 0;4 2 0;4 1 0;4 0 0" and rows[1]["structure"] == "true"


@pytest.mark.slow
def test_validate_accepts_the_schedule_and_refuses_two_dependent_steps_together(reach10_schedule, tmp_path):
    out, _ = reach10_schedule
    done = run_cli("validate", REACH10, out)
    assert done.returncode == 0, done.stderr
    assert "valid schedule, 12 steps in" in done.stdout
    data = json.loads(out.read_text())
    steps = data["time_steps"]
    steps[0]["actions"] += steps.pop(1)["actions"]  # the insertion and the placement of the same robot
    for time, item in enumerate(steps, 1):
        item["time"] = time
    bad = tmp_path / "together.json"
    bad.write_text(json.dumps(data))
    done = run_cli("validate", REACH10, bad)
    assert done.returncode == ExitCode.PLAN_REJECTED and "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1
    assert done.stderr.startswith(f"{bad}: time step 1: step 1 (insert_px ")
    assert "and step 2 (place_right_angle_px_ny " in done.stderr and "not independent" in done.stderr


@pytest.mark.slow
def test_validate_refuses_a_schedule_whose_robot_or_cells_are_wrong(reach10_schedule, tmp_path):
    out, _ = reach10_schedule
    data = json.loads(out.read_text())
    data["time_steps"][3]["actions"][0]["robot"] = "r1"
    bad = tmp_path / "robot.json"
    bad.write_text(json.dumps(data))
    done = run_cli("validate", REACH10, bad)
    assert done.returncode == ExitCode.PLAN_REJECTED
    assert 'time step 4, step 4 (traverse_right_angle' in done.stderr and '"r1"' in done.stderr


@pytest.mark.slow
def test_bad_schedule_input_is_one_line_with_its_position(reach10_schedule, tmp_path):
    out, _ = reach10_schedule
    text = out.read_text()
    broken = tmp_path / "broken.json"
    broken.write_text(text.replace('"time_steps": [', '"time_steps": [,', 1))
    line = next(n for n, row in enumerate(text.splitlines(), 1) if '"time_steps"' in row)
    assert_refused(run_cli("validate", REACH10, broken), f"{broken}:{line}:18", "malformed JSON")
    unknown = tmp_path / "unknown.json"
    unknown.write_text(text.replace("(traverse_py x4 y0", "(traverse_pq x4 y0", 1))
    line = next(n for n, row in enumerate(text.splitlines(), 1) if "(traverse_py x4 y0" in row)
    column = text.splitlines()[line - 1].index("(traverse_py") + 1
    assert_refused(run_cli("validate", REACH10, unknown), f"{unknown}:{line}:{column}", "unknown action 'traverse_pq'")
    line = next(n for n, row in enumerate(text.splitlines(), 1) if '"variant"' in row)
    assert_refused(run_cli("validate", REACH10, out, "--variant", "ncanco"), f"{out}:{line}:15",
                   "the schedule is for variant 'caco', not ncanco: pass --variant caco")


def test_csv_and_stdout(tmp_path):
    plan = tmp_path / "plan.txt"
    plan.write_text(REACH10_PLAN)
    done = run_cli("schedule", REACH10, plan, "--csv", "-o", "-")
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(io.StringIO(done.stdout)))
    assert len(rows) == 12 and rows[0]["robot"] == "r1" and rows[0]["name"].startswith("insert")


@pytest.mark.slow
def test_plan_writes_the_schedule_after_the_simulator_accepts_the_plan(tmp_path):
    done = run_cli("plan", REACH10, "--via", "fdr", "--schedule", "-o", tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "schedule: makespan" in done.stdout and str(tmp_path / "schedule.json") in done.stdout
    checked = run_cli("validate", REACH10, tmp_path / "schedule.json")
    assert checked.returncode == 0, checked.stderr
    data = json.loads((tmp_path / "schedule.json").read_text())
    plan = (tmp_path / "plan.txt").read_text().splitlines()
    assert sorted((a["step"], a["action"]) for t in data["time_steps"] for a in t["actions"]) == \
        list(enumerate(plan, 1))


@pytest.mark.slow
@pytest.mark.browser
def test_viewer_animates_by_time_step_with_the_makespan_in_the_label(reach10_schedule, page10, tmp_path):
    """The page of a schedule has one frame per time step; each shows the plan's state after that time step."""
    out, _ = reach10_schedule
    pages = {"schedule": tmp_path / "schedule.html", "plan": page10}
    done = run_cli("view", REACH10, "--plan", out, "--html", pages["schedule"], "--no-serve", timeout=120)
    assert done.returncode == 0, done.stderr
    data = json.loads(out.read_text())
    makespan = data["makespan"]
    joint = next(t["time"] for t in data["time_steps"] if len(t["actions"]) == 2)
    last_step = data["time_steps"][joint - 1]["actions"][-1]["step"]  # the plan state after that time step
    with Browser(*SIZE) as browser:
        browser.open(pages["schedule"].as_uri())
        assert browser.evaluate("inchworm.ready.then(() => inchworm.steps)") == makespan
        assert browser.evaluate(f"inchworm.seek({joint})") == joint
        title = browser.evaluate("document.title")
        scheduled = colour_pixels(browser.screenshot())
        browser.open(pages["plan"].as_uri())
        browser.evaluate(f"inchworm.ready.then(() => inchworm.seek({last_step}))")
        planned = colour_pixels(browser.screenshot())
    assert f"time step {joint}/{makespan}" in title and f"makespan {makespan}" in title
    assert "2 actions: r2 place_line_py, r3 insert_px" in title
    for colour in ("structure", "transit"):  # the same robots on the same cells (the labels differ)
        assert scheduled[colour] == pytest.approx(planned[colour], rel=0.02, abs=50)
    assert scheduled["transit"] > 2000 and scheduled["structure"] > 4000


def test_the_api_views_a_schedule_object_by_time_step(tmp_path):
    task = inchworm.load(REACH10)
    schedule = task.schedule(REACH10_PLAN.splitlines())
    viewer = task.view(schedule, html=tmp_path / "scene.html")
    viewer.stop()
    page = (tmp_path / "scene.html").read_text()
    assert f"time step 5/{schedule.makespan}  (makespan {schedule.makespan})  2 actions: r2 place_line_py" in page
