"""YAML documents as trees of nodes that remember their line and column.

The tree is composed here from the parser's events, not by PyYAML's composer, so that the
limits hold while parsing (depth, values with every alias expanded, digits of a number),
recursive aliases and unknown tags are refused, and every character of a string can be
traced back to the file (also inside folded, multi-line and escaped strings).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import yaml

from inchworm import limits
from inchworm.errors import InputError, Position, quote

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_YAML_TAG = "tag:yaml.org,2002:"
_STR, _INT, _FLOAT, _BOOL, _NULL, _MAP, _SEQ = (
    f"{_YAML_TAG}{name}" for name in ("str", "int", "float", "bool", "null", "map", "seq"))
_SCALAR_TAGS = {_STR, _INT, _FLOAT, _BOOL, _NULL}
_NOT_YAML = re.compile("[^\x09\x0A\x0D\x20-\x7E\x85\xA0-\uD7FF\uE000-\uFFFD\U00010000-\U0010FFFF]")
_BREAK = re.compile("\r\n|[\r\n\x85\u2028\u2029]")
_BOMS = {b"\xff\xfe\x00\x00": "UTF-32", b"\x00\x00\xfe\xff": "UTF-32", b"\xff\xfe": "UTF-16", b"\xfe\xff": "UTF-16"}
_ESCAPE_LENGTH = {"x": 4, "u": 6, "U": 10}
_PLAIN_INT = re.compile("-?(?:0|[1-9][0-9]{0,17})")  # what YAML 1.1 reads as a decimal int, and short
_NO_KEYS: dict[str, Position] = {}  # shared by every scalar, never written to


def position_in(file: str, text: str, index: int) -> Position:
    """The 1-based line and column of ``text[index]``, counting YAML's line breaks."""
    line, start = 1, 0
    for match in _BREAK.finditer(text, 0, index):
        line, start = line + 1, match.end()
    return Position(file, line, index - start + 1)


@dataclass(frozen=True)
class Span:
    """Where a string scalar lies in its file, to find the position of any of its characters."""

    file: str
    text: str  # the whole file
    start: int  # index of the scalar's first character (its quote or block indicator)
    end: int
    style: str | None  # None (plain), "'", '"', "|" or ">"

    def index_of(self, value: str, index: int) -> int | None:
        """The file index of ``value[index]``, or None when the source does not line up."""
        source, i = self.text, self.start
        if self.style in ("'", '"'):
            i += 1
        elif self.style in ("|", ">"):
            breaks = _BREAK.search(source, i, self.end)
            if breaks is None:
                return None
            i = breaks.end()
        for k, char in enumerate(value[:index + 1]):
            if self.style == '"' and i < self.end and source[i] == "\\":
                while i < self.end and source[i] == "\\" and source[i + 1:i + 2] in ("\n", "\r"):
                    i = _BREAK.match(source, i + 1).end()
                    while i < self.end and source[i] in " \t":
                        i += 1
                if i < self.end and source[i] == "\\":
                    if k == index:
                        return i
                    i += _ESCAPE_LENGTH.get(source[i + 1:i + 2], 2)
                    continue
            if char.isspace():
                if k == index:
                    return i
                if i < self.end and source[i].isspace():
                    i += 2 if source.startswith("\r\n", i) else 1
                continue
            while i < self.end and source[i] != char and source[i].isspace():
                i += 1
            if i >= self.end or source[i] != char:
                return None
            if k == index:
                return i
            i += 2 if self.style == "'" and char == "'" else 1
        return None


@dataclass(frozen=True, slots=True)
class Node:
    """A YAML value with its position: a dict of Nodes, a list of Nodes, or a scalar."""

    value: Any
    pos: Position
    key_pos: dict[str, Position] = field(default_factory=dict)
    span: Span | None = None  # string scalars only

    def fail(self, message: str) -> InputError:
        return InputError(self.pos, message)

    def at(self, key: str) -> Position:
        return self.key_pos.get(key, self.pos)

    def position_of(self, index: int) -> Position:
        """Where the character ``value[index]`` of a string lies in the file (the node's start if unknown)."""
        if self.span is None or not isinstance(self.value, str) or not 0 <= index < len(self.value):
            return self.pos
        found = self.span.index_of(self.value, index)
        return self.pos if found is None else position_in(self.span.file, self.span.text, found)


def _position(file: str, mark: Any) -> Position:
    if mark is None:
        return Position(file, 1, 1)
    return Position(file, mark.line + 1, mark.column + 1)


@dataclass
class _Open:
    """A list or mapping being composed."""

    event: yaml.NodeEvent
    pos: Position
    items: list | dict
    key_pos: dict[str, Position]
    size: int = 1  # nodes in it, every alias expanded
    key: Node | None = None  # a mapping's key waiting for its value


class _Composer:
    """Nodes from the parser's events, under the active limits."""

    def __init__(self, loader: yaml.SafeLoader, file: str, text: str) -> None:
        self.loader, self.file, self.text = loader, file, text
        self.limits = limits.active()
        self.anchors: dict[str, tuple[Node, int, _Open | None]] = {}
        self.nodes = 0
        self.node_limit = self.limits.yaml_nodes

    def fail(self, mark: Any, message: str) -> InputError:
        return InputError(_position(self.file, mark), message)

    def document(self) -> Node:
        loader = self.loader
        loader.get_event()  # stream start
        if loader.check_event(yaml.StreamEndEvent):
            raise InputError(Position(self.file, 1, 1), "the file is empty")
        loader.get_event()  # document start
        root = self.compose()
        loader.get_event()  # document end
        if not loader.check_event(yaml.StreamEndEvent):
            raise self.fail(loader.peek_event().start_mark, "only one YAML document is allowed in a file")
        return root

    def compose(self) -> Node:
        """The next node, composed without recursion so that nesting is bounded only by the limit."""
        stack: list[_Open] = []
        while True:
            event = self.loader.get_event()
            if isinstance(event, yaml.ScalarEvent):
                node, size = self.scalar(event), 1
                self.count(1, event.start_mark)
                self.remember(event.anchor, node, 1)
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                done = stack.pop()
                node = Node(done.items, done.pos, done.key_pos)
                self.remember(done.event.anchor, node, done.size)
                size = done.size
            elif isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                if stack and stack[-1].key is None and isinstance(stack[-1].items, dict):
                    raise self.fail(event.start_mark, "keys must be names, not lists or mappings")
                if len(stack) >= self.limits.yaml_depth:
                    self.limits.check("yaml_depth", len(stack) + 1, _position(self.file, event.start_mark),
                                      "the nesting of lists and mappings")
                mapping_ = isinstance(event, yaml.MappingStartEvent)
                self.check_tag(event, _MAP if mapping_ else _SEQ)
                opened = _Open(event, _position(self.file, event.start_mark), {} if mapping_ else [], {})
                self.count(1, event.start_mark)
                if event.anchor is not None:
                    self.anchors[event.anchor] = (Node(None, opened.pos), 0, opened)
                stack.append(opened)
                continue
            else:
                node, size = self.alias(event, stack)
            if not stack:
                return node
            self.add(stack[-1], node, size)

    def remember(self, anchor: str | None, node: Node, size: int) -> None:
        if anchor is not None:
            self.anchors[anchor] = (node, size, None)

    def count(self, size: int, mark: Any) -> None:
        self.nodes += size
        if self.nodes > self.node_limit:
            self.limits.check("yaml_nodes", self.nodes, _position(self.file, mark),
                              "the number of YAML values (aliases expanded)")

    def alias(self, event: yaml.AliasEvent, stack: list[_Open]) -> tuple[Node, int]:
        if event.anchor not in self.anchors:
            raise self.fail(event.start_mark, f"the alias *{quote(event.anchor)[1:-1]} names no anchor before it")
        node, size, opened = self.anchors[event.anchor]
        if opened is not None and any(o is opened for o in stack):
            raise self.fail(event.start_mark, f"the alias *{quote(event.anchor)[1:-1]} refers to a value "
                                              "that contains it (a recursive structure)")
        self.count(size, event.start_mark)
        return node, size

    def add(self, parent: _Open, node: Node, size: int) -> None:
        parent.size += size
        if isinstance(parent.items, list):
            parent.items.append(node)
        elif parent.key is None:
            if not isinstance(node.value, str):
                raise InputError(node.pos, f"keys must be names, not {quote(node.value)}")
            if node.value in parent.items:
                raise InputError(node.pos, f"duplicate key {quote(node.value)}")
            parent.key = node
        else:
            parent.items[parent.key.value] = node
            parent.key_pos[parent.key.value] = parent.key.pos
            parent.key = None

    def check_tag(self, event: yaml.NodeEvent, allowed: str) -> None:
        if event.tag not in (None, "!", allowed):
            raise self.fail(event.start_mark, f"the YAML tag {_tag_name(event.tag)} is not supported here")

    def scalar(self, event: yaml.ScalarEvent) -> Node:
        pos = _position(self.file, event.start_mark)
        tag, value = event.tag, event.value
        style = event.style or None  # libyaml says '' for plain scalars, PyYAML None
        if tag is None and style in ('"', "'"):
            pos = Position(pos.file, pos.line, pos.column + 1)  # point inside the quotes
        if tag is None and style is None and _PLAIN_INT.fullmatch(value):
            return Node(int(value), pos, _NO_KEYS)
        if tag in (None, "!"):
            tag = self.loader.resolve(yaml.ScalarNode, value, event.implicit)
            if tag not in _SCALAR_TAGS:
                tag = _STR  # timestamps, merge keys and other YAML 1.1 types stay text
        elif tag not in _SCALAR_TAGS:
            raise InputError(pos, f"the YAML tag {_tag_name(tag)} is not supported (only !!str, !!int, "
                                  "!!float, !!bool and !!null)")
        elif not _fits(tag, value):
            raise InputError(pos, f"{quote(value)} is not a valid {_tag_name(tag)}{_TAG_FORMS_SAID[tag]}")
        if tag == _STR:
            span = Span(self.file, self.text, event.start_mark.index, event.end_mark.index, style)
            return Node(value, pos, _NO_KEYS, span)
        if tag == _INT or (tag == _FLOAT and ":" in value):  # sexagesimal floats are summed as integers
            self.limits.check("number_digits", _digits(value), pos, "the number of digits")
        scalar = yaml.ScalarNode(tag, value, event.start_mark, event.end_mark, style)
        try:
            constructed = self.loader.construct_object(scalar, deep=True)
        except OverflowError:
            raise InputError(pos, f"{quote(value)} is too large for a number") from None
        except (ValueError, TypeError, AttributeError, KeyError, IndexError, yaml.YAMLError):
            raise InputError(pos, f"{quote(value)} is not a valid {_tag_name(tag)}") from None
        return Node(constructed, pos, _NO_KEYS)


_TAG_FORMS = {tag: regexp for resolvers in yaml.resolver.Resolver.yaml_implicit_resolvers.values()
              for tag, regexp in resolvers if tag in _SCALAR_TAGS}  # what YAML 1.1 reads as each type
_DECIMAL = re.compile("[-+]?(?:0|[1-9][0-9_]*)")  # also a !!float: `!!float 7` is 7.0
_TAG_FORMS_SAID = {_STR: "", _INT: " (a whole number: 12, -3, 0x1F, 017, 0b101 or 1:30)",
                   _FLOAT: " (a number: 1.5, 7, 6.8e+5, .inf or .nan)",
                   _BOOL: " (true, false, yes, no, on or off)", _NULL: " (~, null or nothing)"}


def _fits(tag: str, value: str) -> bool:
    """Whether an explicitly tagged scalar is written in one of YAML 1.1's forms of its type."""
    if tag == _STR:
        return True
    return bool(_TAG_FORMS[tag].fullmatch(value) or (tag == _FLOAT and _DECIMAL.fullmatch(value)))


def _digits(literal: str) -> int:
    """The digits of a YAML 1.1 integer as written, in its base (no sign, prefix, '_' or ':')."""
    body = literal.lstrip("+-").replace("_", "").replace(":", "")
    if body.startswith(("0x", "0b")):
        return len(body) - 2
    return len(body.split(".")[0])


def _tag_name(tag: str) -> str:
    short = "!!" + tag[len(_YAML_TAG):] if tag.startswith(_YAML_TAG) else tag
    return quote(short)[1:-1]


def _check_characters(text: str, file: str) -> None:
    bad = _NOT_YAML.search(text)
    if bad is not None:
        code = f"U+{ord(bad.group()):04X}"
        raise InputError(position_in(file, text, bad.start()),
                         f"the control character {code} is not allowed in YAML (write it as an escape in a "
                         "double-quoted string)")


def parse_yaml(text: str, file: str) -> Node:
    """Parse one YAML document; syntax errors become ``FILE:LINE:COL`` input errors."""
    _check_characters(text, file)
    loader = _Loader(text)
    try:
        return _Composer(loader, file, text).document()
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        raise InputError(_position(file, mark), f"malformed YAML: {error.problem}") from None
    except yaml.YAMLError as error:
        raise InputError(Position(file, 1, 1), f"malformed YAML: {error}") from None
    finally:
        loader.dispose()


def read_text(path: Path | str, what: str = "file") -> str:
    """A UTF-8 text file, refused with a position when it is too large, unreadable or not UTF-8."""
    path = Path(path)
    file = str(path)
    limit = limits.active().file_bytes
    try:
        with path.open("rb") as handle:
            data = handle.read(limit + 1)
    except OSError as error:
        raise InputError(Position(file, 1, 1), f"cannot read {what}: {error.strerror or error}") from None
    limits.active().check("file_bytes", len(data), Position(file, 1, 1), f"the size of the {what} in bytes")
    for bom, encoding in _BOMS.items():
        if data.startswith(bom):
            raise InputError(Position(file, 1, 1), f"the {what} is {encoding} text; save it as UTF-8")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        before = data[:error.start]
        line_start = before.rfind(b"\n") + 1
        column = len(before[line_start:].decode("utf-8", errors="replace")) + 1
        where = Position(file, before.count(b"\n") + 1, column)
        raise InputError(where, f"the {what} is not UTF-8 text (byte 0x{data[error.start]:02x})") from None


def load_yaml(path: Path | str) -> Node:
    return parse_yaml(read_text(path), str(path))


def mapping(node: Node, required: Iterable[str] = (), optional: Iterable[str] = (), what: str = "") -> dict[str, Node]:
    """The node's items, after checking it is a mapping with only known and all required keys."""
    label = what or "this"
    if not isinstance(node.value, dict):
        raise node.fail(f"{label} must be a mapping")
    required = tuple(required)
    allowed = set(required) | set(optional)
    for key in node.value:
        if key not in allowed:
            known = ", ".join(sorted(allowed))
            raise InputError(node.at(key), f"unknown field {quote(key)} in {label} (known: {known})")
    for key in required:
        if key not in node.value:
            raise node.fail(f"{label} needs the field '{key}'")
    return node.value


def describe(value: Any) -> str:
    """A YAML value as a message shows it: lists and mappings by kind, scalars quoted and cut."""
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    if value is None:
        return "nothing (null)"
    return quote(value)


def sequence(node: Node, what: str) -> list[Node]:
    if not isinstance(node.value, list):
        raise node.fail(f"{what} must be a list, not {describe(node.value)}")
    return node.value


def integer(node: Node, what: str, minimum: int | None = None) -> int:
    value = node.value
    if isinstance(value, bool) or not isinstance(value, int):
        raise node.fail(f"{what} must be a whole number, not {describe(value)}")
    if minimum is not None and value < minimum:
        raise node.fail(f"{what} must be at least {minimum}, not {value}")
    return value


def number(node: Node, what: str) -> float:
    """A finite number, written as an integer or a float (not a bool)."""
    value = node.value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise node.fail(f"{what} must be a number, not {describe(value)}")
    try:
        result = float(value)
    except OverflowError:
        raise node.fail(f"{what} is too large for a number") from None
    if not math.isfinite(result):
        raise node.fail(f"{what} must be finite, not {value}")
    return result


def text(node: Node, what: str) -> str:
    if isinstance(node.value, (dict, list)) or node.value is None:
        raise node.fail(f"{what} must be text, not {describe(node.value)}")
    return str(node.value)


def boolean(node: Node, what: str) -> bool:
    if not isinstance(node.value, bool):
        raise node.fail(f"{what} must be true or false, not {describe(node.value)}")
    return node.value
