"""The spine end to end: plan with Fast Downward, check in the simulator and with an independent validator."""

from __future__ import annotations

from pathlib import Path

import pytest
from unified_planning.engines.plan_validator import SequentialPlanValidator
from unified_planning.engines.results import ValidationResultStatus
from unified_planning.io import PDDLReader
from unified_planning.shortcuts import get_environment

from conftest import EXAMPLES
from inchworm.errors import ExitCode

get_environment().credits_stream = None


def up_validate(outdir: Path, plan: Path | None = None) -> ValidationResultStatus:
    """unified-planning's sequential plan validator on our domain, problem and plan."""
    reader = PDDLReader()
    problem = reader.parse_problem(str(outdir / "domain.pddl"), str(outdir / "problem.pddl"))
    parsed = reader.parse_plan(problem, str(plan or outdir / "plan.txt"))
    return SequentialPlanValidator().validate(problem, parsed).status


@pytest.mark.slow
@pytest.mark.fd
@pytest.mark.parametrize("example", ["reach6", "reach8", "reach10"])
@pytest.mark.parametrize("search", ["lama", "astar-hmax"])
def test_plan_examples(example, search, cli, tmp_path):
    result = cli("plan", EXAMPLES / f"{example}.yaml", "--planner", "fd", "--search", search, "--time-limit", "300",
                 "-o", "out", cwd=tmp_path)
    assert result.returncode == ExitCode.OK, result.stderr
    assert "accepted by the simulator" in result.stdout
    outdir = tmp_path / "out"
    assert sorted(p.name for p in outdir.iterdir()) == ["domain.pddl", "output.sas", "plan.txt", "problem.pddl"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"], "no stray output.sas or sas_plan"
    assert up_validate(outdir) == ValidationResultStatus.VALID
    validated = cli("validate", EXAMPLES / f"{example}.yaml", outdir / "plan.txt")
    assert validated.returncode == ExitCode.OK, validated.stderr


@pytest.mark.slow
@pytest.mark.fd
def test_optimal_plan_is_no_longer_than_lama(cli, tmp_path):
    lengths = {}
    for search in ("lama", "astar-hmax"):
        result = cli("plan", EXAMPLES / "reach8.yaml", "--planner", "fd", "--search", search, "-o", tmp_path / search)
        assert result.returncode == ExitCode.OK, result.stderr
        lengths[search] = len((tmp_path / search / "plan.txt").read_text().splitlines())
    assert lengths["astar-hmax"] <= lengths["lama"]


@pytest.mark.slow
def test_broken_plan_is_rejected_by_both_validators(cli, tmp_path):
    assert cli("plan", EXAMPLES / "reach10.yaml", "-o", tmp_path / "out").returncode == 0
    lines = (tmp_path / "out" / "plan.txt").read_text().splitlines()
    broken = tmp_path / "broken.txt"
    broken.write_text("\n".join(lines[1:]) + "\n")  # the first robot never enters
    result = cli("validate", EXAMPLES / "reach10.yaml", broken)
    assert result.returncode == ExitCode.PLAN_REJECTED
    assert result.stderr.startswith(f"{broken}: step 1 {lines[1]}: ")
    assert up_validate(tmp_path / "out", broken) == ValidationResultStatus.INVALID
    short = tmp_path / "short.txt"
    short.write_text("\n".join(lines[:-1]) + "\n")
    result = cli("validate", EXAMPLES / "reach10.yaml", short)
    assert result.returncode == ExitCode.PLAN_REJECTED
    assert "without reaching the goal" in result.stderr


@pytest.mark.slow
def test_unsolvable_problem_exits_no_plan(cli, write_file, tmp_path):
    problem = write_file("walled.yaml", """
        grid: 6
        robots: 4
        apertures: [{at: [0, 0, 1], axis: x}]
        obstacles: [{box: {min: [4, 0, 0], max: [4, 5, 5]}}]
        goal: {reach: [5, 3, 0]}
    """)
    result = cli("plan", problem, "-o", tmp_path / "out")
    assert result.returncode == ExitCode.NO_PLAN, result.stderr
    assert not (tmp_path / "out" / "plan.txt").exists()


@pytest.mark.fd
def test_time_limit_exits_limit(cli, write_file, tmp_path):
    problem = write_file("big.yaml", """
        grid: 14
        robots: 14
        apertures: [{at: [0, 0, 1], axis: x}]
        goal: {reach: [13, 13, 0]}
    """)
    result = cli("plan", problem, "--planner", "fd", "--variant", "ncanco", "--time-limit", "1", "-o", tmp_path / "out")
    assert result.returncode == ExitCode.LIMIT, result.stderr
    assert "time limit" in result.stderr
    assert not (tmp_path / "out" / "plan.txt").exists()


def test_actions_list_counts_lifted_operators(cli):
    result = cli("actions", "list")
    assert result.returncode == 0
    assert result.stdout.strip().splitlines()[-1] == "55 lifted operators in the canonical (caco) domain"
    names = [line.split()[0] for line in result.stdout.splitlines()[:-1]]
    assert names == sorted(names) or set(names) == {
        "insert", "traverse", "place_line", "place_right_angle", "traverse_right_angle",
        "traverse_vertical", "traverse_horizontal", "place_ceiling"}
