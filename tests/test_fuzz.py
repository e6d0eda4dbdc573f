"""Property-based fuzzing (issue 13): problems, packs, expressions, plans and options never end in an
internal error, a hang or a multi-line message, and ``validate`` agrees with unified-planning.

Derandomised and bounded: 1,070 inputs in well under a minute; ``benchmarks/fuzz.py`` runs the large
random fuzz against the code before issue 13.

Issue 20: every YAML 1.1 scalar form (JSON's in schedules) in every numeric and text field of problems,
packs, sweep files and schedules (tests/scalar_forms.py): a spread of 34 unmarked, 2,265 marked slow,
all 7,431 in ``benchmarks/fuzz.py --forms``.
"""

from __future__ import annotations

import random
import textwrap
from functools import lru_cache
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import EXAMPLES
from inchworm.authoring.differential import random_walk
from fuzzing import (expression, option_values, options, pack_texts, plan_bytes, problem_texts, run_command,
                     time_bound, write)
from inchworm.dsl.expressions import parse
from inchworm.errors import InputError, Position
from inchworm.simulator import initial_state

BOUNDED = settings(deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))


@pytest.mark.slow
@settings(BOUNDED, max_examples=150)
@given(text=problem_texts(), format_=st.sampled_from(["pddl", "pddl", "fdr"]))
def test_problem_files(text, format_, tmp_path):
    problem = write(tmp_path / "problem.yaml", text)
    run_command("problem", ["compile", problem, "--format", format_, "-o", tmp_path / "out"], allowed=(0, 2))


@pytest.mark.slow
@settings(BOUNDED, max_examples=150)
@given(text=pack_texts())
def test_packs(text, tmp_path):
    pack = write(tmp_path / "spec.yaml", text)
    run_command("pack", ["actions", "list", "--actions", "paper", pack], allowed=(0, 2))


@pytest.mark.slow
@settings(BOUNDED, max_examples=500)
@given(text=expression, rule=st.sampled_from(["offset", "cells", "direction", "world_axis"]))
def test_expressions(text, rule):
    with time_bound(10):
        try:
            parse(text, rule, Position("spec.yaml", 3, 15))
        except InputError as error:
            assert "\n" not in str(error) and str(error).startswith("spec.yaml:")


@lru_cache(maxsize=1)
def _reach6_labels() -> list[str]:
    from inchworm import load

    task = load(EXAMPLES / "reach6.yaml")
    rng = random.Random(13)
    labels: list[str] = []
    for _ in range(6):
        labels += [step.label for step, _ in random_walk(task.problem, task.specs, initial_state(task.problem), 8, rng)]
    return sorted(set(labels))


@pytest.mark.slow
@settings(BOUNDED, max_examples=100)
@given(data=st.data())
def test_plan_files(data, tmp_path):
    plan = write(tmp_path / "plan.txt", data.draw(plan_bytes(_reach6_labels())))
    run_command("plan", ["validate", EXAMPLES / "reach6.yaml", plan], allowed=(0, 2, 4))


@pytest.mark.slow
@settings(BOUNDED, max_examples=150)
@given(option=options, value=option_values)
def test_options(option, value, tmp_path):
    missing = tmp_path / "missing.yaml"  # a valid option gets as far as reading the problem
    code, message = run_command("option", ["plan", missing, option, value, "-q"], allowed=(2,))
    assert message.startswith((f"{missing}:1:1: cannot read", "inchworm plan: error: argument")), message


AGREEMENT = """
    grid: [6, 5, 4]
    robots: 3
    apertures: [{at: [0, 0, 1], axis: x}]
    structure: [{at: [0, 1, 0], axis: x}]
    goal: {occupied: [[2, 0, 1]]}
"""  # the first insertion reaches the goal, later moves may leave it: valid and invalid plans alike


@lru_cache(maxsize=4)
def _agreement_task(variant: str, workdir: Path):
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import get_environment

    from inchworm import load

    get_environment().credits_stream = None
    problem = workdir / "agreement.yaml"
    problem.write_text(textwrap.dedent(AGREEMENT))
    task = load(problem, variant=variant)
    domain_file, problem_file = task.write_pddl(workdir / variant)
    reader = PDDLReader()
    return task, reader, reader.parse_problem(str(domain_file), str(problem_file))


@pytest.fixture(scope="module")
def agreement_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("agreement")


@settings(BOUNDED, max_examples=20)
@given(variant=st.sampled_from(["caco", "ncanco"]),
       seed=st.integers(0, 2**32), length=st.integers(0, 6), corruption=st.sampled_from(["none", "drop", "swap", "other"]))
@pytest.mark.slow
def test_validate_agrees_with_unified_planning(variant, seed, length, corruption, agreement_dir):
    from unified_planning.engines.plan_validator import SequentialPlanValidator

    task, reader, up_problem = _agreement_task(variant, agreement_dir)
    rng = random.Random(seed)
    walk = [step.label for step, _ in random_walk(task.problem, task.specs, initial_state(task.problem), length, rng,
                                                  task.variant)]
    pool = [step.label for step, _ in random_walk(task.problem, task.specs, initial_state(task.problem), 6,
                                                  random.Random(seed + 1), task.variant)]
    if walk and corruption == "drop":
        del walk[rng.randrange(len(walk))]
    elif len(walk) > 1 and corruption == "swap":
        i, j = rng.sample(range(len(walk)), 2)
        walk[i], walk[j] = walk[j], walk[i]
    elif walk and pool and corruption == "other":
        walk[rng.randrange(len(walk))] = rng.choice(pool)
    ours = task.validate(walk).ok
    plan = reader.parse_plan_string(up_problem, "\n".join(walk) + "\n")
    theirs = SequentialPlanValidator().validate(up_problem, plan).status.name == "VALID"
    assert ours == theirs, (walk, ours, theirs)


@settings(BOUNDED, max_examples=300)
@given(value=st.text(alphabet="ab+-1 \n\t'\"\\é\x07\u2028", min_size=1, max_size=30),
       style=st.sampled_from([None, '"', "'", "|", ">"]))
def test_positions_inside_strings_point_at_the_character(value, style):
    from inchworm.dsl.source import parse_yaml

    text = yaml.safe_dump({"key": value}, default_style=style, allow_unicode=True, width=12)
    node = parse_yaml(text, "f.yaml").value["key"]
    lines = text.splitlines(keepends=True)
    for index, char in enumerate(node.value):
        if char.isspace():
            continue
        where = node.position_of(index)
        found = lines[where.line - 1][where.column - 1]
        assert found == char or found == "\\", (text, index, where)


# --- every YAML 1.1 scalar form (JSON's in schedules) in every field (issue 20) ------------------------------------

@lru_cache(maxsize=1)
def _form_templates() -> tuple:
    from fuzzing import first_scheduled_step
    from scalar_forms import TEMPLATES, schedule_template

    return tuple(TEMPLATES + [schedule_template(first_scheduled_step())])


@lru_cache(maxsize=1)
def _form_cases() -> tuple:
    from scalar_forms import cases

    return tuple(cases(list(_form_templates())))


@pytest.fixture(scope="module")
def forms_dir(tmp_path_factory) -> Path:
    from scalar_forms import write_terrain_files

    work = tmp_path_factory.mktemp("forms")
    write_terrain_files(work)
    return work


def _check_forms(chosen, work: Path) -> None:
    from fuzzing import form_verdict, run_form_case

    broken = []
    for case in chosen:
        code, message = run_form_case(case, work)
        path = work / ("schedule.json" if case.kind == "schedule" else f"{case.kind}.yaml")
        verdict = form_verdict(case, code, message, path)
        if verdict != "ok":
            broken.append(f"{case.name}: {verdict}: {message[:200]!r}")
    assert not broken, f"{len(broken)} of {len(chosen)}:\n" + "\n".join(broken[:20])


def _check_forms_through_the_cli(chosen, work: Path) -> None:
    """The real ``inchworm`` in a subprocess agrees with the in-process run, exit code and line alike."""
    import subprocess
    import sys

    from fuzzing import form_argv, form_verdict, run_form_case

    for case in chosen:
        code, message = run_form_case(case, work)
        path = work / ("schedule.json" if case.kind == "schedule" else f"{case.kind}.yaml")
        argv = ["sweep", str(path), "-o", str(work / "sweep-out")] if case.kind == "sweep" else form_argv(
            case.kind, path, work)
        done = subprocess.run([sys.executable, "-m", "inchworm.cli.main", *argv], capture_output=True, text=True,
                              timeout=120)
        assert (done.returncode, done.stderr) == (code, message), case.name
        assert form_verdict(case, done.returncode, done.stderr, path) == "ok", (case.name, done.stderr)


def test_every_scalar_form_in_a_sample_of_fields(forms_dir):
    from scalar_forms import sample

    chosen = sample(list(_form_cases()), 8)
    assert {c.kind for c in chosen} == {"problem", "pack", "sweep", "schedule"} and len(chosen) >= 30
    _check_forms(chosen, forms_dir)
    refused = [c for c in chosen if c.form.refused]
    _check_forms_through_the_cli([refused[len(refused) // 2]], forms_dir)


@pytest.mark.slow
def test_every_scalar_form_in_every_field_2000_inputs(forms_dir):
    from scalar_forms import sample

    chosen = sample(list(_form_cases()), 600)
    assert len(chosen) >= 2000
    _check_forms(chosen, forms_dir)
    kinds = {kind: [c for c in chosen if c.kind == kind and (c.form.refused or kind != "sweep")]
             for kind in ("problem", "pack", "sweep", "schedule")}
    _check_forms_through_the_cli([cases[k * 37 % len(cases)] for cases in kinds.values() for k in range(3)], forms_dir)


def test_the_forms_reach_every_field_and_the_templates_are_valid_files(forms_dir):
    """Each template with its defaults is accepted, so that a refusal is the form's doing."""
    from fuzzing import run_form_case
    from scalar_forms import JSON_FORMS, YAML_FORMS, Case, Form, fill

    all_cases = _form_cases()
    assert len(all_cases) >= 2000 and len({(c.kind, c.field) for c in all_cases}) >= 50
    assert len(YAML_FORMS) >= 120 and len(JSON_FORMS) >= 30
    for template in _form_templates():
        slot, value = next(iter(template.defaults.items()))
        text, line, column = fill(template, slot, value)
        code, message = run_form_case(Case(template.kind, slot, Form("default", value), text, line, column), forms_dir)
        assert code in (0, 4), (template.kind, message)


@pytest.mark.parametrize("written, value", [
    ("0x10", 16), ("-0x1F", -31), ("010", 8), ("0b101", 5), ("1:30", 90), ("1_000", 1000), ("+5", 5), ("0o17", "0o17"),
    ("1e3", "1e3"), ("!!float 7", 7.0), ("!!int '7'", 7), ("!!str 7", "7"), ("!!bool off", False), ("!!null ''", None),
    ("2001-12-14", "2001-12-14"), ("1:30.5", 90.5), ("0." + "1" * 10_000, 0.1111111111111111),
])
def test_what_each_scalar_form_reads_as(written, value):
    from inchworm.dsl.source import parse_yaml

    assert parse_yaml(f"a: {written}\n", "f.yaml").value["a"].value == value


@pytest.mark.parametrize("written, message", [
    ("!!bool maybe", "f.yaml:1:4: 'maybe' is not a valid !!bool (true, false, yes, no, on or off)"),
    ("!!null foo", "f.yaml:1:4: 'foo' is not a valid !!null"), ("!!int 0o17", "f.yaml:1:4: '0o17' is not a valid !!int"),
    ("!!int '1:60'", "f.yaml:1:4: '1:60' is not a valid !!int"), ("!!int _", "f.yaml:1:4: '_' is not a valid !!int"),
    ("!!float ''", "f.yaml:1:4: '' is not a valid !!float"), ("!!binary aGk=", "f.yaml:1:4: the YAML tag !!binary"),
    ("0x" + "f" * 31, "f.yaml:1:4: the number of digits is 31, over the limit of 30"),
    ("1" + ":59" * 5000, "f.yaml:1:4: the number of digits is 10,001"),
    ("1" + ":30" * 5000 + ".5", "f.yaml:1:4: the number of digits is 10,001"),
])
def test_forms_that_do_not_fit_are_refused_at_the_value(written, message):
    from inchworm.dsl.source import parse_yaml

    with pytest.raises(InputError) as refused:
        parse_yaml(f"a: {written}\n", "f.yaml")
    assert str(refused.value).startswith(message)


def test_number_digits_stays_within_what_python_converts():
    from inchworm import limits

    with pytest.raises(InputError, match="limit number_digits can be at most 3,000"):
        limits.parse(["number_digits=3001"], "--limit")
    with pytest.raises(ValueError, match="at most 3,000"):
        with limits.using(number_digits=5000):
            pass
    with limits.using(number_digits=3000):
        from inchworm.dsl.source import parse_yaml

        assert parse_yaml("a: 0x" + "f" * 3000, "f.yaml").value["a"].value.bit_length() == 12_000


@pytest.mark.parametrize("text, where, message", [
    ('{"a": "NaN", "b": NaN}', "s.json:1:19", "NaN is not a JSON value"),
    ('{"a": [1,\n -Infinity]}', "s.json:2:2", "-Infinity is not a JSON value"),
    ('{"a": 1' + "0" * 40 + "}", "s.json:1:7", "the number of digits is 41, over the limit of 30"),
    ('{"a": "9999", "b": -' + "9" * 10_000 + "}", "s.json:1:20", "the number of digits is 10,000"),
])
def test_json_forms_that_json_has_not_are_refused_at_the_token(text, where, message):
    from inchworm.dsl.jsonfile import parse_json

    with pytest.raises(InputError) as refused:
        parse_json(text, "s.json")
    assert str(refused.value).startswith(f"{where}: {message}")
