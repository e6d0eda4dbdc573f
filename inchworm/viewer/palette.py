"""The colour of every kind of thing the viewer draws, shared by the scene, legend and exports."""

from __future__ import annotations

import math
from dataclasses import dataclass

from inchworm.dsl.physics import CAPACITY


@dataclass(frozen=True)
class Style:
    """How one kind of part is drawn: its legend label, colour, opacity, and surfaces or lines."""

    label: str
    rgb: tuple[float, float, float]
    opacity: float = 1.0
    lines: bool = False  # drawn as line segments, not surfaces

    @property
    def hex(self) -> int:
        r, g, b = (round(255 * c) for c in self.rgb)
        return r << 16 | g << 8 | b


def _rgb(value: int) -> tuple[float, float, float]:
    return ((value >> 16 & 255) / 255, (value >> 8 & 255) / 255, (value & 255) / 255)


STRUCTURE = Style("structure robot", _rgb(0xF08A1C))
TRANSIT = Style("transit robot", _rgb(0x2F7BE8))
FAILED = Style("failed robot", _rgb(0xD63AA0))
CONNECTOR1 = Style("connector 1", _rgb(0x2A2A30))
RAIL = Style("powered rail", _rgb(0x17803F))
APERTURE = Style("aperture (entry pose)", _rgb(0x36C95A), lines=True)
CLOSED_APERTURE = Style("closed aperture", _rgb(0xB3261E), lines=True)
OBSTACLE = Style("obstacle", _rgb(0x6E747D), 0.5)
TERRAIN = Style("terrain mesh", _rgb(0x8C6A43), 0.35)
GOAL_SHAPE = Style("goal: shape mesh", _rgb(0x9B4DCA), 0.25)
GOAL_TARGET = Style("goal: reach target", _rgb(0xD7263D))
GOAL_REACH = Style("goal: cells next to it", _rgb(0xD7263D), 0.3)
GOAL_CELLS = Style("goal: cells and poses", _rgb(0x9B4DCA), 0.4)
REACH = Style("reachable point", _rgb(0x1FA8B8))
REACH_ADDED = Style("reachable point added by more packs", _rgb(0xA6C81E))
BOUNDS = Style("grid bounds", _rgb(0x3C4048), lines=True)
FLOOR = Style("floor", _rgb(0xAEB4BD), lines=True)

# ``inchworm actions view``: what an action's schema asks of the cells around the mover.
MUST_SUPPORT = Style("must be supported", _rgb(0x23A047))
MUST_OCCUPY = Style("must be occupied", _rgb(0xB0279A))
MUST_FREE = Style("must be free", _rgb(0xE8413C), 0.4)
OTHER_POSE = Style("mover's other pose", _rgb(0x3A4A66), lines=True)

BACKGROUND_TOP = _rgb(0xF7F8FA)
BACKGROUND_BOTTOM = _rgb(0xD5DAE1)

# ``inchworm view --statics``: structure coloured by connector utilisation (1.0 = at capacity) on one fixed scale.
UTILISATION_TOP = 1.5  # the end of the scale; anything beyond is drawn in its colour
UTILISATION_STEP = 0.05  # robots are coloured in steps of 5 %, so a state's colours are few
UTILISATION_TICKS = (0.0, 0.5, 1.0, 1.5)
_WITHIN = ((0.0, 0x2AA198), (0.5, 0xEBD24B), (0.75, 0xF59A45), (1.0, 0xD73027))  # teal, yellow, orange, red
_OVER = ((1.0, 0xB0179E), (1.5, 0x3A0A48))  # over capacity: magenta darkening to near-black violet
UTILISED = Style("structure robot (by utilisation)", _rgb(0xD73027))


def _ramp(stops: tuple[tuple[float, int], ...], value: float) -> tuple[float, float, float]:
    for (low, a), (high, b) in zip(stops, stops[1:]):
        if value <= high:
            t = (value - low) / (high - low)
            return tuple(x + t * (y - x) for x, y in zip(_rgb(a), _rgb(b)))  # type: ignore[return-value]
    return _rgb(stops[-1][1])


def utilisation_rgb(value: float) -> tuple[float, float, float]:
    """The colour of a utilisation: green at 0 through yellow to red at 1.0, then magenta to near-black at 1.5."""
    if value > CAPACITY:
        return _ramp(_OVER, min(value, UTILISATION_TOP))
    return _ramp(_WITHIN, max(value, 0.0))


def utilisation_level(value: float) -> int:
    """The step of the scale a utilisation is drawn in: ``ceil(value / 5 %)``, over capacity exactly when above 1.0."""
    top = round(UTILISATION_TOP / UTILISATION_STEP)
    full = round(CAPACITY / UTILISATION_STEP)
    steps = math.ceil(value / UTILISATION_STEP - 1e-9)
    return min(max(steps, full + 1), top) if value > CAPACITY else min(max(steps, 0), full)


def level_rgb(level: int) -> tuple[float, float, float]:
    """The colour of a step of the scale (that of its upper end)."""
    return utilisation_rgb(level * UTILISATION_STEP)


def overloaded(level: int) -> bool:
    return level * UTILISATION_STEP > CAPACITY + 1e-9
