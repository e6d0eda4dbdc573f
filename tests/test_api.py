"""The Python API: docs/api.md's examples run, and typed errors carry the CLI's one line and exit code."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import pytest

import inchworm
from conftest import EXAMPLES, ROOT
from inchworm.errors import ExitCode

API_DOC = ROOT / "docs" / "api.md"
UNSOLVABLE = """\
grid: 6
robots: 1
apertures: [{at: [0, 1, 1], axis: x}]
goal: {reach: [5, 5, 5]}
"""


def doc_examples() -> list[str]:
    return re.findall(r"```python\n(.*?)```", API_DOC.read_text(), flags=re.DOTALL)


def test_the_doc_has_examples_of_every_part():
    code = "\n".join(doc_examples())
    for call in ("inchworm.load(", ".plan(", ".validate(", ".write_pddl(", ".write_fdr(", ".view(", ".to_up()"):
        assert call in code, call


@pytest.mark.slow
def test_the_doc_examples_run(tmp_path, monkeypatch, capsys):
    shutil.copytree(EXAMPLES, tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for number, block in enumerate(doc_examples(), 1):
        exec(compile(block, f"{API_DOC}:python block {number}", "exec"), namespace)
    assert (tmp_path / "out" / "domain.pddl").exists() and (tmp_path / "out" / "output.sas").exists()
    assert "<html" in (tmp_path / "out" / "scene.html").read_text().lower()
    shown = capsys.readouterr().out
    assert "astar-lmcut cannot handle this task" in shown


def test_errors_carry_the_cli_line_and_exit_code(write_file, cli):
    bad = write_file("bad.yaml", UNSOLVABLE.replace("[5, 5, 5]", "[5, 5, 9]"))
    with pytest.raises(inchworm.InputError) as raised:
        inchworm.load(bad)
    result = cli("plan", bad, "-o", bad.parent / "out")
    assert result.stderr.strip() == str(raised.value)
    assert result.returncode == raised.value.exit_code == ExitCode.BAD_INPUT


@pytest.mark.slow
@pytest.mark.fd
def test_no_plan_is_a_typed_error(write_file):
    task = inchworm.load(write_file("lonely.yaml", UNSOLVABLE))
    with pytest.raises(inchworm.NoPlanError) as raised:
        task.plan(planner="fd", search="astar-blind", time_limit=120)
    assert raised.value.exit_code == ExitCode.NO_PLAN


def test_plan_forms_read_into_the_same_steps(tmp_path):
    task = inchworm.load(EXAMPLES / "reach6.yaml", actions="paper")
    result = task.plan()
    plan_file = tmp_path / "plan.txt"
    plan_file.write_text(result.text())
    labels = [s.label for s in task.steps(result)]
    assert labels == list(result.labels)
    assert [s.label for s in task.steps(plan_file)] == labels == [s.label for s in task.steps(list(result.labels))]
    assert task.steps(list(result.steps)) == list(result.steps)
    assert task.validate(plan_file).states == result.states


def test_unknown_variant_and_search_are_input_errors():
    with pytest.raises(inchworm.InputError, match="unknown variant 'cac0'"):
        inchworm.load(EXAMPLES / "reach6.yaml", variant="cac0")
    with pytest.raises(inchworm.InputError, match="unknown search 'greedy'"):
        inchworm.load(EXAMPLES / "reach6.yaml").plan(search="greedy")


def test_the_api_and_the_viewer_never_import_the_cli():
    code = ("import sys, inchworm, inchworm.viewer.command, inchworm.compiler.up; "
            "assert not [m for m in sys.modules if m.startswith('inchworm.cli')], sorted(sys.modules)")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).returncode == 0
