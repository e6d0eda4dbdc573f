"""``actions check`` and ``actions test``: findings on packs made for the test, verdicts on real and mutated PDDL."""

from __future__ import annotations

import random
import shutil
import time

import pytest
from conftest import ROOT

from inchworm.authoring.check import check
from inchworm.authoring.pack_test import make_walks, our_verdicts, run_variant, up_verdicts
from inchworm.authoring.room import room_for_tests
from inchworm.authoring.up_verdicts import Judge, up_problem
from inchworm.compiler import pddl
from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.dsl.packs import load_actions
from inchworm.errors import ExitCode
from inchworm.task import Task

PAPER = ROOT / "inchworm" / "actions" / "paper"
PLANT = """
name: plant
description: A rider at the end of a line plants itself upright just past it.
employable: [x, y]
displacement: "+4u -1w"
axis: "+w"
supported: "0..3u -1w"
free: "4..7u"
becomes: structure
"""
LEAP = """
name: leap
description: A rider grips a ledge above it that no action of the pack builds.
employable: [x]
displacement: "+1u"
axis: "+u"
supported: "1..4u -1w, 5u +2w"
becomes: transit
"""
WALK_BACK = """
name: walk_back
description: traverse, written backwards.
employable: [x, y, z]
displacement: "-1u"
axis: "+u"
supported: "-1..2u -1w"
becomes: transit
"""


@pytest.fixture
def lint_pack(tmp_path):
    """insert, place_line and traverse from paper, a dead ``leap`` and a redundant ``walk_back``."""
    pack = tmp_path / "lint"
    pack.mkdir()
    for name in ("insert", "place_line", "traverse"):
        shutil.copy(PAPER / f"{name}.yaml", pack / f"{name}.yaml")
    (pack / "leap.yaml").write_text(LEAP.lstrip())
    (pack / "walk_back.yaml").write_text(WALK_BACK.lstrip())
    return pack


def test_check_finds_the_dead_and_the_redundant_action_with_the_reason(lint_pack, cli):
    started = time.monotonic()
    result = cli("actions", "check", lint_pack)
    assert time.monotonic() - started < 30  # a fresh interpreter on a shared machine; the check itself is timed below
    assert result.returncode == ExitCode.BAD_INPUT, result.stderr
    lines = result.stdout.splitlines()
    errors = [line for line in lines if ": error: " in line]
    dead = (f"{lint_pack}/leap.yaml:1:7: error: action 'leap' can never be applied, not even in the default room: "
            "no action of the packs ever puts a supported connector at +5u +2w where the action fits (frame px)")
    assert errors == [dead]
    redundant = [line for line in lines if ": warning: " in line]
    assert len(redundant) == 1 and redundant[0].startswith(f"{lint_pack}/walk_back.yaml:1:7: warning: action "
                                                           "'walk_back' is redundant: each of its 12 frames behaves "
                                                           "exactly as 'traverse' at ")
    assert "walk_back_px as traverse_nx" in redundant[0]
    assert lines[-1].startswith("checked 5 actions in the default room (") and "1 error, 1 warning" in lines[-1]


def test_a_joint_reason_names_the_grip_that_never_comes(lint_pack):
    """Without place_line the rail (four connectors) is all there is: traverse needs a fifth under its front."""
    (lint_pack / "place_line.yaml").unlink()
    report = check(load_actions((str(lint_pack),)))
    traverse = next(f for f in report.findings if "'traverse'" in f.message and f.severity == "error")
    assert "no build has a supported connector at +4u -1w together with a robot in transit on its start cells 0..3u" in traverse.message


@pytest.mark.parametrize("packs", [("paper",), ("paper", "bridge")])
def test_the_built_in_packs_check_clean_of_errors(packs):
    started = time.monotonic()
    report = check(load_actions(packs))
    assert time.monotonic() - started < 10
    assert report.count("error") == 0 and report.count("warning") == 0, [str(f) for f in report.findings]
    notes = [f.message for f in report.findings]
    assert any("'traverse_right_angle' has no inverse among the transit actions" in n for n in notes)
    assert not any("'traverse' has no inverse" in n for n in notes)  # traverse_nx undoes traverse_px
    assert all(any(f"action '{name}' adds " in n for n in notes) for name in ("insert", "traverse"))


def test_on_a_problem_a_dead_action_is_a_warning_and_operators_are_counted(write_file, tmp_path):
    problem = write_file("flagpole.yaml", """
        grid: [12, 2, 5]
        robots: 3
        apertures:
          - {at: [0, 0, 1], axis: x}
        goal:
          robots:
            - {at: [8, 0, 0], axis: z}
    """)
    plant = write_file("mypack/plant.yaml", PLANT)
    from inchworm.model.problem import load_problem

    report = check(load_actions(("paper", str(plant.parent))), load_problem(problem))
    assert report.count("error") == 0
    vertical = next(f for f in report.findings if "'traverse_vertical'" in f.message)
    assert vertical.severity == "warning" and "supported connector at +5u +3w" in vertical.message
    planted = next(f for f in report.findings if "'plant'" in f.message)
    assert planted.severity == "note" and "adds 9 ground operators (4 lifted, caco)" in planted.message


def test_no_pack_that_draws_a_robot_is_one_error():
    report = check(load_actions(("bridge",)))
    errors = [f for f in report.findings if f.severity == "error"]
    assert len(errors) == 1 and "no action of these packs draws a robot" in errors[0].message


@pytest.fixture(scope="module")
def plant_task(tmp_path_factory):
    pack = tmp_path_factory.mktemp("plant")
    (pack / "plant.yaml").write_text(PLANT)
    specs = load_actions(("paper", str(pack)))
    variant = VARIANTS["caco"]
    return Task(room_for_tests(specs), specs, variant, lifted_actions(specs, variant))


@pytest.mark.slow
def test_the_pddl_read_by_fast_downward_is_the_up_problem_we_build(plant_task):
    """The reading of the PDDL text (Fast Downward's parser) and ``task.to_up()`` have the same actions and init."""
    task = plant_task
    ours = up_problem(pddl.domain_text(task.actions, task.variant), pddl.problem_text(task.problem, task.variant))
    reference = task.to_up()
    assert sorted(a.name for a in ours.actions) == sorted(a.name for a in reference.actions)
    for action in ours.actions:
        other = reference.action(action.name)
        assert [str(p.type) for p in action.parameters] == [str(p.type) for p in other.parameters]
        assert set(map(str, action.preconditions[0].args)) == set(map(str, other.preconditions[0].args)), action.name
        assert set(map(str, action.effects)) == set(map(str, other.effects)), action.name
    assert set(map(str, ours.explicit_initial_values)) == set(map(str, reference.explicit_initial_values))


@pytest.mark.slow
def test_step_by_step_verdicts_are_the_plan_validators(plant_task):
    """The walk-sharing judge and ``SequentialPlanValidator`` itself say the same of every plan of a walk."""
    task = plant_task
    walks = make_walks(task, 6, random.Random(5), per_walk=6)
    texts = pddl.domain_text(task.actions, task.variant), pddl.problem_text(task.problem, task.variant)
    judge = Judge(up_problem(*texts))
    used = {label.strip("()").split()[0] for cut in walks[0].cuts for label in walks[0].plan(cut)}
    stepped = up_verdicts(Judge(up_problem(*texts, used)), walks[0])  # only the plans' actions, as run_variant does
    whole = [judge.validate(walks[0].plan(cut)) for cut in walks[0].cuts]  # the whole domain
    assert [v.failed_step for v in stepped] == [v.failed_step for v in whole]
    assert [v.failed_step for v in stepped] == [v.failed_step for v in our_verdicts(task, walks[0])]
    assert len({v.failed_step is None for v in whole}) == 2 or len({v.failed_step for v in whole}) > 2


@pytest.mark.slow
def test_a_dropped_precondition_is_caught_at_the_first_step_where_the_verdicts_part(plant_task):
    """traverse_px without the support under its new front: unified-planning accepts what the simulator refuses."""
    task = plant_task
    text = pddl.domain_text(task.actions, task.variant)
    dropped = "      (supported ?xp4 ?y0 ?zm1)\n"
    at = text.index(dropped, text.index("(:action traverse_px\n"))
    result = run_variant(task, 200, 0, domain_text=text[:at] + text[at + len(dropped):])
    parting = result.parting
    assert parting is not None
    assert parting.plan[parting.step - 1].startswith("(traverse_px ")
    assert parting.ours.failed_step == parting.step and "holds no supported connector to grip" in parting.ours.reason
    assert parting.theirs.failed_step != parting.step
    lines = parting.lines()
    assert lines[0].startswith("caco: a plan of ") and f"part at step {parting.step} (traverse_px " in lines[0]
    assert lines[2] == "  unified-planning:  accepts the step"
