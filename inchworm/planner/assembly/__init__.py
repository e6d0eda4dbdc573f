"""The assembly planner: a build order of placements, and for each robot a shortest path.

Structure never moves and nothing grips a transit robot, so robots can be delivered one
at a time: ``search`` chooses which placement comes next, ``transit`` finds each robot's
path over the structure as it stands (from an aperture, or on a site from where a robot in
transit lies), both from the one grounding; ``pipeline`` then re-times the deliveries so
that the parallel schedule is short. See docs/assembly.md.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING

from inchworm.compiler.naming import name_steps
from inchworm.compiler.reach import PRECHECK_SECONDS, first_reach_poses
from inchworm.errors import LimitError, NoPlanError
from inchworm.model.grounding import build_schemas, canonical_schemas
from inchworm.model.problem import Problem
from inchworm.model.symmetry import IDENTITY, Canonical, canonical, schema_index
from inchworm.planner.assembly.goals import Goals, goals_of, pose_chain
from inchworm.planner.assembly.order import Outcome, search
from inchworm.planner.assembly.pipeline import pipelined
from inchworm.planner.assembly.tiling import covered, tiled
from inchworm.planner.assembly.transit import Moves
from inchworm.planner.base import Found, PlanOptions
from inchworm.progress import Progress

PIPELINE_SECONDS = 2.0  # at most this long re-timing the deliveries for the parallel schedule
PIPELINE_SHARE = 0.1  # and at most a tenth of the search's time beyond the minimum
PIPELINE_MIN_SECONDS = 0.75
GUIDED_SHARE = 0.5  # of the time left, for the goal's cells held by poses (a tiling or a cover)
GUIDED_SECONDS = 60.0  # the time left that the shares are of, without a time limit
GIVEN_FIRST_SHARE = 0.15  # of the time left, for the goal's cells as given before a cover is tried
COVER_SHARE = 0.1  # of the time left, for finding the cover
COVER_SECONDS = 10.0  # the same without a time limit
REACH_FIRST_SHARE = 0.25  # of the time left, for the reach target as given before a pose is tried
REACH_TRIED = 2  # poses next to the reach target tried, each within GUIDED_SHARE of the time left
REACH_POSES_SHARE = 0.1  # of the time left, for the relaxation that names those poses (PRECHECK_SECONDS at most)

if TYPE_CHECKING:
    from inchworm.compiler.task import CompiledTask
    from inchworm.dsl.spec import ActionSpec
    from inchworm.planner.assembly.capacity import Capacity


def _share(share: float, deadline: float | None) -> float:
    """The moment ``share`` of the time left has passed (of ``GUIDED_SECONDS`` without a deadline)."""
    now = time.monotonic()
    until = now + share * (GUIDED_SECONDS if deadline is None else max(0.0, deadline - now))
    return until if deadline is None else min(until, deadline)


def _search_until(problem: Problem, moves: Moves, goals: Goals, share: float, deadline: float | None, report,
                  improve: bool, capacity: Capacity | None) -> Outcome | None:
    """``search`` within ``share`` of the time left; None when it finds no plan by then, exhausted or out of time."""
    try:
        return search(problem, moves, goals, _share(share, deadline), report, improve, capacity)
    except (LimitError, NoPlanError):
        return None


def _held_reach(problem: Problem, specs: tuple[ActionSpec, ...], moves: Moves, deadline: float | None, report,
                improve: bool, capacity: Capacity | None) -> tuple[Outcome, str]:
    """The build order for a goal with a reach target: as given first (a quarter of the time); then held by a
    robot at each of the first poses next to it that the relaxation places (half the time left each); then as
    given again. Also what the plan line says of it (docs/assembly.md, "A reach target held by a pose")."""
    given = goals_of(problem, moves)
    try:  # an exhausted search (NoPlanError) has no plan for any pose either
        return search(problem, moves, given, _share(REACH_FIRST_SHARE, deadline), report, improve, capacity), ""
    except LimitError:
        pass
    seconds = min(PRECHECK_SECONDS, _share(REACH_POSES_SHARE, deadline) - time.monotonic())
    poses = first_reach_poses(problem, specs, seconds)[:REACH_TRIED]
    for pose in poses:
        held = replace(problem, goal=replace(problem.goal, reach=None, poses=problem.goal.poses + (pose,)))
        found = _search_until(held, moves, goals_of(held, moves), GUIDED_SHARE, deadline, report, improve, capacity)
        if found is not None:
            return found, f", the reach target held by a robot at {pose}"
    tried = f"held by {len(poses)} poses in turn" if poses else "no pose next to it placed by the relaxation"
    return (search(problem, moves, given, deadline, report, improve, capacity),
            f", the reach target as given, again ({tried}, no plan in their share of the time)")


def _guided_first(problem: Problem, specs: tuple[ActionSpec, ...], moves: Moves, deadline: float | None, report,
                  improve: bool, capacity: Capacity | None) -> tuple[Outcome, str]:
    """The build order for a goal of cells: first held by the poses of an exact tiling when a scaffold chain
    reaches each (half the time); else as given, briefly, then held by a cover whose poses may stick out of the
    goal (half the time left); then as given. Also what the plan line says of it (docs/assembly.md)."""
    tiling, aside = tiled(problem), ""
    if tiling is not None:
        goals = goals_of(tiling, moves)
        poses = len(tiling.goal.poses) - len(problem.goal.poses)
        if not goals.unchained(tiling, moves):
            found = _search_until(tiling, moves, goals, GUIDED_SHARE, deadline, report, improve, capacity)
            if found is not None:
                return found, f", the goal's cells tiled by {poses} poses"
            return (search(problem, moves, goals_of(problem, moves), deadline, report, improve, capacity),
                    f", the goal's cells as given (tiled by {poses} poses, no plan in its share of the time)")
        aside = f"; tiled by {poses} poses, one of which no scaffold chain reaches"
    if not problem.goal.occupied:
        if problem.goal.reach is not None:
            return _held_reach(problem, specs, moves, deadline, report, improve, capacity)
        return search(problem, moves, goals_of(problem, moves), deadline, report, improve, capacity), ""
    given = goals_of(problem, moves)
    found = _search_until(problem, moves, given, GIVEN_FIRST_SHARE, deadline, report, improve, capacity)
    if found is not None:
        return found, ", the goal's cells as given"
    now = time.monotonic()
    until = now + (COVER_SECONDS if deadline is None else COVER_SHARE * max(0.0, deadline - now))
    held = covered(problem, lambda pose: pose_chain(problem, moves, pose), until)
    if held is None:
        how = "no cover by poses with scaffold chains"
    else:
        poses = len(held.goal.poses) - len(problem.goal.poses)
        found = _search_until(held, moves, goals_of(held, moves), GUIDED_SHARE, deadline, report, improve, capacity)
        if found is not None:
            return found, f", the goal's cells covered by {poses} poses{aside}"
        how = f"covered by {poses} poses, no plan in its share of the time"
    return (search(problem, moves, given, deadline, report, improve, capacity),
            f", the goal's cells as given, again ({how}{aside})")


def plan_assembly(task: CompiledTask, options: PlanOptions) -> Found:
    """Plan by deliveries; raises NoPlanError when no one-at-a-time plan exists, LimitError at the time limit."""
    start = time.monotonic()
    left = options.remaining()
    deadline = None if left is None else start + left
    schemas = canonical_schemas(build_schemas(task.specs))
    # the statics' reasons name poses, so with statics the search keeps the task's own frame
    frame = Canonical(task.problem, IDENTITY) if options.statics else canonical(task.problem, schemas)
    problem = frame.problem
    moves = Moves.of(problem, schemas)
    if options.statics:  # scipy's sparse solvers, only when asked for
        from inchworm.planner.assembly.capacity import Capacity, stands
    capacity = Capacity.of(problem, task.physics) if options.statics else None
    progress = Progress(options.progress)
    progress.show("assembly planner", "reading the goal")
    try:
        report = (lambda detail: progress.show("assembly planner", detail)) if options.progress else None
        outcome, tiling = _guided_first(problem, task.specs, moves, deadline, report, options.improve, capacity)
        actions, timing, checked = outcome.actions, "", False
        if options.pipeline:
            progress.show("assembly planner", f"pipelining {outcome.delivered} deliveries")
            budget = min(PIPELINE_SECONDS, PIPELINE_SHARE * (time.monotonic() - start) + PIPELINE_MIN_SECONDS)
            until = time.monotonic() + budget
            piped = pipelined(problem, moves, actions, until if deadline is None else min(deadline, until))
            checked = capacity is not None and stands(problem, task.physics, piped.actions)  # the new order, too
            if capacity is None or checked:
                actions = piped.actions
                timing = f"; makespan {piped.makespan}" + (", no delivery order shorter" if piped.optimal else "")
            else:
                timing = "; its re-timed order would overload the frame, so the search's order is kept"
    finally:
        progress.done()
    index = schema_index(schemas)
    steps = name_steps(task.actions, task.variant, task.problem, [frame.back(a, index) for a in actions])
    seconds = time.monotonic() - start
    return Found(tuple(steps), "assembly",
                 f"the assembly planner in {seconds:.2f} s ({outcome.delivered} robots delivered, "
                 f"{outcome.explored} structures explored{tiling}{timing})", statics_checked=checked)
