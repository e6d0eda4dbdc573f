"""The bridge and the cube (the paper's Figures 7 and 8): LAMA on CaCo plans them with the
``paper`` and ``bridge`` packs, the simulator accepts the plans, and their final structures
are what the examples promise."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from conftest import EXAMPLES, ROOT, run_cli
from inchworm.compiler.naming import PlanReader
from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.dsl.drawing import draw
from inchworm.dsl.packs import load_actions
from inchworm.model.geometry import Cell, Pose, neighbours
from inchworm.model.problem import Problem, load_problem
from inchworm.simulator import Robot, State, check_global, replay
from inchworm.authoring.differential import compare_with_translator, random_walk

PACKS = ("paper", "bridge")
TIME_LIMIT = "100"  # seconds for Fast Downward; each plan takes 10 to 20 s on 2 cores


def final_state(problem: Problem, plan: Path) -> State:
    """Replay a plan file in the simulator (CaCo, both packs) and return its last state."""
    variant = VARIANTS["caco"]
    steps = PlanReader(variant, lifted_actions(load_actions(PACKS), variant)).read(plan)
    result = replay(problem, steps)
    assert result.ok, f"step {result.failed_step}: {result.reason}"
    return result.states[-1]


def planned(name: str, tmp_path_factory) -> tuple[Problem, State, str]:
    """Run ``inchworm plan`` on an example as a user would; the problem, final state and output."""
    out = tmp_path_factory.mktemp(name)
    example = EXAMPLES / f"{name}.yaml"
    result = run_cli("plan", example, "--planner", "fd", "--actions", *PACKS, "--search", "lama", "--time-limit", TIME_LIMIT,
                     "-o", out, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "accepted by the simulator" in result.stdout
    problem = load_problem(example)
    return problem, final_state(problem, out / "plan.txt"), result.stdout


@pytest.fixture(scope="module")
def bridge(tmp_path_factory):
    return planned("bridge", tmp_path_factory)


@pytest.fixture(scope="module")
def cube(tmp_path_factory):
    return planned("cube", tmp_path_factory)


def component(cells: set[Cell], start: Cell) -> set[Cell]:
    """The cells of ``cells`` reachable from ``start`` through face-adjacent cells."""
    seen, todo = {start}, [start]
    while todo:
        for n in neighbours(todo.pop()):
            if n in cells and n not in seen:
                seen.add(n)
                todo.append(n)
    return seen


@pytest.mark.slow
@pytest.mark.fd
def test_bridge_plan_is_found_and_accepted(bridge):
    problem, state, stdout = bridge
    assert stdout.startswith("plan: ") and "found by lama via fdr" in stdout
    assert any(c in state.occupancy() for c in problem.reach_cells())


@pytest.mark.slow
@pytest.mark.fd
def test_bridge_passes_over_the_wall(bridge):
    problem, state, _ = bridge
    wall = problem.obstacles
    low = min(x for x, _, _ in wall)
    high = max(x for x, _, _ in wall)
    top = max(z for _, _, z in wall)
    ys = {y for _, y, _ in wall}
    assert ys == set(range(problem.size[1])), "the wall spans the whole room"
    cells = set(state.occupancy()) | set(problem.anchors)
    near = next(iter(problem.anchors))
    connected = component(cells, near)
    assert any(x > high for x, _, _ in connected), "the powered structure reaches the far side"
    assert any(low <= x <= high and z > top for x, _, z in connected), "it passes above the wall"
    # every robot connector on the far side is powered through cells above the wall
    assert all(c in connected for c in state.occupancy() if c[0] > high)


@pytest.mark.slow
@pytest.mark.fd
def test_bridge_has_the_standalone_extension(bridge):
    """Robots are four long, so no span along x from a post before the wall ends at the
    target's column (docs/authoring.md); the only way to put a connector there at beam
    height is a robot placed across the span's end (the paper's 'standalone extension'),
    which gives the last rider the cells it hangs from."""
    problem, state, _ = bridge
    target_x = problem.goal.reach[0]
    beam_z = max(z for _, _, z in problem.obstacles) + 1
    extension = [r for r in state.robots if r.structure and any(c[0] == target_x and c[2] == beam_z for c in r.cells)]
    assert extension, "a structure robot reaches past the wall's far face at beam height"
    hanging = [r for r in state.robots if r.structure and r.pose.axis == 2 and r.pose.origin[0] == target_x]
    assert hanging, "a post hangs down the far side to the target"


def frame_cells(low: Cell, high: Cell) -> set[Cell]:
    """The twelve edges of a box: the cells with at least two coordinates on its faces."""
    cells = set()
    for x in range(low[0], high[0] + 1):
        for y in range(low[1], high[1] + 1):
            for z in range(low[2], high[2] + 1):
                on_faces = sum(v in (lo, hi) for v, lo, hi in zip((x, y, z), low, high))
                if on_faces >= 2:
                    cells.add((x, y, z))
    return cells


@pytest.mark.slow
@pytest.mark.fd
def test_cube_plan_is_found_and_accepted(cube):
    problem, state, stdout = cube
    assert "found by lama via fdr" in stdout
    assert {r.pose for r in state.robots} >= set(problem.goal.poses)


@pytest.mark.slow
@pytest.mark.fd
def test_cube_forms_the_frame(cube):
    problem, state, _ = cube
    frame = frame_cells((4, 0, 0), (8, 4, 5))
    assert len(frame) == 48 == 12 * 4
    assert len(state.robots) == 12 and all(r.structure for r in state.robots)
    assert set(state.occupancy()) == frame, "the robots lie exactly on the box's twelve edges"
    axes = sorted(r.pose.axis for r in state.robots)
    assert axes == [0] * 4 + [1] * 4 + [2] * 4, "four robots along each axis, one per edge"


@pytest.mark.slow
@pytest.mark.fd
def test_the_paper_pack_alone_cannot_build_a_post(tmp_path, write_file, cli):
    """Why the bridge pack exists: nothing in ``paper`` turns a rider into a vertical robot."""
    problem = write_file("post.yaml", """
        grid: [9, 1, 6]
        robots: 3
        apertures: [{at: [0, 0, 1], axis: x}]
        goal: {robots: [{at: [7, 0, 1], axis: z}]}
    """)
    alone = cli("plan", problem, "--planner", "fd", "--time-limit", "60", "-o", tmp_path / "a")
    assert alone.returncode == 1, alone.stdout + alone.stderr
    both = cli("plan", problem, "--planner", "fd", "--actions", *PACKS, "--time-limit", "60", "-o", tmp_path / "b")
    assert both.returncode == 0, both.stderr


def test_authoring_doc_draws_every_bridge_action():
    text = (ROOT / "docs" / "authoring.md").read_text()
    for spec in load_actions(("bridge",)):
        assert draw(spec) in text, f"docs/authoring.md lacks the drawing of {spec.name} (inchworm actions draw)"


# A rail along x and nothing else; the states below place a post on the rail's end, a
# climber beside it, a beam across its top and a rider on the beam, so that every bridge
# action applies somewhere.
SMALL = """
grid: [5, 5, 7]
robots: 4
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [3, 4, 0]}
"""


def bridge_states(problem: Problem) -> list[State]:
    """Hand-placed states where each bridge action can apply (r1 in transit, s* structure)."""
    post = Robot("s1", Pose((3, 0, 1), 2).cells(), True)
    beam = Robot("s2", Pose((3, 0, 5), 1).cells(), True)
    climber = Robot("r1", Pose((2, 0, 1), 2).cells(), False)
    climber_down = Robot("r1", tuple(reversed(climber.cells)), False)  # connector 1 on top
    on_rail = Robot("r1", Pose((0, 0, 1), 0).cells(), False)
    on_beam = Robot("r1", Pose((3, 0, 6), 1).cells(), False)
    outside = ("r2", "r3", "r4")
    states = [State((on_rail,), outside), State((post, climber), outside), State((post, climber_down), outside),
              State((post, beam, climber), outside), State((post, beam, on_beam), outside)]
    assert all(check_global(problem, s) is None for s in states)
    return states


@pytest.mark.slow
@pytest.mark.fd
@pytest.mark.parametrize("variant_name", ["caco", "ncaco"])
def test_bridge_actions_agree_with_the_translator(variant_name, make_problem, tmp_path):
    """What the simulator lets apply is what Fast Downward grounds, with the same successors."""
    problem = make_problem(SMALL)
    seen = compare_with_translator(problem, load_actions(PACKS), VARIANTS[variant_name], bridge_states(problem), tmp_path)
    assert {"place_post", "place_beam", "mount", "hang"} <= seen


def test_random_plans_with_the_bridge_pack_never_break_the_global_rules(make_problem):
    """Local preconditions imply the global rules for the bridge actions too."""
    problem = make_problem(SMALL)
    specs = load_actions(PACKS)
    rng = random.Random(6)
    taken: dict[str, int] = {}
    for start in bridge_states(problem):
        for _ in range(30):
            for step, state in random_walk(problem, specs, start, 25, rng):
                assert check_global(problem, state) is None, step.label
                taken[step.action.schema.spec] = taken.get(step.action.schema.spec, 0) + 1
    assert all(taken.get(name, 0) > 0 for name in ("place_post", "place_beam", "mount", "hang")), taken
