"""The command line's value types: each refuses a bad value with one line, as argparse reports it."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from inchworm import limits
from inchworm.errors import ExitCode, InchwormError, InputError, quote
from inchworm.files import output_problem
from inchworm.planner.base import MAX_MEGABYTES, MAX_SECONDS, MIN_MEGABYTES

if TYPE_CHECKING:
    from inchworm.task import Task


def seconds(text: str) -> float:
    """A wall-clock time limit: a finite number of seconds from 1 to MAX_SECONDS."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, not {quote(text)}") from None
    if not math.isfinite(value) or not 1 <= value <= MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"the time limit must be from 1 to {MAX_SECONDS:,} seconds, "
                                         f"not {quote(text)} (leave it out for no limit)")
    return value


def megabytes(text: str) -> int:
    """A memory limit: a whole number of MB from MIN_MEGABYTES to MAX_MEGABYTES."""
    try:
        value = int(text.strip()) if len(text) <= 20 else None
    except ValueError:
        value = None
    if value is None:
        raise argparse.ArgumentTypeError(f"expected a whole number of MB, not {quote(text)}")
    if not MIN_MEGABYTES <= value <= MAX_MEGABYTES:
        raise argparse.ArgumentTypeError(f"the memory limit must be from {MIN_MEGABYTES} to {MAX_MEGABYTES:,} MB, "
                                         f"not {quote(text)}")
    return value


def limit_setting(text: str) -> tuple[str, int]:
    """``NAME=VALUE`` for one of the documented limits (``--limit grid_cells=8000000``)."""
    try:
        ((name, value),) = limits.parse([text], "--limit").items()
    except InputError as error:
        raise argparse.ArgumentTypeError(error.message) from None
    return name, value


def output_dir(text: str) -> str:
    """A directory that exists and is writable, or that can be made (nothing is created here)."""
    problem = output_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(f"cannot write to {quote(text)}: {problem}")
    return text


def load_task(args: argparse.Namespace) -> Task:
    """The task the command line names: its problem, packs and variant."""
    from inchworm.task import load

    return load(args.problem, tuple(args.actions), args.variant)


class UsageError(InchwormError):
    """A bad command line: ``inchworm COMMAND: error: message`` on one line."""

    exit_code = ExitCode.BAD_INPUT
