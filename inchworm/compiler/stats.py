"""Sizes of a compiled task, next to the paper's state-size equations (1a)-(1d)."""

from __future__ import annotations

from pathlib import Path

from inchworm.compiler import pddl
from inchworm.compiler.fdr import write_fdr
from inchworm.compiler.reach import reach_map
from inchworm.compiler.variants import LiftedAction, Variant
from inchworm.files import scratch_directory
from inchworm.model.geometry import ROBOT_LENGTH
from inchworm.model.grounding import ground
from inchworm.model.problem import Problem
from inchworm.compiler.translator import SasSummary, run_translator, summarize_sas


def paper_state_bits(variant: Variant, gs: int) -> int:
    """The paper's M for grid size GS with GS robots: equations (1a)-(1d)."""
    orientations = 3 if variant.canonical else 6
    per_robot = 1 if variant.countable else gs
    return 2 * gs**3 + orientations * (gs**2 * (gs - 3)) * per_robot + gs + 1


def pose_count(size: tuple[int, int, int]) -> int:
    """Canonical poses that fit in the grid: the at_robot facts of one robot."""
    total = 0
    for axis in range(3):
        extent = [size[0], size[1], size[2]]
        extent[axis] -= ROBOT_LENGTH - 1
        total += max(0, extent[0]) * max(0, extent[1]) * max(0, extent[2])
    return total


def fact_bits(problem: Problem, variant: Variant) -> int:
    """One bit per fluent ground fact, the paper's accounting: dyn_at and supported per point,
    at_robot per pose (per robot that may move, for agents: outside or in transit), the robot counter,
    and the goal axiom."""
    X, Y, Z = problem.size
    poses = pose_count(problem.size) * (1 if variant.canonical else 2)
    robots = problem.robots + len(problem.transit)
    at_robot = poses if variant.countable else poses * robots
    outside = problem.robots + 1 if variant.countable else robots
    axiom = 1 if problem.goal.reach is not None else 0
    return 2 * X * Y * Z + at_robot + outside + axiom


def grounded_operators(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant) -> int:
    """Ground operators from inchworm's grounding: every geometric fit, before reachability pruning
    (insertions once per robot outside; agents' moves once per robot outside or in transit)."""
    grounding = ground(problem, tuple(dict.fromkeys(a.schema for a in actions)))
    fits = dict(zip(grounding.schemas, (len(o) for o in grounding.origins)))
    movers = problem.robots + len(problem.transit)
    total = 0
    for action in actions:
        count = fits[action.schema]
        if action.schema.draws_robot:
            total += count * problem.robots
        else:
            total += count if variant.countable else count * movers
    return total


def _fdr_summary(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant) -> SasSummary:
    with scratch_directory("stats") as work:
        path = Path(work) / "output.sas"
        with open(path, "w", encoding="utf-8") as handle:
            write_fdr(problem, actions, variant, handle)
        return summarize_sas(path)


def task_stats(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant,
               translator: bool = False) -> dict:
    X, Y, Z = problem.size
    cubic = X == Y == Z
    stats: dict = {
        "variant": variant.name,
        "grid": [X, Y, Z],
        "robots": problem.robots,
        "transit_robots": len(problem.transit),
        "failed_robots": len(problem.failed),
        "closed_apertures": sum(a.closed for a in problem.apertures),
        "lifted_operators": len(actions),
        "grounded_operators": grounded_operators(problem, actions, variant),
        "grounded_operators_source": "inchworm grounding: every geometric fit, before reachability pruning",
        "fact_bits": fact_bits(problem, variant),
        "paper_state_bits": paper_state_bits(variant, X) if cubic and problem.robots == X else None,
        "obstacle_cells": len(problem.obstacles),
        "reachable_points": reach_map(problem, actions, variant).count,
        "terrain_meshes": len(problem.terrain.surfaces),
        "terrain_load_seconds": round(problem.terrain.load_seconds, 4),
        "voxelise_seconds": round(problem.terrain.voxelise_seconds, 4),
    }
    fdr = _fdr_summary(problem, actions, variant)
    stats.update({
        "state_variables": fdr.variables,
        "state_bits": fdr.state_bits,
        "state_source": "inchworm's direct FDR (multi-valued, unreachable parts pruned)",
        "fdr_operators": fdr.operators,
        "fdr_facts": fdr.facts,
    })
    if translator:
        with scratch_directory("stats") as work:
            domain = Path(work) / "domain.pddl"
            task = Path(work) / "problem.pddl"
            domain.write_text(pddl.domain_text(actions, variant))
            task.write_text(pddl.problem_text(problem, variant))
            run = run_translator(domain, task)
        stats["translator_status"] = run.status
        stats["translator_seconds"] = round(run.seconds, 3)
        stats["translator_peak_mb"] = round(run.peak_mb, 1)
        if run.summary is not None:
            stats.update({
                "translator_operators": run.summary.operators,
                "translator_variables": run.summary.variables,
                "translator_facts": run.summary.facts,
                "translator_state_bits": run.summary.state_bits,
                "translator_axioms": run.summary.axioms,
            })
    return stats
