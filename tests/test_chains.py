"""The goal as the search reads it (planner/assembly/goals.py): where the scaffold chains' backward search may stop
early, and which placements shut a goal pose for good."""

from __future__ import annotations

import random
import sys
from pathlib import Path

import numpy as np

import inchworm
from inchworm.model.grounding import build_schemas, canonical_schemas, ground
from inchworm.planner.assembly import goals
from inchworm.planner.assembly.transit import Moves
from inchworm.planner.repair import Faults, site_with_faults

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from assembly_tasks import high, write  # noqa: E402


def _chains(task, monkeypatch, slack: int) -> goals.Chains:
    monkeypatch.setattr(goals, "CHAIN_SLACK", slack)
    problem = task.problem
    moves = Moves.of(problem, canonical_schemas(build_schemas(task.specs)))
    return goals.chains_to(problem, moves, goals.goal_parts(problem))


def test_on_a_site_the_chains_stop_near_its_structure_and_keep_every_label(tmp_path, monkeypatch):
    build = high(30, random.Random(7))
    task = inchworm.load(write(build, tmp_path), build.actions)
    result = task.plan(planner="assembly", time_limit=60)
    k = result.length - 5
    moving = [r.name for r in result.states[k].robots if not r.structure]
    site = task.at_site(site_with_faults(task, list(result.steps), k, Faults(fail=tuple(moving[:1])))[0])
    assert site.problem.structure, "the site stands on the structure built"
    full, early = _chains(site, monkeypatch, 10_000), _chains(site, monkeypatch, 3)
    start = [None] + list(site.problem.structure)
    assert early.gap(start) == full.gap(start) <= 2, "the structure reaches the goal: its chain is as long either way"
    assert early.horizon <= early.gap(start) + 4 < full.horizon
    kept, every = early.labelled(), full.labelled()
    assert len(kept) < len(every) / 3
    assert all(every[pose] == depth for pose, depth in kept.items())


def test_one_of_each_keeps_every_value_once():
    rng = np.random.default_rng(3)
    flat = rng.integers(0, 50, size=400)
    picked = flat[goals.one_of_each(flat, np.zeros(50, dtype=np.int64))]
    assert sorted(picked.tolist()) == sorted(set(flat.tolist()))


def test_a_goal_pose_is_shut_exactly_when_every_action_that_ends_there_needs_a_cell_the_structure_holds():
    """The paper's cube: each post shuts the bottom-square robot beneath it, and nothing else shuts anything; the
    arrivals are checked against every ground action of the task, enumerated apart from ``Moves``."""
    task = inchworm.load(ROOT / "examples" / "cube.yaml", ("paper", "bridge"))
    problem = task.problem
    schemas = canonical_schemas(build_schemas(task.specs))
    moves = Moves.of(problem, schemas)
    goal = goals.goals_of(problem, moves)
    every = list(ground(problem, schemas).actions())
    shut = []
    for placed in problem.goal.poses:
        for i, part in enumerate(goal.parts):
            if part.pose is None or part.pose == placed:
                continue
            arriving = [a for a in every if a.after_pose == part.pose]
            assert arriving, f"some action puts a robot at {part.pose}"
            expected = all(set(a.before + a.free + a.after) & set(placed.cells()) for a in arriving)
            assert goal.shut(problem, moves, frozenset([i]), set(), placed) == expected, (placed, part.pose)
            shut += [(placed, part.pose)] if expected else []
    posts = [p for p in problem.goal.poses if p.axis == 2]
    assert sorted(shut) == sorted((post, next(p for p in problem.goal.poses if p.axis != 2 and p.origin[2] == 0
                                              and post.origin[:2] in [c[:2] for c in p.cells()])) for post in posts)



# The cube of twelve poses at GS 40 after step 213 of its plan, with the robot then in transit on the rail (r12)
# failed there: deliveries now reach the cube only over a scaffold that climbs past r12.
CUBE_PAST_A_FAILED_ROBOT = """\
grid: [40, 40, 40]
robots: 50
apertures:
  - {at: [0, 0, 1], axis: x}
structure:
  - {name: r1, at: [4, 0, 0], axis: x}
  - {name: r2, at: [8, 0, 0], axis: x}
  - {name: r3, at: [12, 0, 0], axis: x}
  - {name: r4, at: [16, 0, 0], axis: x}
  - {name: r5, at: [20, 0, 0], axis: x}
  - {name: r6, at: [24, 0, 0], axis: y}
  - {name: r7, at: [25, 0, 0], axis: x}
  - {name: r8, at: [24, 4, 0], axis: x}
  - {name: r9, at: [29, 0, 0], axis: x}
  - {name: r10, at: [28, 1, 0], axis: y}
  - {name: r11, at: [33, 0, 0], axis: y}
failed:
  - {name: r12, at: [17, 0, 1], axis: x}
goal:
  robots:
    - {at: [29, 0, 0], axis: x}
    - {at: [33, 0, 0], axis: y}
    - {at: [30, 4, 0], axis: x}
    - {at: [29, 1, 0], axis: y}
    - {at: [29, 0, 1], axis: z}
    - {at: [33, 0, 1], axis: z}
    - {at: [33, 4, 1], axis: z}
    - {at: [29, 4, 1], axis: z}
    - {at: [29, 0, 5], axis: x}
    - {at: [33, 0, 5], axis: y}
    - {at: [30, 4, 5], axis: x}
    - {at: [29, 1, 5], axis: y}
"""


def test_a_focused_search_never_hands_back_a_build_that_shuts_another_goal_pose(tmp_path):
    """Placed one goal group at a time (``Serial.place``), the top beam, then the post beneath it, then the
    post at its other end: that post, placed the quickest way, would shut the bottom-square robot under it,
    so the search must look further and give no build, or one that leaves every missing goal pose open."""
    from inchworm.model.geometry import Pose
    from inchworm.model.symmetry import canonical
    from inchworm.planner.assembly.builds import root_build
    from inchworm.planner.assembly.order import Clock, Serial, shuts_a_goal_pose

    path = tmp_path / "site.yaml"
    path.write_text(CUBE_PAST_A_FAILED_ROBOT)
    task = inchworm.load(path, ("paper", "bridge"))
    schemas = canonical_schemas(build_schemas(task.specs))
    problem = canonical(task.problem, schemas).problem
    moves = Moves.of(problem, schemas)
    goal = goals.goals_of(problem, moves)
    serial = Serial(problem, moves, goal, Clock(None, None), True)

    def group(origin: tuple[int, int, int], axis: int) -> int:
        return next(g for g, found in enumerate(goal.groups) if goal.parts[found.parts[0]].pose == Pose(origin, axis))

    build = root_build(problem, goal)
    for origin, axis in (((29, 1, 5), 1), ((29, 0, 1), 2)):
        build = serial.place(build, group(origin, axis))
        assert build is not None and not shuts_a_goal_pose(problem, moves, goal, build)
    last = serial.place(build, group((29, 4, 1), 2))
    assert last is None or not shuts_a_goal_pose(problem, moves, goal, last)
