"""``task.to_up()``: equal to unified-planning's reading of our PDDL, solved by a UP engine, checked twice."""

from __future__ import annotations

import pytest
from unified_planning.engines.plan_validator import SequentialPlanValidator
from unified_planning.engines.results import PlanGenerationResultStatus, ValidationResultStatus
from unified_planning.io import PDDLReader
from unified_planning.plans import SequentialPlan
from unified_planning.shortcuts import OneshotPlanner, get_environment

import inchworm
from conftest import EXAMPLES
from test_parsers import FORMS

get_environment().credits_stream = None



@pytest.mark.slow
@pytest.mark.parametrize("variant, packs", [("caco", ("paper", "bridge")), ("ncanco", ("paper",))])
def test_to_up_equals_the_pddl_we_write(variant, packs, write_file, tmp_path):
    """Both axes of the variants and both packs; unified-planning's reader takes 10-30 s per domain."""
    task = inchworm.load(write_file("forms.yaml", FORMS), packs, variant)
    domain, problem_file = task.write_pddl(tmp_path)
    ours = task.to_up()
    assert ours == PDDLReader().parse_problem(str(domain), str(problem_file))
    assert len(ours.actions) == len(task.actions)


def test_to_up_differs_when_the_task_does(tmp_path):
    """Equality is not vacuous: another goal gives another problem."""
    six, eight = inchworm.load(EXAMPLES / "reach6.yaml"), inchworm.load(EXAMPLES / "reach8.yaml")
    assert six.to_up() != eight.to_up()
    assert six.to_up() != inchworm.load(EXAMPLES / "reach6.yaml", variant="ncaco").to_up()


def _ground(action_instance) -> str:
    return "(" + " ".join([action_instance.action.name, *map(str, action_instance.actual_parameters)]) + ")"


@pytest.fixture(scope="module", params=["caco", "canco"])
def solved(request, tmp_path_factory):
    """reach6 in a countable and an agent variant, solved by up-fast-downward's engine.

    The engine's driver writes ``output.sas`` into the working directory, so each solve runs in
    its own: two pytest workers sharing the repository's would read each other's task and plan.
    """
    task = inchworm.load(EXAMPLES / "reach6.yaml", variant=request.param)
    problem = task.to_up()
    with pytest.MonkeyPatch.context() as patch, OneshotPlanner(name="fast-downward") as planner:
        patch.chdir(tmp_path_factory.mktemp(f"up-{request.param}"))
        result = planner.solve(problem, timeout=120)
    return task, problem, result


@pytest.mark.slow
def test_a_up_engine_solves_it_and_both_checks_accept_the_plan(solved):
    task, problem, result = solved
    assert result.status in (PlanGenerationResultStatus.SOLVED_SATISFICING, PlanGenerationResultStatus.SOLVED_OPTIMALLY)
    steps = [_ground(a) for a in result.plan.actions]
    assert task.validate(steps).ok
    assert SequentialPlanValidator().validate(problem, result.plan).status == ValidationResultStatus.VALID
    assert task.plan(search="lama").length == len(steps)


@pytest.mark.slow
def test_up_validator_rejects_a_plan_the_simulator_rejects(solved):
    task, problem, result = solved
    cut = SequentialPlan(result.plan.actions[1:])
    assert not task.validate([_ground(a) for a in cut.actions]).ok
    assert SequentialPlanValidator().validate(problem, cut).status == ValidationResultStatus.INVALID
