"""The lark grammar of offsets, cell sets and directions, and its typed results."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

from lark import Lark, Token, Transformer, UnexpectedInput, v_args

from inchworm.errors import InputError, Position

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
    unit: str  # "u", "v" or "w"
    sign: int  # +1 or -1

    def vector(self) -> Vec:
        return Vec(**{self.unit: self.sign})


@dataclass(frozen=True)
class WorldAxis:
    axis: str  # "x", "y" or "z"
    sign: int | None  # None: both directions


class ExpressionError(Exception):
    def __init__(self, line: int, column: int, message: str) -> None:
        self.line, self.column, self.message = line, column, message
        super().__init__(message)


def _sign(token: Token | None) -> int:
    return -1 if token is not None and str(token) == "-" else 1


@v_args(inline=True)
class _ToObjects(Transformer):
    def term(self, *tokens: Token) -> tuple[str, int, Token]:
        sign = next((t for t in tokens if t.type == "SIGN"), None)
        number = next(t for t in tokens if t.type == "INT")
        unit = next((t for t in tokens if t.type == "UNIT"), None)
        value = _sign(sign) * int(number)
        if unit is None:
            if value != 0:
                raise ExpressionError(number.line, number.column, f"'{number}' needs a unit: u, v or w")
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
                values.append(_sign(sign) * int(token))
                sign = None
            elif token.type == "UNIT":
                unit = token
        first = tokens[0]
        low, high = values[0], values[-1]
        if low > high:
            raise ExpressionError(first.line, first.column, f"empty range {low}..{high}: write the low end first")
        if unit is None:
            if (low, high) != (0, 0):
                raise ExpressionError(first.line, first.column, "a range needs a unit: u, v or w")
            return ("", range(0, 1), first)
        return (str(unit), range(low, high + 1), unit)

    def cell(self, *spans: tuple[str, range, Token]) -> list[Vec]:
        ranges = _per_unit(spans, default=range(0, 1))
        return [Vec(u, v, w) for u in ranges["u"] for v in ranges["v"] for w in ranges["w"]]

    def cells(self, *groups: list[Vec]) -> tuple[Vec, ...]:
        seen: dict[Vec, None] = {}
        for group in groups:
            for cell in group:
                seen.setdefault(cell)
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
            raise ExpressionError(token.line, token.column, f"the unit '{unit}' appears twice")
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


def parse(text: str, start: str, where: Position):
    """Parse ``text`` as the rule ``start``; errors point into the YAML file at ``where``."""
    try:
        tree = _parser().parse(text, start=start)
        return _ToObjects().transform(tree)
    except UnexpectedInput as error:
        line, column = getattr(error, "line", 1), getattr(error, "column", 1)
        found = _found(text, error)
        raise InputError(_shift(where, line, column), f"expected {_EXPECTED[start]}, found {found}") from None
    except ExpressionError as error:
        raise InputError(_shift(where, error.line, error.column), error.message) from None
    except Exception as error:  # lark wraps transformer errors in VisitError
        inner = getattr(error, "orig_exc", None)
        if isinstance(inner, ExpressionError):
            raise InputError(_shift(where, inner.line, inner.column), inner.message) from None
        raise


def _found(text: str, error: UnexpectedInput) -> str:
    position = getattr(error, "pos_in_stream", None)
    if position is None or position >= len(text):
        return "the end of the expression"
    return repr(text[position])


def _shift(where: Position, line: int, column: int) -> Position:
    if line is None or line < 1:
        return where
    if line == 1:
        return Position(where.file, where.line, where.column + (column or 1) - 1)
    return Position(where.file, where.line + line - 1, column or 1)
