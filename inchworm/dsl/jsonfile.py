"""JSON files (schedules) read with positions: JSON's own forms only, integers within ``number_digits``.

Python's ``json`` also reads ``NaN`` and ``Infinity``, which JSON has not, and fails with a
``ValueError`` (not a decode error) on an integer over 4,300 digits; both are refused here
at the token. Positions of values come from the YAML tree of the same text.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from typing import Any

from inchworm import limits
from inchworm.dsl.source import parse_yaml, position_in
from inchworm.errors import InputError, Position

_CONSTANTS = ("NaN", "Infinity", "-Infinity")


class _Refused(Exception):
    """A token the decoder's hooks refuse, to be reported at its position."""

    def __init__(self, token: str) -> None:
        super().__init__(token)
        self.token = token


def _integer(token: str) -> int:
    if len(token.lstrip("-")) > limits.active().number_digits:
        raise _Refused(token)
    return int(token)


def _constant(token: str) -> float:
    raise _Refused(token)


def _token_position(text: str, file: str, token: str) -> Position:
    """The first ``token`` outside a string (JSON strings are skipped whole)."""
    pattern = re.compile(r'"(?:[^"\\]|\\.)*"|(?<![\w.+-])' + re.escape(token) + r"(?![\w.])")
    for found in pattern.finditer(text):
        if not found.group().startswith('"'):
            return position_in(file, text, found.start())
    return Position(file, 1, 1)


def parse_json(text: str, file: str) -> Any:
    """One JSON value; malformed JSON, NaN, Infinity and integers over the limit are input errors."""
    try:
        return json.loads(text, parse_int=_integer, parse_constant=_constant)
    except json.JSONDecodeError as error:
        raise InputError(Position(file, error.lineno, error.colno), f"malformed JSON: {error.msg}") from None
    except RecursionError:
        raise InputError(Position(file, 1, 1), "malformed JSON: lists and objects nested too deeply") from None
    except _Refused as refused:
        where = _token_position(text, file, refused.token)
        if refused.token in _CONSTANTS:
            raise InputError(where, f"{refused.token} is not a JSON value (JSON has no NaN or Infinity)") from None
        limits.active().check("number_digits", len(refused.token.lstrip("-")), where, "the number of digits")
        raise


def locate(text: str, file: str, keys: Sequence[str | int]) -> Position:
    """Where the value at ``keys`` lies in the JSON text (the start of the file when YAML cannot read it)."""
    try:
        node = parse_yaml(text, file)
    except InputError:  # JSON that YAML 1.1 or its limits refuse: a key over 1,024 characters, deep nesting
        return Position(file, 1, 1)
    for key in keys:
        if isinstance(node.value, dict) and key in node.value:
            node = node.value[key]
        elif isinstance(node.value, list) and isinstance(key, int) and key < len(node.value):
            node = node.value[key]
        else:
            break
    return node.pos
