"""The sweep file: what to vary (grids, robots, variants, planners, searches, packs, goals) and the limits.

Parsed with ``inchworm.dsl.source`` so that every refusal is one ``FILE:LINE:COL`` line.
See ``docs/sweeps.md`` for the schema.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from inchworm.compiler.variants import VARIANTS
from inchworm.dsl.packs import load_actions
from inchworm.dsl.source import Node, integer, load_yaml, mapping, sequence, text
from inchworm.errors import InputError, Position
from inchworm.files import exists
from inchworm.model.geometry import ROBOT_LENGTH

GOAL_KINDS = ("reach-floor", "reach-3d", "structure")
VIAS = ("pddl", "fdr")
MIN_GRID = ROBOT_LENGTH + 1  # the aperture's rail and one robot beside it
MIN_MEMORY_MB = 512  # the job's own process (Python, numpy, inchworm) needs about 400 MB of address space


@dataclass(frozen=True)
class GoalGenerator:
    """How an instance's goal is drawn: a reach target (floor or 3D) or ``cells`` floor cells to cover."""

    kind: str
    cells: int = 0  # for "structure"

    @property
    def name(self) -> str:
        return f"structure{self.cells}" if self.kind == "structure" else self.kind


@dataclass(frozen=True)
class JobLimits:
    """The wall-clock seconds and memory (MB) each job of a sweep may use."""

    time: float  # wall-clock seconds per task, everything included
    memory: int  # MB per process (address space), as the paper's 12 GB per process


@dataclass(frozen=True)
class Sweep:
    """A sweep file read and checked: the grid of instances and the planner configurations to run on each."""

    name: str
    source: Path
    seed: int
    cells: tuple[tuple[int, int], ...]  # (GS, robots): grid x robots, or listed as the paper's GS10_A5
    variants: tuple[str, ...]
    planners: tuple[str, ...]
    searches: tuple[str, ...]
    vias: tuple[str, ...]
    packs: tuple[tuple[str, ...], ...]
    goals: tuple[GoalGenerator, ...]
    instances: int
    limits: JobLimits


FIELDS_REQUIRED = ("instances", "limits")
FIELDS_OPTIONAL = ("name", "seed", "grid", "robots", "cells", "variants", "planners", "searches", "via", "packs",
                   "goal")


def _items(node: Node | None, what: str, default: list) -> list[Node]:
    """A list field that also takes a single value; ``default`` values when the field is absent."""
    if node is None:
        return [Node(value, Position("<default>", 1, 1)) for value in default]
    items = node.value if isinstance(node.value, list) else [node]
    if not items:
        raise node.fail(f"{what} must list at least one value")
    return items


def _unique(nodes: list[Node], values: list, what: str) -> None:
    seen = set()
    for node, value in zip(nodes, values):
        if value in seen:
            raise node.fail(f"{what} '{value}' is listed twice")
        seen.add(value)


def _choices(node: Node | None, what: str, known: tuple[str, ...] | list[str], default: list[str]) -> tuple[str, ...]:
    nodes = _items(node, what, default)
    values = [text(n, what) for n in nodes]
    for n, value in zip(nodes, values):
        if value not in known:
            raise n.fail(f"unknown {what} '{value}' (known: {', '.join(sorted(known))})")
    _unique(nodes, values, what)
    return tuple(values)


def _grids(node: Node) -> tuple[int, ...]:
    nodes = _items(node, "grid size", [])
    values = [integer(n, "a grid size", minimum=MIN_GRID) for n in nodes]
    _unique(nodes, values, "grid size")
    return tuple(values)


def _robot_count(node: Node) -> int | str:
    if node.value == "grid":
        return "grid"
    if isinstance(node.value, int) and not isinstance(node.value, bool):
        return integer(node, "robots", minimum=1)
    raise node.fail(f"robots must be a whole number or 'grid' (robots = GS), not {node.value!r}")


def _robots(node: Node | None) -> tuple[int | str, ...]:
    nodes = _items(node, "robots", ["grid"])
    values = [_robot_count(n) for n in nodes]
    _unique(nodes, values, "robots")
    return tuple(values)


def _cells(items: dict[str, Node], root: Node) -> tuple[tuple[int, int], ...]:
    """``grid`` x ``robots``, or ``cells: [[GS, robots], ...]``; robots = ``grid`` means GS."""
    if "cells" in items and "grid" in items:
        raise InputError(root.at("cells"), "give grid (with robots) or cells, not both")
    if "cells" not in items:
        if "grid" not in items:
            raise root.fail("a sweep file needs the field 'grid' (or 'cells')")
        pairs = [(gs, robots) for gs in _grids(items["grid"]) for robots in _robots(items.get("robots"))]
    else:
        if "robots" in items:
            raise InputError(root.at("robots"), "with cells, each cell names its robots: [GS, robots]")
        pairs = []
        for node in _items(items["cells"], "cells", []):
            pair = sequence(node, "a cell [GS, robots]")
            if len(pair) != 2:
                raise node.fail("a cell is [GS, robots], e.g. [10, 5]")
            pairs.append((integer(pair[0], "a grid size", minimum=MIN_GRID), _robot_count(pair[1])))
    cells = [(gs, gs if robots == "grid" else robots) for gs, robots in pairs]
    return tuple(dict.fromkeys(cells))  # robots [grid, 8] meet at GS 8


def _resolve_pack(reference: str, base: Path) -> str:
    """A pack directory relative to the sweep file, when it exists there; otherwise the name as given."""
    candidate = base / reference
    return str(candidate) if not Path(reference).is_absolute() and exists(candidate) else reference


def _packs(node: Node | None, base: Path) -> tuple[tuple[str, ...], ...]:
    """A list of pack sets; an entry is one pack name (or directory) or a list of them used together."""
    nodes = _items(node, "packs", ["paper"])
    result = []
    for n in nodes:
        members = sequence(n, "a pack set") if isinstance(n.value, list) else [n]
        if not members:
            raise n.fail("a pack set must name at least one pack")
        names = []
        for member in members:
            name = _resolve_pack(text(member, "a pack"), base)
            try:
                load_actions((name,))
            except InputError as error:
                if isinstance(error.where, Position) and error.where.file == name:  # the pack itself is missing
                    raise member.fail(error.message) from None
                raise
            names.append(name)
        try:
            load_actions(tuple(names))  # two actions of one name across the set
        except InputError as error:
            raise n.fail(f"these packs cannot be used together: {error}") from None
        result.append(tuple(names))
    _unique(nodes, result, "pack set")
    return tuple(result)


def _goals(node: Node | None) -> tuple[GoalGenerator, ...]:
    nodes = _items(node, "goal", ["reach-floor"])
    goals = []
    for n in nodes:
        if isinstance(n.value, dict):
            items = mapping(n, required=("kind",), optional=("cells",), what="a goal generator")
            kind = text(items["kind"], "the goal kind")
            where = items["kind"]
        else:
            items, kind, where = {}, text(n, "a goal generator"), n
        if kind not in GOAL_KINDS:
            raise where.fail(f"unknown goal generator '{kind}' (known: {', '.join(GOAL_KINDS)})")
        if kind == "structure":
            cells = integer(items["cells"], "cells", minimum=1) if "cells" in items else 2
        elif "cells" in items:
            raise InputError(n.at("cells"), f"'cells' belongs to the structure generator, not '{kind}'")
        else:
            cells = 0
        goals.append(GoalGenerator(kind, cells))
    _unique(nodes, [g.name for g in goals], "goal generator")
    return tuple(goals)


def _limits(node: Node) -> JobLimits:
    items = mapping(node, required=("time", "memory"), what="limits")
    seconds = items["time"].value
    if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not 0 < seconds < math.inf:
        raise items["time"].fail(f"the time limit must be a positive, finite number of seconds, not {seconds!r}")
    return JobLimits(float(seconds), integer(items["memory"], "the memory limit (MB)", minimum=MIN_MEMORY_MB))


def parse_sweep(root: Node, source: Path) -> Sweep:
    from inchworm.planner import PLANNERS, SEARCHES

    items = mapping(root, required=FIELDS_REQUIRED, optional=FIELDS_OPTIONAL, what="a sweep file")
    seed = integer(items["seed"], "the seed") if "seed" in items else 1
    return Sweep(
        name=text(items["name"], "the name") if "name" in items else source.stem,
        source=source,
        seed=seed,
        cells=_cells(items, root),
        variants=_choices(items.get("variants"), "variant", tuple(VARIANTS), ["caco"]),
        planners=_choices(items.get("planners"), "planner", tuple(PLANNERS), ["fd"]),
        searches=_choices(items.get("searches"), "search", tuple(SEARCHES), ["lama"]),
        vias=_choices(items.get("via"), "via", VIAS, ["fdr"]),
        packs=_packs(items.get("packs"), source.parent),
        goals=_goals(items.get("goal")),
        instances=integer(items["instances"], "instances", minimum=1),
        limits=_limits(items["limits"]),
    )


def load_sweep(path: Path | str) -> Sweep:
    path = Path(path)
    return parse_sweep(load_yaml(path), path)
