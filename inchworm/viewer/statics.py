"""``inchworm view --statics``: each state's connector utilisation, as colours per structure robot and a HUD line.

One ``Analyser`` runs over all the states, so a transit move reuses the structure's
stiffness and factorisation (``inchworm/statics/check.py``). A structure robot's connectors
that take part in a joint are drawn in their own utilisation's colour; its other connectors
and its bridges in its highest (``palette.utilisation_level``: steps of 5 % on a fixed scale).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from inchworm.dsl.physics import Physics
from inchworm.model.geometry import Cell
from inchworm.model.problem import Problem
from inchworm.model.state import State
from inchworm.viewer import palette

if TYPE_CHECKING:
    from inchworm.statics.check import Overload


@dataclass(frozen=True)
class StepStatics:
    """One state's statics as the viewer shows it: each jointed connector's utilisation, the peak, the worst joint."""

    utilisation: Mapping[Cell, float]
    peak: float
    worst: Overload | None

    def lines(self) -> list[str]:
        """What the HUD writes under the colour scale."""
        if self.worst is None:
            return ["no structure joint carries a load yet"]
        return [f"worst: {self.worst.text()}"]


def analyse_states(problem: Problem, states: Sequence[State], physics: Physics) -> tuple[StepStatics, ...]:
    """Every state analysed by one ``Analyser``, which keeps each structure's stiffness across the steps."""
    from inchworm.statics.check import Analyser, worst_joint  # scipy's sparse solvers, only with --statics

    analyser = Analyser(problem, physics)
    found = []
    for state in states:
        analysis = analyser.analyse(state)
        found.append(StepStatics(analysis.by_connector(), analysis.peak, worst_joint(analysis)))
    return tuple(found)


def robot_levels(state: State, statics: StepStatics) -> dict[tuple[Cell, ...], tuple[int, ...]]:
    """Each structure robot's colour steps, connector by connector (those in no joint take the robot's highest)."""
    levels = {}
    for robot in state.robots:
        if not robot.structure:
            continue
        own = [statics.utilisation.get(c) for c in robot.cells]
        peak = max((u for u in own if u is not None), default=0.0)
        levels[robot.cells] = tuple(palette.utilisation_level(peak if u is None else u) for u in own)
    return levels
