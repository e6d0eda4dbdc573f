"""Hypothesis strategies for hostile inputs and the contract every command keeps on them.

Shared by tests/test_fuzz.py (small, derandomised, in the suite) and benchmarks/fuzz.py (large,
random, once). Commands run in-process through ``inchworm.cli.main.main``; the cases of
tests/scalar_forms.py run through ``run_form_case`` and are judged by ``form_verdict``.
"""

from __future__ import annotations

import contextlib
import io
import random
import re
import signal
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from hypothesis import strategies as st

from inchworm.cli.main import main

ERROR_LINE = re.compile(r"(?:.+:\d+:\d+: .+|inchworm[a-z ]*: error: .+)")
REJECTION_LINE = re.compile(r".+: (?:step \d+ \(.+\): )?.+")  # PLAN: step N (action ...): reason
HOSTILE_NUMBERS = st.sampled_from([0, -1, 10**6, 10**30, -(10**9), 2**63, int("9" * 400), 1.5, float("nan"), True])
HOSTILE_TEXT = st.sampled_from(["x\n", "\x00", "\u2028", "'", '"', "\\", "!!int", "*a", "&a", "é", "x" * 300, ""])
SNIPPETS = ["!!int ten", "!!python/object:x", "!!timestamp bad", "&a [*a]", "*undefined", "\x07", "\x00", "\ufeff",
            "\t", "? [1]", "---\n", "...", "<<: *a", "!!binary aGk=", "\"\\u00\"", "{", "]", ": :", "%YAML 1.1\n",
            "'\n'", ">\n  folded\n", "|\n  lit\n", "0x10", "1e999", ".nan", "~", "2001-12-14", "0o17", "1_000"]


class Hang(BaseException):
    """A command ran past its time bound (a BaseException, so ``main`` cannot turn it into an exit code)."""


@contextlib.contextmanager
def time_bound(seconds: float) -> Iterator[None]:
    def expire(signum, frame):
        raise Hang(f"no answer in {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@dataclass
class Tally:
    """What the fuzz saw, per kind of input (for the benchmark's table)."""

    codes: Counter = field(default_factory=Counter)
    seconds: dict[str, list[float]] = field(default_factory=dict)
    disagreements: int = 0

    def add(self, kind: str, code: int | str, seconds: float) -> None:
        self.codes[(kind, code)] += 1
        self.seconds.setdefault(kind, []).append(seconds)


TALLY = Tally()


def run_command(kind: str, argv: list, allowed: tuple[int, ...], bound: float = 60) -> tuple[int, str]:
    """Run ``inchworm ARGV`` in-process and assert the contract; returns the exit code and stderr."""
    out, err = io.StringIO(), io.StringIO()
    started = time.perf_counter()
    try:
        with time_bound(bound), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in argv])
    except Hang:
        TALLY.add(kind, "hang", time.perf_counter() - started)
        raise
    TALLY.add(kind, code, time.perf_counter() - started)
    message = err.getvalue()
    assert code in allowed, f"exit {code}: {message}"
    lines = message.splitlines()
    if code != 0:
        assert len(lines) == 1, f"exit {code} with {len(lines)} lines: {message!r}"
        assert (ERROR_LINE if code == 2 else REJECTION_LINE).fullmatch(lines[0]), lines[0]
    return code, message


def mutate(text: str, rng: random.Random, times: int) -> str:
    """``text`` with a few random edits: characters and YAML snippets inserted, spans deleted or repeated."""
    for _ in range(times):
        at = rng.randrange(len(text) + 1)
        choice = rng.randrange(5)
        if choice == 0:
            text = text[:at] + rng.choice(SNIPPETS) + text[at:]
        elif choice == 1:
            text = text[:at] + chr(rng.choice([rng.randrange(32, 127), rng.randrange(0, 0x3000)])) + text[at:]
        elif choice == 2:
            text = text[:at] + text[at + rng.randrange(1, 8):]
        elif choice == 3:
            end = min(len(text), at + rng.randrange(1, 30))
            text = text[:end] + text[at:end] + text[end:]
        else:
            text = text[:at] + "\n" + " " * rng.randrange(4) + text[at:]
    return text


def as_yaml(data: object, flow: bool) -> str:
    return yaml.safe_dump(data, default_flow_style=flow, allow_unicode=True, sort_keys=False)


coordinate = st.integers(-1, 7) | HOSTILE_NUMBERS
cell = st.lists(st.integers(0, 6), min_size=3, max_size=3) | st.lists(coordinate, max_size=4) | HOSTILE_TEXT
axis = st.sampled_from(["x", "y", "z"]) | HOSTILE_TEXT | HOSTILE_NUMBERS
pose = st.fixed_dictionaries({"at": cell, "axis": axis}, optional={"extra": st.integers()})
aperture = st.just({"at": [0, 0, 1], "axis": "x"}) | st.just({"at": [0, 1, 1], "axis": "y"}) | pose
obstacle = (st.fixed_dictionaries({"cells": st.lists(cell, max_size=3)})
            | st.fixed_dictionaries({"box": st.fixed_dictionaries({"min": cell, "max": cell})})
            | st.fixed_dictionaries({}, optional={"cells": st.lists(cell), "box": cell}))
goal = st.fixed_dictionaries({}, optional={"reach": cell, "occupied": st.lists(cell, max_size=3),
                                           "robots": st.lists(pose, max_size=2)})
PROBLEM_FIELDS = {
    "grid": st.integers(4, 8) | st.lists(st.integers(1, 8), min_size=3, max_size=3) | HOSTILE_NUMBERS | cell,
    "robots": st.integers(0, 6) | HOSTILE_NUMBERS | HOSTILE_TEXT,
    "apertures": st.lists(aperture, min_size=1, max_size=2) | HOSTILE_TEXT,
    "goal": goal | HOSTILE_TEXT,
    "obstacles": st.lists(obstacle, max_size=2) | HOSTILE_TEXT,
    "structure": st.lists(pose, max_size=3) | HOSTILE_TEXT,
    "colour": HOSTILE_TEXT,
}
VALID_PROBLEM = {"grid": 6, "robots": 4, "apertures": [{"at": [0, 0, 1], "axis": "x"}],
                 "obstacles": [{"cells": [[3, 3, 0]]}], "structure": [{"at": [0, 1, 0], "axis": "x"}],
                 "goal": {"reach": [5, 3, 0]}}


@st.composite
def problem_data(draw) -> dict:
    """A valid problem with some fields dropped or replaced by hostile values."""
    data = dict(VALID_PROBLEM)
    for key, values in PROBLEM_FIELDS.items():
        fate = draw(st.integers(0, 5))
        if fate == 0:
            data[key] = draw(values)
        elif fate == 1 and key in ("obstacles", "structure"):
            data.pop(key)
    if "colour" in data and draw(st.integers(0, 3)):
        data.pop("colour")
    return data


@st.composite
def problem_texts(draw) -> str:
    text = as_yaml(draw(problem_data()), draw(st.booleans()))
    edits = draw(st.sampled_from([0, 0, 1, 2, 5]))
    return mutate(text, random.Random(draw(st.integers(0, 2**32))), edits)


term = st.builds(lambda s, n, u: f"{s}{n}{u}", st.sampled_from(["", "+", "-"]),
                 st.integers(0, 6) | st.sampled_from([33, 10**7, int("9" * 60)]), st.sampled_from(["u", "v", "w", ""]))
span = st.builds(lambda a, b, u: f"{a}..{b}{u}", st.integers(-4, 6), st.integers(-4, 6) | st.just(10**6),
                 st.sampled_from(["u", "v", "w"]))
expression = (st.lists(term | span, min_size=1, max_size=3).map(" ".join)
              | st.lists(st.lists(term | span, min_size=1, max_size=3).map(" ".join), min_size=1, max_size=3).map(", ".join)
              | st.text(alphabet="uvwxyz+-.,0123456789 \n\t\\é", max_size=16) | HOSTILE_TEXT)
SPEC_FIELDS = {
    "name": st.sampled_from(["traverse_pz", "insert", "h0p_2"]) | st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True)
    | HOSTILE_TEXT,
    "employable": st.lists(st.sampled_from(["x", "y", "z", "+z", "-x"]) | HOSTILE_TEXT, max_size=3) | HOSTILE_TEXT,
    "displacement": st.sampled_from(["+2u", "+1u +1w"]) | expression,
    "supported": st.sampled_from(["0..3u -1w", "4u"]) | expression,
    "becomes": st.sampled_from(["structure"]) | HOSTILE_TEXT,
    "free": expression, "occupied": expression, "axis": st.sampled_from(["+u", "-w", "+v"]) | expression,
    "draws_robot": st.booleans() | HOSTILE_TEXT, "description": HOSTILE_TEXT,
}
VALID_SPEC = {"name": "hop", "employable": ["x"], "displacement": "+1u", "supported": "1..4u -1w",
              "becomes": "transit"}


@st.composite
def spec_data(draw) -> dict:
    """A sound spec with some fields replaced or added."""
    data = dict(VALID_SPEC, name=draw(st.sampled_from(["hop", "skip", "jump"])))
    for key, values in SPEC_FIELDS.items():
        if draw(st.integers(0, 9)) == 0:
            data[key] = draw(values)
    return data


@st.composite
def pack_texts(draw) -> str:
    data = draw(spec_data())
    text = as_yaml({"actions": [data, draw(spec_data())]} if draw(st.booleans()) else data, draw(st.booleans()))
    return mutate(text, random.Random(draw(st.integers(0, 2**32))), draw(st.sampled_from([0, 0, 1, 3])))


@st.composite
def plan_bytes(draw, labels: list[str]) -> bytes:
    rng = random.Random(draw(st.integers(0, 2**32)))
    lines = [rng.choice(labels) for _ in range(draw(st.integers(0, 6)))]
    for k in range(len(lines)):
        if rng.random() < 0.3:
            words = lines[k][1:-1].split()
            words[rng.randrange(len(words))] = rng.choice(["x99", "n-1", "x٣", "y", "", "(", "X0", "z" + "9" * 40,
                                                           rng.choice(words)])
            lines[k] = "(" + " ".join(words) + ")"
        if rng.random() < 0.1:
            lines[k] = mutate(lines[k], rng, 2)
        if rng.random() < 0.1:
            lines[k] += " ; comment é"
    text = "\n".join(lines) + rng.choice(["\n", "", "\r\n", "\n\n; end\n"])
    encoding = draw(st.sampled_from(["utf-8", "utf-8", "utf-8", "utf-16", "latin-1"]))
    return text.encode(encoding, errors="replace")


option_values = st.sampled_from(["nan", "inf", "-inf", "1e300", "0", "-5", "1", "60", "0.5", "1e3", "64", "abc", "",
                                 " 7", "9" * 30, "0x10", "1_000", "٣"]) | st.text(max_size=6)
options = st.sampled_from(["--time-limit", "--memory-limit", "--limit", "--variant", "--search", "--via",
                           "--planner", "-o"])


def write(path: Path, content: str | bytes) -> Path:
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8", errors="surrogatepass"))
    return path


# --- every scalar form in every field (issue 20): tests/scalar_forms.py makes the cases ---------------------------

FORM_COMMANDS = {  # the command each kind of file goes through; PATH is the case's file
    "problem": ["validate", "PATH", "EMPTY"],  # the whole problem is read; exit 4: valid, no plan reaches its goal
    "pack": ["actions", "list", "--actions", "paper", "PATH"],
    "schedule": ["validate", "REACH6", "PATH"],
}


def first_scheduled_step() -> dict:
    """The JSON of the first step of a short schedule on examples/reach6.yaml (the schedule template's action)."""
    from inchworm.authoring.differential import random_walk

    from inchworm import load
    from inchworm.simulator import initial_state
    from inchworm.simulator.schedule import schedule_plan
    from inchworm.simulator.schedule_file import to_json

    task = load(Path(__file__).resolve().parent.parent / "examples" / "reach6.yaml")
    walk = [step for step, _ in random_walk(task.problem, task.specs, initial_state(task.problem), 1, random.Random(20))]
    schedule, _ = schedule_plan(task.problem, walk, task.variant.name, require_goal=False)
    return to_json(schedule)["time_steps"][0]["actions"][0]


def form_argv(kind: str, path: Path, work: Path) -> list[str]:
    reach6 = Path(__file__).resolve().parent.parent / "examples" / "reach6.yaml"
    empty = work / "empty-plan.txt"
    if not empty.exists():
        empty.write_text("")
    replace = {"PATH": str(path), "EMPTY": str(empty), "REACH6": str(reach6)}
    return [replace.get(a, a) for a in FORM_COMMANDS[kind]]


def load_sweep_like_the_cli(path: Path) -> tuple[int, str]:
    """What ``inchworm sweep PATH`` does before it starts Dask: read the sweep file (exit 0 or 2, stderr)."""
    from inchworm.errors import InputError, one_line
    from inchworm.sweep.spec import load_sweep

    try:
        load_sweep(path)
    except InputError as error:
        return 2, one_line(str(error)) + "\n"
    return 0, ""


def run_form_case(case, work: Path, bound: float = 60) -> tuple[int, str]:
    """Write ``case`` into ``work`` and run it in-process; returns the exit code and stderr."""
    path = write(work / ("schedule.json" if case.kind == "schedule" else f"{case.kind}.yaml"), case.text)
    if case.kind == "sweep":
        started = time.perf_counter()
        with time_bound(bound):
            try:
                code, message = load_sweep_like_the_cli(path)
            except Exception as error:  # the CLI's catch-all: an internal error
                code, message = 70, f"internal error: {type(error).__name__}: {error}\n"
        TALLY.add("forms:sweep", code, time.perf_counter() - started)
        return code, message
    return run_command(f"forms:{case.kind}", form_argv(case.kind, path, work), allowed=(0, 2, 4, 70), bound=bound)


def form_verdict(case, code: int | str, message: str, path: Path) -> str:
    """'ok', or what breaks the contract of tests/scalar_forms.py for this case and its outcome."""
    lines = message.splitlines()
    if code in (0, 4) and not case.form.refused:
        return "ok"
    if code != 2:
        return "internal" if code in (70, "exception", "crash") else f"exit {code}"
    if len(lines) != 1:
        return "multi-line"
    found = re.fullmatch(r"(.+):(\d+):(\d+): .+", lines[0])
    if found is None or found.group(1) != str(path):
        return "not at a position in the file"
    line, column = int(found.group(2)), int(found.group(3))
    if case.form.refused and (line, column) != (case.line, case.column):
        return f"at {line}:{column}, not at the value's {case.line}:{case.column}"
    return "ok" if 1 <= line <= case.text.count("\n") + 1 else "line out of the file"
