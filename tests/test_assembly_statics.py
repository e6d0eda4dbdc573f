"""``statics=True``: the assembly planner keeps every state of its plans within the frame's capacity
(docs/assembly.md, "Statics"); plans that break are refused, and a goal that cannot stand is said to."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import inchworm
from conftest import ROOT
from inchworm.errors import NoPlanError
from inchworm.planner.assembly import plan_assembly
from inchworm.planner.base import PlanOptions
from inchworm.planner.capacity import breaks, goal_overload

sys.path.insert(0, str(ROOT / "benchmarks"))
from assembly_tasks import bridge, cube, write  # noqa: E402

PACKS = ["paper", "bridge"]
CANTILEVER = """\
grid: [8, 5, 6]
robots: 5
apertures:
  - {at: [0, 0, 1], axis: x}
goal:
  reach: [6, 3, 5]
physics: {moment_capacity: 2}
"""
FLOATING_BEAM = """\
grid: [9, 4, 7]
robots: 4
apertures:
  - {at: [0, 0, 1], axis: x}
goal:
  robots:
    - {at: [4, 0, 5], axis: y}
physics: {moment_capacity: 2}
"""


def load(tmp_path: Path, text: str) -> inchworm.Task:
    path = tmp_path / "problem.yaml"
    path.write_text(text)
    return inchworm.load(path, actions=PACKS)


def within(task: inchworm.Task, result: inchworm.PlanResult) -> None:
    """The plan is valid and every state it passes through stands."""
    assert task.validate(result).ok
    report = task.statics(result)
    assert report.ok, report.reason()
    assert report.peak <= 1.0


@pytest.mark.slow
def test_a_cantilever_that_breaks_today_stands_with_statics(tmp_path):
    task = load(tmp_path, CANTILEVER)
    today = task.plan(planner="assembly", time_limit=60)
    report = task.statics(today)
    assert not report.ok and "moment capacity" in report.reason()
    assert breaks(task, today.steps, "the assembly planner").startswith("no plan within capacity: ")
    within(task, task.plan(planner="assembly", time_limit=60, statics=True))


@pytest.mark.slow
def test_the_bridge_over_a_3_high_wall_stands_with_statics(tmp_path):
    bench = bridge(20, 3)
    task = inchworm.load(write(bench, tmp_path), actions=list(bench.actions))
    assert not task.statics(task.plan(planner="assembly", time_limit=60)).ok
    within(task, task.plan(planner="assembly", time_limit=120, statics=True))


@pytest.mark.slow
def test_the_cube_stands_with_statics(tmp_path):
    bench = cube(10, 0)
    task = inchworm.load(write(bench, tmp_path), actions=list(bench.actions))
    within(task, task.plan(planner="assembly", time_limit=120, statics=True))


def test_a_goal_that_cannot_stand_is_refused_naming_the_connector(tmp_path):
    text = write(cube(10, 0), tmp_path).read_text() + "physics: {moment_capacity: 0.5}\n"
    task = load(tmp_path, text)
    reason = goal_overload(task)
    assert reason is not None and "connector (" in reason and "goal robot" in reason
    with pytest.raises(NoPlanError, match="no plan within capacity: the goal structure alone"):
        task.plan(planner="assembly", time_limit=60, statics=True)


def test_a_search_exhausted_within_capacity_says_why(tmp_path):
    task = load(tmp_path, FLOATING_BEAM)
    assert goal_overload(task) is None  # the beam alone is held by nothing: only scaffold could carry it
    with pytest.raises(NoPlanError, match=r"no plan within capacity .* refused as over capacity; the first, "
                                          r"delivery \d+: (riding at .*: )?connector \("):
        plan_assembly(task, PlanOptions(planner="assembly", statics=True, time_limit=60))


def test_statics_is_off_by_default():
    assert PlanOptions().statics is False
