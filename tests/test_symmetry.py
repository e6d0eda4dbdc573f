"""The floor plan's symmetries (inchworm/model/symmetry.py): the assembly planner searches every rotated or
mirrored copy of a task in one canonical frame, so each copy gets the same plan, moved, after the same search;
a pack that breaks a symmetry keeps the planner out of it."""

from __future__ import annotations

import random
import re
import shutil
import sys
from dataclasses import replace

import numpy as np
import pytest

import inchworm
from conftest import ROOT
from inchworm.errors import ExitCode, LimitError, NoPlanError
from inchworm.model.grounding import build_schemas, canonical_schemas
from inchworm.model.problem import load_problem
from inchworm.model.site import site_after, site_text
from inchworm.model.symmetry import IDENTITY, SYMMETRIES, Symmetry, canonical, moved, symmetries_kept
from sites import random_sites
from test_assembly import val_accepts
from test_planning import up_validate
from unified_planning.engines.results import ValidationResultStatus

sys.path.insert(0, str(ROOT / "benchmarks"))
from assembly_tasks import bridge, cube, transformed, write  # noqa: E402

PACKS = ("paper", "bridge")
EXPLORED = re.compile(r"(\d+) structures explored")


def _schemas(task) -> tuple:
    return canonical_schemas(build_schemas(task.specs))


def _plain(problem):
    """A problem with what the file's name and the drawing add left out."""
    return replace(problem, path="")


def _outcome(task) -> tuple:
    """What the assembly planner answers: the plan's length and the structures it explored, or the failure's kind."""
    try:
        result = task.plan(planner="assembly", time_limit=60)
    except (NoPlanError, LimitError) as error:
        return (type(error).__name__, None), None
    assert task.validate(result).ok
    return (len(result.steps), int(EXPLORED.search(result.detail).group(1))), result


def test_an_image_moved_back_is_the_problem_again(tmp_path):
    site = next(random_sites(1, 4, inchworm.load(ROOT / "examples" / "reach10.yaml").specs, tmp_path))
    for symmetry in SYMMETRIES:
        there = moved(site, symmetry)
        back = moved(there, symmetry.inverse)
        assert back.size == site.size and back.obstacles == site.obstacles
        assert {(r.name, r.cells) for r in back.transit} == {(r.name, r.cells) for r in site.transit}
        assert set(back.goal.poses) == set(site.goal.poses) and back.goal.reach == site.goal.reach
        assert {a.pose for a in back.apertures} == {a.pose for a in site.apertures}
        if symmetry != IDENTITY:
            assert there.obstacles != site.obstacles or there.goal != site.goal or there.apertures != site.apertures


@pytest.mark.parametrize("base", [cube(12, 2, "cells"), bridge(20, 5)], ids=["cube", "bridge"])
def test_every_copy_has_one_canonical_frame(base, tmp_path):
    images = []
    for symmetry in SYMMETRIES:
        copy = transformed(base, symmetry)
        task = inchworm.load(write(copy, tmp_path / (symmetry.name or "identity")), PACKS)
        assert len(symmetries_kept(task.problem, _schemas(task))) == 8, "the packs share all eight symmetries"
        images.append(_plain(canonical(task.problem, _schemas(task)).problem))
    assert all(image == images[0] for image in images)


def test_copies_that_differ_only_in_their_obstacles_meet_in_one_frame(tmp_path):
    """Aperture and goal on the line y = 3 of a grid 7 wide: mirror y keeps them, so the obstacles decide."""
    images = []
    for y in (1, 5):
        path = tmp_path / f"block{y}.yaml"
        path.write_text("grid: [10, 7, 3]\nrobots: 3\napertures: [{at: [0, 3, 1], axis: x}]\n"
                        f"obstacles: [{{cells: [[5, {y}, 0]]}}]\ngoal: {{reach: [8, 3, 0]}}\n")
        task = inchworm.load(path, PACKS)
        images.append(canonical(task.problem, _schemas(task)))
    assert images[0].symmetry == IDENTITY and images[1].symmetry == Symmetry(flip_y=True)
    assert _plain(images[0].problem) == _plain(images[1].problem)


@pytest.mark.slow
def test_every_copy_of_a_cube_gets_the_same_plan_after_the_same_search(tmp_path):
    answers = set()
    for symmetry in SYMMETRIES:
        copy = transformed(cube(12, 2, "cells"), symmetry)
        task = inchworm.load(write(copy, tmp_path / (symmetry.name or "identity")), PACKS)
        answer, result = _outcome(task)
        answers.add(answer)
        assert result is not None, copy.name
    assert len(answers) == 1, answers


def _in_transit(result, after: int) -> tuple[int, str]:
    """The first step from ``after`` on that leaves a robot in transit, and that robot."""
    for k in range(after, len(result.steps)):
        moving = [r.name for r in result.states[k].robots if not r.structure]
        if moving:
            return k, moving[0]
    raise AssertionError("no robot in transit")


@pytest.mark.slow
def test_a_site_with_a_failed_robot_and_one_in_transit_plans_alike_in_every_frame(tmp_path):
    """The cube's plan, a robot failed in transit past a third of the way (the first whose failure leaves a
    plan); the new plan, cut where a robot is on its way: that site (failed robot, robot in transit, structure) written out in all eight frames.

    Four robots more than the benchmark's cube has: with none to spare, whether any failure leaves a plan hung on
    which plan the (time-bounded) pipelining pass gave, and the robot count proved every one of them unplannable."""
    bench = cube(12, 2, "cells")
    bench = replace(bench, problem={**bench.problem, "robots": bench.problem["robots"] + 4})
    task = inchworm.load(write(bench, tmp_path / "cube"), PACKS)
    first = task.plan(planner="assembly", time_limit=60)
    k, second = len(first.steps) // 3, None
    while second is None:  # the first robot in transit whose failure leaves a plan
        k, robot = _in_transit(first, k + 1)
        (tmp_path / "failed.yaml").write_text(site_text(site_after(task.problem, first.states[k], failed=[robot])))
        failed = inchworm.load(tmp_path / "failed.yaml", PACKS)
        _, second = _outcome(failed)
    k, _ = _in_transit(second, 1)
    site = site_after(failed.problem, second.states[k])
    assert site.failed and site.transit and site.structure
    answers = {}
    for symmetry in SYMMETRIES:
        path = tmp_path / f"site-{symmetry.name or 'identity'}.yaml"
        path.write_text(site_text(moved(site, symmetry)))
        answers[symmetry.name], result = _outcome(inchworm.load(path, PACKS))
        assert result is not None, symmetry.name
    assert len(set(answers.values())) == 1, answers


@pytest.mark.slow
def test_random_sites_get_one_answer_in_every_frame(tmp_path):
    """Random sites (transit and failed robots, closed apertures): each of eight frames answers alike."""
    specs = inchworm.load(ROOT / "examples" / "reach10.yaml").specs
    for number, site in enumerate(random_sites(6, 11, specs, tmp_path)):
        answers = {}
        for symmetry in SYMMETRIES:
            path = tmp_path / f"site{number}-{symmetry.name or 'identity'}.yaml"
            path.write_text(site_text(moved(site, symmetry)))
            answers[symmetry.name], _ = _outcome(inchworm.load(path, ("paper",)))
        assert len(set(answers.values())) == 1, (number, answers)


def test_a_pack_that_breaks_a_symmetry_keeps_the_planner_out_of_it(tmp_path):
    """Traverse only towards +x: mirrored in x, the robots could not walk, so only mirror y is kept."""
    pack = tmp_path / "oneway"
    shutil.copytree(ROOT / "inchworm" / "actions" / "paper", pack)
    text = (pack / "traverse.yaml").read_text()
    (pack / "traverse.yaml").write_text(text.replace("employable: [x, y, z]", "employable: [+x, y, z]"))
    problem = tmp_path / "corridor.yaml"
    problem.write_text("grid: [10, 6, 3]\nrobots: 3\napertures: [{at: [0, 4, 1], axis: x}]\n"
                       "goal: {reach: [8, 4, 0]}\n")
    task = inchworm.load(problem, (pack,))
    assert symmetries_kept(task.problem, _schemas(task)) == [IDENTITY, Symmetry(flip_y=True)]
    frame = canonical(task.problem, _schemas(task))
    assert frame.symmetry == Symmetry(flip_y=True), "the aperture nearer y = 0 comes first"
    result = task.plan(planner="assembly", time_limit=60)
    assert task.validate(result).ok


def test_a_vertical_aperture_keeps_the_symmetries_that_keep_its_rail(tmp_path):
    problem = tmp_path / "shaft.yaml"
    problem.write_text("grid: [6, 6, 8]\nrobots: 2\napertures: [{at: [2, 3, 0], axis: z}]\ngoal: {reach: [3, 3, 6]}\n")
    task = inchworm.load(problem, PACKS)
    assert symmetries_kept(task.problem, _schemas(task)) == [IDENTITY, Symmetry(flip_y=True)], \
        "its rail lies at -x: a mirror in x or a swap would move it"


@pytest.mark.slow
def test_a_mirrored_bridge_planned_in_the_canonical_frame_is_valid_for_val_and_unified_planning(cli, tmp_path):
    copy = transformed(bridge(20, 5), Symmetry(swap=True, flip_x=True))
    problem = write(copy, tmp_path)
    assert canonical(load_problem(problem), _schemas(inchworm.load(problem, PACKS))).symmetry != IDENTITY
    result = cli("plan", problem, "--actions", *PACKS, "--planner", "assembly", "-o", tmp_path / "out")
    assert result.returncode == ExitCode.OK, result.stderr
    assert val_accepts(tmp_path / "out")
    assert up_validate(tmp_path / "out") == ValidationResultStatus.VALID


def test_the_inverse_undoes_each_symmetry():
    rng = random.Random(3)
    for _ in range(20):
        symmetry = rng.choice(SYMMETRIES)
        cell = (rng.randrange(7), rng.randrange(5), rng.randrange(4))
        there = symmetry.cell(cell, (7, 5, 4))
        assert symmetry.inverse.cell(there, symmetry.size((7, 5, 4))) == cell
        assert tuple(symmetry.points(np.array([cell]), (7, 5, 4))[0]) == there, "one rule, point by point or in bulk"
