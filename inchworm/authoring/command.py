"""The two authoring commands, ``actions check`` and ``actions test``, over loaded packs (docs/cli.md)."""

from __future__ import annotations

import argparse

from inchworm.errors import ExitCode, quote

MAX_PLANS = 100_000


def plan_count(text: str) -> int:
    """``--plans N``: a whole number of random plans per variant, 1 to MAX_PLANS."""
    value = int(text) if text.strip().isdigit() and len(text) <= 9 else 0
    if not 1 <= value <= MAX_PLANS:
        raise argparse.ArgumentTypeError(f"expected a whole number of plans from 1 to {MAX_PLANS:,}, not {quote(text)}")
    return value


def check_command(packs: list[str], problem: str | None) -> int:
    """Print every finding, then a summary; exit 2 when there is an error."""
    from inchworm.authoring.check import check
    from inchworm.dsl.packs import load_actions
    from inchworm.model.problem import load_problem

    specs = load_actions(tuple(packs))
    report = check(specs, None if problem is None else load_problem(problem))
    for finding in report.findings:
        print(finding)
    print(report.summary())
    return ExitCode.BAD_INPUT if report.count("error") else ExitCode.OK


def test_command(packs: list[str], problem: str | None, plans: int, seed: int, full_validator: bool) -> int:
    """Exit 0 when every verdict agrees, 1 at the first disagreement (shown)."""
    from inchworm.authoring.pack_test import run
    from inchworm.dsl.packs import load_actions
    from inchworm.model.problem import load_problem

    specs = load_actions(tuple(packs))
    return run(specs, None if problem is None else load_problem(problem), plans, seed, full_validator,
               out=lambda line: print(line, flush=True))
