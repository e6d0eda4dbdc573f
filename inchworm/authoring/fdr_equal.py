"""The direct FDR against Fast Downward's translator: the same task, compared as transition systems.

Both ``output.sas`` files are parsed strictly (version 3) and explored breadth first; states
are compared as the sets of PDDL atoms they make true (restricted to the atoms both files
name), transitions by ground action name. Used by ``actions test`` on a small room and by
``tests/test_fdr.py``.
"""

from __future__ import annotations

import tempfile
from collections import deque
from dataclasses import dataclass
from pathlib import Path

from inchworm.compiler import pddl
from inchworm.compiler.fdr import fdr_text
from inchworm.compiler.variants import LiftedAction, Variant
from inchworm.files import write_atomic
from inchworm.model.problem import Problem
from inchworm.compiler.translator import run_translator

Fact = tuple[int, int]


class SasFormatError(ValueError):
    """An ``output.sas`` text that is not Fast Downward's format, version 3."""


@dataclass(frozen=True)
class Operator:
    """One operator of an FDR task: its prevail conditions and its effects as (conditions, variable, value)."""

    name: str
    conditions: tuple[Fact, ...]
    effects: tuple[tuple[tuple[Fact, ...], int, int], ...]  # (effect conditions, var, value)


class _Reader:
    def __init__(self, text: str) -> None:
        self.lines = iter(text.split("\n"))

    def take(self) -> str:
        return next(self.lines)

    def ints(self) -> tuple[int, ...]:
        return tuple(int(w) for w in self.take().split())

    def expect(self, word: str) -> None:
        line = self.take()
        if line != word:
            raise SasFormatError(f"expected {word!r}, found {line!r}")

    def operator(self) -> Operator:
        self.expect("begin_operator")
        name = self.take()
        conditions = [self.ints() for _ in range(int(self.take()))]
        effects = []
        for _ in range(int(self.take())):
            words = self.ints()
            k = words[0]
            cond = tuple(zip(words[1:1 + 2 * k:2], words[2:2 + 2 * k:2]))
            var, pre, post = words[1 + 2 * k:]
            if pre >= 0:
                conditions.append((var, pre))
            effects.append((cond, var, post))
        if int(self.take()) != 1:
            raise SasFormatError(f"operator {name}: cost other than 1")
        self.expect("end_operator")
        return Operator(name, tuple(conditions), tuple(effects))


@dataclass(frozen=True)
class Sas:
    """An ``output.sas`` file, parsed strictly (version 3)."""

    values: tuple[tuple[str, ...], ...]
    layers: tuple[int, ...]
    init: tuple[int, ...]
    goal: tuple[Fact, ...]
    operators: tuple[Operator, ...]
    axioms: tuple[tuple[tuple[Fact, ...], int, int], ...]

    @staticmethod
    def parse(text: str) -> Sas:
        read = _Reader(text)
        for word in ("begin_version", "3", "end_version", "begin_metric"):
            read.expect(word)
        if read.take() not in ("0", "1"):  # the translator's trivial tasks say 1; every cost is checked to be 1
            raise SasFormatError("the metric flag is neither 0 nor 1")
        read.expect("end_metric")
        values, layers = [], []
        for index in range(int(read.take())):
            read.expect("begin_variable")
            read.expect(f"var{index}")
            layers.append(int(read.take()))
            values.append(tuple(read.take() for _ in range(int(read.take()))))
            read.expect("end_variable")
        for _ in range(int(read.take())):
            read.expect("begin_mutex_group")
            for _ in range(int(read.take())):
                read.take()
            read.expect("end_mutex_group")
        read.expect("begin_state")
        init = tuple(int(read.take()) for _ in values)
        read.expect("end_state")
        read.expect("begin_goal")
        goal = tuple(read.ints() for _ in range(int(read.take())))
        read.expect("end_goal")
        operators = tuple(read.operator() for _ in range(int(read.take())))
        axioms = []
        for _ in range(int(read.take())):
            read.expect("begin_rule")
            cond = tuple(read.ints() for _ in range(int(read.take())))
            var, _, post = read.ints()
            axioms.append((cond, var, post))
            read.expect("end_rule")
        if any(line != "" for line in read.lines):
            raise SasFormatError("text after the last axiom")
        return Sas(tuple(values), tuple(layers), init, goal, operators, tuple(axioms))

    @property
    def trivial(self) -> bool:
        """The one-variable task written when the goal always or never holds."""
        return len(self.values) == 1 and self.values[0][0] == "Atom dummy(val1)"

    def derive(self, state: tuple[int, ...]) -> list[int]:
        """The state with its derived variables evaluated, layer by layer."""
        full = list(state)
        for layer in sorted({layer for layer in self.layers if layer >= 0}):
            changed = True
            while changed:
                changed = False
                for cond, var, value in self.axioms:
                    if self.layers[var] == layer and full[var] != value and all(full[v] == x for v, x in cond):
                        full[var] = value
                        changed = True
        return full

    def is_goal(self, state: tuple[int, ...]) -> bool:
        full = self.derive(state)
        return all(full[v] == x for v, x in self.goal)

    def successors(self, state: tuple[int, ...]):
        full = self.derive(state)
        for op in self.operators:
            if all(full[v] == x for v, x in op.conditions):
                after = list(state)
                for cond, var, value in op.effects:
                    if all(full[v] == x for v, x in cond):
                        after[var] = value
                yield op.name, tuple(after)

    def atoms(self) -> list[list[frozenset[str]]]:
        """Per variable and value: the PDDL atoms it makes true (derived variables: none)."""
        table = []
        for values, layer in zip(self.values, self.layers):
            row = []
            for name in values:
                atoms: set[str] = set()
                if layer < 0 and name.startswith("Atom "):
                    atom = name[len("Atom "):]
                    atoms.add(atom)
                    if atom.startswith("supported("):
                        atoms.add("dyn_at(" + atom[len("supported("):])
                row.append(frozenset(atoms))
            table.append(row)
        return table


class StateSpaceTooLarge(Exception):
    """The room's state space has more states than the comparison explores."""


def explore(sas: Sas, keep: set[str], limit: int = 200_000):
    """Breadth-first search: the projected transition system, the projected goal states, the states seen."""
    atoms = sas.atoms()
    project = lambda s: frozenset(a for v, x in enumerate(s) for a in atoms[v][x] & keep)  # noqa: E731
    seen = {sas.init}
    queue = deque([sas.init])
    edges: dict[frozenset, set] = {}
    goals = set()
    while queue:
        state = queue.popleft()
        here = project(state)
        if sas.is_goal(state):
            goals.add(here)
        out = edges.setdefault(here, set())
        for name, after in sas.successors(state):
            out.add((name, project(after)))
            if after not in seen:
                seen.add(after)
                queue.append(after)
        if len(seen) >= limit:
            raise StateSpaceTooLarge(f"more than {limit:,} states")
    return edges, goals, len(seen)


def named_atoms(sas: Sas, variables: set[int] | None = None) -> set[str]:
    """The atoms the task's variables (or only ``variables``) name."""
    return {a for var, row in enumerate(sas.atoms()) if variables is None or var in variables for atoms in row
            for a in atoms}


def goal_relevant(sas: Sas) -> tuple[Sas, set[int]]:
    """The task as Fast Downward's translator filters it: the variables the goal depends on in the causal graph
    (a condition of an operator or axiom on one variable, an effect on another), and the operators that change
    one of them, with their effects on the others left out; and those variables."""
    before: dict[int, set[int]] = {}
    for op in sas.operators:
        sources = {v for v, _ in op.conditions} | {v for cond, _, _ in op.effects for v, _ in cond}
        for _, target, _ in op.effects:
            before.setdefault(target, set()).update(sources - {target})
    for cond, target, _ in sas.axioms:
        before.setdefault(target, set()).update(v for v, _ in cond if v != target)
    needed = {v for v, _ in sas.goal}
    stack = list(needed)
    while stack:
        for source in before.get(stack.pop(), ()):
            if source not in needed:
                needed.add(source)
                stack.append(source)
    operators = tuple(Operator(op.name, op.conditions, tuple(e for e in op.effects if e[1] in needed))
                      for op in sas.operators if any(e[1] in needed for e in op.effects))
    return Sas(sas.values, sas.layers, sas.init, sas.goal, operators, sas.axioms), needed


def translate(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant, workdir: Path) -> str:
    """Fast Downward's translator's ``output.sas`` for our PDDL (written to ``workdir``)."""
    domain = write_atomic(workdir / "domain.pddl", pddl.domain_text(actions, variant))
    task = write_atomic(workdir / "problem.pddl", pddl.problem_text(problem, variant))
    run = run_translator(domain, task, keep_sas=workdir / "output.sas")
    if not run.ok:
        raise RuntimeError(f"Fast Downward's translator failed: {run.status}")
    return (workdir / "output.sas").read_text()


@dataclass(frozen=True)
class FdrComparison:
    """Both tasks explored: ``difference`` is None when they are equal, else what differs first."""

    states: int
    operators: int  # ground operators of the direct FDR
    goals: int  # projected goal states
    difference: str | None
    dropped: tuple[str, ...] = ()  # atoms only the direct FDR names: the translator drops variables nothing reads
    irrelevant: int = 0  # our operators that change nothing the goal depends on, which the translator leaves out


def _first_difference(ours: dict, theirs: dict) -> str:
    for state in sorted(set(ours) | set(theirs), key=lambda s: (len(s), sorted(s))):
        mine, other = ours.get(state), theirs.get(state)
        if mine != other:
            if mine is None or other is None:
                return f"only {'the translator' if mine is None else 'the direct FDR'} reaches a state {sorted(state)[:6]}"
            extra = sorted(name for name, _ in mine - other)[:3]
            missing = sorted(name for name, _ in other - mine)[:3]
            return (f"in a state {sorted(state)[:6]}: only the direct FDR has {extra}, "
                    f"only the translator has {missing}")
    return "the transition systems differ"


def compare_fdr(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant,
                workdir: Path | None = None, limit: int = 200_000) -> FdrComparison:
    """Our ``output.sas`` against the translator's, explored whole (keep the room small).

    States are compared on the atoms both files name: the translator leaves out variables
    that no precondition or goal reads (``dropped``), which cannot change any transition.
    It also leaves out what the goal does not depend on (a robot on site whose moves can
    never bear on the goal): ours is compared as the translator would filter it
    (``goal_relevant``), and ``irrelevant`` counts the operators that takes out.
    """
    ours = Sas.parse(fdr_text(problem, actions, variant))
    with tempfile.TemporaryDirectory(prefix="inchworm-fdr-") as scratch:
        theirs = Sas.parse(translate(problem, actions, variant, Path(workdir or scratch)))
    if ours.trivial:  # the goal holds in every state, or in none the relaxation reaches
        _, goals, states = explore(theirs, set(), limit)
        solvable = ours.is_goal(ours.init)
        return FdrComparison(states, 0, len(goals), None if bool(goals) == solvable else
                             f"the direct FDR's trivial task is {'' if solvable else 'un'}solvable, "
                             "the translator's is not")
    count = len(ours.operators)
    ours, needed = goal_relevant(ours)
    irrelevant = count - len(ours.operators)
    only_ours = sorted({op.name for op in ours.operators} - {op.name for op in theirs.operators})
    if only_ours:
        return FdrComparison(0, count, 0, f"operators only in the direct FDR: {only_ours[:3]}", (), irrelevant)
    keep = named_atoms(ours, needed) & named_atoms(theirs)
    dropped = tuple(sorted(named_atoms(ours, needed) - keep))
    our_edges, our_goals, states = explore(ours, keep, limit)
    their_edges, their_goals, _ = explore(theirs, keep, limit)
    difference = None
    if our_edges != their_edges:
        difference = _first_difference(our_edges, their_edges)
    elif our_goals != their_goals:
        difference = "the goal states differ"
    return FdrComparison(states, count, len(our_goals), difference, dropped, irrelevant)
