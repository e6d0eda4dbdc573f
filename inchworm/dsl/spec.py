"""Action specs: YAML in the mover's local frame, turned into typed, frozen objects."""

from __future__ import annotations

import re
from dataclasses import dataclass

from inchworm.dsl import expressions
from inchworm.dsl.expressions import LocalDirection, Vec, WorldAxis
from inchworm.dsl.source import Node, boolean, mapping, sequence, text
from inchworm.errors import InputError, Position, quote

ROBOT_LENGTH = 4
NAME = re.compile(r"[a-z][a-z0-9_]*")
NAME_CHARACTER = re.compile(r"[a-z0-9_]")
MAX_NAME = 64  # generated names add a frame tag; planners and validators print them whole
FIELDS = ("name", "description", "employable", "draws_robot", "displacement", "axis",
          "free", "occupied", "supported", "becomes")


@dataclass(frozen=True)
class ActionSpec:
    """One action: where the mover goes and which cells it reads, in its local frame.

    The mover lies on local cells 0u..3u (connector 1 at the origin); ``draws_robot``
    actions have no mover before and place a robot relative to an aperture instead.
    """

    name: str
    description: str
    employable: tuple[WorldAxis, ...]
    draws_robot: bool
    displacement: Vec
    axis: LocalDirection
    free: tuple[Vec, ...]
    occupied: tuple[Vec, ...]
    supported: tuple[Vec, ...]
    becomes_structure: bool
    source: Position

    def before_cells(self) -> tuple[Vec, ...]:
        """The mover's cells before the action, in connector order (empty for insertions)."""
        if self.draws_robot:
            return ()
        return tuple(Vec(u=k) for k in range(ROBOT_LENGTH))

    def after_cells(self) -> tuple[Vec, ...]:
        step = self.axis.vector()
        return tuple(self.displacement + step.scaled(k) for k in range(ROBOT_LENGTH))

    def required_free(self) -> tuple[Vec, ...]:
        """The cells that must be empty: the swept ones listed, and every cell the mover enters."""
        before = set(self.before_cells())
        cells = dict.fromkeys(self.free)
        cells.update(dict.fromkeys(c for c in self.after_cells() if c not in before))
        return tuple(cells)


def _adjacent(a: Vec, b: Vec) -> bool:
    return abs(a.u - b.u) + abs(a.v - b.v) + abs(a.w - b.w) == 1


def _expression(items: dict[str, Node], key: str, rule: str, default):
    node = items.get(key)
    if node is None:
        return default
    return expressions.parse(text(node, key), rule, node)


def parse_spec(node: Node) -> ActionSpec:
    """Build one spec from its YAML mapping, checking that its local checks are sound."""
    items = mapping(node, required=("name", "displacement", "becomes"), optional=FIELDS, what="an action")
    name = text(items["name"], "name")
    bad = next((i for i, c in enumerate(name) if not NAME_CHARACTER.fullmatch(c)), None)
    if bad is not None or not NAME.fullmatch(name):
        where = items["name"].position_of(bad) if bad is not None else items["name"].pos
        raise InputError(where, f"action name {quote(name)} must be lower case letters, digits and '_', "
                                "starting with a letter")
    if len(name) > MAX_NAME:
        raise items["name"].fail(f"action name {quote(name)} is longer than {MAX_NAME} characters")
    draws = boolean(items["draws_robot"], "draws_robot") if "draws_robot" in items else False
    employable: tuple[WorldAxis, ...] = ()
    if draws:
        if "employable" in items:
            raise InputError(node.at("employable"), "an action that draws a robot is employed at apertures only")
    else:
        if "employable" not in items:
            raise node.fail("an action needs the field 'employable' (the axes its forward direction may take)")
        entries = sequence(items["employable"], "employable")
        if not entries:
            raise items["employable"].fail("employable needs at least one axis")
        employable = tuple(expressions.parse(text(e, "an axis"), "world_axis", e) for e in entries)
    becomes = text(items["becomes"], "becomes")
    if becomes not in ("transit", "structure"):
        raise items["becomes"].fail(f"becomes must be 'transit' or 'structure', not {quote(becomes)}")
    spec = ActionSpec(
        name=name,
        description=text(items["description"], "description") if "description" in items else "",
        employable=employable,
        draws_robot=draws,
        displacement=_expression(items, "displacement", "offset", Vec()),
        axis=_expression(items, "axis", "direction", LocalDirection("u", 1)),
        free=_expression(items, "free", "cells", ()),
        occupied=_expression(items, "occupied", "cells", ()),
        supported=_expression(items, "supported", "cells", ()),
        becomes_structure=becomes == "structure",
        source=items["name"].pos,
    )
    _check_sound(spec, items, node)
    return spec


def _check_sound(spec: ActionSpec, items: dict[str, Node], node: Node) -> None:
    """Refuse specs whose local checks could not guarantee the simulator's global rules."""
    before, after = set(spec.before_cells()), set(spec.after_cells())
    grips = set(spec.supported) | set(spec.occupied)
    where = {key: items[key].pos if key in items else node.pos for key in FIELDS}
    if after == before:
        raise InputError(where["displacement"], "the action leaves the mover where it is")
    if grips & before:
        raise InputError(where["supported"], "a mover cannot grip its own connectors")
    if grips & after:
        raise InputError(where["supported"], "a gripped cell lies where the mover ends up")
    if grips & set(spec.free):
        raise InputError(where["free"], "a cell cannot be both free and gripped")
    if not any(_adjacent(a, s) for a in after for s in spec.supported):
        raise InputError(
            where["supported"],
            "no supported cell touches the mover's final cells: the robot could lose its "
            "connection to the powered structure",
        )
