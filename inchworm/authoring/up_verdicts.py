"""unified-planning's verdicts on plans of the compiled PDDL text.

The PDDL text is read by Fast Downward's PDDL parser and turned into a
``unified_planning.model.Problem`` (unified-planning's own PDDL reader takes 10-30 s on
one of our domains; Fast Downward's, a tenth of a second). Plans are then judged by
unified-planning's sequential simulator, the engine inside its ``SequentialPlanValidator``,
step by step as that validator does, so that plans sharing a prefix share its states
(``walk``); ``validate`` runs the validator itself on one plan.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any


def import_judges() -> None:
    """Import what the judges use (Fast Downward's parser, unified-planning's model and simulator) ahead of time."""
    import fast_downward.translate.pddl_parser  # noqa: F401
    import unified_planning.engines.plan_validator  # noqa: F401
    import unified_planning.engines.sequential_simulator  # noqa: F401
    import unified_planning.shortcuts  # noqa: F401


@dataclass(frozen=True)
class UpVerdict:
    """Where a plan fails (1-based; one past its length: the goal) or None when valid, and why."""

    failed_step: int | None
    reason: str = ""


def _closing(text: str, start: int) -> int:
    """The index just past the parenthesis that closes the one at ``start`` (``;`` comments skipped)."""
    depth, index = 0, start
    while index < len(text):
        char = text[index]
        if char == ";":
            index = text.find("\n", index)
            if index < 0:
                break
        elif char == "(":
            depth += 1
        elif char == ")":
            depth -= 1
            if depth == 0:
                return index + 1
        index += 1
    raise ValueError("unbalanced parentheses in the PDDL domain")


def only_actions(domain_text: str, used: set[str]) -> str:
    """The domain text without the ``(:action ...)`` blocks of actions not in ``used`` (the rest as it is)."""
    kept, index = [], 0
    for match in re.finditer(r"\(:action\s+([^\s()]+)", domain_text):
        if match.start() < index:
            continue
        end = _closing(domain_text, match.start())
        if match.group(1).lower() not in used:
            kept.append(domain_text[index:match.start()])
            index = end
    return "".join(kept) + domain_text[index:]


def _fd_task(domain_text: str, problem_text: str):
    from fast_downward.translate import options, pddl_parser

    with tempfile.TemporaryDirectory(prefix="inchworm-up-") as work:
        domain, problem = Path(work) / "domain.pddl", Path(work) / "problem.pddl"
        domain.write_text(domain_text)
        problem.write_text(problem_text)
        options.set_options([str(domain), str(problem)])
        return pddl_parser.open(domain_filename=str(domain), problem_filename=str(problem))


def _condition(node, scope: dict[str, Any], fluents: dict, manager):
    from fast_downward.translate import pddl

    if isinstance(node, pddl.Literal):
        value = fluents[node.predicate](*(scope[a] for a in node.args))
        return manager.Not(value) if node.negated else value
    parts = [_condition(p, scope, fluents, manager) for p in node.parts]
    if isinstance(node, pddl.Conjunction):
        return manager.And(*parts)
    if isinstance(node, pddl.Disjunction):
        return manager.Or(*parts)
    raise ValueError(f"unsupported PDDL condition {type(node).__name__}")


def up_problem(domain_text: str, problem_text: str, used: set[str] | None = None):
    """The PDDL text as a unified-planning problem (Fast Downward's parser reads it).

    ``used``: keep only these actions (their blocks are cut from the text before it is
    parsed). A plan's verdict depends only on the actions it uses (a fluent only the others
    change is then static, and stays at its initial value in every state of such a plan);
    parsing and unified-planning's set-up time grow with the actions.
    """
    from fast_downward.translate import pddl
    from unified_planning.model import Fluent, InstantaneousAction, Object, Problem
    from unified_planning.shortcuts import BoolType, UserType, get_environment

    task = _fd_task(domain_text if used is None else only_actions(domain_text, used), problem_text)
    environment = get_environment()
    environment.credits_stream = None
    manager = environment.expression_manager
    kinds: dict[str, Any] = {}
    for kind in sorted(task.types, key=lambda t: t.basetype_name not in (None, "object")):
        if kind.name != "object":
            parent = kind.basetype_name
            kinds[kind.name] = UserType(kind.name, None if parent in (None, "object") else kinds[parent])
    fluents = {p.name: Fluent(p.name, BoolType(), None, environment,
                              **{a.name.lstrip("?"): kinds[a.type_name] for a in p.arguments})
               for p in task.predicates if p.name != "="}
    result = Problem(task.problem_name, environment)
    for fluent in fluents.values():
        result.add_fluent(fluent, default_initial_value=False)
    things = {o.name: Object(o.name, kinds[o.type_name], environment) for o in task.objects}
    result.add_objects(things.values())
    for parsed in task.actions:
        action = InstantaneousAction(parsed.name, None, environment,
                                     **{p.name.lstrip("?"): kinds[p.type_name] for p in parsed.parameters})
        scope = dict(things) | {p.name: action.parameter(p.name.lstrip("?")) for p in parsed.parameters}
        action.add_precondition(_condition(parsed.precondition, scope, fluents, manager))
        for effect in parsed.effects:
            if effect.parameters or not isinstance(effect.condition, pddl.Truth):
                raise ValueError(f"action {parsed.name}: conditional or universal effects are not supported")
            literal = effect.literal
            action.add_effect(fluents[literal.predicate](*(scope[a] for a in literal.args)), not literal.negated)
        result.add_action(action)
    for atom in task.init:
        if atom.predicate != "=":
            result.set_initial_value(fluents[atom.predicate](*(things[a] for a in atom.args)), True)
    result.add_goal(_condition(task.goal, things, fluents, manager))
    return result


def instance(problem, label: str):
    """A plan line ``(name arg ...)`` as a unified-planning action instance."""
    from unified_planning.plans import ActionInstance

    words = label.strip().strip("()").split()
    return ActionInstance(problem.action(words[0]), [problem.object(w) for w in words[1:]])


class Judge:
    """unified-planning's sequential simulator on one problem, kept for every plan of a run."""

    def __init__(self, problem) -> None:
        from unified_planning.engines.sequential_simulator import UPSequentialSimulator

        self.problem = problem
        self.simulator = UPSequentialSimulator(problem, error_on_failed_checks=False)
        self.initial = self.simulator.get_initial_state()

    def step(self, state, label: str) -> tuple[Any, str]:
        """The state after one step, or (None, why not): the checks of ``SequentialPlanValidator``, in its order."""
        from unified_planning.exceptions import UPConflictingEffectsException, UPInvalidActionError, UPUsageError

        action = instance(self.problem, label)
        try:
            unsatisfied, _ = self.simulator.get_unsatisfied_conditions(state, action)
            if unsatisfied:
                return None, f"preconditions {', '.join(map(str, unsatisfied))[:200]} do not hold"
            return self.simulator.apply_unsafe(state, action), ""
        except (UPUsageError, UPInvalidActionError, UPConflictingEffectsException) as error:
            return None, f"{type(error).__name__}: {error}"

    def walk(self, labels: list[str], state=None) -> tuple[list, UpVerdict | None]:
        """The states after each step from ``state`` (the initial one by default), up to the first that fails."""
        states = [self.initial if state is None else state]
        for number, label in enumerate(labels, 1):
            after, why = self.step(states[-1], label)
            if after is None:
                return states, UpVerdict(number, why)
            states.append(after)
        return states, None

    def goal_verdict(self, state, length: int) -> UpVerdict:
        unsatisfied = self.simulator.get_unsatisfied_goals(state)
        return UpVerdict(length + 1, "the goal does not hold") if unsatisfied else UpVerdict(None)

    def validate(self, labels: list[str]) -> UpVerdict:
        """``SequentialPlanValidator`` itself on the whole plan (a second or more per call)."""
        from unified_planning.engines.plan_validator import SequentialPlanValidator
        from unified_planning.engines.results import FailedValidationReason, ValidationResultStatus
        from unified_planning.plans import SequentialPlan

        plan = SequentialPlan([instance(self.problem, label) for label in labels])
        result = SequentialPlanValidator().validate(self.problem, plan)
        if result.status == ValidationResultStatus.VALID:
            return UpVerdict(None)
        if result.reason == FailedValidationReason.UNSATISFIED_GOALS:
            return UpVerdict(len(labels) + 1, "the goal does not hold")
        return UpVerdict(len(result.trace), "; ".join(m.message for m in result.log_messages)[:300])
