"""The differential checks of a pack: the simulator against Fast Downward's grounding and unified-planning.

The core the project's own semantics tests use (``random_walk``, ``compare_with_translator``)
lives here, and ``actions test`` runs it on any pack (``authoring/pack_test.py``): random
plans, a mix of applicable steps and near misses, judged by our simulator and by
unified-planning on the compiled PDDL text.
"""

from __future__ import annotations

import random
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path

from inchworm.compiler import pddl
from inchworm.compiler.naming import Signature, namings, variant_steps
from inchworm.compiler.variants import VARIANTS, LiftedAction, Variant, lifted_actions
from inchworm.model.grounding import Grounding, ground
from inchworm.model.problem import Problem
from inchworm.model.state import State, Step, initial_state, local_failure
from inchworm.simulator import apply


class Disagreement(AssertionError):
    """Two semantics judged the same thing differently."""


@lru_cache(maxsize=8)
def _ground(problem: Problem, schemas: tuple) -> Grounding:
    return ground(problem, schemas)


@lru_cache(maxsize=8)
def _lifted(specs: tuple, variant: Variant) -> tuple[LiftedAction, ...]:
    return lifted_actions(specs, variant)


@lru_cache(maxsize=8)
def grounded(problem: Problem, specs: tuple, variant: Variant) -> tuple[tuple[LiftedAction, ...], Grounding]:
    """The variant's lifted actions and their grounding (shared by the variants with the same schemas)."""
    actions = _lifted(specs, variant)
    return actions, _ground(problem, tuple(dict.fromkeys(a.schema for a in actions)))


def random_walk(problem: Problem, specs, start: State, steps: int, rng: random.Random,
                variant: Variant = VARIANTS["caco"]) -> Iterator[tuple[Step, State]]:
    """A seeded random walk of applicable steps of a variant (CaCo by default) from ``start``: each step and the state after it.

    The simulator's own global check is off, so callers check the global rules themselves.
    """
    actions, grounding = grounded(problem, tuple(specs), variant)
    state = start
    for _ in range(steps):
        choices = variant_steps(actions, variant, grounding, state)
        if not choices:
            return
        step = rng.choice(choices)
        state = apply(problem, state, step, check=False)
        yield step, state


def fd_ground(domain_file: Path, problem_file: Path) -> dict:
    """Fast Downward's own grounding of the PDDL task: its propositional actions by name."""
    from fast_downward.translate import instantiate, normalize, options, pddl_parser

    options.set_options([str(domain_file), str(problem_file)])
    task = pddl_parser.open(domain_filename=str(domain_file), problem_filename=str(problem_file))
    normalize.normalize(task)
    _, _, actions, _, _, _ = instantiate.explore(task)
    return {action.name: action for action in actions}


def atom_text(atom) -> str:
    return "(" + " ".join([atom.predicate, *atom.args]) + ")"


def holds(action, facts: set[str]) -> bool:
    return all((atom_text(a) in facts) != a.negated for a in action.precondition)


def successor(action, facts: set[str]) -> set[str]:
    result = set(facts) - {atom_text(a) for _, a in action.del_effects}
    return result | {atom_text(a) for _, a in action.add_effects}


def compare_with_translator(problem: Problem, specs, variant: Variant, states, work: Path) -> set[str]:
    """Raise Disagreement unless in each state the applicable actions and their successors are the translator's.

    Returns the names of the specs that applied somewhere.
    """
    actions, grounding = grounded(problem, tuple(specs), variant)
    domain_file = work / "domain.pddl"
    domain_file.write_text(pddl.domain_text(actions, variant))
    seen: set[str] = set()
    for number, state in enumerate(states):
        problem_file = work / f"problem{number}.pddl"
        problem_file.write_text(pddl.problem_text(problem, variant, state))
        fd_actions = fd_ground(domain_file, problem_file)
        facts = set(pddl.state_facts(problem, state, variant))
        fd_applicable = {name for name, action in fd_actions.items() if holds(action, facts)}
        ours = {step.label: step for step in variant_steps(actions, variant, grounding, state)}
        if set(ours) != fd_applicable:
            raise Disagreement(f"state {number}: {sorted(set(ours) ^ fd_applicable)[:6]}")
        for name, step in ours.items():
            after = apply(problem, state, step)
            if set(pddl.state_facts(problem, after, variant)) != successor(fd_actions[name], facts):
                raise Disagreement(f"state {number}: the successors of {name} differ")
            seen.add(step.action.schema.spec)
    return seen


def near_misses(actions, variant: Variant, grounding: Grounding, state: State) -> list[str]:
    """Ground actions for a robot present in ``state`` that the simulator refuses there: one precondition away, often."""
    by_schema: dict = {}
    for action in actions:
        by_schema.setdefault(action.schema, []).append(action)
    occupancy = state.occupancy()
    problem = grounding.problem
    misses = []
    for ground_action in grounding.candidates(r.pose for r in state.robots if not r.structure):
        lifted = by_schema.get(ground_action.schema)
        if lifted and local_failure(problem, state, Step(ground_action), occupancy) is not None:
            if ground_action.schema.draws_robot and not state.outside:
                continue
            misses += [s.label for s in namings(lifted, ground_action.origin, variant, state, occupancy)]
    return misses


def any_ground_label(actions, variant: Variant, grounding: Grounding, problem: Problem, rng: random.Random) -> str | None:
    """Any ground action of the variant, named with a random robot or count."""
    schema = rng.choice(grounding.schemas)
    origins = grounding.origins[grounding.schemas.index(schema)]
    lifted = [a for a in actions if a.schema == schema]
    if not len(origins) or not lifted or problem.robots == 0:
        return None
    origin = tuple(int(c) for c in origins[rng.randrange(len(origins))])
    signature = Signature(rng.choice(lifted), not variant.countable)
    robot = rng.choice(pddl.robot_names(initial_state(problem))) if signature.agent else None
    return signature.ground_name(origin, robot, rng.randint(1, problem.robots) if signature.counted else None)
