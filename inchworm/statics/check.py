"""Statics over a plan: the frame analysed after every step, incrementally.

A step changes one robot. Transit moves leave the structure as it is, so its stiffness and
factorisation are kept and only the riders' loads change; a placement adds one robot's
nodes and joints, and the stiffness is assembled anew (a sparse LU of at most a few
thousand nodes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from inchworm.dsl.physics import Physics
from inchworm.model.geometry import Cell
from inchworm.model.problem import Problem
from inchworm.model.state import State, cell_text
from inchworm.statics.frame import skeleton_of, with_riders
from inchworm.statics.solve import CAPACITIES, Analysis, Stiffness, analyse


def structure_key(state: State) -> frozenset[tuple[Cell, ...]]:
    return frozenset(r.cells for r in state.robots if r.structure)


@dataclass
class Analyser:
    """Analyses states of one problem, keeping the stiffness of the structures it has seen most recently."""

    problem: Problem
    physics: Physics
    keep: int = 8
    _cache: dict[frozenset, Stiffness] = field(default_factory=dict)

    def analyse(self, state: State, point_loads: dict[Cell, float] | None = None) -> Analysis:
        """The analysis of ``state``, with extra downward loads in N on some of its structure's connectors."""
        key = structure_key(state)
        stiffness = self._cache.pop(key, None)
        if stiffness is None:
            structure = tuple(r for r in state.robots if r.structure)
            stiffness = Stiffness(skeleton_of(self.problem, structure, self.physics), self.physics)
        self._cache[key] = stiffness
        while len(self._cache) > self.keep:
            self._cache.pop(next(iter(self._cache)))
        model = with_riders(self.problem, stiffness.model, state, self.physics)
        if point_loads:
            loads = model.loads.copy()
            for cell, load in point_loads.items():
                loads[model.points.index(cell), 2] -= load
            model = replace(model, loads=loads)
        return analyse(model, self.physics, stiffness)


@dataclass(frozen=True)
class Overload:
    """The most utilised joint of a state: its connector, the robot it belongs to, and which capacity governs."""

    connector: Cell
    other: Cell
    robot: str
    utilisation: float
    capacity: str

    def text(self, owner: str | None = None) -> str:
        """``connector (x,y,z) of robot R at 143 % of its moment capacity (the joint with (x,y,z))``.

        ``owner`` says whose connector it is instead of the robot's name ("" leaves it out).
        """
        owner = f"of robot {self.robot}" if owner is None else owner
        return (f"connector {cell_text(self.connector)} {owner + ' ' if owner else ''}at {self.utilisation * 100:.0f} % "
                f"of its {self.capacity} capacity (the joint with {cell_text(self.other)})")


def worst_joint(analysis: Analysis) -> Overload | None:
    """The most utilised joint, named by the connector of the robot placed later (a rail's partner otherwise)."""
    index = analysis.worst()
    if index is None:
        return None
    model = analysis.model
    a, b = (int(n) for n in model.joints[index])
    if model.owners[a] == "" or (model.owners[b] != "" and b > a):
        a, b = b, a
    return Overload(model.points[a], model.points[b], model.owners[a], float(analysis.utilisation[index]),
                    CAPACITIES[int(analysis.governing[index])])


@dataclass(frozen=True)
class StaticsReport:
    """Each state's peak utilisation and its worst joint; the first state over capacity, if any (0: the start)."""

    peaks: tuple[float, ...]
    worst: tuple[Overload | None, ...]
    failed_step: int | None

    @property
    def ok(self) -> bool:
        return self.failed_step is None

    @property
    def peak(self) -> float:
        return max(self.peaks, default=0.0)

    @property
    def peak_step(self) -> int:
        return max(range(len(self.peaks)), key=self.peaks.__getitem__) if self.peaks else 0

    def reason(self, labels: Sequence[str] = ()) -> str:
        """``step N: connector ...`` (``step N (action ...)`` with the plan's ``labels``), or '' when none is over."""
        if self.failed_step is None:
            return ""
        overload = self.worst[self.failed_step]
        where = "the start" if self.failed_step == 0 else f"step {self.failed_step}"
        if 0 < self.failed_step <= len(labels):
            where += f" {labels[self.failed_step - 1]}"
        return f"{where}: {overload.text() if overload else 'over capacity'}"


def check_states(problem: Problem, states: tuple[State, ...] | list[State], physics: Physics,
                 stop_at_failure: bool = False) -> StaticsReport:
    """Analyse every state of a replay (the start first), transit robots' weight included."""
    analyser = Analyser(problem, physics)
    peaks: list[float] = []
    worst: list[Overload | None] = []
    failed: int | None = None
    for number, state in enumerate(states):
        analysis = analyser.analyse(state)
        peaks.append(analysis.peak)
        worst.append(worst_joint(analysis))
        if failed is None and analysis.overloaded:
            failed = number
            if stop_at_failure:
                break
    return StaticsReport(tuple(peaks), tuple(worst), failed)


def service_check(problem: Problem, state: State, physics: Physics) -> tuple[float, Overload | None, Cell | None]:
    """The finished structure under the service load on each walkable connector in turn: the peak, where, and the load's cell.

    A connector is walkable when the point above it is free and inside the grid.
    """
    if physics.service_load <= 0:
        return 0.0, None, None
    analyser = Analyser(problem, physics)
    occupied = state.occupancy()
    best: tuple[float, Overload | None, Cell | None] = (0.0, None, None)
    for robot in (r for r in state.robots if r.structure):
        for cell in robot.cells:
            above = (cell[0], cell[1], cell[2] + 1)
            if above in occupied or problem.forbidden(above):
                continue
            analysis = analyser.analyse(state, {cell: physics.service_load})
            if analysis.peak > best[0]:
                best = (analysis.peak, worst_joint(analysis), cell)
    return best
