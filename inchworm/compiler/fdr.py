"""Fast Downward's input (``output.sas``, version 3) written straight from the grounding.

The encoding (docs/fdr.md): one variable per cell that may change, with the values it may
take of empty / transit connector / structure connector; one binary ``at_robot`` variable
per pose that some move starts from or a goal names (countable variants) or one variable
per robot that may move, whose values are the poses it may take and, for a robot outside,
``outside`` (agent variants); the robot counter as one variable with N+1 values. The initial
state is the site's: transit robots on their cells and poses. Derived variables stand for disjunctions (a
connector of either kind, the reach goal, a goal pose held from either end or by any robot).
Only what relaxed reachability reaches is written. Operators are formatted per lifted
action: every line of a block is looked up in a table of strings indexed by cell or pose,
and a chunk of blocks is joined at once.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import TextIO

import numpy as np

from inchworm.compiler.fdr_encoding import Encoding, FdrStats, encode, many_args
from inchworm.compiler.naming import Signature, coord_name, count_name
from inchworm.compiler.reachability import ORIGIN, Layout
from inchworm.compiler.variants import LiftedAction, Variant, angle_names
from inchworm.model.problem import Problem

CHUNK = 1 << 15
HEADER = "begin_version\n3\nend_version\nbegin_metric\n0\nend_metric\n"


def _table(strings: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """A lookup table of lines with '' last (for cells or poses without one), and line counts."""
    table = np.array(strings + [""], dtype=object)
    has = np.array([1 if line else 0 for line in strings] + [0], dtype=np.int64)
    return table, has


def _ranks(size: int, index: np.ndarray) -> np.ndarray:
    """Per cell or pose: its position in ``index``, or len(index) (the table's '' entry)."""
    rank = np.full(size, len(index), dtype=np.int64)
    rank[index] = np.arange(len(index))
    return rank


@dataclass(frozen=True)
class _Lines:
    """Every condition and effect line an operator may hold, by role, looked up by rank."""

    enc: Encoding

    @cached_property
    def cell_rank(self) -> np.ndarray:
        return _ranks(len(self.enc.cell_var), self.enc.cells)

    @cached_property
    def pose_rank(self) -> np.ndarray:
        return _ranks(len(self.enc.pose_id), self.enc.poses)

    def _cells(self, line) -> tuple[np.ndarray, np.ndarray]:
        e = self.enc
        rows = zip(e.cell_var[e.cells].tolist(), e.empty_value[e.cells].tolist(), e.transit_value[e.cells].tolist(),
                   e.structure_value[e.cells].tolist(), e.connector_var[e.cells].tolist())
        return _table([line(v, x, t, s, d) for v, x, t, s, d in rows])

    def _poses(self, line) -> tuple[np.ndarray, np.ndarray]:
        return _table([line(v) for v in self.enc.pose_id[self.enc.poses].tolist()])

    # A cell that is never empty (a transit robot's that no action leaves) is never entered, swept or
    # left: relaxed reachability fires no such action. It always holds a connector.
    @cached_property
    def empty(self):
        return self._cells(lambda v, x, t, s, d: f"{v} {x}\n")

    @cached_property
    def transit(self):
        return self._cells(lambda v, x, t, s, d: f"{v} {t}\n" if t >= 0 else "")

    @cached_property
    def support(self):
        return self._cells(lambda v, x, t, s, d: f"{v} {s}\n" if s >= 0 else "")

    @cached_property
    def connector(self):
        return self._cells(lambda v, x, t, s, d: f"{d} 1\n" if d >= 0 else
                           "" if x < 0 else f"{v} {s if s >= 0 else t}\n")

    @cached_property
    def leave(self):
        return self._cells(lambda v, x, t, s, d: f"0 {v} {t} {x}\n" if t >= 0 else "")

    @cached_property
    def enter(self):
        return self._cells(lambda v, x, t, s, d: f"0 {v} {x} {t}\n" if t >= 0 else "")

    @cached_property
    def place(self):
        return self._cells(lambda v, x, t, s, d: f"0 {v} {x} {s}\n" if s >= 0 else "")

    @cached_property
    def settle(self):
        return self._cells(lambda v, x, t, s, d: f"0 {v} {t} {s}\n" if t >= 0 and s >= 0 else "")

    @cached_property
    def pose_off(self):
        return self._poses(lambda v: f"0 {v} 1 0\n")

    @cached_property
    def pose_on(self):
        return self._poses(lambda v: f"0 {v} 0 1\n")

    def _values(self, end: str) -> np.ndarray:
        """Agents, per robot class and pose rank: the pose's value in that class's variables, then ``end``."""
        table = np.full(self.enc.class_value.shape, "", dtype=object)
        for c, row in enumerate(self.enc.class_value.tolist()):
            table[c] = [f"{v}{end}" if v >= 0 else "" for v in row]
        return table

    @cached_property
    def value_space(self):
        return self._values(" ")

    @cached_property
    def value_line(self):
        return self._values("\n")


@lru_cache(maxsize=None)
def _numbers(limit: int) -> np.ndarray:
    """Count lines ``0\n`` .. ``limit\n``."""
    return np.array([f"{i}\n" for i in range(limit + 1)], dtype=object)


@dataclass
class _Names:
    """Ground action names ``name x.. y.. z..`` as in naming.Signature, from string tables."""

    size: tuple[int, int, int]
    chains: dict = field(default_factory=dict)

    def chain(self, axis: int, length: int, end: str) -> np.ndarray:
        """Per start coordinate: ``length`` consecutive coordinate names, then ``end``."""
        key = (axis, length, end)
        if key not in self.chains:
            n = self.size[axis]
            names = [coord_name(axis, v) for v in range(n + length)]
            self.chains[key] = np.array([" ".join(names[v:v + length]) + end for v in range(n)], dtype=object)
        return self.chains[key]


@dataclass(frozen=True)
class _Template:
    """One lifted action's operator blocks: the fixed text and the slots each ground action fills."""

    layout: Layout
    head: str  # "begin_operator", then the action's name
    chains: tuple[tuple[int, int, np.ndarray], ...]  # per axis: (axis, first offset, coordinate-name table)
    robot: bool  # agent variants: a robot's name follows the action's, its variable changes
    counted: bool  # countable insertions: the counter's values end the name, the counter changes
    prevail: tuple[tuple[int, str], ...]  # (cell delta, line role), in variable order
    effects: tuple[tuple[int, str], ...]  # (cell delta, line role)
    poses: tuple[tuple[int, str], ...]  # (pose delta, line role)

    @staticmethod
    def of(layout: Layout, enc: Encoding, names: _Names) -> _Template:
        space = enc.reach.space
        d = space.delta
        sig = Signature(layout.action, enc.agents)
        ends = (" ", " ", " " if sig.counted else "\n")
        chains = tuple((axis, r.start, names.chain(axis, len(r), ends[axis])) for axis, r in enumerate(sig.ranges))
        prevail = [(d(c), "empty") for c in layout.free] + [(d(c), "support") for c in layout.supported]
        prevail += [(d(c), "connector") for c in layout.occupied]
        if ORIGIN in layout.stay and not layout.structure:
            prevail.append((d(ORIGIN), "transit"))
        effects = [(d(c), "leave") for c in layout.leave]
        effects += [(d(c), "place" if layout.structure else "enter") for c in layout.enter]
        if layout.structure:
            effects += [(d(c), "settle") for c in layout.stay]
        poses: list[tuple[int, str]] = []
        if not enc.agents:
            if layout.before is not None:
                poses.append((d(layout.before[0]) * space.angles + layout.before[1], "pose_off"))
            poses.append((d(layout.after[0]) * space.angles + layout.after[1], "pose_on"))
        return _Template(layout, f"begin_operator\n{layout.action.name} ", chains, enc.agents, sig.counted,
                         tuple(sorted(prevail)), tuple(sorted(effects)), tuple(sorted(poses)))


@dataclass(frozen=True)
class _Writer:
    enc: Encoding
    out: TextIO

    @cached_property
    def lines(self) -> _Lines:
        return _Lines(self.enc)

    @cached_property
    def names(self) -> _Names:
        return _Names(self.enc.problem.size)

    @cached_property
    def per_robot(self) -> tuple[np.ndarray, np.ndarray]:
        """Agent variants, per robot variable: the robot's name in operator names, and its effect line's start."""
        return (np.array([f"{name} " for name in self.enc.robots], dtype=object),
                np.array([f"0 {r} " for r in range(len(self.enc.robots))], dtype=object))

    @cached_property
    def per_count(self) -> tuple[np.ndarray, np.ndarray]:
        """Countable insertions, per robots outside k: the name's end, and the counter's effect line."""
        counts = range(self.enc.problem.robots + 1)
        return (np.array([f"{count_name(k)} {count_name(k - 1)}\n" for k in counts], dtype=object),
                np.array([f"0 0 {k} {k - 1}\n" for k in counts], dtype=object))

    def ground(self, layout: Layout, origins: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The operators of a layout: their origins, and their robot variables (agents) or robots outside
        (countable insertions); by origin, then robot."""
        enc = self.enc
        if not enc.agents:
            if not layout.draws:
                return origins, None
            extras = np.arange(enc.problem.robots, 0, -1)
            return np.repeat(origins, len(extras)), np.tile(extras, len(origins))
        if layout.draws:
            robots = np.array(enc.outside, dtype=np.int64)
            return np.repeat(origins, len(robots)), np.tile(robots, len(origins))
        space = enc.reach.space
        rank = self.lines.pose_rank[(origins + space.delta(layout.before[0])) * space.angles + layout.before[1]]
        may = enc.class_value[:, rank] >= 0  # (class, origin): the class reaches the mover's pose
        at, robot = np.nonzero(may[enc.robot_class].T)
        return origins[at], robot

    def operator_count(self) -> int:
        total = 0
        for layout, origins in zip(self.enc.reach.layouts, self.enc.reach.origins):
            total += len(self.ground(layout, origins)[0])
        return total

    def operators(self) -> None:
        for layout, origins in zip(self.enc.reach.layouts, self.enc.reach.origins):
            at, extra = self.ground(layout, origins)
            template = _Template.of(layout, self.enc, self.names)
            for start in range(0, len(at), CHUNK):
                self.block(template, at[start:start + CHUNK], None if extra is None else extra[start:start + CHUNK])

    def _fill(self, slots: tuple[tuple[int, str], ...], ranks: np.ndarray, at: np.ndarray, count: np.ndarray
               ) -> list[np.ndarray]:
        rows = []
        for delta, role in slots:
            table, has = getattr(self.lines, role)
            rank = ranks[at + delta]
            rows.append(table[rank])
            count += has[rank]
        return rows

    def block(self, t: _Template, at: np.ndarray, extra: np.ndarray | None) -> None:
        """Write the operators of one template at these origins (and robots or counts)."""
        space, lines = self.enc.reach.space, self.lines
        coords = space.coords(at)
        pieces: list = [t.head]
        if t.robot:
            pieces.append(self.per_robot[0][extra])
        pieces += [table[coords[:, axis] + first] for axis, first, table in t.chains]
        if t.counted:
            pieces.append(self.per_count[0][extra])
        count = np.zeros(len(at), dtype=np.int64)
        rows = self._fill(t.prevail, lines.cell_rank, at, count)
        pieces += [_numbers(len(t.prevail))[count]] + rows
        count = np.zeros(len(at), dtype=np.int64)
        rows = []
        if t.robot:
            rows.append(self.robot_effects(t.layout, at, extra))
        elif t.counted:
            rows.append(self.per_count[1][extra])
        count += len(rows)
        rows += self._fill(t.effects, lines.cell_rank, at, count)
        rows += self._fill(t.poses, lines.pose_rank, at * space.angles, count)
        pieces += [_numbers(len(rows))[count]] + rows + ["1\nend_operator\n"]
        matrix = np.empty((len(at), len(pieces)), dtype=object)
        for j, piece in enumerate(pieces):
            matrix[:, j] = piece
        self.out.write("".join(matrix.ravel().tolist()))

    def robot_effects(self, layout: Layout, at: np.ndarray, robots: np.ndarray) -> np.ndarray:
        """Agent variants: the mover's variable goes from outside or its pose to its new pose."""
        space, lines = self.enc.reach.space, self.lines
        pose = lambda rep: lines.pose_rank[(at + space.delta(rep[0])) * space.angles + rep[1]]  # noqa: E731
        kind = self.enc.robot_class[robots]
        before = "0 " if layout.before is None else lines.value_space[kind, pose(layout.before)]
        return self.per_robot[1][robots] + before + lines.value_line[kind, pose(layout.after)]

    def variables(self) -> None:
        enc, space, problem = self.enc, self.enc.reach.space, self.enc.problem
        out = self.out
        out.write(f"{enc.variables}\n")
        angles = angle_names(enc.variant)
        pose_cells = many_args(space.coords(enc.poses // space.angles), problem.size)
        pose_args = [f"{c}, {angles[a]}" for c, a in zip(pose_cells, (enc.poses % space.angles).tolist())]
        if enc.agents:
            outside = set(enc.outside)
            for r, robot in enumerate(enc.robots):
                values = [f"Atom is_outside({robot})"] if r in outside else []
                values += [f"Atom at_robot({robot}, {pose_args[k]})" for k in enc.domain(r).tolist()]
                out.write(_variable(r, -1, values))
        elif enc.heads:
            out.write(_variable(0, -1, [f"Atom is_outside({count_name(k)})" for k in range(problem.robots + 1)]))
        rows = zip(many_args(space.coords(enc.cells), problem.size), enc.empty_value[enc.cells].tolist(),
                   enc.transit_value[enc.cells].tolist(), enc.structure_value[enc.cells].tolist())
        out.write("".join(
            _variable(enc.heads + i, -1, ([f"NegatedAtom dyn_at({c})"] if x >= 0 else [])
                      + ([f"Atom dyn_at({c})"] if t >= 0 else []) + ([f"Atom supported({c})"] if s >= 0 else []))
            for i, (c, x, t, s) in enumerate(rows)))
        if not enc.agents:
            base = enc.heads + len(enc.cells)
            out.write("".join(_variable(base + i, -1, [f"NegatedAtom at_robot({a})", f"Atom at_robot({a})"])
                              for i, a in enumerate(pose_args)))
        for i, d in enumerate(enc.derived):
            out.write(_variable(enc.first_derived + i, 0, [f"NegatedAtom {d.name}", f"Atom {d.name}"]))

    def state(self) -> None:
        """Robots outside, the site's transit robots on their cells and poses, every other cell empty."""
        enc = self.enc
        values = ["0"] * enc.variables
        if enc.agents:
            values[:enc.heads] = [str(v) for v in enc.robot_start]
        elif enc.heads:
            values[0] = str(enc.problem.robots)
        for c in enc.start_cells.tolist():
            if enc.cell_var[c] >= 0:
                values[enc.cell_var[c]] = str(enc.transit_value[c])
        if not enc.agents:
            for p in enc.start_poses.tolist():
                if enc.pose_id[p] >= 0:
                    values[enc.pose_id[p]] = "1"
        self.out.write("begin_state\n" + "\n".join(values) + "\nend_state\n")

    def axioms(self) -> int:
        rules = [f"begin_rule\n1\n{var} {value}\n{self.enc.first_derived + i} 0 1\nend_rule\n"
                 for i, d in enumerate(self.enc.derived) for var, value in d.conditions]
        self.out.write(f"{len(rules)}\n" + "".join(rules))
        return len(rules)


def _variable(index: int, layer: int, values: list[str]) -> str:
    return f"begin_variable\nvar{index}\n{layer}\n{len(values)}\n" + "\n".join(values) + "\nend_variable\n"


def _trivial(out: TextIO, solvable: bool) -> FdrStats:
    """A one-variable task, as the translator writes when the goal always or never holds."""
    out.write(HEADER + "1\n" + _variable(0, -1, ["Atom dummy(val1)", "Atom dummy(val2)"]))
    out.write(f"0\nbegin_state\n0\nend_state\nbegin_goal\n1\n0 {0 if solvable else 1}\nend_goal\n0\n0\n")
    return FdrStats(1, 0, 2, 0, 0, 0)


def write_fdr(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant, out: TextIO) -> FdrStats:
    """Write the task to ``out``; returns its sizes."""
    enc = encode(problem, actions, variant)
    if enc.goal is None or not enc.goal:
        return _trivial(out, solvable=enc.goal is not None)
    writer = _Writer(enc, out)
    out.write(HEADER)
    writer.variables()
    out.write("0\n")
    writer.state()
    out.write(f"begin_goal\n{len(enc.goal)}\n" + "".join(f"{v} {x}\n" for v, x in enc.goal) + "end_goal\n")
    operators = writer.operator_count()
    out.write(f"{operators}\n")
    writer.operators()
    axioms = writer.axioms()
    return FdrStats(enc.variables, len(enc.derived), enc.facts, operators, axioms, enc.reach.layers)


def fdr_text(problem: Problem, actions: tuple[LiftedAction, ...], variant: Variant) -> str:
    buffer = io.StringIO()
    write_fdr(problem, actions, variant, buffer)
    return buffer.getvalue()
