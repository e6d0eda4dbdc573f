"""The unified-planning export: the same types, predicates, actions and goal as the PDDL writer.

Built from ``compiler/pddl.py``'s data (``types``, ``predicates``, ``action_parts``,
``objects``, ``init_atoms``, ``goal_conditions``), so ``to_up(task)`` equals what
unified-planning's own PDDL reader makes of the files we write.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from inchworm.compiler import pddl
from inchworm.compiler.variants import angle_names
from inchworm.model.state import initial_state

if TYPE_CHECKING:
    from unified_planning.model import Problem

    from inchworm.compiler.task import CompiledTask


def _name(parameter: str) -> str:
    return parameter.removeprefix("?")


def to_up(task: CompiledTask) -> Problem:
    """``task`` as a ``unified_planning.model.Problem`` (needs the ``unified-planning`` package)."""
    try:
        from unified_planning.model import Fluent, InstantaneousAction, Object, Problem
        from unified_planning.shortcuts import BoolType, UserType, get_environment
    except ModuleNotFoundError as missing:
        raise ModuleNotFoundError("task.to_up() needs unified-planning: pip install 'inchworm[up]'") from missing

    environment = get_environment()
    manager = environment.expression_manager
    variant, problem = task.variant, task.problem
    kinds: dict[str, object] = {}
    for name, parent in sorted(pddl.types(variant), key=lambda t: t[1] != "object"):
        kinds[name] = UserType(name, None if parent == "object" else kinds[parent])
    fluents = {name: Fluent(name, BoolType(), None, environment, **{_name(p): kinds[k] for p, k in params})
               for name, params in pddl.predicates(variant)}

    result = Problem(f"inchworm-{variant.name}-task", environment)
    for fluent in fluents.values():
        result.add_fluent(fluent, default_initial_value=False)
    things = {name: Object(name, kinds["angle"], environment) for name in angle_names(variant)}
    state = initial_state(problem)
    things.update({name: Object(name, kinds[kind], environment) for name, kind in pddl.objects(problem, variant, state)})
    result.add_objects(things.values())

    def literal(atom: pddl.Atom, scope: dict[str, object]):
        value = fluents[atom.predicate](*(scope[a] for a in atom.args))
        return manager.Not(value) if atom.negated else value

    def condition(item: pddl.Condition, scope: dict[str, object]):
        if isinstance(item, pddl.Atom):
            return literal(item, scope)
        return manager.Not(manager.And(*(literal(o.negate(), scope) for o in item.options)))

    for lifted in task.actions:
        parts = pddl.action_parts(lifted, variant)
        action = InstantaneousAction(parts.name, None, environment,
                                     **{_name(p): kinds[k] for p, k in parts.parameters})
        scope = dict(things) | {p: action.parameter(_name(p)) for p, _ in parts.parameters}
        action.add_precondition(manager.And(*(literal(a, scope) for a in parts.preconditions)))
        for effect in parts.effects:
            action.add_effect(fluents[effect.predicate](*(scope[a] for a in effect.args)), not effect.negated)
        result.add_action(action)
    for atom in pddl.init_atoms(problem, variant, state):
        result.set_initial_value(literal(atom, things), True)
    result.add_goal(manager.And(*(condition(c, things) for c in pddl.goal_conditions(problem, variant, state))))
    return result
