"""One semantics: the simulator, the compiled PDDL (grounded by Fast Downward) and the global rules agree."""

from __future__ import annotations

import itertools
import random

import pytest
from inchworm.authoring.differential import compare_with_translator, random_walk
from inchworm.compiler.variants import VARIANTS
from inchworm.dsl.packs import load_actions
from inchworm.model.geometry import Pose
from inchworm.model.grounding import build_schemas, canonical_schemas
from inchworm.planner.assembly.transit import Moves, applies, carrying
from inchworm.simulator import check_global, initial_state
from sites import random_sites
from test_fdr import OCCUPIED_PACK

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


def _every_pose(problem, occupancy):
    """Every pose of the grid whose cells are inside, clear of obstacles and rails, and free of robots."""
    x, y, z = problem.size
    for origin in itertools.product(range(x), range(y), range(z)):
        for axis in range(3):
            pose = Pose(origin, axis)
            if all(not problem.forbidden(c) and c not in occupancy for c in pose.cells()):
                yield pose


# Moves that touch a connector ahead (a transit robot's too): the shipped packs have no occupied cell off the mover.
TOUCHING_PACK = OCCUPIED_PACK + """\
  - name: settle
    description: one step forward, staying as structure against the connector ahead
    employable: [x, y]
    displacement: "+1u"
    axis: "+u"
    supported: "1..4u -1w"
    occupied: "5u"
    becomes: structure
"""


@pytest.mark.parametrize("packs", [("paper",), ("paper", "bridge"), ("paper", "touching.yaml")])
def test_the_planners_flat_lattice_agrees_with_the_simulators_local_rules(packs, make_problem, tmp_path):
    """Every transit move and placement the assembly planner finds on its flat lattice is one that the
    simulator's local_failure accepts, and none it accepts is missed: from every free pose of rooms with
    structure, robots in transit, failed robots and closed apertures."""
    (tmp_path / "touching.yaml").write_text(TOUCHING_PACK)
    specs = load_actions(tuple(str(tmp_path / p) if p.endswith(".yaml") else p for p in packs))
    sites = [make_problem(WORLD)] + list(random_sites(10, 31, specs, tmp_path))
    assert any(site.failed for site in sites) and any(site.transit for site in sites)
    applicable = {"transit": 0, "placements": 0}
    for site in sites:
        moves = Moves.of(site, canonical_schemas(build_schemas(specs)))
        lattice = moves.lattice(site)
        for state in [initial_state(site)] + [s for _, s in random_walk(site, specs, initial_state(site), 6,
                                                                          random.Random(5))]:
            occupancy = state.occupancy()
            codes = lattice.codes(occupancy)
            for pose in _every_pose(site, occupancy):
                for kind, tables, schemas in (("transit", lattice.transit, moves.transit),
                                              ("placements", lattice.placements, moves.placements)):
                    fast = [(s, reached) for _, s, reached in lattice.applicable(codes, [pose], tables)]
                    with carrying(pose, occupancy) as view:
                        slow = [s for s in schemas[pose.axis] if applies(site, moves.at(s, pose.origin), view)]
                    assert [s for s, _ in fast] == slow, (site.path, pose)
                    assert all(reached == moves.at(s, pose.origin).after_pose for s, reached in fast)
                    applicable[kind] += len(slow)
    assert applicable["transit"] >= 200 and applicable["placements"] >= 30, applicable
