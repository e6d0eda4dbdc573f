"""Every ``$ inchworm ...`` command of docs/authoring.md's tutorial, run as the page shows it.

The scratch directory holds ``flagpole.yaml`` and ``mypack/plant.yaml`` taken from the
page's YAML blocks: before each command, ``plant.yaml`` is the last draft shown above it.
Each command must exit as its ``[exit N]`` line says and print the lines shown (times and
the checkout's path aside).
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest
from conftest import ROOT, run_cli

pytestmark = [pytest.mark.slow, pytest.mark.fd,
              pytest.mark.xdist_group("tutorial")]  # its commands build on each other's files: one worker, in order

DOC = ROOT / "docs" / "authoring.md"
FENCE = re.compile(r"^(`{3,})(\w*)\s*$")
OTHER_PLANNER = re.compile(r"\(auto, [^()]*(\([^()]*\)[^()]*)*\)")
SECONDS = re.compile(r"\d+(?:\.\d+)? s\b")


@dataclass(frozen=True)
class Command:
    words: tuple[str, ...]
    expected: tuple[str, ...]
    exit_code: int
    problem: str
    plant: str

    @property
    def name(self) -> str:
        return " ".join(self.words[:3])


def _blocks(text: str) -> list[tuple[str, list[str]]]:
    """Fenced blocks in order: (language, lines); a longer fence may hold shorter ones."""
    blocks, lines, opened = [], None, None
    for line in text.splitlines():
        match = FENCE.match(line)
        if opened is None and match:
            opened, language, lines = match.group(1), match.group(2), []
        elif opened is not None and line.strip() == opened:
            blocks.append((language, lines))
            opened = None
        elif opened is not None:
            lines.append(line)
    return blocks


def _commands(lines: list[str]) -> list[tuple[list[str], list[str]]]:
    """The ``$ ...`` lines of a block, each with the lines shown after it."""
    found: list[tuple[list[str], list[str]]] = []
    for line in lines:
        if line.startswith("$ "):
            found.append((shlex.split(line[2:]), []))
        elif found:
            found[-1][1].append(line)
    return found


def tutorial_commands() -> list[Command]:
    text = DOC.read_text()
    section = text[text.index("## 1. Tutorial"):text.index("## 2. Reference")]
    problem = plant = ""
    commands = []
    for language, lines in _blocks(section):
        body = "\n".join(lines) + "\n"
        if language == "yaml" and body.startswith("name: plant"):
            plant = body
        elif language == "yaml" and "grid:" in body:
            problem = body
        for words, shown in _commands(lines):
            if words[0] != "inchworm":
                continue
            exits = [int(line[len("[exit "):-1]) for line in shown if line.startswith("[exit ")]
            expected = tuple(line for line in shown if not line.startswith("[exit ") and line != "````")
            commands.append(Command(tuple(words[1:]), expected, exits[0] if exits else 0, problem, plant))
    return commands


COMMANDS = tutorial_commands()


def test_the_tutorial_runs_every_step():
    names = [c.name for c in COMMANDS]
    for step in ("actions view plant", "actions check paper", "reach flagpole.yaml --actions", "actions test paper",
                 "plan flagpole.yaml --actions"):
        assert step in names, names


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("tutorial")


def _normal(line: str) -> str:
    """Times, the checkout's path and what auto's other planner did (a race) are left out of the comparison."""
    line = OTHER_PLANNER.sub("(auto, ...)", line)
    return SECONDS.sub("T s", line.replace(str(ROOT), "/work/main")).rstrip()


@pytest.mark.parametrize("command", COMMANDS, ids=[f"{i:02d}-{c.name}" for i, c in enumerate(COMMANDS, 1)])
def test_tutorial_command(command: Command, scratch: Path):
    (scratch / "flagpole.yaml").write_text(command.problem)
    (scratch / "mypack").mkdir(exist_ok=True)
    (scratch / "mypack" / "plant.yaml").write_text(command.plant)
    (scratch / "clashpack").mkdir(exist_ok=True)  # "plant.yaml with name: place_post"
    (scratch / "clashpack" / "plant.yaml").write_text(command.plant.replace("name: plant", "name: place_post", 1))
    result = run_cli(*command.words, cwd=scratch, timeout=600)
    shown = [_normal(line) for line in (result.stdout + result.stderr).splitlines()]
    assert result.returncode == command.exit_code, result.stdout + result.stderr
    assert shown == [_normal(line) for line in command.expected]
