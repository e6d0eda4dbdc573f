"""Shared fixtures: the paper pack, small problems written on the fly, the CLI as a user runs it."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from inchworm.dsl.packs import load_actions
from inchworm.errors import ExitCode
from inchworm.processes import children
from inchworm.model.problem import Problem, load_problem

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"

# pytest-xdist's workers ignore SIGINT, and an ignored signal stays ignored in every child
# they start: the tests that press Ctrl-C on a command would find it deaf. Handled, it is
# reset to the default in the children, as in a terminal.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def paper_specs():
    return load_actions(("paper",))


@pytest.fixture
def write_file(tmp_path: Path):
    def write(name: str, text: str) -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path

    return write


@pytest.fixture
def make_problem(write_file):
    def make(text: str, name: str = "problem.yaml") -> Problem:
        return load_problem(write_file(name, text))

    return make


def run_cli(*args: str | Path, cwd: Path | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """Run ``inchworm ARGS`` in a fresh interpreter, as a user would."""
    command = [sys.executable, "-m", "inchworm.cli.main", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, cwd=cwd, timeout=timeout)


def assert_refused(result: subprocess.CompletedProcess, location: str, fragment: str) -> str:
    """Bad input: exit 2 and one line ``LOCATION: ...fragment...``, no traceback; returns the line."""
    assert result.returncode == ExitCode.BAD_INPUT, result.stdout + result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(location + ": "), lines[0]
    assert fragment in lines[0], lines[0]
    return lines[0]


@pytest.fixture
def cli():
    return run_cli


def child_processes(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    return children(pid)
