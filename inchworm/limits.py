"""The documented limits on inputs, checked before any work that they bound is done.

Defaults are in ``Limits``; ``INCHWORM_LIMITS="grid_cells=8000000,yaml_nodes=5e6"`` or the
command line's ``--limit NAME=VALUE`` raise (or lower) them; ``using()`` does it in Python.
See docs/cli.md for the table and why each default is what it is.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, fields, replace
from functools import lru_cache

from inchworm.errors import InputError, Position, quote

ENVIRONMENT = "INCHWORM_LIMITS"
MAXIMA = {"number_digits": 3_000}  # 3,000 hexadecimal digits are 3,613 decimal ones, under the 4,300 Python converts


@dataclass(frozen=True)
class Limits:
    """Bounds on the size of any input, each refused in one line when exceeded (docs/cli.md, ``--limit``)."""

    file_bytes: int = 16_000_000  # one input file (problem, pack or plan)
    yaml_nodes: int = 500_000  # values in one YAML file, every alias expanded
    yaml_depth: int = 64  # nesting of lists and mappings
    number_digits: int = 30  # digits of one number in YAML, an expression or a plan
    grid_cells: int = 1_000_000  # X * Y * Z (100 x 100 x 100)
    obstacle_cells: int = 1_000_000  # obstacle cells a problem lists or boxes cover, counted before filling
    robots: int = 10_000  # robots outside at the start
    extent: int = 32  # lattice units any cell of an action spec may lie from the mover's origin
    spec_cells: int = 4_096  # cells one expression of a spec may name
    ground_operators: int = 60_000_000  # estimate: lifted actions x grid cells (x robots for agents)
    plan_line_chars: int = 100_000  # one line of a plan file

    def check(self, name: str, value: int, where: Position, what: str) -> None:
        """Refuse ``value`` of the limit ``name`` at ``where``; ``what`` says what was counted."""
        limit = getattr(self, name)
        if value > limit:
            raise InputError(where, f"{what} is {value:,}, over the limit of {limit:,} "
                                    f"(raise it with --limit {name}=N or {ENVIRONMENT})")


def parse(settings: Sequence[str], where: str) -> dict[str, int]:
    """``["grid_cells=8e6", ...]`` as a dict; unknown names and bad numbers are input errors at ``where``."""
    known = {f.name for f in fields(Limits)}
    result: dict[str, int] = {}
    for setting in settings:
        name, equals, number = (part.strip() for part in setting.partition("="))
        if name not in known or not equals:
            names = ", ".join(sorted(known))
            raise InputError(Position(where, 1, 1), f"expected a limit NAME=VALUE, found {quote(setting)} "
                                                     f"(names: {names})")
        try:
            value = float(number)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value >= 0 and value == int(value)):
            raise InputError(Position(where, 1, 1), f"limit {name} must be a whole number, not {quote(number)}")
        if value > MAXIMA.get(name, math.inf):
            raise InputError(Position(where, 1, 1),
                             f"limit {name} can be at most {MAXIMA[name]:,}, not {quote(number)}")
        result[name] = int(value)
    return result


def _from_environment() -> Limits:
    return _from_text(os.environ.get(ENVIRONMENT, ""))


@lru_cache(maxsize=8)
def _from_text(text: str) -> Limits:
    """The defaults with ``INCHWORM_LIMITS``'s text applied, parsed once per text (every plan line reads them)."""
    return replace(Limits(), **parse([s for s in text.split(",") if s.strip()], f"<{ENVIRONMENT}>"))


_ACTIVE: ContextVar[Limits | None] = ContextVar("inchworm_limits", default=None)


def active() -> Limits:
    """The limits in force: those ``using()`` set, else the defaults with ``INCHWORM_LIMITS`` applied."""
    current = _ACTIVE.get()
    return current if current is not None else _from_environment()


@contextmanager
def using(**overrides: int) -> Iterator[Limits]:
    """Run a block under the active limits with ``overrides`` (``using(grid_cells=8_000_000)``)."""
    for name, value in overrides.items():
        if value > MAXIMA.get(name, math.inf):
            raise ValueError(f"limit {name} can be at most {MAXIMA[name]:,}, not {value}")
    token = _ACTIVE.set(replace(active(), **overrides))
    try:
        yield _ACTIVE.get()
    finally:
        _ACTIVE.reset(token)
