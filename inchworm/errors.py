"""Errors that reach the user as one line, and the exit codes of the command line."""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

QUOTE_LIMIT = 60  # characters of a quoted value shown in a message
MESSAGE_LIMIT = 1000  # characters of a whole message


class ExitCode(IntEnum):
    """The exit codes of the command line (docs/cli.md)."""

    OK = 0
    NO_PLAN = 1  # the task is unsolvable, or the search space was exhausted
    BAD_INPUT = 2  # malformed YAML, grammar error, unknown action, pose outside the grid...
    LIMIT = 3  # time or memory limit reached
    PLAN_REJECTED = 4  # the simulator rejected a plan
    INTERNAL = 70  # a bug in inchworm or an unexpected planner failure
    INTERRUPTED = 130  # SIGINT (Ctrl-C): 128 + 2, as shells report it
    TERMINATED = 143  # SIGTERM: 128 + 15


def escape(text: str) -> str:
    """``text`` with line breaks, tabs and other control characters written as escapes."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def quote(value: object, limit: int = QUOTE_LIMIT) -> str:
    """A value for a message: in quotes, escaped, cut to ``limit`` characters with its full length."""
    text = value if isinstance(value, str) else str(value)
    mark = '"' if "'" in text[:limit] and '"' not in text[:limit] else "'"
    if len(text) > limit:
        return f"{mark}{escape(text[:limit])}...{mark} ({len(text):,} characters)"
    return f"{mark}{escape(text)}{mark}"


def one_line(message: str, limit: int = MESSAGE_LIMIT) -> str:
    """A message fit for one line of stderr: escaped, and cut when longer than ``limit``."""
    text = escape(message)
    return text if len(text) <= limit else text[:limit] + f"... ({len(text):,} characters)"


class Position(NamedTuple):
    """1-based line and column inside a file (a tuple: every YAML value has one, so it must be cheap)."""

    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{escape(self.file)}:{self.line}:{self.column}"


class InchwormError(Exception):
    """An error that reaches the user as one line and exits with ``exit_code``."""

    exit_code = ExitCode.INTERNAL


class InputError(InchwormError):
    """Bad input, reported as ``FILE:LINE:COL: message``."""

    exit_code = ExitCode.BAD_INPUT

    def __init__(self, where: Position | str, message: str) -> None:
        self.where = where
        self.message = one_line(message)
        super().__init__(f"{where}: {self.message}")


class PlannerError(InchwormError):
    """A planner's failure that is neither a limit nor a proof of no plan, with the exit code to report."""

    def __init__(self, message: str, exit_code: ExitCode) -> None:
        self.exit_code = exit_code
        super().__init__(message)


class NoPlanError(InchwormError):
    """The planner proved the task unsolvable or exhausted its search space; ``proof=False`` when only an
    incomplete search came up empty (the task may still have a plan another planner finds)."""

    exit_code = ExitCode.NO_PLAN

    def __init__(self, message: str, proof: bool = True) -> None:
        self.proof = proof
        super().__init__(message)


class LimitError(InchwormError):
    """A time or memory limit struck before a plan was found."""

    exit_code = ExitCode.LIMIT


class Terminated(BaseException):
    """SIGTERM, raised from the signal handler so ``finally`` blocks clean up (like KeyboardInterrupt)."""


class PlanRejected(InchwormError):
    """The simulator refused a plan: ``PLAN: step N (action ...): reason``."""

    exit_code = ExitCode.PLAN_REJECTED

    def __init__(self, replay, labels: list[str], plan_name: str) -> None:
        self.replay = replay
        step = replay.failed_step
        if step is not None and 1 <= step <= len(labels):
            message = f"{plan_name}: step {step} {labels[step - 1]}: {replay.reason}"
        else:
            message = f"{plan_name}: {replay.reason}"
        super().__init__(message)
