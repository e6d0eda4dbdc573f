"""The differential check shared by the semantics tests: our simulator against Fast Downward's grounding."""

from __future__ import annotations

import random
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path

from fast_downward.translate import instantiate, normalize, options, pddl_parser

from inchworm.compiler import pddl
from inchworm.compiler.naming import variant_steps
from inchworm.compiler.variants import VARIANTS, Variant, lifted_actions
from inchworm.model.grounding import ground
from inchworm.simulator import State, Step, apply


@lru_cache(maxsize=8)
def _grounded(problem, specs, variant: Variant):
    actions = lifted_actions(specs, variant)
    return actions, ground(problem, tuple(dict.fromkeys(a.schema for a in actions)))


def random_walk(problem, specs, start: State, steps: int, rng: random.Random,
                variant: Variant = VARIANTS["caco"]) -> Iterator[tuple[Step, State]]:
    """A seeded random walk of applicable steps of a variant (CaCo by default) from ``start``: each step and the state after it.

    The simulator's own global check is off, so callers check the global rules themselves.
    """
    actions, grounding = _grounded(problem, tuple(specs), variant)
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


def compare_with_translator(problem, specs, variant: Variant, states, work: Path) -> set[str]:
    """Assert that in each state the applicable actions and their successors are the translator's.

    Returns the names of the specs that applied somewhere.
    """
    actions = lifted_actions(specs, variant)
    grounding = ground(problem, tuple(dict.fromkeys(a.schema for a in actions)))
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
        assert set(ours) == fd_applicable, f"state {number}: {sorted(set(ours) ^ fd_applicable)[:6]}"
        for name, step in ours.items():
            after = apply(problem, state, step)
            assert set(pddl.state_facts(problem, after, variant)) == successor(fd_actions[name], facts), name
            seen.add(step.action.schema.spec)
    return seen
