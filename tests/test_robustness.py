"""Issue 13: one regression test per class of hostile input, run through the CLI as a user would.

Every bad input ends in exit 2 and one line ``FILE:LINE:COL: message`` (option errors in
``inchworm COMMAND: error: ...``), never an internal error; signals stop everything and clean up.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import EXAMPLES
from inchworm.cli.main import main
from inchworm.errors import ExitCode
from inchworm.files import TEMPORARY_SUFFIX, write_atomic
from inchworm.processes import alive, command_line, descendants

HEAD = "grid: 6\nrobots: 4\napertures: [{at: [0, 0, 1], axis: x}]\n"
GOOD = HEAD + "goal: {reach: [5, 3, 0]}\n"
SPEC = 'name: hop\nemployable: [x]\ndisplacement: "+1u"\nsupported: "1..4u -1w"\nbecomes: transit\n'
LINE = re.compile(r"(?P<where>.+):(?P<line>\d+):(?P<column>\d+): (?P<message>.+)")


def run(argv: list, capsys) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().err


def refused(argv: list, capsys, where: str, fragment: str) -> str:
    """Exit 2 and one line ``where: ...fragment...``; returns the message."""
    code, err = run(argv, capsys)
    assert code == ExitCode.BAD_INPUT, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(where + ": "), lines[0]
    assert fragment in lines[0], lines[0]
    return lines[0]


@pytest.fixture
def problem_file(tmp_path):
    def write(text: str | bytes, name: str = "p.yaml") -> Path:
        path = tmp_path / name
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        return path

    return write


def compile_refused(path: Path, capsys, where: str, fragment: str, *more: str) -> str:
    out = path.parent / "out"
    message = refused(["compile", path, "-o", out, *more], capsys, f"{path}:{where}", fragment)
    assert not out.exists(), "nothing is written for bad input"
    return message


# --- YAML: tags, control characters, recursion, long numbers, bombs ---------------------------------

@pytest.mark.parametrize("text, where, fragment", [
    (GOOD.replace("grid: 6", "grid: !!int ten"), "1:7", "'ten' is not a valid !!int"),
    (GOOD.replace("robots: 4", "robots: !!timestamp bad"), "2:9", "tag !!timestamp is not supported"),
    ("!!python/object:x\n" + GOOD, "1:1", "tag !!python/object:x is not supported"),
    (GOOD.replace("apertures: [", "apertures: !!set ["), "3:12", "tag !!set is not supported"),
    (GOOD.replace("robots: 4", "robots: !custom 4"), "2:9", "tag !custom is not supported"),
])
def test_yaml_tags(text, where, fragment, problem_file, capsys):
    compile_refused(problem_file(text), capsys, where, fragment)


@pytest.mark.parametrize("character", ["\x07", "\x00", "\x1b", "\ufffe"])
def test_control_characters(character, problem_file, capsys):
    path = problem_file(GOOD.replace("robots: 4", "robots: 4" + character))
    compile_refused(path, capsys, "2:10", f"U+{ord(character):04X} is not allowed")


def test_recursive_alias_and_deep_nesting(problem_file, capsys):
    compile_refused(problem_file(HEAD + "structure: &s [*s]\ngoal: {reach: [5, 3, 0]}\n"), capsys, "4:16",
                    "recursive structure")
    deep = problem_file(HEAD + "structure: " + "[" * 1000 + "]" * 1000 + "\ngoal: {reach: [5, 3, 0]}\n", "deep.yaml")
    code, err = run(["compile", deep], capsys)  # libyaml may stop first, at its own depth of 1,000
    assert code == ExitCode.BAD_INPUT and re.fullmatch(rf"{re.escape(str(deep))}:4:\d+: .*nesting.*\n", err), err
    block = "".join(" " * k + "- \n" for k in range(100))
    compile_refused(problem_file("grid: 6\nstructure:\n" + block, "block.yaml"), capsys, "66:64", "nesting of lists")


def test_alias_bombs_in_a_problem_and_a_pack(problem_file, tmp_path, capsys):
    bomb = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    bomb += "".join(f"{n}: &{n} [{', '.join(['*' + p] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi"))
    compile_refused(problem_file(bomb), capsys, "6:32", "aliases expanded")
    pack = tmp_path / "pack.yaml"
    pack.write_text(bomb)
    refused(["actions", "list", "--actions", pack], capsys, f"{pack}:6:32", "over the limit of 500,000")


def test_long_integers(problem_file, capsys):
    compile_refused(problem_file(GOOD.replace("grid: 6", "grid: " + "9" * 5000)), capsys, "1:7",
                    "digits is 5,000, over the limit")


# --- files: encodings, sizes, paths ---------------------------------------------------------------------

def test_plan_files_in_other_encodings(tmp_path, capsys):
    step = "(insert_px x0 x1 x2 x3 y1 z0 z1 n6 n5)"
    utf16 = tmp_path / "utf16.txt"
    utf16.write_bytes((step + "\n").encode("utf-16"))
    refused(["validate", EXAMPLES / "reach6.yaml", utf16], capsys, f"{utf16}:1:1", "UTF-16 text; save it as UTF-8")
    latin = tmp_path / "latin.txt"
    latin.write_bytes((step + " ; café\n").encode("latin-1"))
    refused(["validate", EXAMPLES / "reach6.yaml", latin], capsys, f"{latin}:1:45", "not UTF-8 text (byte 0xe9)")
    problem = tmp_path / "latin.yaml"
    problem.write_bytes(("# café\n" + GOOD).encode("latin-1"))
    compile_refused(problem, capsys, "1:6", "not UTF-8")


def test_a_20_mb_file_is_refused_at_once(tmp_path, capsys):
    path = tmp_path / "big.yaml"
    path.write_text(GOOD + "# " + "x" * 20_000_000 + "\n")
    started = time.monotonic()
    compile_refused(path, capsys, "1:1", "over the limit of 16,000,000")
    assert time.monotonic() - started < 10


def test_output_paths(tmp_path, capsys, problem_file):
    good = problem_file(GOOD)
    a_file = tmp_path / "passwd"
    a_file.write_text("root:x:0:0\n")
    for command in ("plan", "compile"):
        refused([command, good, "-o", a_file], capsys, f"inchworm {command}", "not a directory")
        refused([command, good, "-o", a_file / "sub"], capsys, f"inchworm {command}", "is not a directory")
    refused(["compile", good, "-o", "/proc/self/no/such"], capsys, "inchworm compile", "permission denied")
    assert a_file.read_text() == "root:x:0:0\n"


def test_packs_that_are_devices(problem_file, capsys):
    good = problem_file(GOOD)
    refused(["compile", good, "--actions", "/dev/null"], capsys, "/dev/null:1:1", "the file is empty")
    refused(["actions", "list", "--actions", "/dev/zero"], capsys, "/dev/zero:1:1", "over the limit")


# --- names --------------------------------------------------------------------------------------------

def test_names_the_writers_would_mangle_or_that_collide(tmp_path, problem_file, capsys):
    pack = tmp_path / "pack"
    pack.mkdir()
    (pack / "a.yaml").write_text(SPEC.replace("name: hop", 'name: "plant\\n"'))
    line = refused(["actions", "list", "--actions", pack], capsys, f"{pack / 'a.yaml'}:1:13", "'plant\\n'")
    assert "must be lower case" in line
    (pack / "a.yaml").write_text(SPEC.replace("name: hop", "name: traverse_pz"))
    refused(["compile", problem_file(GOOD), "--actions", "paper", pack], capsys, f"{pack / 'a.yaml'}:1:7",
            "generates the name 'traverse_pz_px', which action 'traverse'")
    refused(["actions", "draw", "plant\nhop"], capsys, "plant\\nhop:1:1", "no such action")


# --- semantics: refused at load where the simulator and the PDDL would disagree -----------------------

@pytest.mark.parametrize("text, where, fragment", [
    (HEAD + "goal: {occupied: [[0, 0, 0]]}\n", "4:19", "goal cell [0, 0, 0] is an aperture's rail"),
    (HEAD + "obstacles: [{cells: [[3, 3, 3]]}]\ngoal: {occupied: [[3, 3, 3]]}\n", "5:19", "is an obstacle"),
    (HEAD + "structure: [{at: [0, 3, 3], axis: x}]\n" + "goal: {reach: [5, 3, 0]}\n", "4:13",
     "not connected to a powered rail"),
    (HEAD + "goal: {robots: [{at: [4, 0, 0], axis: x}]}\n", "4:17", "reaches [6, 0, 0], which is outside the grid"),
    (HEAD + "goal: {robots: [{at: [0, 0, 0], axis: y}]}\n", "4:17", "which is an aperture's rail"),
    (HEAD + "goal: {robots: [{at: [1, 2, 2], axis: x}, {at: [2, 0, 2], axis: y}]}\n", "4:43", "overlaps goal robot"),
    (HEAD.replace("robots: 4", "robots: 0") + "goal: {robots: [{at: [1, 2, 2], axis: x}]}\n", "4:16",
     "1 goal robots, but only 0 robots"),
    (HEAD + "obstacles: [{cells: [[4, 5, 0], [5, 4, 0], [5, 5, 1]]}]\ngoal: {reach: [5, 5, 0]}\n", "5:15",
     "no point next to the reach target"),
])
def test_goals_and_initial_states_that_can_never_hold(text, where, fragment, problem_file, capsys):
    compile_refused(problem_file(text), capsys, where, fragment)


@pytest.mark.slow
def test_an_insertion_away_from_an_aperture_is_invalid_for_both_validators(problem_file, tmp_path, capsys):
    from unified_planning.engines.plan_validator import SequentialPlanValidator
    from unified_planning.io import PDDLReader

    from inchworm import load

    # a structure robot powered by the rail lies where the insertion's grips would be met one cell over
    path = problem_file(HEAD + "structure: [{at: [0, 1, 0], axis: x}]\ngoal: {reach: [5, 3, 0]}\n")
    task = load(path)
    step = "(insert_px x0 x1 x2 x3 y1 z0 z1 n4 n3)"
    replay = task.validate([step])
    assert not replay.ok and "no aperture along x at (0,1,1)" in replay.reason
    task.write_pddl(tmp_path / "pddl")
    (tmp_path / "plan.txt").write_text(step + "\n")
    reader = PDDLReader()
    parsed = reader.parse_problem(str(tmp_path / "pddl" / "domain.pddl"), str(tmp_path / "pddl" / "problem.pddl"))
    plan = reader.parse_plan(parsed, str(tmp_path / "plan.txt"))
    assert SequentialPlanValidator().validate(parsed, plan).status.name == "INVALID"


# --- limits: refused before allocating ----------------------------------------------------------------

def test_sizes_over_the_limits(problem_file, tmp_path, capsys):
    started = time.monotonic()
    compile_refused(problem_file(GOOD.replace("grid: 6", "grid: 500")), capsys, "1:7", "125,000,000, over the limit")
    box = GOOD.replace("grid: 6", "grid: 100") + "obstacles: [{box: {min: [0, 0, 50], max: [99, 99, 99]}}]\n"
    compile_refused(problem_file(box), capsys, "5:19", "obstacle cells with this box is 500,000", "--limit",
                    "obstacle_cells=1000")
    compile_refused(problem_file(GOOD.replace("grid: 6", "grid: 100").replace("robots: 4", "robots: 100")), capsys,
                    "1:1", "estimate of ground operators", "--variant", "canco")
    assert time.monotonic() - started < 20
    message = compile_refused(problem_file(GOOD.replace("grid: 6", "grid: 500")), capsys, "1:1",
                              "ground operators", "--limit", "grid_cells=200000000")
    assert "--limit ground_operators=N" in message


@pytest.mark.parametrize("field, value, where, fragment", [
    ("free", '"4..10000000u"', "4:11", "10000000 lies farther than 32"),
    ("displacement", '"+1000000u"', "3:17", "1000000 lies farther than 32"),
    ("free", '"-30..30u -30..30v 1..30w"', "4:15", "name 111,630 cells"),
    ("displacement", '"+' + "1" * 40 + 'u"', "3:17", "40 digits"),
])
def test_spec_extents(field, value, where, fragment, tmp_path, capsys):
    spec = SPEC.replace('displacement: "+1u"', f"displacement: {value}") if field == "displacement" else (
        SPEC.replace("supported:", f"{field}: {value}\nsupported:"))
    path = tmp_path / "a.yaml"
    path.write_text(spec)
    refused(["actions", "list", "--actions", path], capsys, f"{path}:{where}", fragment)


def test_limits_from_the_environment(problem_file, capsys, monkeypatch):
    monkeypatch.setenv("INCHWORM_LIMITS", "grid_cells=100")
    compile_refused(problem_file(GOOD), capsys, "1:7", "216, over the limit of 100")
    monkeypatch.setenv("INCHWORM_LIMITS", "grid_cells=lots")
    refused(["compile", problem_file(GOOD)], capsys, "<INCHWORM_LIMITS>:1:1", "must be a whole number")


# --- options ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("option, value", [
    ("--time-limit", "nan"), ("--time-limit", "inf"), ("--time-limit", "1e300"), ("--time-limit", "0"),
    ("--time-limit", "-5"), ("--memory-limit", "0"), ("--memory-limit", "-1"), ("--memory-limit", "1"),
    ("--memory-limit", "1e3"), ("--limit", "grid_cells"), ("--limit", "nonsense=3"), ("--variant", "xyz"),
])
def test_bad_option_values(option, value, problem_file, capsys):
    line = refused(["plan", problem_file(GOOD), option, value], capsys, "inchworm plan", f"error: argument {option}")
    assert f"'{value}'" in line


@pytest.mark.parametrize("argv, start", [
    ([], "inchworm: error:"), (["frob"], "inchworm: error:"), (["plan"], "inchworm plan: error:"),
    (["actions"], "inchworm actions: error:"), (["plan", "p.yaml", "--bogus"], "inchworm: error:"),
])
def test_usage_errors_are_one_line(argv, start, capsys):
    refused(argv, capsys, start.split(":")[0], start.split(": ", 1)[1])


# --- messages and positions ---------------------------------------------------------------------------

def test_messages_show_values_not_internals(problem_file, tmp_path, capsys):
    line = compile_refused(problem_file(GOOD.replace("grid: 6", "grid: [[10]]")), capsys, "1:8", "not a list")
    assert "Node(" not in line
    compile_refused(problem_file(GOOD.replace("axis: x", 'axis: "x\\n"')), capsys, "3:36", "not 'x\\n'")
    plan = tmp_path / "long.txt"
    plan.write_text("(" + "a" * 5_000_000 + ")\n")
    line = refused(["validate", EXAMPLES / "reach6.yaml", plan], capsys, f"{plan}:1:1", "over the limit")
    assert len(line) < 300
    plan.write_text("(" + "a" * 50_000 + ")\n")
    line = refused(["validate", EXAMPLES / "reach6.yaml", plan], capsys, f"{plan}:1:1", "(50,000 characters)")
    assert len(line) < 300


@pytest.mark.parametrize("displacement, where", [
    ('"+1u \\u002b1q"', "3:27"),  # an escape before the error
    (">\n  +1u\n  +1q", "5:5"),  # folded
    ("+1u\n  +2v\n   +1q", "5:6"),  # plain, over three lines
    ("'+1u ''+1q'", "3:20"),  # single-quoted with a doubled quote
    ('"+1u\\\n   +1q"', "4:6"),  # an escaped line break
])
def test_positions_inside_strings(displacement, where, tmp_path, capsys):
    path = tmp_path / "a.yaml"
    path.write_text(SPEC.replace('displacement: "+1u"', f"displacement: {displacement}"))
    refused(["actions", "list", "--actions", path], capsys, f"{path}:{where}", "expected an offset")


# --- signals and temporaries --------------------------------------------------------------------------

def _start(args: list, tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    scratch = tmp_path / "tmp"
    scratch.mkdir(exist_ok=True)
    env = dict(os.environ, TMPDIR=str(scratch))
    command = [sys.executable, "-m", "inchworm.cli.main", *map(str, args)]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env), scratch


def _wait_for(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return False


# Far for blind A*, and reachable: a wall that paper cannot cross would be refused before any search
# (plan's reach pre-check, docs/assembly.md), with no Fast Downward to signal.
HARD = "grid: 9\nrobots: 9\napertures: [{at: [0, 0, 1], axis: x}]\ngoal: {reach: [8, 8, 0]}\n"


@pytest.mark.fd
@pytest.mark.parametrize("number, code", [(signal.SIGTERM, ExitCode.TERMINATED), (signal.SIGINT, ExitCode.INTERRUPTED)])
def test_a_signal_stops_fast_downward_and_removes_temporaries(number, code, tmp_path):
    problem = tmp_path / "hard.yaml"
    problem.write_text(HARD)
    out = tmp_path / "out"
    process, scratch = _start(["plan", problem, "--planner", "fd", "--via", "pddl", "--search", "astar-blind", "-o", out,
                               "--time-limit", "600"],
                              tmp_path)
    searching = lambda: any("downward" in command_line(p) and "fast-downward.py" not in command_line(p)  # noqa: E731
                            for p in descendants(process.pid))
    assert _wait_for(searching, 300), process.communicate()
    planners = descendants(process.pid)
    process.send_signal(number)
    _, err = process.communicate(timeout=120)
    assert process.returncode == code, err
    assert err.splitlines() == ["inchworm: " + ("terminated" if number == signal.SIGTERM else "interrupted")]
    assert _wait_for(lambda: not any(alive(p) for p in planners), 30), [command_line(p) for p in planners]
    assert list(scratch.iterdir()) == []
    assert not (out / "plan.txt").exists()
    assert not [p for p in out.iterdir() if p.name.endswith(TEMPORARY_SUFFIX)]


def _big_fdr(tmp_path: Path) -> Path:
    problem = tmp_path / "big.yaml"
    problem.write_text("grid: 34\nrobots: 20\napertures: [{at: [0, 0, 1], axis: x}]\ngoal: {reach: [30, 30, 0]}\n")
    return problem


def test_sigterm_and_sigkill_while_writing_fdr(tmp_path, problem_file):
    out = tmp_path / "out"
    for number in (signal.SIGTERM, signal.SIGKILL):
        process, _ = _start(["compile", _big_fdr(tmp_path), "--actions", "paper", "bridge", "--format", "fdr",
                             "-o", out], tmp_path)
        temporaries = lambda: [p for p in out.glob(".output.sas.*")] if out.exists() else []  # noqa: E731
        assert _wait_for(temporaries, 300), process.communicate()
        process.send_signal(number)
        process.communicate(timeout=120)
        assert process.returncode == (ExitCode.TERMINATED if number == signal.SIGTERM else -signal.SIGKILL)
        assert not (out / "output.sas").exists()
    stale = temporaries()
    assert len(stale) == 1 and stale[0].name.endswith(TEMPORARY_SUFFIX), "only SIGKILL leaves one, marked as such"
    write_atomic(out / "other.txt", "x")
    assert not stale[0].exists(), "the next write into its directory removes it (its process is gone)"
    assert main(["compile", str(problem_file(GOOD)), "--format", "fdr", "-o", str(out)]) == ExitCode.OK
    assert sorted(p.name for p in out.iterdir()) == ["other.txt", "output.sas"]


def test_a_file_name_with_a_line_break_stays_in_its_pddl_comment(tmp_path, capsys):
    folder = tmp_path / "two\nlines"
    folder.mkdir()
    problem = folder / "p.yaml"
    problem.write_text(GOOD)
    assert main(["compile", str(problem), "-o", str(tmp_path / "out")]) == ExitCode.OK
    first, second = (tmp_path / "out" / "problem.pddl").read_text().splitlines()[:2]
    assert first.startswith("; inchworm problem from ") and "two\\nlines" in first
    assert second.startswith("(define")
    refused(["compile", folder / "missing.yaml"], capsys, str(folder).replace("\n", "\\n") + "/missing.yaml:1:1",
            "cannot read")
