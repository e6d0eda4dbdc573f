"""Bad input: one line ``FILE:LINE:COL: message``, exit code 2, no traceback, nothing written."""

from __future__ import annotations

import re

import pytest

from conftest import EXAMPLES, assert_refused

GOOD = """\
grid: 6
robots: 4
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [5, 3, 0]}
"""


@pytest.mark.parametrize("text, where, fragment", [
    (GOOD.replace("robots: 4", "robots: [4"), "3:10", "malformed YAML"),
    (GOOD + "colour: red\n", "5:1", "unknown field 'colour'"),
    (GOOD.replace("[5, 3, 0]", "[5, 3, 9]"), "4:15", "outside the grid"),
    (GOOD.replace("[0, 0, 1]", "[0, 0, 0]"), "3:13", "rail would lie at [0, 0, -1]"),
    (GOOD.replace("[0, 0, 1], axis: x", "[3, 0, 1], axis: x"), "3:13", "outside the grid"),
    (GOOD + "structure: [{at: [0, 4, 4], axis: z}]\n", "5:13", "outside the grid"),
    (GOOD.replace("axis: x", "axis: q"), "3:35", "axis must be x, y or z"),
    (GOOD.replace("robots: 4", "robots: four"), "2:9", "robots must be a whole number"),
])
@pytest.mark.slow
def test_bad_problem(text, where, fragment, cli, write_file, tmp_path):
    problem = write_file("bad.yaml", text)
    for command in (["compile", problem, "-o", tmp_path / "out"], ["plan", problem, "-o", tmp_path / "out"]):
        result = cli(*command)
        assert_refused(result, f"{problem}:{where}", fragment)
    assert not (tmp_path / "out").exists(), "nothing is written for bad input"


def test_grammar_error_points_into_the_expression(cli, write_file, tmp_path):
    pack = tmp_path / "pack"
    write_file("pack/hop.yaml", """
        name: hop
        employable: [x]
        displacement: "+2u +1q"
        supported: "1..4u -1w"
        becomes: transit
    """)
    problem = write_file("p.yaml", GOOD)
    result = cli("compile", problem, "--actions", "paper", pack, "-o", tmp_path / "out")
    assert_refused(result, f"{pack / 'hop.yaml'}:3:22", "expected an offset")


def test_unknown_action_in_a_plan(cli, write_file):
    plan = write_file("plan.txt", "(insert_px x0 x1 x2 x3 y0 z0 z1 n4 n3)\n  (teleport x0 y0 z0)\n")
    result = cli("validate", EXAMPLES / "reach6.yaml", plan)
    assert_refused(result, f"{plan}:2:3", "unknown action 'teleport'")


def test_inconsistent_arguments_in_a_plan(cli, write_file):
    plan = write_file("plan.txt", "(insert_px x0 x1 x2 x4 y1 z0 z1 n6 n5)\n")
    result = cli("validate", EXAMPLES / "reach6.yaml", plan)
    assert_refused(result, f"{plan}:1:1", "inconsistent arguments")


def test_unknown_pack(cli, tmp_path):
    result = cli("compile", EXAMPLES / "reach6.yaml", "--actions", "nosuchpack", "-o", tmp_path / "out")
    assert_refused(result, "nosuchpack:1:1", "no such action pack")


def test_missing_problem_file(cli, tmp_path):
    missing = tmp_path / "missing.yaml"
    result = cli("plan", missing, "-o", tmp_path / "out")
    assert_refused(result, f"{missing}:1:1", "cannot read file")


def test_error_lines_have_the_documented_shape(cli, write_file):
    problem = write_file("bad.yaml", GOOD + "colour: red\n")
    line = cli("stats", problem).stderr.strip()
    assert re.fullmatch(r".+:\d+:\d+: .+", line)
