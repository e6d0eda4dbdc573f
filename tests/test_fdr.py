"""The FDR writer: the same task as Fast Downward's translator, accepted by its search, faster.

The central check explores both ``output.sas`` files breadth first and compares them as
labelled transition systems: states as the sets of PDDL atoms they make true (restricted to
the atoms both files name), transitions by ground action name.
"""

from __future__ import annotations

import io
import random
from pathlib import Path

import numpy as np
import pytest

from conftest import EXAMPLES, run_cli
from sites import random_sites
from inchworm.authoring.differential import grounded
from inchworm.authoring.fdr_equal import Sas, compare_fdr, explore, named_atoms, translate
from inchworm.compiler import pddl
from inchworm.compiler.fdr import fdr_text, write_fdr
from inchworm.compiler.naming import PlanReader, variant_steps
from inchworm.compiler.reachability import fit_mask, layouts_of, space_of
from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.dsl.packs import load_actions
from inchworm.model.grounding import WorldMasks, ground_origins
from inchworm.model.problem import load_problem
from inchworm.planner.fast_downward import run_planner
from inchworm.model.state import initial_state
from inchworm.simulator import replay

SMALL = {
    "reach5": """
        grid: 5
        robots: 3
        apertures:
          - {at: [0, 1, 1], axis: x}
        goal:
          reach: [4, 4, 0]
    """,
    "structure8": """
        grid: [8, 8, 4]
        robots: 3
        apertures:
          - {at: [0, 2, 1], axis: x}
        structure:
          - {at: [4, 2, 0], axis: y}
        obstacles:
          - {cells: [[6, 0, 0], [3, 5, 0]]}
        goal:
          occupied: [[4, 7, 0]]
          robots: [{at: [0, 2, 1], axis: x}]
    """,
    "two_levels6": """
        grid: 6
        robots: 3
        apertures:
          - {at: [0, 0, 1], axis: x}
          - {at: [0, 3, 2], axis: x}
        goal:
          reach: [5, 5, 0]
    """,
    "climb8": """
        grid: [8, 1, 6]
        robots: 3
        apertures:
          - {at: [0, 0, 1], axis: x}
        goal:
          reach: [7, 0, 3]
    """,
    "reach6": """
        grid: 6
        robots: 6
        apertures:
          - {at: [0, 1, 1], axis: x}
        obstacles:
          - {cells: [[1, 4, 0]]}
        goal:
          reach: [5, 5, 0]
    """,
}

OCCUPIED_PACK = """
actions:
  - name: nudge
    description: one step forward, touching whatever connector lies ahead
    employable: [x, y]
    displacement: "+1u"
    axis: "+u"
    supported: "1..4u -1w"
    occupied: "5u"
    becomes: transit
"""

CASES = [("reach6", 6, "caco", True), ("reach6", 6, "ncaco", True), ("reach6", 3, "canco", True),
         ("reach6", 3, "ncanco", True), ("reach5", 3, "caco", True), ("structure8", 3, "caco", True),
         ("structure8", 3, "ncaco", True), ("structure8", 2, "canco", False), ("structure8", 2, "ncanco", False)]
CLIMBS = [("caco", 3), ("ncaco", 3), ("canco", 2)]


@pytest.fixture(scope="module")
def packs(tmp_path_factory):
    path = tmp_path_factory.mktemp("pack") / "nudge.yaml"
    path.write_text(OCCUPIED_PACK)
    return {"paper": load_actions(("paper",)), "nudge": load_actions(("paper", str(path))),
            "bridge": load_actions(("paper", "bridge"))}


def _compare(problem, specs, variant_name: str, workdir: Path, solvable: bool = True) -> None:
    variant = VARIANTS[variant_name]
    result = compare_fdr(problem, lifted_actions(specs, variant), variant, workdir)
    assert result.difference is None, result.difference
    # agents: poses robots are placed at, which nothing reads
    assert all(a.startswith("at_robot(") for a in result.dropped) and (not result.dropped or not variant.countable)
    assert result.states >= 12
    assert bool(result.goals) == solvable


def _small(name: str, robots: int | None = None) -> str:
    text = SMALL[name]
    return text if robots is None else "\n".join(
        f"        robots: {robots}" if line.startswith("        robots:") else line for line in text.split("\n"))


@pytest.mark.slow
@pytest.mark.fd
@pytest.mark.parametrize("name,robots,variant,solvable", CASES)
def test_same_state_space_as_translator(name, robots, variant, solvable, make_problem, packs, tmp_path):
    _compare(make_problem(_small(name, robots)), packs["paper"], variant, tmp_path, solvable)


@pytest.mark.slow
@pytest.mark.fd
@pytest.mark.parametrize("variant,robots", CLIMBS)
def test_climbing_structure_same_state_space(variant, robots, make_problem, packs, tmp_path):
    """With the bridge pack structure rises, so cells may hold either kind of connector."""
    problem = make_problem(_small("climb8", robots))
    sas = Sas.parse(fdr_text(problem, lifted_actions(packs["bridge"], VARIANTS[variant]), VARIANTS[variant]))
    assert any(len(values) == 3 for values, layer in zip(sas.values, sas.layers) if layer < 0 and "dyn_at" in values[0])
    _compare(problem, packs["bridge"], variant, tmp_path)


@pytest.mark.slow
@pytest.mark.fd
@pytest.mark.parametrize("variant", ["caco", "canco"])
def test_occupied_grips_same_state_space(variant, make_problem, packs, tmp_path):
    problem = make_problem(SMALL["two_levels6"])
    sas = Sas.parse(fdr_text(problem, lifted_actions(packs["nudge"], VARIANTS[variant]), VARIANTS[variant]))
    assert any(layer == 0 and "dyn_at(" in values[1] for values, layer in zip(sas.values, sas.layers))
    _compare(problem, packs["nudge"], variant, tmp_path)


def _plan_and_check(problem, specs, variant_name: str, search: str, workdir: Path) -> list[str]:
    variant = VARIANTS[variant_name]
    actions = lifted_actions(specs, variant)
    workdir.mkdir(parents=True, exist_ok=True)
    sas = workdir / "output.sas"
    sas.write_text(fdr_text(problem, actions, variant))
    result = run_planner([sas], search, time_limit=60)
    assert "warning" not in result.log.lower()
    assert result.plan is not None, result.log[-2000:]
    plan = workdir / "plan.txt"
    plan.write_text("".join(line + "\n" for line in result.plan))
    steps = PlanReader(variant, actions).read(plan)
    checked = replay(problem, steps)
    assert checked.ok, checked.reason
    return result.plan


@pytest.mark.fd
@pytest.mark.parametrize("variant", sorted(VARIANTS))
@pytest.mark.parametrize("search", ["lama", "astar-hmax"])
def test_search_accepts_and_plans_validate(variant, search, make_problem, packs, tmp_path):
    for name in ("reach5", "structure8"):
        _plan_and_check(make_problem(SMALL[name], f"{name}.yaml"), packs["paper"], variant, search, tmp_path / name)


def _random_problem(rng: random.Random) -> str:
    size = rng.randint(5, 7)
    cells = [(x, y, 0) for x in range(size) for y in range(size) if x > 4 or y > 1]
    goal = rng.choice(cells)
    obstacle = rng.choice([c for c in cells if c != goal])
    return f"""
        grid: {size}
        robots: {rng.randint(2, 4)}
        apertures:
          - {{at: [0, 0, 1], axis: x}}
        obstacles:
          - {{cells: [{list(obstacle)}]}}
        goal:
          reach: {list(goal)}
    """


@pytest.mark.slow
@pytest.mark.fd
def test_random_problems_validate_in_simulator_and_unified_planning(make_problem, packs, tmp_path):
    from unified_planning.engines.plan_validator import SequentialPlanValidator
    from unified_planning.io import PDDLReader
    from unified_planning.plans import ActionInstance, SequentialPlan

    rng = random.Random(4)
    checked = 0
    for index in range(8):
        problem = make_problem(_random_problem(rng), f"random{index}.yaml")
        variant_name = ("caco", "ncaco", "canco", "ncanco")[index % 4]
        variant = VARIANTS[variant_name]
        workdir = tmp_path / f"random{index}"
        try:
            plan = _plan_and_check(problem, packs["paper"], variant_name, "lama", workdir)
        except AssertionError:
            result = run_planner([workdir / "output.sas"], "astar-hmax", time_limit=60)
            assert result.plan is None, "LAMA missed a plan that exists"
            continue
        if problem.size[0] > 5 or checked >= 2:
            continue
        actions = lifted_actions(packs["paper"], variant)
        (workdir / "domain.pddl").write_text(pddl.domain_text(actions, variant))
        (workdir / "problem.pddl").write_text(pddl.problem_text(problem, variant))
        task = PDDLReader().parse_problem(str(workdir / "domain.pddl"), str(workdir / "problem.pddl"))
        steps = []
        for line in plan:
            words = line.strip("()").split()
            steps.append(ActionInstance(task.action(words[0]), [task.object(w) for w in words[1:]]))
        assert SequentialPlanValidator().validate(task, SequentialPlan(steps)).status.name == "VALID"
        checked += 1
    assert checked >= 1


@pytest.mark.fd
def test_goal_out_of_relaxed_reach_is_unreachable_for_the_translator_too(make_problem, packs, tmp_path):
    problem = make_problem(SMALL["reach6"].replace("[1, 4, 0]", "[4, 4, 0]"))
    actions = lifted_actions(packs["paper"], VARIANTS["caco"])
    ours = Sas.parse(fdr_text(problem, actions, VARIANTS["caco"]))
    theirs = Sas.parse(translate(problem, actions, VARIANTS["caco"], tmp_path))
    assert not ours.operators and not ours.is_goal(ours.init)
    assert theirs.operators and not explore(theirs, set())[1]


@pytest.mark.fd
def test_goals_that_always_or_never_hold(make_problem, packs, tmp_path):
    actions = lifted_actions(packs["paper"], VARIANTS["caco"])
    never = make_problem(SMALL["reach5"].replace("reach: [4, 4, 0]", "reach: [2, 2, 4]"), "never.yaml")
    goal = SMALL["structure8"].index("        goal:")
    always = make_problem(SMALL["structure8"][:goal] + "        goal:\n          reach: [5, 3, 0]\n", "always.yaml")
    for problem, solvable in ((never, False), (always, True)):
        sas = tmp_path / f"{solvable}.sas"
        sas.write_text(fdr_text(problem, actions, VARIANTS["caco"]))
        result = run_planner([sas], "astar-hmax", time_limit=30)
        assert (result.plan == []) if solvable else (result.plan is None)


@pytest.mark.slow
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_stats_and_names_match_the_file(variant, packs):
    problem = load_problem(EXAMPLES / "reach8.yaml")
    actions = lifted_actions(packs["bridge"], VARIANTS[variant])
    buffer = io.StringIO()
    stats = write_fdr(problem, actions, VARIANTS[variant], buffer)
    sas = Sas.parse(buffer.getvalue())
    assert (stats.variables, stats.facts, stats.operators, stats.axioms) == (
        len(sas.values), sum(len(v) for v in sas.values), len(sas.operators), len(sas.axioms))
    reader = PlanReader(VARIANTS[variant], actions)
    for op in sas.operators[::97]:
        assert reader.step(f"({op.name})", None).label == f"({op.name})"


JAMMED = """
    grid: [8, 8, 4]
    robots: 2
    apertures:
      - {at: [0, 2, 1], axis: x, closed: true}
      - {at: [0, 6, 1], axis: x}
    structure:
      - {at: [4, 2, 0], axis: y}
    transit:
      - {at: [0, 2, 1], axis: x}
    failed:
      - {at: [4, 4, 1], axis: y}
    goal:
      reach: [7, 3, 0]
"""


def test_fit_mask_is_ground_origins(make_problem, packs):
    """Also on a site: a closed aperture takes no insertion, and nothing fits on a failed robot."""
    for problem in (make_problem(SMALL["structure8"]), make_problem(JAMMED, "jammed.yaml")):
        for variant in (VARIANTS["caco"], VARIANTS["ncaco"]):
            layouts = layouts_of(lifted_actions(packs["nudge"], variant), variant)
            space = space_of(problem, layouts, variant)
            masks = WorldMasks.of(problem, space.pad)
            for layout in layouts:
                expected = np.sort(space.flat(ground_origins(problem, layout.action.schema, masks)))
                fits = np.flatnonzero(fit_mask(problem, layout, space, masks))
                assert np.array_equal(fits, expected)
                if not problem.failed:
                    continue
                origins = [tuple(c) for c in space.coords(fits).tolist()]
                if layout.draws:
                    assert origins == ([(0, 6, 1)] if layout.action.schema.aperture_axis == 0 else [])
                touched = {(o[0] + d[0], o[1] + d[1], o[2] + d[2]) for o in origins
                           for d in layout.offsets() + layout.action.schema.after}
                assert not touched & set(problem.failed_cells)


@pytest.mark.slow
@pytest.mark.fd
def test_cli_plan_via_fdr_end_to_end(tmp_path):
    out = tmp_path / "out"
    planned = run_cli("plan", EXAMPLES / "reach8.yaml", "--planner", "fd", "--via", "fdr", "-o", out, timeout=120)
    assert planned.returncode == 0, planned.stderr
    assert (out / "output.sas").exists()
    checked = run_cli("validate", EXAMPLES / "reach8.yaml", out / "plan.txt")
    assert checked.returncode == 0, checked.stderr
    compiled = run_cli("compile", EXAMPLES / "reach8.yaml", "--format", "fdr", "-o", tmp_path / "c")
    assert compiled.returncode == 0 and (tmp_path / "c" / "output.sas").read_text().startswith("begin_version\n3\n")


# --- sites: transit robots, failed robots and closed apertures -------------------------------


def _failed_or_closed_use(problem, sas: Sas, reader: PlanReader) -> list[str]:
    """Operators that grip, enter or sweep a failed robot's cell, or insert at a closed aperture."""
    failed = set(problem.failed_cells)
    closed = {a.pose.origin for a in problem.apertures if a.closed}
    bad = []
    for op in sas.operators:
        action = reader.step(f"({op.name})", None).action
        touched = set(action.before + action.after + action.free + action.supported + action.occupied)
        if touched & failed or (action.schema.draws_robot and action.origin in closed):
            bad.append(op.name)
    return bad


def test_a_site_starts_where_it_stands_in_every_variant(packs, tmp_path):
    """The initial state of our FDR is the PDDL init (transit robots on their cells and poses, named in the
    agent variants), the operators applicable there are the simulator's steps, and no operator grips or
    enters a failed robot or inserts at a closed aperture."""
    seen = {"moving transit": 0, "failed": 0, "closed": 0}
    lifted = {name: lifted_actions(packs["paper"], variant) for name, variant in VARIANTS.items()}
    for problem in random_sites(4, 40, packs["paper"], tmp_path):
        state = initial_state(problem)
        seen["failed"] += bool(problem.failed)
        seen["closed"] += any(a.closed for a in problem.apertures)
        for name, variant in VARIANTS.items():
            actions = lifted[name]
            sas = Sas.parse(fdr_text(problem, actions, variant))
            assert not _failed_or_closed_use(problem, sas, PlanReader(variant, actions))
            if sas.trivial:
                continue
            for op in sas.operators:
                assert all(0 <= x < len(sas.values[v]) for v, x in op.conditions + tuple(e[1:] for e in op.effects))
            _, grounding = grounded(problem, tuple(packs["paper"]), variant)
            steps = {s.label[1:-1] for s in variant_steps(actions, variant, grounding, state)}
            assert {op for op, _ in sas.successors(sas.init)} == steps, name
            atoms = sas.atoms()
            true = {a for var, value in enumerate(sas.init) for a in atoms[var][value]}
            expected = {str(a)[1:-1] for a in pddl.state_atoms(problem, state, variant)}
            named = {a.replace(",", "").replace("(", " ").replace(")", "") for a in named_atoms(sas)}
            assert {a.replace(",", "").replace("(", " ").replace(")", "") for a in true} == expected & named, name
            if not variant.countable:
                robots = [values[-1].split("(")[1].split(",")[0] for values in sas.values if "at_robot(" in values[-1]]
                assert set(robots) <= {r.name for r in problem.transit} | set(state.outside)
                moving = {op.name.split()[1] for op in sas.operators if not op.name.startswith("insert")}
                seen["moving transit"] += len(moving & {r.name for r in problem.transit})
    assert all(seen.values()), seen


ON_THE_APERTURE = """
    grid: [9, 1, 3]
    robots: 2
    apertures:
      - {at: [0, 0, 1], axis: x}
    structure:
      - {at: [4, 0, 0], axis: x}
    transit:
      - {name: t1, at: [0, 0, 1], axis: x}
    goal:
      reach: [4, 0, 2]
"""


def test_a_robot_on_the_aperture_holds_it_until_it_leaves(make_problem, packs):
    """Robots enter only once t1 has left the aperture; with a failed robot one step ahead it never does,
    and then no insertion is written at all."""
    free = make_problem(ON_THE_APERTURE)
    stuck = make_problem(ON_THE_APERTURE.replace("    goal:", "    failed:\n      - {at: [5, 0, 1], axis: x}\n    goal:"),
                         "stuck.yaml")
    for name, variant in VARIANTS.items():
        actions = lifted_actions(packs["paper"], variant)
        for problem in (free, stuck):
            sas = Sas.parse(fdr_text(problem, actions, variant))
            inserts = [op for op in sas.operators if op.name.startswith("insert")]
            assert bool(inserts) == (problem is free), name
            _, grounding = grounded(problem, tuple(packs["paper"]), variant)
            steps = {s.label[1:-1] for s in variant_steps(actions, variant, grounding, initial_state(problem))}
            assert {op for op, _ in sas.successors(sas.init)} == steps and steps, name


@pytest.mark.slow
@pytest.mark.fd
def test_sites_agree_with_the_translator_and_their_plans_replay(packs, tmp_path):
    """On random sites, every variant: the same transition system as the translator's task, Fast Downward finds
    a plan on ours exactly when it finds one on the translator's, and each plan replays in the simulator."""
    seen = {"solved": 0, "unsolvable": 0, "transit robot moved": 0, "failed": 0, "closed": 0}
    lifted = {name: lifted_actions(packs["paper"], variant) for name, variant in VARIANTS.items()}
    for number, problem in enumerate(random_sites(6, 0, packs["paper"], tmp_path)):
        seen["failed"] += bool(problem.failed)
        seen["closed"] += any(a.closed for a in problem.apertures)
        for name, variant in VARIANTS.items():
            work = tmp_path / f"{number}-{name}"
            work.mkdir()
            result = compare_fdr(problem, lifted[name], variant, work, limit=50_000)
            assert result.difference is None, (problem.path, name, result.difference)
            assert all(a.startswith("at_robot(") and not variant.countable for a in result.dropped), result.dropped
            ours = work / "ours.sas"
            ours.write_text(fdr_text(problem, lifted[name], variant))
            plans = [run_planner([sas], "astar-blind", time_limit=60).plan for sas in (ours, work / "output.sas")]
            assert (plans[0] is None) == (plans[1] is None), (problem.path, name)
            for plan in plans:
                if plan is not None:
                    steps = [PlanReader(variant, lifted[name]).step(line, None) for line in plan]
                    checked = replay(problem, steps)
                    assert checked.ok, (problem.path, name, checked.reason)
            seen["solved" if plans[0] is not None else "unsolvable"] += 1
            if plans[0] and not variant.countable:
                names = {r.name for r in problem.transit}
                seen["transit robot moved"] += any(line.split()[1] in names for line in plans[0])
    assert seen["solved"] >= 8 and seen["unsolvable"] >= 4 and all(seen.values()), seen
