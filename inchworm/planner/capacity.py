"""``statics=True`` around every planner: the goal checked before the search, each plan checked after it.

The assembly planner keeps every state within capacity itself (``assembly/capacity.py``); Fast
Downward knows nothing of statics, so its plans count only when every state they pass through
stands (docs/assembly.md, "Statics").
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from inchworm.model.state import Robot, State, Step, initial_state
from inchworm.simulator import replay
from inchworm.statics.check import Analyser, StaticsReport, check_states, worst_joint
from inchworm.statics.solve import StaticsError

if TYPE_CHECKING:
    from inchworm.compiler.task import CompiledTask


def goal_overload(task: CompiledTask) -> str | None:
    """Why the goal's robots, standing as structure beside the site's, are over capacity under their own weight
    (and the failed robots'); None when they stand or the goal names no robot poses."""
    problem = task.problem
    if not problem.goal.poses:
        return None
    site = tuple(r for r in initial_state(problem).robots if r.structure)
    taken = {r.pose for r in site}
    goal = tuple(Robot(f"goal{n}", pose.cells(), True)
                 for n, pose in enumerate(problem.goal.poses, 1) if pose not in taken)
    try:
        analysis = Analyser(problem, task.physics).analyse(State(site + goal, ()))
    except StaticsError:  # the goal's robots alone are held by nothing: only scaffold can carry them
        return None
    overload = worst_joint(analysis)
    if not analysis.overloaded or overload is None:
        return None
    pose = next((r.pose for r in goal if overload.connector in r.cells), None)
    owner = f"of the goal robot at {pose}" if pose is not None else "of the site's structure"
    return f"no plan within capacity: the goal structure alone is over capacity under its own weight: {overload.text(owner)}"


def plan_statics(task: CompiledTask, steps: Sequence[Step]) -> StaticsReport | None:
    """Every state of the plan analysed (the start first); None when the simulator refuses the plan."""
    checked = replay(task.problem, list(steps))
    if not checked.ok:
        return None
    return check_states(task.problem, checked.states, task.physics, stop_at_failure=True)


def breaks(task: CompiledTask, steps: Sequence[Step], planner: str) -> str | None:
    """Why the plan of ``planner`` breaks the frame, as a "no plan within capacity" reason; None when it stands."""
    report = plan_statics(task, steps)
    if report is None or report.ok:
        return None
    return (f"no plan within capacity: {planner}'s plan of {len(steps)} steps is over capacity at "
            f"{report.reason([s.label for s in steps])}")

