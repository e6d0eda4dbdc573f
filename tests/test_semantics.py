"""One semantics: the simulator, the compiled PDDL (grounded by Fast Downward) and the global rules agree."""

from __future__ import annotations

import random

import pytest
from inchworm.authoring.differential import compare_with_translator, random_walk
from inchworm.compiler.variants import VARIANTS
from inchworm.simulator import check_global, initial_state

# A rail along x at z=0, a line continuing it, a post on the line and a pillar: every paper
# action (vertical ones included) can apply somewhere.
WORLD = """
grid: [9, 4, 7]
robots: 3
apertures: [{at: [0, 1, 1], axis: x}]
obstacles: [{cells: [[7, 2, 1], [2, 3, 0]]}]
structure:
  - {at: [4, 1, 0], axis: x}
  - {at: [5, 1, 1], axis: z}
goal: {reach: [8, 3, 0]}
"""


def random_states(problem, specs, count: int, seed: int, steps: int = 12):
    """Distinct states met on seeded random walks of applicable actions."""
    rng = random.Random(seed)
    states = [initial_state(problem)]
    while len(states) < count:
        for _, state in random_walk(problem, specs, initial_state(problem), rng.randint(1, steps), rng):
            assert check_global(problem, state) is None
            if state not in states:
                states.append(state)
    return states[:count]


@pytest.mark.slow
@pytest.mark.fd
@pytest.mark.parametrize("variant_name", ["caco", "ncaco", "canco", "ncanco"])
def test_simulator_and_translator_agree_on_random_states(variant_name, make_problem, paper_specs, tmp_path):
    problem = make_problem(WORLD)
    states = random_states(problem, paper_specs, count=8, seed=7 + len(variant_name))
    specs_seen = compare_with_translator(problem, paper_specs, VARIANTS[variant_name], states, tmp_path)
    assert {"insert", "traverse", "traverse_vertical", "place_ceiling", "traverse_horizontal"} <= specs_seen


@pytest.mark.slow
def test_random_plans_never_break_the_global_rules(make_problem, paper_specs):
    """Local preconditions imply the global rules: checked independently after every step."""
    problem = make_problem(WORLD.replace("robots: 3", "robots: 8"))
    rng = random.Random(2024)
    steps_taken = 0
    for _ in range(200):
        for _, state in random_walk(problem, paper_specs, initial_state(problem), 40, rng):
            assert check_global(problem, state) is None
            steps_taken += 1
    assert steps_taken > 2000


def test_global_check_catches_a_disconnected_robot(make_problem):
    from inchworm.simulator import Robot, State

    problem = make_problem(WORLD)
    floating = Robot("r1", ((0, 3, 4), (1, 3, 4), (2, 3, 4), (3, 3, 4)), False)
    state = State(initial_state(problem).robots + (floating,), ())
    assert "not connected" in check_global(problem, state)
