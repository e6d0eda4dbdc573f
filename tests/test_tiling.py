"""Occupied goal cells tiled by robot poses (planner/assembly/tiling.py), and the plans planned through them."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import inchworm
from inchworm.model.geometry import Pose
from inchworm.planner.assembly.tiling import cover, covered, tile, tiled

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

from assembly_tasks import SYMMETRIES, cube, transformed, write  # noqa: E402
from test_assembly import val_accepts
from test_planning import up_validate
from unified_planning.engines.results import ValidationResultStatus

PACKS = ("paper", "bridge")


def _cells(poses: list[Pose]) -> list[tuple[int, int, int]]:
    return [c for p in poses for c in p.cells()]


def test_the_cube_by_cells_tiles_exactly_under_every_symmetry():
    for symmetry in SYMMETRIES:
        task = transformed(cube(12, 2, "cells"), symmetry)
        cells = frozenset(tuple(c) for c in task.problem["goal"]["occupied"])
        poses, left = tile(cells)
        assert not left and len(poses) == 12, symmetry
        assert sorted(_cells(poses)) == sorted(cells)  # every cell once: no overlap, nothing outside


def test_cells_no_run_of_four_covers_are_left_as_cells():
    row = frozenset((x, 0, 0) for x in range(5)) | {(0, 1, 0), (9, 9, 0)}
    poses, left = tile(row)
    assert len(poses) == 1 and len(left) == 3
    assert set(_cells(poses)) | left == row and set(_cells(poses)).isdisjoint(left)
    assert tile(frozenset({(0, 0, 0), (1, 0, 0)})) == ([], frozenset({(0, 0, 0), (1, 0, 0)}))


def test_the_search_backtracks_to_an_exact_tiling():
    """Run along x from the corner first leaves four cells; the exact tiling takes the column first."""
    ell = frozenset({(x, 0, 0) for x in range(5)} | {(0, y, 0) for y in range(1, 4)})
    poses, left = tile(ell)
    assert not left and sorted(_cells(poses)) == sorted(ell)


def test_a_large_goal_tiles_without_recursion():
    """A plate of 20,000 cells (issue: 2,000 cells overflowed the recursive search's stack)."""
    plate = frozenset((x, 0, z) for x in range(1000) for z in range(20))
    poses, left = tile(plate)
    assert not left and len(poses) == 5000 and len(set(_cells(poses))) == len(plate)


def test_cells_under_a_goal_pose_are_not_tiled_again(tmp_path):
    path = tmp_path / "both.yaml"
    path.write_text("grid: [12, 6, 4]\nrobots: 6\napertures: [{at: [0, 0, 1], axis: x}]\n"
                    "goal: {robots: [{at: [5, 2, 0], axis: x}],\n"
                    "       occupied: [[5, 2, 0], [6, 2, 0], [7, 2, 0], [8, 2, 0],\n"
                    "                  [5, 3, 0], [6, 3, 0], [7, 3, 0], [8, 3, 0]]}\n")
    guided = tiled(inchworm.load(path, PACKS).problem)
    assert guided is not None and not guided.goal.occupied
    assert set(guided.goal.poses) == {Pose((5, 2, 0), 0), Pose((5, 3, 0), 0)}


def test_a_tiling_that_leaves_cells_over_is_not_used(tmp_path):
    """A letter's strokes may tile into poses and cells left over. The tiled goal then fixes poses no rider may
    reach: on 11 mesh goals of seeds 13-17 and 101 every such search failed where the goal as given planned
    (docs/assembly.md). So the cells are planned as given, and the plan line says nothing of a tiling."""
    path = tmp_path / "ell.yaml"
    ell = [[x, 2, 0] for x in range(5, 10)] + [[5, 3, 0], [5, 4, 0]]  # an L of 5 and 3 cells on the floor
    path.write_text("grid: [12, 8, 4]\nrobots: 6\napertures: [{at: [0, 0, 1], axis: x}]\n"
                    f"goal: {{occupied: {ell}}}\n")
    task = inchworm.load(path, PACKS)
    assert tile(frozenset(tuple(c) for c in ell))[0]  # poses can be cut from it, with cells left over
    assert tiled(task.problem) is None
    result = task.plan(planner="assembly", time_limit=60)
    assert "tiled" not in result.detail and task.validate(result).ok
    with_pose = path.parent / "with-pose.yaml"  # the goal's own pose holds the cells no run could
    with_pose.write_text(path.read_text().replace("goal: {", "goal: {robots: [{at: [5, 2, 0], axis: y}], "))
    assert tiled(inchworm.load(with_pose, PACKS).problem) is not None


def test_the_tiled_problem_keeps_what_the_goal_asks(tmp_path):
    task = inchworm.load(write(cube(12, 2, "cells"), tmp_path), PACKS)
    guided = tiled(task.problem)
    assert guided is not None and not guided.goal.occupied and len(guided.goal.poses) == 12
    assert set(_cells(list(guided.goal.poses))) == set(task.problem.goal.occupied)
    assert guided.goal.reach == task.problem.goal.reach and guided.obstacles == task.problem.obstacles


@pytest.mark.slow
def test_a_cube_by_cells_is_planned_through_its_tiling(tmp_path):
    task = inchworm.load(write(transformed(cube(12, 2, "cells"), SYMMETRIES[5]), tmp_path), PACKS)
    result = task.plan(planner="assembly", time_limit=120)
    assert "the goal's cells tiled by 12 poses" in result.detail
    assert task.validate(result).ok
    held = {c for r in result.states[-1].robots for c in r.cells}
    assert set(task.problem.goal.occupied) <= held


@pytest.mark.parametrize("second", ["nearest", "chain"])
def test_a_pose_off_the_apertures_line_is_placed_by_a_second_focused_pass(second, tmp_path, monkeypatch):
    """The distance field reads one cell from the rider's place after two robots of line, whichever way the line
    ends; the focused search (ties to fewer steps) stalls there. Its second pass, ties to the robot placed nearest
    the pose, places it; so does the third, which follows the pose's own scaffold chain (run here with the second
    pass made the first again)."""
    from inchworm.model.grounding import build_schemas, canonical_schemas
    from inchworm.planner.assembly import order
    from inchworm.planner.assembly.builds import root_build
    from inchworm.planner.assembly.goals import goals_of
    from inchworm.planner.assembly.order import SUBGOAL_BUDGET, Clock, Serial
    from inchworm.planner.assembly.transit import Moves

    if second == "chain":
        monkeypatch.setattr(order, "nearest", lambda goals, group=None: order.fewest_steps)
    path = tmp_path / "aside.yaml"
    path.write_text("grid: 21\nrobots: 12\napertures: [{at: [0, 17, 1], axis: y}]\n"
                    "goal: {robots: [{at: [13, 11, 0], axis: y}]}\n")
    task = inchworm.load(path, PACKS)
    problem = task.problem
    moves = Moves.of(problem, canonical_schemas(build_schemas(task.specs)))
    goals = goals_of(problem, moves)
    clock = Clock(None, None, len(goals.parts), problem.robots)
    found = Serial(problem, moves, goals, clock, True).place(root_build(problem, goals), 0)
    assert found is not None and not found.missing
    assert Pose((13, 11, 0), 1) in {r.pose for r in found.robots}
    assert SUBGOAL_BUDGET < clock.explored, "the first pass did not place it"
    if second == "chain":
        assert clock.explored <= 3 * SUBGOAL_BUDGET + 3
        assert 0 in goals.by_group, "the third pass ran, with the pose's own chains"
    else:
        assert clock.explored <= 2 * SUBGOAL_BUDGET + 2
        assert 0 not in goals.by_group, "the second pass placed it"


def test_a_tiling_with_a_pose_no_scaffold_chain_reaches_is_not_tried(tmp_path):
    """A wall of 4 by 4 cells tiles into four bars stacked in its plane; nothing carries the placement of a bar
    on a bar there, so the tiled goal cannot be built and the cells are planned as given (a wall at GS 21 of seed
    23 spent 30 s in the tiled search, then planned as given in 1 s)."""
    from inchworm.model.grounding import build_schemas, canonical_schemas
    from inchworm.planner.assembly.goals import goals_of
    from inchworm.planner.assembly.transit import Moves

    path = tmp_path / "wall.yaml"
    wall = [[x, 4, z] for x in range(5, 9) for z in range(4)]
    path.write_text("grid: [12, 8, 8]\nrobots: 16\napertures: [{at: [0, 0, 1], axis: x}]\n"
                    f"goal: {{occupied: {wall}}}\n")
    task = inchworm.load(path, PACKS)
    guided = tiled(task.problem)
    assert guided is not None and {p.axis for p in guided.goal.poses} == {0}  # four bars along x, stacked
    moves = Moves.of(guided, canonical_schemas(build_schemas(task.specs)))
    goals = goals_of(guided, moves)
    stacked = sorted(goals.parts[goals.groups[g].parts[0]].pose.origin[2] for g in goals.unchained(guided, moves))
    assert stacked == [1, 2, 3]  # the bar on the floor has its chain, the three above it none
    result = task.plan(planner="assembly", time_limit=60)
    assert "tiled by 4 poses, no plan" not in result.detail and task.validate(result).ok
    cube_task = inchworm.load(write(cube(12, 2, "cells"), tmp_path), PACKS)
    cube_goal = tiled(cube_task.problem)
    cube_moves = Moves.of(cube_goal, canonical_schemas(build_schemas(cube_task.specs)))
    assert goals_of(cube_goal, cube_moves).unchained(cube_goal, cube_moves) == []


def test_a_cover_may_stick_out_of_the_goal_where_it_fits():
    row = frozenset((x, 0, 0) for x in range(6))  # six cells: no exact tiling by runs of four
    inside = lambda limit: lambda pose: all(0 <= c[0] < limit and 0 <= c[1] < 4 and c[2] == 0 for c in pose.cells())
    poses = cover(row, inside(8), lambda pose: 0)
    assert poses is not None and row <= set(_cells(poses)) and len(set(_cells(poses))) == 4 * len(poses)
    assert set(_cells(poses)) - row  # a pose sticks out
    narrow = cover(row, inside(6), lambda pose: 0)  # no room past x = 5: the last cells are held across the row
    assert narrow is not None and row <= set(_cells(narrow)) and all(c[0] < 6 for c in _cells(narrow))
    assert any(p.axis == 1 for p in narrow)
    assert cover(row, inside(8), lambda pose: None) is None  # no pose has a chain
    shortest = cover(row, inside(8), lambda pose: 1 if pose.axis == 0 else 0)
    assert shortest is not None and all(p.axis == 1 for p in shortest)  # the shortest chains first
    plate = frozenset((x, 0, z) for x in range(1001) for z in range(20))  # 20,020 cells: no exact tiling
    assert cover(plate, lambda pose: True, lambda pose: 0, deadline=0.0) is None  # gives up at its deadline


def _wall(tmp_path):
    path = tmp_path / "wall.yaml"
    wall = [[x, 4, z] for x in range(5, 12) for z in range(4)]  # 7 by 4 cells, standing across y
    path.write_text("grid: [16, 10, 8]\nrobots: 30\napertures: [{at: [0, 0, 1], axis: x}]\n"
                    f"goal: {{occupied: {wall}}}\n")
    return path, {tuple(c) for c in wall}


def test_a_walls_cover_holds_it_by_poses_each_with_a_scaffold_chain(tmp_path):
    from inchworm.model.grounding import build_schemas, canonical_schemas
    from inchworm.planner.assembly.goals import pose_chain
    from inchworm.planner.assembly.transit import Moves

    path, wall = _wall(tmp_path)
    task = inchworm.load(path, PACKS)
    moves = Moves.of(task.problem, canonical_schemas(build_schemas(task.specs)))
    held = covered(task.problem, lambda pose: pose_chain(task.problem, moves, pose))
    assert held is not None and not held.goal.occupied
    cells = _cells(list(held.goal.poses))
    assert len(cells) == len(set(cells)) and wall <= set(cells) and set(cells) - wall
    assert all(pose_chain(task.problem, moves, pose) is not None for pose in held.goal.poses)
    assert all(not task.problem.forbidden(c) for c in cells)


@pytest.mark.slow
def test_a_wall_is_planned_through_its_cover(tmp_path, monkeypatch):
    """With no time for the goal as given first, the wall is planned through its cover; the plan holds every
    cell of the wall, and VAL and unified-planning accept it."""
    from inchworm.planner import assembly

    monkeypatch.setattr(assembly, "GIVEN_FIRST_SHARE", 0.0)
    path, wall = _wall(tmp_path)
    task = inchworm.load(path, PACKS)
    result = task.plan(planner="assembly", time_limit=120)
    assert "the goal's cells covered by" in result.detail
    assert task.validate(result).ok
    assert wall <= {c for r in result.states[-1].robots for c in r.cells}
    task.write_pddl(tmp_path)
    (tmp_path / "plan.txt").write_text("".join(label + "\n" for label in result.labels))
    assert val_accepts(tmp_path)
    assert up_validate(tmp_path) == ValidationResultStatus.VALID
