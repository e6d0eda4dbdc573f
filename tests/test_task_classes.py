"""The benchmark's seeded classes of tasks and the floor plan's symmetries (benchmarks/assembly_tasks.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import inchworm

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

from assembly_tasks import (CLASSES, SYMMETRIES, BenchTask, bridge, cube, fresh_tasks,  # noqa: E402
                            symmetric_copies, task_set, transformed, write)

PACKS = ("paper", "bridge")


def _moved(points: np.ndarray, symmetry, size) -> np.ndarray:
    return np.rint(symmetry.points(points, list(size))).astype(int)


@pytest.mark.parametrize("symmetry", SYMMETRIES, ids=lambda s: s.name or "identity")
def test_a_copy_reaches_the_points_its_original_reaches_moved(symmetry, tmp_path):
    """The packs share the floor plan's symmetries: the reach map of a copy is the original's, moved."""
    original = BenchTask("ledge", "test", 9, {"grid": [9, 7, 5], "robots": 6, "apertures": [{"at": [0, 2, 1], "axis": "x"}],
                                             "obstacles": [{"box": {"min": [5, 0, 0], "max": [5, 6, 1]}}],
                                             "goal": {"reach": [7, 5, 0]}})
    copy = transformed(original, symmetry)
    theirs = inchworm.load(write(original, tmp_path / "a"), PACKS).reach_map()
    ours = inchworm.load(write(copy, tmp_path / "b"), PACKS).reach_map()
    expected = {tuple(p) for p in _moved(np.argwhere(theirs.points), symmetry, theirs.size)}
    assert {tuple(p) for p in np.argwhere(ours.points)} == expected
    assert len(ours.poses) == len(theirs.poses)


def test_poses_boxes_and_heightmaps_move_together(tmp_path):
    flipped = transformed(cube(12, 1), SYMMETRIES[7])  # swap, then mirror x and y
    original = inchworm.load(write(cube(12, 1), tmp_path / "a"), PACKS).problem
    moved = inchworm.load(write(flipped, tmp_path / "b"), PACKS).problem
    cells = lambda poses: sorted(c for p in poses for c in p.cells())  # noqa: E731
    want = sorted(tuple(c) for c in _moved(np.array(cells(original.goal.poses)), SYMMETRIES[7], original.size))
    assert cells(moved.goal.poses) == want
    assert moved.anchors == {tuple(c) for c in _moved(np.array(sorted(original.anchors)), SYMMETRIES[7], original.size)}
    wall = transformed(bridge(20, 3), SYMMETRIES[4])  # swap: the wall now runs along x
    assert inchworm.load(write(wall, tmp_path / "c"), PACKS).problem.size == (5, 20, 7)


def test_every_class_draws_tasks_that_load(tmp_path):
    tasks = fresh_tasks(seed=5, per_class=2)
    assert {t.family for t in tasks} == set(CLASSES) and len(tasks) == 2 * len(CLASSES)
    assert len({t.name for t in tasks}) == len(tasks)
    assert fresh_tasks(seed=5, per_class=2)[0].problem == tasks[0].problem, "seeded"
    assert fresh_tasks(seed=6, per_class=2)[0].problem != tasks[0].problem
    for task in tasks:
        loaded = inchworm.load(write(task, tmp_path), task.actions)  # meshes and heightmaps written beside it
        assert loaded.problem.goal.reach or loaded.problem.goal.occupied or loaded.problem.goal.poses, task.name


def test_every_benchmark_task_has_a_symmetric_copy():
    originals = task_set()
    copies = symmetric_copies(originals, seed=3)
    assert len(copies) == len(originals)
    assert all(c.name.startswith(o.name + "-") and c.name != o.name for o, c in zip(originals, copies))


def test_the_generality_benchmark_checks_plans_with_val_and_unified_planning(tmp_path):
    from generality import independent_checks

    path = write(BenchTask("near", "test", 8, {"grid": [8, 4, 4], "robots": 3,
                                                 "apertures": [{"at": [0, 1, 1], "axis": "x"}],
                                                 "goal": {"reach": [6, 1, 0]}}), tmp_path)
    task = inchworm.load(path, PACKS)
    labels = list(task.plan(planner="assembly", time_limit=60).labels)
    assert independent_checks(task, labels) == "ok"
    assert independent_checks(task, labels[1:]) == "VAL rejects it"
