"""YAML documents as trees of nodes that remember their line and column."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import yaml

from inchworm.errors import InputError, Position


@dataclass(frozen=True)
class Node:
    """A YAML value with its position: a dict of Nodes, a list of Nodes, or a scalar."""

    value: Any
    pos: Position
    key_pos: dict[str, Position] = field(default_factory=dict)

    def fail(self, message: str) -> InputError:
        return InputError(self.pos, message)

    def at(self, key: str) -> Position:
        return self.key_pos.get(key, self.pos)


def _position(file: str, mark: yaml.Mark | None) -> Position:
    if mark is None:
        return Position(file, 1, 1)
    return Position(file, mark.line + 1, mark.column + 1)


def _convert(loader: yaml.SafeLoader, node: yaml.Node, file: str) -> Node:
    pos = _position(file, node.start_mark)
    if isinstance(node, yaml.MappingNode):
        items: dict[str, Node] = {}
        key_pos: dict[str, Position] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node)
            where = _position(file, key_node.start_mark)
            if not isinstance(key, str):
                raise InputError(where, f"keys must be names, not {key!r}")
            if key in items:
                raise InputError(where, f"duplicate key '{key}'")
            items[key] = _convert(loader, value_node, file)
            key_pos[key] = where
        return Node(items, pos, key_pos)
    if isinstance(node, yaml.SequenceNode):
        return Node([_convert(loader, item, file) for item in node.value], pos)
    if getattr(node, "style", None) in ('"', "'"):
        pos = Position(file, pos.line, pos.column + 1)  # point inside the quotes
    return Node(loader.construct_object(node), pos)


def parse_yaml(text: str, file: str) -> Node:
    """Parse one YAML document; syntax errors become ``FILE:LINE:COL`` input errors."""
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            raise InputError(Position(file, 1, 1), "the file is empty")
        return _convert(loader, root, file)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        raise InputError(_position(file, mark), f"malformed YAML: {error.problem}") from None
    except yaml.YAMLError as error:
        raise InputError(Position(file, 1, 1), f"malformed YAML: {error}") from None
    finally:
        loader.dispose()


def load_yaml(path: Path | str) -> Node:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise InputError(Position(str(path), 1, 1), f"cannot read file: {error.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(Position(str(path), 1, 1), "the file is not UTF-8 text") from None
    return parse_yaml(text, str(path))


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
            raise InputError(node.at(key), f"unknown field '{key}' in {label} (known: {known})")
    for key in required:
        if key not in node.value:
            raise node.fail(f"{label} needs the field '{key}'")
    return node.value


def sequence(node: Node, what: str) -> list[Node]:
    if not isinstance(node.value, list):
        raise node.fail(f"{what} must be a list")
    return node.value


def integer(node: Node, what: str, minimum: int | None = None) -> int:
    value = node.value
    if isinstance(value, bool) or not isinstance(value, int):
        raise node.fail(f"{what} must be a whole number, not {value!r}")
    if minimum is not None and value < minimum:
        raise node.fail(f"{what} must be at least {minimum}, not {value}")
    return value


def text(node: Node, what: str) -> str:
    if isinstance(node.value, (dict, list)) or node.value is None:
        raise node.fail(f"{what} must be text")
    return str(node.value)


def boolean(node: Node, what: str) -> bool:
    if not isinstance(node.value, bool):
        raise node.fail(f"{what} must be true or false")
    return node.value
