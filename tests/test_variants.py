"""The four variants come from one pack and describe the same physical world."""

from __future__ import annotations

from collections import deque

import pytest

from conftest import EXAMPLES
from inchworm.compiler.naming import PlanReader, variant_steps
from inchworm.compiler.stats import fact_bits, paper_state_bits, pose_count
from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.model.grounding import ground
from inchworm.model.problem import load_problem
from inchworm.simulator import apply, goal_reached, initial_state, physical_key, replay

WORLDS = {
    # a post and a line placed at the start: the vertical actions come into play
    "post": """
grid: [9, 5, 7]
robots: 3
apertures: [{at: [0, 0, 1], axis: x}]
structure:
  - {at: [4, 0, 0], axis: x}
  - {at: [5, 0, 1], axis: z}
goal: {reach: [8, 3, 0]}
""",
    # an empty floor: lines and corners
    "floor": """
grid: [8, 6, 3]
robots: 3
apertures: [{at: [0, 1, 1], axis: x}]
goal: {reach: [7, 5, 0]}
""",
}


def variant_key(state, variant):
    """What the variant's planning state distinguishes: identities, and which end is connector 1."""
    if variant.countable and variant.canonical:
        return physical_key(state)
    robots = []
    for robot in state.robots:
        cells = robot.cells if not variant.canonical else frozenset(robot.cells)
        robots.append((robot.name if not variant.countable else "", cells, robot.structure))
    outside = state.outside if not variant.countable else len(state.outside)
    return (frozenset(robots), outside)


def reachable(problem, specs, variant):
    actions = lifted_actions(specs, variant)
    grounding = ground(problem, tuple(dict.fromkeys(a.schema for a in actions)))
    start = initial_state(problem)
    seen = {variant_key(start, variant): start}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        for step in variant_steps(actions, variant, grounding, state):
            after = apply(problem, state, step)
            key = variant_key(after, variant)
            if key not in seen:
                seen[key] = after
                queue.append(after)
    return seen


@pytest.mark.parametrize("world, configurations_at_least, symmetric_states", [("post", 10, 27), ("floor", 60, 61)])
def test_all_variants_reach_the_same_configurations(world, configurations_at_least, symmetric_states,
                                                     make_problem, paper_specs):
    problem = make_problem(WORLDS[world])
    spaces = {name: reachable(problem, paper_specs, v) for name, v in VARIANTS.items()}
    configurations = {name: {physical_key(s) for s in space.values()} for name, space in spaces.items()}
    assert len(configurations["caco"]) >= configurations_at_least
    for name in ("ncaco", "canco", "ncanco"):
        assert configurations[name] == configurations["caco"], name
    # breadth-first search: canonical countable states are exactly the configurations, the other
    # representations pay for symmetric ends and for identities, as the paper argues
    sizes = {name: len(space) for name, space in spaces.items()}
    assert sizes["caco"] == len(configurations["caco"])
    assert sizes["ncaco"] == symmetric_states
    assert sizes["caco"] < sizes["canco"] <= sizes["ncanco"]


@pytest.mark.slow
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_plans_of_every_variant_replay_to_the_goal(variant, cli, tmp_path):
    example = EXAMPLES / "reach10.yaml"
    result = cli("plan", example, "--variant", variant, "--time-limit", "300", "-o", tmp_path)
    assert result.returncode == 0, result.stderr
    problem = load_problem(example)
    from inchworm.dsl.packs import load_actions

    reader = PlanReader(VARIANTS[variant], lifted_actions(load_actions(("paper",)), VARIANTS[variant]))
    outcome = replay(problem, reader.read(tmp_path / "plan.txt"))
    assert outcome.ok and goal_reached(problem, outcome.states[-1])
    assert cli("validate", example, tmp_path / "plan.txt", "--variant", variant).returncode == 0


@pytest.mark.slow
def test_a_plan_of_one_variant_is_not_read_as_another(cli, tmp_path):
    example = EXAMPLES / "reach6.yaml"
    assert cli("plan", example, "-o", tmp_path).returncode == 0
    result = cli("validate", example, tmp_path / "plan.txt", "--variant", "canco")
    assert result.returncode == 2 and "takes" in result.stderr


@pytest.mark.parametrize("gs", [4, 5, 8, 10, 15, 30])
def test_state_bit_formula(gs, make_problem):
    expected = {
        "caco": 2 * gs**3 + 3 * gs**2 * (gs - 3) + gs + 1,
        "ncaco": 2 * gs**3 + 6 * gs**2 * (gs - 3) + gs + 1,
        "canco": 2 * gs**3 + 3 * gs**3 * (gs - 3) + gs + 1,
        "ncanco": 2 * gs**3 + 6 * gs**3 * (gs - 3) + gs + 1,
    }
    problem = make_problem(f"grid: {gs}\nrobots: {gs}\napertures: [{{at: [0, 0, 1], axis: x}}]\ngoal: {{reach: [1, 1, 1]}}\n")
    assert pose_count(problem.size) == 3 * gs**2 * (gs - 3)
    for name, variant in VARIANTS.items():
        assert paper_state_bits(variant, gs) == expected[name]
        # our fact count is the formula's, plus the counter's zero (n0) in the countable variants
        assert fact_bits(problem, variant) == expected[name] + (1 if variant.countable else 0)


def test_paper_figures_at_gs10():
    assert paper_state_bits(VARIANTS["caco"], 10) == 4111
    assert paper_state_bits(VARIANTS["ncanco"], 10) == 44011


@pytest.mark.slow
@pytest.mark.fd
def test_stats_json_reports_both_groundings(cli):
    import json

    result = cli("stats", EXAMPLES / "reach10.yaml", "--variant", "caco", "--json", "--translator")
    assert result.returncode == 0, result.stderr
    stats = json.loads(result.stdout)
    for key in ("lifted_operators", "grounded_operators", "state_variables", "state_bits"):
        assert isinstance(stats[key], int), key
    assert stats["lifted_operators"] == 55
    assert stats["paper_state_bits"] == 4111 and stats["fact_bits"] == 4112
    # after pruning, our direct FDR and the translator keep the same operators on this task
    assert stats["fdr_operators"] == stats["translator_operators"] <= stats["grounded_operators"]
    assert stats["state_bits"] <= stats["translator_state_bits"]


def test_stats_count_the_site(tmp_path, capsys):
    """Transit and failed robots and closed apertures, in --json and in the text form."""
    import json

    from inchworm.cli.main import main

    site = tmp_path / "site.yaml"
    site.write_text("grid: [9, 3, 3]\nrobots: 2\napertures:\n  - {at: [0, 0, 1], axis: x, closed: true}\n"
                    "  - {at: [0, 2, 1], axis: x}\nstructure:\n  - {at: [4, 0, 0], axis: x}\n"
                    "transit:\n  - {name: t1, at: [0, 0, 1], axis: x}\n  - {at: [4, 0, 1], axis: x}\n"
                    "failed:\n  - {at: [5, 2, 0], axis: x}\ngoal:\n  reach: [8, 0, 1]\n")
    assert main(["stats", str(site), "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert (stats["robots"], stats["transit_robots"], stats["failed_robots"], stats["closed_apertures"]) == (2, 2, 1, 1)
    assert main(["stats", str(site), "--variant", "canco"]) == 0
    lines = {line.split()[0]: line.split()[1] for line in capsys.readouterr().out.splitlines()}
    assert (lines["transit_robots"], lines["failed_robots"], lines["closed_apertures"]) == ("2", "1", "1")
