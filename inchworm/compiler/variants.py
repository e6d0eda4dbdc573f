"""The four domain variants: canonical or not (3 or 6 orientations), countable or agents."""

from __future__ import annotations

from dataclasses import dataclass

from inchworm.dsl.spec import ActionSpec
from inchworm.errors import InputError
from inchworm.model.geometry import Cell, Direction, Pose, pose_of, sub
from inchworm.model.grounding import Schema, build_schemas, canonical_schemas


@dataclass(frozen=True)
class Variant:
    """One of the four task variants: canonical or non-canonical orientations, countable robots or agents."""

    name: str
    canonical: bool
    countable: bool


VARIANTS = {
    "caco": Variant("caco", canonical=True, countable=True),
    "ncaco": Variant("ncaco", canonical=False, countable=True),
    "canco": Variant("canco", canonical=True, countable=False),
    "ncanco": Variant("ncanco", canonical=False, countable=False),
}

CANONICAL_ANGLES = ("ang0", "ang90", "ang450")
DIRECTED_ANGLES = {
    Direction(0, 1): "ang0", Direction(0, -1): "ang180",
    Direction(1, 1): "ang90", Direction(1, -1): "ang270",
    Direction(2, 1): "ang450", Direction(2, -1): "ang630",
}


def angle_names(variant: Variant) -> tuple[str, ...]:
    """The angle constants of a variant, in the order the FDR pose indices use."""
    return CANONICAL_ANGLES if variant.canonical else tuple(DIRECTED_ANGLES.values())


def pose_reps(pose: Pose, variant: Variant) -> list[tuple[Cell, str]]:
    """Every way at_robot may name a robot lying at a canonical pose: (cell, angle) per end."""
    if variant.canonical:
        return [(pose.origin, CANONICAL_ANGLES[pose.axis])]
    cells = pose.cells()
    return [(cells[0], DIRECTED_ANGLES[Direction(pose.axis, 1)]), (cells[3], DIRECTED_ANGLES[Direction(pose.axis, -1)])]


def robot_rep(cells: tuple[Cell, ...], variant: Variant) -> tuple[Cell, str]:
    """How at_robot names a robot on these cells (connector 1 first): canonical origin and axis, or
    connector 1 and the direction to connector 2."""
    if variant.canonical:
        pose = pose_of(cells)
        return pose.origin, CANONICAL_ANGLES[pose.axis]
    return cells[0], DIRECTED_ANGLES[direction_between(cells[0], cells[1])]


def direction_between(a: Cell, b: Cell) -> Direction:
    step = sub(b, a)
    axis = next(i for i in range(3) if step[i] != 0)
    return Direction(axis, 1 if step[axis] > 0 else -1)


@dataclass(frozen=True)
class LiftedAction:
    """One PDDL action schema: a schema and, when not canonical, which end is connector 1.

    ``reverse`` means the mover's connector 1 sits at local index 3 (it faces -u).
    """

    schema: Schema
    reverse: bool | None  # None in canonical variants

    @property
    def name(self) -> str:
        if self.reverse is None or self.schema.draws_robot:
            return self.schema.name
        return self.schema.name + ("_r" if self.reverse else "_f")

    def before_rep(self) -> tuple[Cell, str] | None:
        return _rep(self.schema.before, self.reverse) if self.schema.before else None

    def after_rep(self) -> tuple[Cell, str]:
        return _rep(self.schema.after, self.reverse)


def _rep(cells: tuple[Cell, ...], reverse: bool | None) -> tuple[Cell, str]:
    """How at_robot names a robot on these cells: (offset of its origin, angle constant)."""
    if reverse is None:
        low = min(cells)
        axis = next(i for i in range(3) if max(cells)[i] != low[i])
        return low, CANONICAL_ANGLES[axis]
    first, second = (cells[3], cells[2]) if reverse else (cells[0], cells[1])
    return first, DIRECTED_ANGLES[direction_between(first, second)]


def lifted_actions(specs: tuple[ActionSpec, ...], variant: Variant) -> tuple[LiftedAction, ...]:
    schemas = build_schemas(specs)
    if variant.canonical:
        actions = [LiftedAction(s, None) for s in canonical_schemas(schemas)]
    else:
        actions = [LiftedAction(s, r) for s in schemas for r in ((False,) if s.draws_robot else (False, True))]
    _check_names(actions, specs)
    return tuple(actions)


def _check_names(actions: list[LiftedAction], specs: tuple[ActionSpec, ...]) -> None:
    """Refuse two specs whose generated names meet (``traverse`` in frame ``pz`` and a spec ``traverse_pz``)."""
    by_name = {spec.name: spec for spec in specs}
    first: dict[str, LiftedAction] = {}
    for action in actions:
        other = first.setdefault(action.name, action)
        if other is not action and other.schema.spec != action.schema.spec:
            a, b = sorted((by_name[other.schema.spec], by_name[action.schema.spec]), key=lambda s: specs.index(s))
            raise InputError(b.source, f"action '{b.name}' generates the name '{action.name}', which action "
                                       f"'{a.name}' at {a.source} generates too: rename one")
