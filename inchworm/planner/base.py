"""What every planner shares: how to plan (``PlanOptions``), what it returns (``Found``), its signature."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm.errors import InputError, Position, quote

if TYPE_CHECKING:
    from inchworm.compiler.task import CompiledTask
    from inchworm.model.state import Step

DEFAULT_PLANNER = "auto"  # the benchmark in docs/assembly.md: it solves what fd solves, and far more
VIAS = ("pddl", "fdr")
MAX_SECONDS = 1_000_000  # about 11.6 days; None means no limit
MIN_MEGABYTES = 64  # below this Fast Downward's Python driver cannot start
MAX_MEGABYTES = 1 << 24  # 16 TB


@dataclass(frozen=True)
class PlanOptions:
    """How to plan; refused in one line when out of range. ``time_limit`` is wall-clock seconds for the whole call."""

    planner: str = DEFAULT_PLANNER
    search: str = "lama"
    via: str = "fdr"  # what Fast Downward reads: our direct FDR, or the PDDL (through its translator)
    time_limit: float | None = None
    memory_limit: int | None = None  # MB
    workdir: Path | None = None  # where Fast Downward's input files go (a temporary directory when None)
    progress: bool = False  # report long work on stderr
    fd_alias: str | None = None  # a Fast Downward alias, passed as it is (instead of search)
    fd_search: str | None = None  # a Fast Downward search string, passed as it is (instead of search)
    started: float | None = None  # time.monotonic() when the command began: the time limit counts from it
    pipeline: bool = True  # the assembly planner re-times its deliveries for a short parallel schedule
    improve: bool = True  # the assembly planner searches on for a shorter plan after its first
    statics: bool = False  # every state of the plan within the frame's capacity (docs/assembly.md, "Statics")

    def __post_init__(self) -> None:
        for reason in (seconds_problem(self.time_limit), megabytes_problem(self.memory_limit)):
            if reason:
                name, message = reason
                raise InputError(Position(f"<{name}>", 1, 1), message)
        if self.via not in VIAS:
            raise InputError(Position("<via>", 1, 1), f"unknown via {quote(self.via)} (known: {', '.join(VIAS)})")

    def remaining(self, start: float | None = None) -> float | None:
        """The wall-clock seconds left of ``time_limit`` since ``start`` (time.monotonic(); default ``started``)."""
        if self.time_limit is None:
            return None
        start = self.started if start is None else start
        return self.time_limit if start is None else self.time_limit - (time.monotonic() - start)


def seconds_problem(value: object) -> tuple[str, str] | None:
    """Why ``value`` is no wall-clock time limit (a finite number of seconds, over 0 and at most MAX_SECONDS, or None).

    The command line asks for at least 1 s; a planner's share of a limit may be less.
    """
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not 0 < value <= MAX_SECONDS:
        return "time_limit", (f"the time limit must be over 0 and at most {MAX_SECONDS:,} seconds, "
                              f"not {quote(repr(value))} (None for no limit)")
    return None


def megabytes_problem(value: object) -> tuple[str, str] | None:
    """Why ``value`` is no memory limit (a whole number of MB from MIN_MEGABYTES to MAX_MEGABYTES, or None)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not MIN_MEGABYTES <= value <= MAX_MEGABYTES:
        return "memory_limit", (f"the memory limit must be a whole number of MB from {MIN_MEGABYTES} to "
                                f"{MAX_MEGABYTES:,}, not {quote(repr(value))} (None for no limit)")
    return None


@dataclass(frozen=True)
class Found:
    """A plan as a planner returns it, before the simulator's replay."""

    steps: tuple[Step, ...]
    planner: str
    detail: str = ""
    statics_checked: bool = False  # check_states has passed every state of exactly these steps


Planner = Callable[["CompiledTask", PlanOptions], Found]
