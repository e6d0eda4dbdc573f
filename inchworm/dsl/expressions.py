"""The lark grammar of offsets, cell sets and directions, and its typed results."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import TYPE_CHECKING

from lark import Lark, Token, Transformer, UnexpectedInput, v_args

from inchworm import limits
from inchworm.errors import InputError, Position, quote

if TYPE_CHECKING:
    from inchworm.dsl.source import Node

UNITS = "uvw"
AXES = "xyz"


@dataclass(frozen=True, order=True)
class Vec:
    """A vector in the mover's local frame (forward u, lateral v, up w)."""

    u: int = 0
    v: int = 0
    w: int = 0

    def __add__(self, other: Vec) -> Vec:
        return Vec(self.u + other.u, self.v + other.v, self.w + other.w)

    def scaled(self, k: int) -> Vec:
        return Vec(self.u * k, self.v * k, self.w * k)

    def as_tuple(self) -> tuple[int, int, int]:
        return (self.u, self.v, self.w)


@dataclass(frozen=True)
class LocalDirection:
    """A signed axis of the mover's local frame: ``+u``, ``-w``..."""

    unit: str  # "u", "v" or "w"
    sign: int  # +1 or -1

    def vector(self) -> Vec:
        return Vec(**{self.unit: self.sign})


@dataclass(frozen=True)
class WorldAxis:
    """A world axis an action is employable along, with its sign, or both signs."""

    axis: str  # "x", "y" or "z"
    sign: int | None  # None: both directions


class ExpressionError(Exception):
    """An error at the character ``index`` of the expression."""

    def __init__(self, index: int, message: str) -> None:
        self.index, self.message = index, message
        super().__init__(message)


def _sign(token: Token | None) -> int:
    return -1 if token is not None and str(token) == "-" else 1


def _number(sign: Token | None, token: Token) -> int:
    """A signed INT token, refused when it has too many digits or lies beyond the extent limit."""
    active = limits.active()
    if len(token) > active.number_digits:
        raise ExpressionError(token.start_pos, f"a number of {len(token):,} digits (the limit is "
                                               f"{active.number_digits}: --limit number_digits=N)")
    value = _sign(sign) * int(token)
    if abs(value) > active.extent:
        raise ExpressionError(token.start_pos, f"{value} lies farther than {active.extent} lattice units from the "
                                               "mover (--limit extent=N)")
    return value


@v_args(inline=True)
class _ToObjects(Transformer):
    def term(self, *tokens: Token) -> tuple[str, int, Token]:
        sign = next((t for t in tokens if t.type == "SIGN"), None)
        number = next(t for t in tokens if t.type == "INT")
        unit = next((t for t in tokens if t.type == "UNIT"), None)
        value = _number(sign, number)
        if unit is None:
            if value != 0:
                raise ExpressionError(number.start_pos, f"'{number}' needs a unit: u, v or w")
            return ("", 0, number)
        return (str(unit), value, unit)

    def offset(self, *terms: tuple[str, int, Token]) -> Vec:
        return Vec(**_per_unit(terms))

    def span(self, *tokens: Token) -> tuple[str, range, Token]:
        values: list[int] = []
        sign: Token | None = None
        unit: Token | None = None
        for token in tokens:
            if token.type == "SIGN":
                sign = token
            elif token.type == "INT":
                values.append(_number(sign, token))
                sign = None
            elif token.type == "UNIT":
                unit = token
        first = tokens[0]
        low, high = values[0], values[-1]
        if low > high:
            raise ExpressionError(first.start_pos, f"empty range {low}..{high}: write the low end first")
        if unit is None:
            if (low, high) != (0, 0):
                raise ExpressionError(first.start_pos, "a range needs a unit: u, v or w")
            return ("", range(0, 1), first)
        return (str(unit), range(low, high + 1), unit)

    def cell(self, *spans: tuple[str, range, Token]) -> list[Vec]:
        ranges = _per_unit(spans, default=range(0, 1))
        count = len(ranges["u"]) * len(ranges["v"]) * len(ranges["w"])
        if count > limits.active().spec_cells:
            raise ExpressionError(spans[0][2].start_pos, f"these ranges name {count:,} cells (the limit is "
                                                         f"{limits.active().spec_cells:,}: --limit spec_cells=N)")
        return [Vec(u, v, w) for u in ranges["u"] for v in ranges["v"] for w in ranges["w"]]

    def cells(self, *groups: list[Vec]) -> tuple[Vec, ...]:
        seen: dict[Vec, None] = {}
        for group in groups:
            for cell in group:
                seen.setdefault(cell)
        limit = limits.active().spec_cells
        if len(seen) > limit:
            raise ExpressionError(0, f"the expression names {len(seen):,} cells (the limit is {limit:,}: "
                                     "--limit spec_cells=N)")
        return tuple(seen)

    def direction(self, *tokens: Token) -> LocalDirection:
        sign = next((t for t in tokens if t.type == "SIGN"), None)
        unit = next(t for t in tokens if t.type == "UNIT")
        return LocalDirection(str(unit), _sign(sign))

    def world_axis(self, *tokens: Token) -> WorldAxis:
        sign = next((t for t in tokens if t.type == "SIGN"), None)
        axis = next(t for t in tokens if t.type == "AXIS")
        return WorldAxis(str(axis), None if sign is None else _sign(sign))


def _per_unit(items, default=0) -> dict:
    result = {unit: default for unit in UNITS}
    seen: set[str] = set()
    for unit, value, token in items:
        if not unit:
            continue
        if unit in seen:
            raise ExpressionError(token.start_pos, f"the unit '{unit}' appears twice")
        seen.add(unit)
        result[unit] = value
    return result


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = resources.files("inchworm.dsl").joinpath("expressions.lark").read_text(encoding="utf-8")
    return Lark(grammar, start=["offset", "cells", "direction", "world_axis"], parser="lalr")


_EXPECTED = {
    "offset": "an offset such as '+4u -1w'",
    "cells": "cells such as '1..4u -1w, 5u'",
    "direction": "a direction such as '+u' or '-w'",
    "world_axis": "an axis such as 'x' or '+z'",
}


def parse(text: str, start: str, where: Position | Node):
    """Parse ``text`` as the rule ``start``; errors point into the YAML file at ``where``.

    ``where`` is the string's node (errors then point at the very character, also inside
    folded or escaped strings) or the position of its first character.
    """
    try:
        tree = _parser().parse(text, start=start)
        return _ToObjects().transform(tree)
    except UnexpectedInput as error:
        index = getattr(error, "pos_in_stream", None)
        index = len(text) if index is None else index
        found = "the end of the expression" if index >= len(text) else quote(text[index])
        raise InputError(_locate(where, text, index), f"expected {_EXPECTED[start]}, found {found}") from None
    except ExpressionError as error:
        raise InputError(_locate(where, text, error.index), error.message) from None
    except Exception as error:  # lark wraps transformer errors in VisitError
        inner = getattr(error, "orig_exc", None)
        if isinstance(inner, ExpressionError):
            raise InputError(_locate(where, text, inner.index), inner.message) from None
        raise


def _locate(where: Position | Node, text: str, index: int) -> Position:
    if not isinstance(where, Position):
        return where.position_of(min(index, len(text) - 1)) if text else where.pos
    before = text[:index]
    line_start = before.rfind("\n") + 1
    if line_start == 0:
        return Position(where.file, where.line, where.column + index)
    return Position(where.file, where.line + before.count("\n"), index - line_start + 1)
