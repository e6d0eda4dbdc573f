"""The assembly planner: plans every validator accepts, in every variant; a pack it has never
seen; as complete as breadth-first search over the full task on small tasks, except in the
documented class (a robot that must wait in transit), where ``auto`` answers with Fast Downward's plan."""

from __future__ import annotations

import random
import re
import subprocess
import textwrap
import time
from pathlib import Path

import pytest
import yaml

import inchworm
from conftest import EXAMPLES
from inchworm.compiler.variants import VARIANTS
from inchworm.errors import ExitCode, InputError, LimitError, NoPlanError
from inchworm.model.geometry import Pose
from inchworm.model.grounding import build_schemas, canonical_schemas
from inchworm.planner.assembly.goals import goals_of
from inchworm.planner.assembly.order import search
from inchworm.planner.assembly.transit import Moves
from relay_task import relay
from test_parsers import VALIDATE
from test_planning import up_validate
from test_reach import EIGHT_HIGH
from unified_planning.engines.results import ValidationResultStatus

PACKS = ("paper", "bridge")


def val_accepts(outdir: Path) -> bool:
    run = subprocess.run([str(VALIDATE), str(outdir / "domain.pddl"), str(outdir / "problem.pddl"),
                          str(outdir / "plan.txt")], capture_output=True, text=True, timeout=300)
    return run.returncode == 0 and "Plan valid" in run.stdout


@pytest.mark.slow
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_cube_in_every_variant(variant, cli, tmp_path):
    result = cli("plan", EXAMPLES / "cube.yaml", "--actions", *PACKS, "--planner", "assembly", "--variant", variant,
                 "-o", tmp_path)
    assert result.returncode == ExitCode.OK, result.stderr
    assert "found by the assembly planner" in result.stdout and "accepted by the simulator" in result.stdout
    assert val_accepts(tmp_path)
    checked = cli("validate", EXAMPLES / "cube.yaml", tmp_path / "plan.txt", "--actions", *PACKS, "--variant", variant)
    assert checked.returncode == ExitCode.OK, checked.stderr


@pytest.mark.slow
def test_bridge_is_valid_for_unified_planning_and_val(cli, tmp_path):
    result = cli("plan", EXAMPLES / "bridge.yaml", "--actions", *PACKS, "--planner", "assembly", "-o", tmp_path)
    assert result.returncode == ExitCode.OK, result.stderr
    assert up_validate(tmp_path) == ValidationResultStatus.VALID
    assert val_accepts(tmp_path)


@pytest.mark.slow
def test_far_cube_over_the_api(tmp_path):
    """A cube whose near face is six cells past the rail: the rail line does not reach it in whole robots."""
    poses = yaml.safe_load((EXAMPLES / "cube.yaml").read_text())["goal"]["robots"]
    for pose in poses:
        pose["at"][0] += 6
    problem = tmp_path / "far.yaml"
    problem.write_text(yaml.safe_dump({"grid": [16, 8, 7], "robots": 24, "apertures": [{"at": [0, 0, 1], "axis": "x"}],
                                       "goal": {"robots": poses}}))
    task = inchworm.load(problem, PACKS)
    result = task.plan(planner="assembly", time_limit=300)
    assert result.planner == "assembly"
    assert task.validate(result).ok
    final = {r.pose for r in result.states[-1].robots}
    assert {Pose(tuple(p["at"]), "xyz".index(p["axis"])) for p in poses} <= final


@pytest.mark.slow
def test_a_pack_it_has_never_seen(tmp_path, cli):
    """Actions written here, with names and geometry of their own: the planner uses them unchanged."""
    pack = tmp_path / "stilts"
    pack.mkdir()
    specs = {
        "enter.yaml": """\
            name: enter
            draws_robot: true
            displacement: "0"
            axis: "+u"
            supported: "0..3u -1w"
            becomes: transit""",
        "stride.yaml": """\
            name: stride
            description: two connectors forward at once
            employable: [x, y]
            displacement: "+2u"
            axis: "+u"
            supported: "2..5u -1w"
            becomes: transit""",
        "lay.yaml": """\
            name: lay
            description: extend a line by one robot
            employable: [x, y]
            displacement: "+4u -1w"
            axis: "+u"
            supported: "0..3u -1w"
            free: "4..7u"
            becomes: structure""",
        "elbow.yaml": """\
            name: elbow
            description: an L corner at the end of a line
            employable: [x, y]
            displacement: "+4u -3v -1w"
            axis: "+v"
            supported: "0..3u -1w"
            free: "4u -3..0v"
            becomes: structure""",
        "pivot.yaml": """\
            name: pivot
            description: turn the corner onto the arm of an L
            employable: [x, y]
            displacement: "+4u -3v"
            axis: "+v"
            supported: "4u -3..0v -1w"
            becomes: transit""",
    }
    for name, text in specs.items():
        (pack / name).write_text(textwrap.dedent(text) + "\n")
    problem = tmp_path / "far.yaml"
    problem.write_text("grid: [20, 12, 3]\nrobots: 12\napertures: [{at: [0, 0, 1], axis: x}]\n"
                       "goal: {reach: [17, 9, 0]}\n")
    result = cli("plan", problem, "--actions", pack, "--planner", "assembly", "-o", tmp_path / "out")
    assert result.returncode == ExitCode.OK, result.stderr
    names = {line.split()[0].strip("(") for line in (tmp_path / "out" / "plan.txt").read_text().splitlines()}
    assert {name.split("_")[0] for name in names} <= {"enter", "stride", "lay", "elbow", "pivot"}
    assert "stride_px" in names and "enter_px" in names, names
    assert val_accepts(tmp_path / "out")


def _tiny(rng: random.Random) -> dict:
    X, Y, Z = rng.choice([5, 6, 7]), rng.choice([3, 4, 5]), rng.choice([3, 4])
    problem: dict = {"grid": [X, Y, Z], "robots": rng.randint(2, 3),
                     "apertures": [{"at": [0, rng.randrange(Y), 1], "axis": "x"}]}
    if rng.random() < 0.4:
        problem["obstacles"] = [{"cells": [[rng.randrange(4, X), rng.randrange(Y), 0]]}]
    kind = rng.choice(["reach", "reach", "occupied", "robots"])
    if kind == "reach":
        problem["goal"] = {"reach": [rng.randrange(2, X), rng.randrange(Y), rng.randrange(2)]}
    elif kind == "occupied":
        problem["goal"] = {"occupied": [[rng.randrange(4, X), rng.randrange(Y), 0]]}
    else:
        problem["goal"] = {"robots": [{"at": [4, rng.randrange(max(1, Y - 3)), 0], "axis": "y"}]}
    return problem


@pytest.mark.slow
@pytest.mark.fd
def test_as_complete_as_breadth_first_search_on_small_tasks(tmp_path):
    """Blind A* over the full task (breadth-first search in unit costs) against the assembly planner."""
    rng = random.Random(20261213)
    solved = 0
    for k in range(16):
        path = tmp_path / f"tiny{k}.yaml"
        path.write_text(yaml.safe_dump(_tiny(rng)))
        try:
            task = inchworm.load(path)
        except InputError:  # a goal pose the generator let reach out of the grid: refused at load
            continue
        try:
            optimal = task.plan(planner="fd", search="astar-blind", time_limit=120)
        except NoPlanError:
            with pytest.raises(NoPlanError):
                task.plan(planner="assembly", time_limit=120)
            continue
        found = task.plan(planner="assembly", time_limit=120)
        assert task.validate(found).ok
        assert found.length <= 2 * optimal.length + 2, (path.read_text(), found.steps, optimal.steps)
        solved += 1
    assert solved >= 6, "the sample must hold solvable tasks"


@pytest.mark.slow
@pytest.mark.fd
def test_the_class_it_cannot_handle(tmp_path, cli):
    """A placement that grips a robot waiting in transit behind the rider: two robots in transit at once."""
    problem, pack = relay(tmp_path)
    alone = cli("plan", problem, "--actions", pack, "--planner", "assembly", "-o", tmp_path / "a")
    assert alone.returncode == ExitCode.NO_PLAN, alone.stdout + alone.stderr
    lines = alone.stderr.strip().splitlines()
    assert len(lines) == 1 and "no plan that delivers one robot at a time" in lines[0], alone.stderr
    assert not (tmp_path / "a" / "plan.txt").exists()
    auto = cli("plan", problem, "--actions", pack, "--planner", "auto", "--search", "astar-blind", "-o", tmp_path / "b")
    assert auto.returncode == ExitCode.OK, auto.stderr
    assert "(auto, " in auto.stdout and "the assembly planner: assembly: no plan that delivers" in auto.stdout
    assert len((tmp_path / "b" / "plan.txt").read_text().splitlines()) == 7


LEFT_OPEN = re.compile(r"^assembly: the time limit struck after (\d+) structures explored \([\d.]+ s\); "
                       r"left open: (\d+) of (\d+) goal parts \(the best structure met (\d+) with (\d+) of the "
                       r"(\d+) robots; the largest used (\d+)\)$")


@pytest.mark.slow
def test_time_limit(tmp_path, cli):
    """One line that says what was left open: the parts the best structure lacks, the robots it and the
    largest structure took."""
    poses = yaml.safe_load((EXAMPLES / "cube.yaml").read_text())["goal"]["robots"]
    problem = tmp_path / "cube.yaml"
    problem.write_text(yaml.safe_dump({"grid": [40, 40, 10], "robots": 200, "apertures": [{"at": [0, 0, 1], "axis": "x"}],
                                       "goal": {"robots": [dict(p, at=[p["at"][0] + 25, p["at"][1] + 25, p["at"][2]])
                                                           for p in poses]}}))
    result = cli("plan", problem, "--actions", *PACKS, "--planner", "assembly", "--time-limit", "2", "-o", tmp_path / "o")
    assert result.returncode == ExitCode.LIMIT, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    found = LEFT_OPEN.match(lines[0])
    assert found, lines[0]
    explored, left, parts, met, used, robots, largest = map(int, found.groups())
    assert explored >= 1 and parts == 12 and left + met == parts and robots == 200 and used <= largest <= robots


def test_time_limit_counts_what_the_structure_already_holds(tmp_path):
    """The cube's bottom square given as structure, the deadline already past: the root is the best
    structure, with 4 of the 12 poses met and no robot delivered."""
    cube = yaml.safe_load((EXAMPLES / "cube.yaml").read_text())
    problem = tmp_path / "half.yaml"
    problem.write_text(yaml.safe_dump(dict(cube, robots=8, structure=cube["goal"]["robots"][:4])))
    task = inchworm.load(problem, PACKS)
    moves = Moves.of(task.problem, canonical_schemas(build_schemas(task.specs)))
    with pytest.raises(LimitError) as failure:
        search(task.problem, moves, goals_of(task.problem, moves), time.monotonic() - 1)
    assert str(failure.value).endswith("left open: 8 of 12 goal parts (the best structure met 4 with 0 of the "
                                       "8 robots; the largest used 0)")


def test_progress_on_a_terminal(tmp_path):
    from test_fd_configs import _on_a_terminal

    code, out, shown = _on_a_terminal(tmp_path, "--planner", "assembly")
    assert code == ExitCode.OK, out + shown
    assert "inchworm: assembly planner" in shown and shown.endswith("\r\x1b[K")
    assert "inchworm:" not in out


BEHIND_A_LOW_WALL = {  # generality seed 27's miss: the paper's cube three cells behind a wall 2 high across the line
    "grid": 24, "robots": 29, "apertures": [{"at": [0, 19, 1], "axis": "x"}],
    "obstacles": [{"box": {"min": [10, 14, 0], "max": [10, 22, 1]}}],
    "goal": {"robots": [{"at": at, "axis": axis} for at, axis in [
        ([13, 20, 0], "x"), ([17, 17, 0], "y"), ([14, 16, 0], "x"), ([13, 16, 0], "y"),
        ([13, 20, 1], "z"), ([17, 20, 1], "z"), ([17, 16, 1], "z"), ([13, 16, 1], "z"),
        ([13, 20, 5], "x"), ([17, 17, 5], "y"), ([14, 16, 5], "x"), ([13, 16, 5], "y")]]},
}


@pytest.mark.slow
def test_a_cube_behind_a_low_wall_lays_its_floor_ring_over_a_scaffold(cli, tmp_path):
    """Each floor robot behind the wall needs a scaffold over it: the focused search along the scaffold chain
    places the first in 349 builds, more than one budget of 150, so with one budget the cube's posts and top ring
    go up on scaffolding and the ring beneath is never laid (the limit, 8 of 12 poses met)."""
    problem = tmp_path / "behind.yaml"
    problem.write_text(yaml.safe_dump(BEHIND_A_LOW_WALL))
    result = cli("plan", problem, "--actions", *PACKS, "--planner", "assembly", "--time-limit", "40", "-o", tmp_path)
    assert result.returncode == ExitCode.OK, result.stdout + result.stderr
    assert "accepted by the simulator" in result.stdout
    assert up_validate(tmp_path) == ValidationResultStatus.VALID
    assert val_accepts(tmp_path)


@pytest.mark.slow
def test_a_reach_target_the_search_misses_is_held_by_the_pose_the_relaxation_places_first(cli, tmp_path):
    """The reach as given reaches the limit (its chain leads over the wall at z = 9, one cell too high for a hung
    post); held by the post the relaxation hangs first, from a beam at z = 8, it plans."""
    problem = tmp_path / "eight-high.yaml"
    problem.write_text(yaml.safe_dump(EIGHT_HIGH))
    result = cli("plan", problem, "--actions", *PACKS, "--planner", "assembly", "--time-limit", "30", "-o", tmp_path)
    assert result.returncode == ExitCode.OK, result.stdout + result.stderr
    assert "the reach target held by a robot at (18,7,4) along z" in result.stdout
    assert "accepted by the simulator" in result.stdout
    assert up_validate(tmp_path) == ValidationResultStatus.VALID
    assert val_accepts(tmp_path)


def test_a_floor_target_takes_the_short_plan_the_beam_priced_in_steps_finds(cli, tmp_path):
    """The build-order searches count robots: at GS 30 their plan delivers 8 robots in 116 steps, walking each down
    a long line. The beam over deliveries, priced in steps, finds 8 robots in 44 (``beam.py``)."""
    problem = tmp_path / "floor.yaml"
    problem.write_text(yaml.safe_dump({"grid": 30, "robots": 30, "apertures": [{"at": [0, 0, 1], "axis": "x"}],
                                       "goal": {"reach": [18, 15, 0]}}))
    result = cli("plan", problem, "--actions", *PACKS, "--planner", "assembly", "--time-limit", "60", "-o", tmp_path)
    assert result.returncode == ExitCode.OK, result.stdout + result.stderr
    steps = int(re.search(r"plan: (\d+) steps", result.stdout).group(1))
    assert steps <= 50, result.stdout
    assert up_validate(tmp_path) == ValidationResultStatus.VALID
    assert val_accepts(tmp_path)


def test_a_plan_wanted_at_once_gets_the_beam_briefly(tmp_path):
    """Without ``improve`` (repair's rest of the build), no search for a shorter plan, but ``BEAM_FIRST_SECONDS`` of
    the beam: the floor target at GS 30 in 44 steps, not the first plan's 116."""
    problem = tmp_path / "floor.yaml"
    problem.write_text(yaml.safe_dump({"grid": 30, "robots": 30, "apertures": [{"at": [0, 0, 1], "axis": "x"}],
                                       "goal": {"reach": [18, 15, 0]}}))
    task = inchworm.load(problem, PACKS)
    result = task.plan(planner="assembly", improve=False, pipeline=False, time_limit=60)
    assert result.length <= 50, result.detail
    assert task.validate(result).ok
