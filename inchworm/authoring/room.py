"""The default rooms of ``actions check`` and ``actions test``: problems made for a pack, not read from a file.

A pack is checked in a room large enough for every offset of its actions, with an
aperture along each axis in the middle, so that an action that never applies there
cannot be blamed on a wall or on a missing aperture (docs/authoring.md, "Checking a pack").
"""

from __future__ import annotations

from inchworm.dsl.spec import ActionSpec
from inchworm.model.geometry import ROBOT_LENGTH, Pose
from inchworm.model.grounding import build_schemas
from inchworm.model.problem import Aperture, Goal, Problem

DEFAULT_ROOM = "<default room>"
TEST_ROOM = "<test room>"


def extent(specs: tuple[ActionSpec, ...]) -> int:
    """The farthest any cell of any action lies from its mover's origin, in lattice units."""
    offsets = [abs(c) for schema in build_schemas(specs) for o in schema.all_offsets() for c in o]
    return max([ROBOT_LENGTH, *offsets])


def default_room(specs: tuple[ActionSpec, ...], robots: int = 4) -> Problem:
    """A room of side 2E + 8 (E the packs' extent) and height E + 6, with three apertures near its middle.

    Robots enter lying along x or y on the floor's centre (rails at z = 0), or standing
    against the wall x = 0 (rail at x = 0); the goal is a connector on the x aperture, so
    that a plan can be valid from its first step.
    """
    reach = extent(specs)
    side, centre = 2 * reach + 8, reach + 4
    apertures = (Aperture(Pose((centre, centre + 2, 1), 0)), Aperture(Pose((centre - 2, centre - 2, 1), 1)),
                 Aperture(Pose((1, centre, 1), 2)))
    goal = Goal(occupied=((centre, centre + 2, 1),))
    return Problem(DEFAULT_ROOM, (side, side, reach + 6), robots, apertures, frozenset(), (), goal)


def describe(problem: Problem, long: bool = False) -> str:
    """Where the actions are checked, as a message says it: "on FILE" or "in the default room"."""
    if problem.path == TEST_ROOM:
        X, Y, Z = problem.size
        return f"in the test room ({X} x {Y} x {Z}, apertures along x, y and z)"
    if problem.path != DEFAULT_ROOM:
        return f"on {problem.path}"
    X, Y, Z = problem.size
    return f"in the default room ({X} x {Y} x {Z}, apertures along x, y and z)" if long else "in the default room"


def small_room(robots: int = 3) -> Problem:
    """The room where the direct FDR and the translator's task are explored whole: 9 x 4 x 6, three robots."""
    aperture = Aperture(Pose((0, 1, 1), 0))
    return Problem("<small room>", (9, 4, 6), robots, (aperture,), frozenset(), (), Goal(occupied=((0, 1, 1),)))


def room_for_tests(specs: tuple[ActionSpec, ...], robots: int = 4) -> Problem:
    """The room of ``actions test``: (E + 4) x E x E for the packs' extent E, apertures along x, y and z at its walls.

    Smaller than the default room of ``check``: the random walks index every ground action.
    """
    reach = extent(specs)
    X, Y = reach + 4, reach
    apertures = (Aperture(Pose((0, 1, 1), 0)), Aperture(Pose((X - 2, 0, 1), 1)), Aperture(Pose((1, Y - 2, 1), 2)))
    return Problem(TEST_ROOM, (X, Y, reach), robots, apertures, frozenset(), (), Goal(occupied=((0, 1, 1),)))
