"""The build-order search's open list (planner/assembly/frontier.py): greedy, and type-based exploration on a
plateau."""

from __future__ import annotations

import re
from dataclasses import dataclass

import pytest

import inchworm
from inchworm.planner.assembly.frontier import STALL, Frontier

# Repair sites from benchmarks/repair.py (seed 19) on which greedy order alone explored thousands of structures
# on one estimate's plateau and struck the 30 s limit.
POST_BY_THE_LINE = """\
# A high target; a placement failed, so a post stands dead beside the top of aperture 1's line.
grid: [30, 30, 30]
robots: 26
apertures: [{at: [0, 0, 1], axis: x}, {at: [0, 29, 1], axis: x}]
structure:
  - {name: r1, at: [4, 0, 0], axis: x}
  - {name: r2, at: [8, 0, 0], axis: x}
  - {name: r3, at: [11, 0, 1], axis: z}
failed: [{name: r4, at: [10, 0, 1], axis: z}]
goal: {reach: [11, 12, 28]}
"""

ON_THE_BEAM = """\
# A bridge over a wall 5 high; a placement failed, so a robot lies dead on the beam every rider crosses.
grid: [20, 5, 8]
robots: 14
apertures: [{at: [0, 0, 1], axis: x}, {at: [0, 4, 1], axis: x}]
obstacles: [{box: {min: [10, 0, 0], max: [12, 4, 4]}}]
structure:
  - {name: r1, at: [4, 4, 0], axis: x}
  - {name: r2, at: [7, 4, 1], axis: z}
  - {name: r3, at: [7, 1, 5], axis: y}
  - {name: r4, at: [7, 0, 5], axis: x}
  - {name: r5, at: [11, 0, 5], axis: y}
failed: [{name: r6, at: [8, 0, 6], axis: x}]
goal: {reach: [13, 4, 0]}
"""


@dataclass(frozen=True)
class Node:
    delivered: int
    name: str


def _frontier() -> Frontier:
    return Frontier(lambda node: (0,))


def test_greedy_takes_the_lowest_estimate_first_and_ties_by_rank():
    frontier = Frontier(lambda node: (len(node.name),))
    for value, name in ((2.0, "b"), (1.0, "long"), (1.0, "a"), (3.0, "c")):
        frontier.push(value, Node(1, name))
    taken = [frontier.pop() for _ in range(4)]
    assert [entry.build.name for entry, _ in taken] == ["a", "long", "b", "c"]
    assert not any(explored for _, explored in taken)
    assert frontier.pop() is not None, "the buckets still hold the builds (the search skips those it expanded)"


def test_a_build_queued_again_goes_to_greedy_alone():
    frontier = _frontier()
    node = Node(2, "n")
    frontier.push(1.0, node)
    frontier.pop()
    frontier.requeue(3.0, node, exact=True)
    assert sum(len(bucket) for bucket in frontier.types.values()) == 1, "its bucket entry is the first one"
    entry, explored = frontier.pop()
    assert (entry.value, entry.exact, explored) == (3.0, True, False)


def test_after_a_stall_every_other_build_is_drawn_by_type_until_the_estimate_falls():
    frontier = _frontier()
    for k in range(200):
        frontier.push(5.0 if k % 2 else 6.0, Node(k % 7, str(k)))
    for _ in range(STALL + 1):  # the first sets the best estimate, each later one stalls
        entry, explored = frontier.pop()
        assert not explored
        frontier.expanded(entry.value, explored)
    kinds = []
    for _ in range(10):
        entry, explored = frontier.pop()
        kinds.append(explored)
        frontier.expanded(entry.value, explored)
    assert kinds == [True, False] * 5 or kinds == [False, True] * 5
    frontier.expanded(1.0, False)
    assert not any(frontier.pop()[1] for _ in range(10)), "a lower estimate puts greedy back in charge"


def test_exploration_is_seeded_and_can_be_turned_off():
    def draws(explore: bool) -> list[str]:
        frontier = Frontier(lambda node: (0,), explore)
        for k in range(300):
            frontier.push(float(k % 3), Node(k % 5, str(k)))
        frontier.stalled = STALL
        return [frontier.pop()[0].build.name for _ in range(40)]

    assert draws(True) == draws(True)
    assert draws(False) == [str(k) for k in range(0, 120, 3)], "without exploration: greedy order alone"
    assert draws(True) != draws(False)


def _explored(detail: str) -> int:
    return int(re.search(r"(\d+) structures explored", detail).group(1))


@pytest.mark.parametrize("site, most", [(POST_BY_THE_LINE, 1000), (ON_THE_BEAM, 4000)],
                         ids=["post-by-the-line", "on-the-beam"])
def test_a_plateau_behind_a_failed_robot_is_left_for_a_second_route(site, most, tmp_path):
    """Before exploration and the nearest-first tie, greedy order explored more than 2,000 structures on each
    without a plan; on the beam site, in the canonical frame (model/symmetry.py), greedy order alone still
    explores 5,649 in 60 s without one, and with exploration plans after 3,383."""
    path = tmp_path / "site.yaml"
    path.write_text(site)
    task = inchworm.load(path, ("paper", "bridge"))
    result = task.plan(planner="assembly", time_limit=120)
    assert task.validate(result.steps).ok
    assert _explored(result.detail) < most
