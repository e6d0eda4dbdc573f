"""The physical robot: mass, connector pitch, connector capacities and frame stiffness (docs/model.md, "Statics").

A pack (a ``physics.yaml`` holding ``physics:``) and a problem file (``physics:``) may
override any of them, key by key: defaults, then each pack in order, then the problem.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from inchworm.dsl.source import Node, mapping, number
from inchworm.errors import InputError, Position

Overrides = tuple[tuple[str, float, Position], ...]  # key, value and where the file gives it


@dataclass(frozen=True)
class Physics:
    """The robot as a beam and its connectors as joints; SI units (kg, m, N, N·m, Pa)."""

    robot_mass: float = 2.5  # body 0.7 kg + six servos of the two 3-DOF manipulators at 0.3 kg
    pitch: float = 0.1  # connector spacing: a robot is 4 pitches long (0.4 m)
    gravity: float = 9.81
    moment_capacity: float = 50.0  # two latches 0.05 m apart, 1 kN each: F * a
    shear_capacity: float = 1000.0  # one latch's pin, 1 kN
    tension_capacity: float = 2000.0  # both latches pulling, 2 kN
    transit_factor: float = 1.5  # a transit robot's weight times this (a hoist's dynamic factor, EN 13001-2)
    service_load: float = 0.0  # N at each walkable node of the finished structure; 0: none
    youngs_modulus: float = 70e9  # aluminium 6061
    shear_modulus: float = 26e9
    section_side: float = 0.1  # the body: a square tube as wide as a pitch
    section_wall: float = 0.003
    joint_stiffness: float = 1.0  # a joint's stiffness as a fraction of the body's

    @property
    def weight(self) -> float:
        """One robot's weight in N."""
        return self.robot_mass * self.gravity

    @property
    def area(self) -> float:
        inner = self.section_side - 2 * self.section_wall
        return self.section_side ** 2 - inner ** 2

    @property
    def inertia(self) -> float:
        """The second moment of area of the square tube, about either axis."""
        inner = self.section_side - 2 * self.section_wall
        return (self.section_side ** 4 - inner ** 4) / 12

    @property
    def torsion_constant(self) -> float:
        """Bredt's thin-walled tube: 4 A_m^2 t / perimeter of the mid-line."""
        middle = self.section_side - self.section_wall
        return middle ** 3 * self.section_wall


DEFAULT_PHYSICS = Physics()
CAPACITY = 1.0  # a joint's utilisation at its capacity: a state with a joint above it is overloaded
PHYSICS_KEYS = tuple(f.name for f in fields(Physics))
_MAY_BE_ZERO = ("transit_factor", "service_load")


def _value(node: Node, key: str) -> float:
    value = number(node, f"physics '{key}'")
    if key in _MAY_BE_ZERO:
        if value < 0:
            raise node.fail(f"physics '{key}' must be zero or more, not {node.value}")
    elif value <= 0:
        raise node.fail(f"physics '{key}' must be more than zero, not {node.value}")
    return value


def parse_physics(node: Node) -> Overrides:
    """The overrides a ``physics:`` mapping gives, checked key by key (the units are those of ``Physics``)."""
    items = mapping(node, optional=PHYSICS_KEYS, what="physics")
    overrides = tuple((key, _value(value, key), value.pos) for key, value in items.items())
    resolve_physics(overrides)
    return overrides


def resolve_physics(*layers: Overrides) -> Physics:
    """The defaults with each layer of overrides applied in turn (packs in order, then the problem)."""
    physics, where = DEFAULT_PHYSICS, {}
    for layer in layers:
        physics = replace(physics, **{key: value for key, value, _ in layer})
        where.update({key: pos for key, _, pos in layer})
    if 2 * physics.section_wall >= physics.section_side:
        pos = where.get("section_wall") or where["section_side"]
        raise InputError(pos, f"physics 'section_wall' {physics.section_wall} must be less than half of "
                              f"'section_side' {physics.section_side}")
    return physics
