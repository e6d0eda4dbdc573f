"""``inchworm actions test``: random plans of every variant judged by the simulator and by unified-planning.

Plans are cut from random walks: a walk's first k steps and, in about 60% of the plans, one
more step that is a near miss (a ground action for a robot that is there, which the
simulator refuses), any ground action of the variant (a random robot or count), the last
step again, or a later step of the walk. Both judges replay each walk once and judge every
cut from its states, as their validators would (docs/authoring.md, "Testing a pack").
"""

from __future__ import annotations

import multiprocessing
import os
import random
import signal
import threading
import time
from dataclasses import dataclass

from inchworm.authoring.differential import any_ground_label, grounded, near_misses, random_walk
from inchworm.authoring.fdr_equal import FdrComparison, StateSpaceTooLarge, compare_fdr
from inchworm.authoring.room import describe, room_for_tests, small_room
from inchworm.authoring.up_verdicts import Judge, UpVerdict, import_judges, up_problem
from inchworm.compiler import pddl
from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.errors import one_line
from inchworm.model.problem import Problem
from inchworm.simulator import State, StepError, apply, goal_reached, initial_state, replay
from inchworm.task import Task

UNREACHED = "the plan ends without reaching the goal"


@dataclass(frozen=True)
class Walk:
    """A random walk of applicable steps, and the plans cut from it: (steps taken, one further step or None)."""

    labels: tuple[str, ...]
    cuts: tuple[tuple[int, str | None], ...]

    def plan(self, cut: tuple[int, str | None]) -> list[str]:
        taken, extra = cut
        return list(self.labels[:taken]) + ([extra] if extra else [])


def _extra(task: Task, labels: tuple[str, ...], states: list[State], taken: int, rng: random.Random) -> str | None:
    actions, grounding = grounded(task.problem, task.specs, task.variant)
    draw = rng.random()
    if draw < 0.4:
        return None
    if draw < 0.7:
        misses = near_misses(actions, task.variant, grounding, states[taken])
        return rng.choice(misses) if misses else None
    if draw < 0.8:
        return any_ground_label(actions, task.variant, grounding, task.problem, rng)
    if draw < 0.9:
        return labels[taken - 1] if taken else None
    return rng.choice(labels[taken + 1:]) if taken + 1 < len(labels) else None


def make_walks(task: Task, plans: int, rng: random.Random, per_walk: int = 20) -> list[Walk]:
    """Random walks of 8 to 30 steps from the initial state, ``per_walk`` plans cut from each."""
    problem = task.problem
    walks: list[Walk] = []
    while sum(len(w.cuts) for w in walks) < plans:
        start = initial_state(problem)
        trace = list(random_walk(problem, task.specs, start, rng.randint(8, 30), rng, task.variant))
        labels = tuple(step.label for step, _ in trace)
        states = [start] + [state for _, state in trace]
        count = min(per_walk, plans - sum(len(w.cuts) for w in walks))
        cuts = []
        for _ in range(count):
            taken = rng.randint(0, len(labels))
            cuts.append((taken, _extra(task, labels, states, taken, rng)))
        walks.append(Walk(labels, tuple(cuts)))
    return walks


def our_verdicts(task: Task, walk: Walk) -> list[UpVerdict]:
    """The simulator's verdict on each plan of the walk, as ``inchworm validate`` gives it."""
    problem = task.problem
    trace = replay(problem, task.steps(list(walk.labels)), require_goal=False)
    verdicts = []
    for taken, extra in walk.cuts:
        if trace.failed_step is not None and trace.failed_step <= taken:
            verdicts.append(UpVerdict(trace.failed_step, trace.reason))
            continue
        state, length = trace.states[taken], taken
        if extra:
            length += 1
            try:
                state = apply(problem, state, task.steps([extra])[0])
            except StepError as error:
                verdicts.append(UpVerdict(length, str(error)))
                continue
        verdicts.append(UpVerdict(None) if goal_reached(problem, state) else UpVerdict(length + 1, UNREACHED))
    return verdicts


def up_verdicts(judge: Judge, walk: Walk) -> list[UpVerdict]:
    """unified-planning's verdict on each plan of the walk."""
    deepest = max(taken for taken, _ in walk.cuts)
    states, failed = judge.walk(list(walk.labels[:deepest]))
    verdicts = []
    for taken, extra in walk.cuts:
        if failed is not None and failed.failed_step <= taken:
            verdicts.append(failed)
            continue
        state, length = states[taken], taken
        if extra:
            length += 1
            state, why = judge.step(state, extra)
            if state is None:
                verdicts.append(UpVerdict(length, why))
                continue
        verdicts.append(judge.goal_verdict(state, length))
    return verdicts


@dataclass(frozen=True)
class Parting:
    """The first step where the two verdicts on a plan part (one past its length: the goal)."""

    variant: str
    plan: tuple[str, ...]
    step: int
    ours: UpVerdict
    theirs: UpVerdict

    def lines(self) -> list[str]:
        goal = self.step == len(self.plan) + 1
        where = "at the goal" if goal else f"at step {self.step} {self.plan[self.step - 1]}"
        return [f"{self.variant}: a plan of {len(self.plan)} steps where the verdicts part {where}:",
                f"  simulator:         {_said(self.ours, self.step, goal)}",
                f"  unified-planning:  {_said(self.theirs, self.step, goal)}",
                "  plan: " + " ".join(self.plan)]


def _said(verdict: UpVerdict, step: int, goal: bool) -> str:
    if verdict.failed_step == step:
        return f"refuses it: {verdict.reason}"
    return "the goal holds, the plan is valid" if goal else "accepts the step"


def parting(variant: str, plan: list[str], ours: UpVerdict, theirs: UpVerdict) -> Parting | None:
    if ours.failed_step == theirs.failed_step:
        return None
    never = len(plan) + 2
    step = min(ours.failed_step or never, theirs.failed_step or never)
    return Parting(variant, tuple(plan), step, ours, theirs)


@dataclass(frozen=True)
class VariantResult:
    """What the random plans of one variant gave: how many were valid or refused, and the first parting."""

    variant: str
    plans: int
    steps: int
    valid: int
    refused_at_step: int
    refused_at_goal: int
    seconds: float
    parting: Parting | None

    def line(self) -> str:
        verdict = "every verdict agrees" if self.parting is None else "the verdicts part"
        return (f"{self.variant:<7} {self.plans} plans ({self.steps:,} steps): {self.valid} valid, "
                f"{self.refused_at_step} refused at a step, {self.refused_at_goal} at the goal; "
                f"{verdict} ({self.seconds:.1f} s)")


def run_variant(task: Task, plans: int, seed: int, domain_text: str | None = None,
                full_validator: bool = False) -> VariantResult:
    """``plans`` random plans of the task's variant, judged by both; the domain text may be given (to mutate it)."""
    started = time.monotonic()
    domain_text = pddl.domain_text(task.actions, task.variant) if domain_text is None else domain_text
    walks = make_walks(task, plans, random.Random(seed))
    used = {label.strip("()").split()[0] for walk in walks for label in walk.labels + tuple(e for _, e in walk.cuts if e)}
    judge = Judge(up_problem(domain_text, pddl.problem_text(task.problem, task.variant), used))
    tally = {"steps": 0, "valid": 0, "step": 0, "goal": 0}
    found = None
    for walk in walks:
        ours = our_verdicts(task, walk)
        theirs = ([judge.validate(walk.plan(cut)) for cut in walk.cuts] if full_validator
                  else up_verdicts(judge, walk))
        for cut, mine, other in zip(walk.cuts, ours, theirs):
            plan = walk.plan(cut)
            tally["steps"] += len(plan)
            kind = "valid" if mine.failed_step is None else "goal" if mine.failed_step > len(plan) else "step"
            tally[kind] += 1
            found = found or parting(task.variant.name, plan, mine, other)
    return VariantResult(task.variant.name, plans, tally["steps"], tally["valid"], tally["step"], tally["goal"],
                         time.monotonic() - started, found)


def _variant_job(job: tuple) -> VariantResult:
    """One variant's plans, in a worker process: the variants are judged side by side on the machine's cores."""
    room, specs, name, plans, seed, full_validator = job
    variant = VARIANTS[name]
    task = Task(room, specs, variant, lifted_actions(specs, variant))
    return run_variant(task, plans, seed, full_validator=full_validator)


def _quiet_worker() -> None:
    """A worker leaves Ctrl-C to the command, and dies at once on SIGTERM (the command then stops the pool)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class _Background(threading.Thread):
    """The FDR comparison, run beside the plans: the translator is a child process, so both make progress."""

    def __init__(self, specs: tuple) -> None:
        super().__init__(daemon=True)
        self.specs, self.result, self.error, self.failed = specs, None, None, False

    def run(self) -> None:
        try:
            variant = VARIANTS["caco"]
            self.result = compare_fdr(small_room(), lifted_actions(self.specs, variant), variant)
        except StateSpaceTooLarge as error:
            self.error = f"not compared: the small room has {error}"
        except Exception as error:  # the translator refused our PDDL: a failure of the pack's compiled task
            self.error, self.failed = f"not compared: {one_line(str(error))}", True


def fdr_line(room: Problem, comparison: FdrComparison) -> str:
    X, Y, Z = room.size
    where = f"on a small room ({X} x {Y} x {Z}, {room.robots} robots, caco)"
    if comparison.difference is not None:
        return f"fdr     the direct FDR and Fast Downward's translator differ {where}: {comparison.difference}"
    return (f"fdr     the direct FDR and Fast Downward's translator have the same transition system {where}: "
            f"{comparison.states:,} states, {comparison.operators:,} operators")


def run(specs: tuple, problem: Problem | None, plans: int, seed: int, full_validator: bool = False,
        out=print) -> int:
    """``actions test``: exit 0 when every verdict agrees and both FDR tasks are equal, else 1."""
    started = time.monotonic()
    background = _Background(specs)
    background.start()
    room = room_for_tests(specs) if problem is None else problem
    out(f"testing {len(specs)} actions {describe(room)}: {plans} random plans per variant (seed {seed})")
    agree = True
    jobs = [(room, specs, name, plans, seed + offset, full_validator) for offset, name in enumerate(VARIANTS)]
    workers = min(len(jobs), len(os.sched_getaffinity(0)))
    if workers > 1:
        import_judges()  # once, before the fork: the workers share the imported modules
    pool = multiprocessing.get_context("fork").Pool(workers, initializer=_quiet_worker) if workers > 1 else None
    try:
        results = pool.imap(_variant_job, jobs) if pool is not None else map(_variant_job, jobs)
        for result in results:
            out(result.line())
            if result.parting is not None:
                agree = False
                for line in result.parting.lines():
                    out(line)
    finally:  # also on Ctrl-C or SIGTERM: the workers stop, the translator's temporaries go with the thread
        if pool is not None:
            pool.terminate()
            pool.join()
        background.join()
    if background.error is not None:
        out(f"fdr     {background.error}")
        agree = agree and not background.failed
    else:
        out(fdr_line(small_room(), background.result))
        agree = agree and background.result.difference is None
    out(f"{'every verdict agrees' if agree else 'the verdicts part'} ({time.monotonic() - started:.1f} s)")
    return 0 if agree else 1
