"""Statics in the build-order search (``statics=True``): every state of every delivery within capacity.

A delivery's states are its parent's structure with the mover riding it at each pose of its
trip (the insertion's pose first), then the structure with the new robot. A rider is a
back-solve with the parent structure's factorisation, which ``statics.check.Analyser`` keeps;
each pose's verdict is kept too, since siblings share the beginnings of their trips. The check
is lazy: a build is checked when it is taken from the queue (``order.best_first``), before its
paths are computed, never when it is queued. See docs/assembly.md, "Statics".
"""

from __future__ import annotations

from dataclasses import dataclass, field

from inchworm.dsl.physics import CAPACITY, Physics
from inchworm.model.geometry import Pose
from inchworm.model.grounding import GroundAction
from inchworm.model.problem import Problem
from inchworm.model.state import Robot, State, Step
from inchworm.planner.assembly.builds import Build, Key
from inchworm.simulator import replay
from inchworm.statics.check import Analyser, check_states, worst_joint
from inchworm.statics.solve import StaticsError

STRAIN_WEIGHT = 8.0  # robots a structure at capacity is worth in the heuristic (it prefers supported orders)...
STRAIN_FROM = 0.5  # ...counted from this utilisation up (below it, the search is the one without statics)
KEEP = 48  # structures whose stiffness and factorisations are kept (a build's children ride its structure)
MOVER = "mover"


@dataclass
class Capacity:
    """The statics check of the search's builds, with what it refused (for the reason of a "no plan")."""

    analyser: Analyser
    rides: dict[tuple[Key, Pose | None, Pose], str | None] = field(default_factory=dict)
    stands: dict[Key, str | None] = field(default_factory=dict)
    peaks: dict[Key, float] = field(default_factory=dict)  # each structure's peak as it stands
    refused: int = 0
    first: str | None = None  # the first refusal, as a reason

    @staticmethod
    def of(problem: Problem, physics: Physics) -> Capacity:
        return Capacity(Analyser(problem, physics, keep=KEEP))

    def verdict(self, state: State, key: Key | None = None) -> str | None:
        """Why ``state`` is over capacity, or None when it stands; its peak kept under ``key``, when given."""
        try:
            analysis = self.analyser.analyse(state)
        except StaticsError as error:
            return str(error)
        if key is not None:
            self.peaks[key] = analysis.peak
        if not analysis.overloaded:
            return None
        overload = worst_joint(analysis)
        return overload.text(owner="") if overload else f"over capacity ({analysis.peak * 100:.0f} %)"

    def standing(self, build: Build) -> str | None:
        """Why the structure of ``build`` as it stands (its riders included) is over capacity, or None."""
        if build.key not in self.stands:
            self.stands[build.key] = self.verdict(State(build.robots, ()), build.key)
        return self.stands[build.key]

    def strain(self, build: Build) -> float:
        """What the heuristic adds for the build's peak utilisation (its parent's until it is analysed)."""
        node: Build | None = build
        while node is not None and node.key not in self.peaks:
            node = node.parent
        peak = 0.0 if node is None else self.peaks[node.key]
        return STRAIN_WEIGHT * max(0.0, peak - STRAIN_FROM) / (CAPACITY - STRAIN_FROM)

    def holds(self, build: Build) -> bool:
        """True when every state of the delivery that made ``build`` is within capacity (the root: as it stands)."""
        reason = self.standing(build) if build.parent is None else self.delivery_failure(build)
        if reason is not None:
            self.refused += 1
            if self.first is None:
                self.first = f"delivery {build.delivered}: {reason}"
        return reason is None

    def delivery_failure(self, build: Build) -> str | None:
        """Why a state of the delivery that made ``build`` from its parent is over capacity, or None."""
        parent, delivery = build.parent, build.delivery
        waited = delivery.waited
        base = tuple(r for r in parent.robots if r is not waited)
        start = None if waited is None else waited.pose
        for action in delivery.trip:
            pose = action.after_pose
            key = (parent.key, start, pose)
            if key not in self.rides:
                self.rides[key] = self.verdict(State(base + (Robot(MOVER, action.after, False),), ()))
            if self.rides[key] is not None:
                return f"riding at {pose}: {self.rides[key]}"
        if delivery.last is None:  # parked: its last ride is the state it leaves
            return None
        return self.standing(build)


def stands(problem: Problem, physics: Physics, actions: list[GroundAction]) -> bool:
    """True when the simulator replays ``actions`` and every state they pass through is within capacity."""
    checked = replay(problem, [Step(a) for a in actions])
    return checked.ok and check_states(problem, checked.states, physics, stop_at_failure=True).ok
