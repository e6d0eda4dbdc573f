"""The large fuzz of issue 13: random hostile inputs of every kind, run once, against a baseline commit.

    python benchmarks/fuzz.py --examples 250 --baseline 7e3628d    # ~1,250 inputs, the code before issue 13
    python benchmarks/fuzz.py --examples 20                         # smoke run
    python benchmarks/fuzz.py --forms --baseline 329b26d            # issue 20: every scalar form in every field

``--forms`` runs instead every case of tests/scalar_forms.py (7,431: each YAML 1.1 scalar form, and
JSON's in schedules, in each numeric and text field of problems, packs, sweep files and schedules)
and writes benchmarks/results/fuzz_forms.csv.

Inputs come from the strategies of tests/fuzzing.py (not derandomised: a new sample each run).
Each runs in-process through ``inchworm.cli.main.main`` under a 30 s alarm; the baseline
(``git archive COMMIT``) runs the same inputs in one subprocess under a 3 GB address-space
limit. Prints two tables and writes benchmarks/results/fuzz.csv (per kind of input) and
fuzz_bombs.csv (the resource attacks of the issue, one by one); also checks ``validate``
against unified-planning's validator on random, corrupted plans.
"""

from __future__ import annotations

import argparse
import csv
import json
import random
import statistics
import subprocess
import sys
import tarfile
import tempfile
import textwrap
import time
from io import BytesIO
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "benchmarks")]

import fuzzing  # noqa: E402
from machine import describe  # noqa: E402

KINDS = ("problem", "pack", "plan", "option", "expression", "bomb")
GOOD = "grid: 6\nrobots: 4\napertures: [{at: [0, 0, 1], axis: x}]\ngoal: {reach: [5, 3, 0]}\n"
SPEC = 'name: hop\nemployable: [x]\ndisplacement: "+1u"\nsupported: "1..4u -1w"\nbecomes: transit\n'
LAUGHS = ('a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
          + "".join(f"{n}: &{n} [{', '.join(['*' + p] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi")))
BOX = "obstacles: [{box: {min: [0, 0, 2], max: [99, 99, 99]}}]\n"
WITHIN_LIMITS = {"an obstacle box of 980,000 cells (within the limits)"}
BOMBS = {  # the resource attacks of issue 13's table: a few hundred bytes that used to take memory or time
    "alias bomb in a problem": ("problem", GOOD + LAUGHS.replace("a: &a", "x: &a")),
    "alias bomb in a pack": ("pack", LAUGHS),
    "grid: 500": ("problem", GOOD.replace("grid: 6", "grid: 500")),
    "an obstacle box of 980,000 cells (within the limits)": ("problem", GOOD.replace("grid: 6", "grid: 100") + BOX),
    "two boxes of 980,000 cells": ("problem", GOOD.replace("grid: 6", "grid: 100") + BOX.replace("]\n", ", " + BOX[12:])),
    "free: 4..10000000u": ("pack", SPEC.replace("supported:", 'free: "4..10000000u"\nsupported:')),
    "displacement: +1000000u": ("pack", SPEC.replace('"+1u"', '"+1000000u"')),
    "5,000-digit grid": ("problem", GOOD.replace("grid: 6", "grid: " + "9" * 5000)),
    "lists nested 1,000 deep": ("problem", GOOD + "structure: " + "[" * 1000 + "]" * 1000 + "\n"),
    "20 MB problem file": ("problem", GOOD + "obstacles: [" + ", ".join(["{cells: [[3, 3, 3]]}"] * 900_000) + "]\n"),
}
RULES = ("offset", "cells", "direction", "world_axis")


def collect(strategy, count: int) -> list:
    """``count`` examples drawn by Hypothesis (its generation, without a test to pass)."""
    found: list = []

    @settings(max_examples=count, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(strategy)
    def keep(example):
        found.append(example)

    keep()
    return found[:count]


def cases(count: int, work: Path) -> list[dict]:
    """Input files and the command line of each, for every kind."""
    reach6 = ROOT / "examples" / "reach6.yaml"
    out = work / "out"
    labels = sorted({line for line in _labels(reach6)})
    made: list[dict] = []
    for k, (text, fmt) in enumerate(collect(st.tuples(fuzzing.problem_texts(), st.sampled_from(["pddl", "fdr"])), count)):
        path = fuzzing.write(work / f"problem{k}.yaml", text)
        made.append({"kind": "problem", "argv": ["compile", str(path), "--format", fmt, "-o", str(out)], "allowed": [0, 2]})
    for k, text in enumerate(collect(fuzzing.pack_texts(), count)):
        path = fuzzing.write(work / f"pack{k}.yaml", text)
        made.append({"kind": "pack", "argv": ["actions", "list", "--actions", "paper", str(path)], "allowed": [0, 2]})
    for k, data in enumerate(collect(fuzzing.plan_bytes(labels), count)):
        path = fuzzing.write(work / f"plan{k}.txt", data)
        made.append({"kind": "plan", "argv": ["validate", str(reach6), str(path)], "allowed": [0, 2, 4]})
    for option, value in collect(st.tuples(fuzzing.options, fuzzing.option_values), count):
        made.append({"kind": "option", "argv": ["plan", str(work / "missing.yaml"), option, value], "allowed": [2]})
    for text, rule in collect(st.tuples(fuzzing.expression, st.sampled_from(RULES)), count):
        made.append({"kind": "expression", "text": text, "rule": rule, "allowed": [0, 2]})
    for k, (name, (kind, text)) in enumerate(BOMBS.items()):
        path = fuzzing.write(work / f"bomb{k}.yaml", text)
        argv = ["compile", str(path), "--format", "fdr", "-o", str(out)] if kind == "problem" else (
            ["actions", "list", "--actions", "paper", str(path)])
        made.append({"kind": "bomb", "name": name, "argv": argv, "allowed": [0, 2] if name in WITHIN_LIMITS else [2]})
    return made


def _labels(problem: Path) -> list[str]:
    from inchworm.authoring.differential import random_walk

    from inchworm import load
    from inchworm.simulator import initial_state

    task = load(problem)
    rng = random.Random(13)
    return [s.label for _ in range(6) for s, _ in random_walk(task.problem, task.specs, initial_state(task.problem), 8, rng)]


RUNNER = textwrap.dedent('''
    import contextlib, io, json, resource, signal, sys, time
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
    from inchworm.cli.main import main
    from inchworm.dsl.expressions import parse
    from inchworm.errors import InputError, Position

    class Hang(BaseException):
        pass

    def expire(signum, frame):
        raise Hang()

    signal.signal(signal.SIGALRM, expire)
    for line in sys.stdin:
        case = json.loads(line)
        out, err = io.StringIO(), io.StringIO()
        started = time.perf_counter()
        signal.alarm(30)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                if case["kind"] == "forms:sweep":  # what `inchworm sweep` reads before it starts Dask
                    from inchworm.sweep.spec import load_sweep
                    try:
                        load_sweep(case["path"])
                        code = 0
                    except InputError as error:
                        print(str(error), file=sys.stderr)
                        code = 2
                elif case["kind"] == "expression":
                    try:
                        parse(case["text"], case["rule"], Position("spec.yaml", 3, 15))
                        code = 0
                    except InputError as error:
                        print(str(error), file=sys.stderr)
                        code = 2
                else:
                    code = main(case["argv"])
        except SystemExit as done:
            code = done.code if isinstance(done.code, int) else 2
        except Hang:
            code = "hang"
        except BaseException as error:
            code = "exception"
            err.write(f"{type(error).__name__}: {error}\\n")
        finally:
            signal.alarm(0)
        print(json.dumps({"code": code, "stderr": err.getvalue()[-2000:], "seconds": time.perf_counter() - started}),
              flush=True)
''')


def run_all(made: list[dict], python_path: Path, work: Path) -> list[dict]:
    """Every case through the code at ``python_path``, in one interpreter."""
    env = {"PYTHONPATH": str(python_path), "PATH": "/usr/bin:/bin"}
    lines = "".join(json.dumps(c) + "\n" for c in made)
    done = subprocess.run([sys.executable, "-c", RUNNER], input=lines, capture_output=True, text=True, env=env,
                          cwd=work)
    results = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    if len(results) < len(made):  # the interpreter died (memory, a crash): the rest count as internal errors
        results += [{"code": "crash", "stderr": done.stderr[-500:], "seconds": 0.0}] * (len(made) - len(results))
    return results


def judge(case: dict, result: dict) -> str:
    """ok, internal, hang, multi-line or bad-format: the contract of issue 13 for one run."""
    code, lines = result["code"], result["stderr"].splitlines()
    if code == "hang":
        return "hang"
    if code not in case["allowed"]:
        return "internal" if code in (70, "exception", "crash") or not isinstance(code, int) else f"exit {code}"
    if code != 0:
        if len(lines) != 1:
            return "multi-line"
        pattern = fuzzing.ERROR_LINE if code == 2 else fuzzing.REJECTION_LINE
        if not pattern.fullmatch(lines[0]):
            return "bad-format"
    return "ok"


def agreement(count: int, work: Path) -> tuple[int, int, int]:
    """Random, corrupted plans: (valid, invalid, disagreements) of validate against unified-planning."""
    from inchworm.authoring.differential import random_walk
    from unified_planning.engines.plan_validator import SequentialPlanValidator
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import get_environment

    from inchworm import load
    from inchworm.simulator import initial_state
    from test_fuzz import AGREEMENT

    get_environment().credits_stream = None
    problem = work / "agreement.yaml"
    problem.write_text(textwrap.dedent(AGREEMENT))
    tally = [0, 0, 0]
    rng = random.Random()
    for variant in ("caco", "ncaco", "canco", "ncanco"):
        task = load(problem, variant=variant)
        reader = PDDLReader()
        up = reader.parse_problem(*map(str, task.write_pddl(work / variant)))
        for _ in range(count // 4):
            walk = [s.label for s, _ in random_walk(task.problem, task.specs, initial_state(task.problem),
                                                    rng.randint(0, 6), rng, task.variant)]
            pool = [s.label for s, _ in random_walk(task.problem, task.specs, initial_state(task.problem), 6, rng,
                                                    task.variant)]
            if walk and rng.random() < 0.5:
                walk[rng.randrange(len(walk))] = rng.choice(pool) if pool and rng.random() < 0.5 else walk[-1]
            ours = task.validate(walk).ok
            theirs = SequentialPlanValidator().validate(up, reader.parse_plan_string(up, "\n".join(walk) + "\n"))
            tally[0 if ours else 1] += 1
            tally[2] += ours != (theirs.status.name == "VALID")
    return tuple(tally)


def summarise(made: list[dict], results: list[dict], version: str) -> list[dict]:
    rows = []
    for kind in KINDS:
        pairs = [(c, r) for c, r in zip(made, results) if c["kind"] == kind]
        verdicts = [judge(c, r) for c, r in pairs]
        codes = [r["code"] for _, r in pairs]
        times = sorted(r["seconds"] * 1000 for _, r in pairs)
        rows.append({
            "version": version, "kind": kind, "inputs": len(pairs),
            "exit_0": codes.count(0), "exit_2": codes.count(2), "exit_4": codes.count(4),
            "internal": verdicts.count("internal"), "hangs": verdicts.count("hang"),
            "multi_line": verdicts.count("multi-line"), "bad_format": verdicts.count("bad-format"),
            "other": sum(v.startswith("exit") for v in verdicts),
            "median_ms": round(statistics.median(times), 1) if times else 0,
            "max_ms": round(times[-1], 1) if times else 0,
        })
    return rows


def bomb_rows(made: list[dict], results: list[dict], version: str) -> list[dict]:
    return [{"version": version, "input": c["name"], "verdict": judge(c, r), "exit": r["code"],
             "seconds": round(r["seconds"], 2), "message": (r["stderr"].splitlines() or [""])[-1][:90]}
            for c, r in zip(made, results) if c["kind"] == "bomb"]


def table(rows: list[dict]) -> str:
    header = list(rows[0])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(row[h]).replace("|", "/") for h in header) + " |" for row in rows]
    return "\n".join(lines)


def form_cases(work: Path) -> tuple[list[dict], list]:
    """Every case of tests/scalar_forms.py written to a file, with its command line (as ``cases``)."""
    import scalar_forms

    folder = work / "forms"
    folder.mkdir()
    scalar_forms.write_terrain_files(folder)
    all_cases = scalar_forms.cases(scalar_forms.TEMPLATES + [scalar_forms.schedule_template(
        fuzzing.first_scheduled_step())])
    made = []
    for k, case in enumerate(all_cases):
        path = fuzzing.write(folder / f"{case.kind}{k}.{'json' if case.kind == 'schedule' else 'yaml'}", case.text)
        argv = [] if case.kind == "sweep" else fuzzing.form_argv(case.kind, path, folder)
        made.append({"kind": f"forms:{case.kind}", "argv": argv, "path": str(path), "allowed": [0, 2, 4]})
    return made, all_cases


def form_rows(made: list[dict], all_cases: list, results: list[dict], version: str) -> list[dict]:
    rows = []
    for kind in ("problem", "pack", "sweep", "schedule"):
        verdicts = [("hang" if r["code"] == "hang" else fuzzing.form_verdict(c, r["code"], r["stderr"], Path(m["path"])),
                     r["code"]) for m, c, r in zip(made, all_cases, results) if c.kind == kind]
        rows.append({"version": version, "kind": kind, "inputs": len(verdicts),
                     "accepted": sum(code in (0, 4) for _, code in verdicts),
                     "refused": sum(code == 2 for _, code in verdicts),
                     "internal": sum(v == "internal" for v, _ in verdicts), "hangs": sum(v == "hang" for v, _ in verdicts),
                     "off_position": sum(v.startswith("at ") for v, _ in verdicts),
                     "other": sum(v not in ("ok", "internal", "hang") and not v.startswith("at ") for v, _ in verdicts)})
    return rows


def run_forms(args: argparse.Namespace) -> None:
    with tempfile.TemporaryDirectory(prefix="inchworm-fuzz-") as scratch:
        work = Path(scratch)
        made, all_cases = form_cases(work)
        started = time.perf_counter()
        rows = form_rows(made, all_cases, run_all(made, ROOT, work), "current")
        seconds = time.perf_counter() - started
        if args.baseline:
            base = work / "baseline"
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline], capture_output=True, check=True)
            tarfile.open(fileobj=BytesIO(archive.stdout)).extractall(base)
            rows = form_rows(made, all_cases, run_all(made, base, work), args.baseline) + rows
    print(f"Machine: {describe()} (shared with other work).")
    print(f"{len(made)} inputs (every scalar form in every field), {seconds:.0f} s on the current code\n")
    print(table(rows))
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "fuzz_forms.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--examples", type=int, default=250, help="inputs per kind")
    parser.add_argument("--baseline", default=None, metavar="COMMIT", help="also run the inputs on this commit")
    parser.add_argument("--agreement", type=int, default=200, help="random plans checked against unified-planning")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    parser.add_argument("--forms", action="store_true", help="every scalar form in every field instead (issue 20)")
    args = parser.parse_args()
    if args.forms:
        return run_forms(args)
    with tempfile.TemporaryDirectory(prefix="inchworm-fuzz-") as scratch:
        work = Path(scratch)
        made = cases(args.examples, work)
        started = time.perf_counter()
        current = run_all(made, ROOT, work)
        seconds = time.perf_counter() - started
        rows, bombs = summarise(made, current, "current"), bomb_rows(made, current, "current")
        if args.baseline:
            base = work / "baseline"
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline], capture_output=True, check=True)
            tarfile.open(fileobj=BytesIO(archive.stdout)).extractall(base)
            old = run_all(made, base, work)
            rows = summarise(made, old, args.baseline) + rows
            bombs = [row for pair in zip(bomb_rows(made, old, args.baseline), bombs) for row in pair]
        valid, invalid, disagreements = agreement(args.agreement, work)
    header = list(rows[0])
    print(f"Machine: {describe()} (shared with other work).")
    print(f"{len(made)} inputs, {seconds:.0f} s on the current code; "
          f"validate vs unified-planning: {valid} valid + {invalid} invalid plans, {disagreements} disagreements\n")
    print(table(rows) + "\n\n" + table(bombs))
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "fuzz_bombs.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(bombs[0]))
        writer.writeheader()
        writer.writerows(bombs)
    with open(args.out / "fuzz.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=header + ["plans_valid", "plans_invalid", "up_disagreements"])
        writer.writeheader()
        for row in rows:
            writer.writerow({**row, "plans_valid": valid, "plans_invalid": invalid, "up_disagreements": disagreements})


if __name__ == "__main__":
    main()
