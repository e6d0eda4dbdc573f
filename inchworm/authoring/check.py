"""``inchworm actions check``: a linter for action packs, one ``FILE:LINE:COL: severity: message`` per finding.

Every finding comes from the compiler's own data: dead actions from the delete-free
relaxation (``compiler/reachability.py``), redundant ones from ``Schema.key()`` (equal keys,
equal ground actions), inverses from the schemas' cells. Severities (docs/authoring.md):

- error: an action that never applies in the default room (nor, then, in any build from an
  aperture), or packs with nothing that draws a robot;
- warning: an action that never applies on the problem given, or whose ground behaviour
  another action already has (redundant);
- note: a transit action with no inverse, frames folded together, and each action's
  ground operators.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inchworm.authoring.room import default_room, describe
from inchworm.compiler.reachability import Layout, Reach, fit_mask, relaxed_reach
from inchworm.compiler.variants import VARIANTS, LiftedAction, lifted_actions
from inchworm.dsl.expressions import Vec
from inchworm.dsl.spec import ActionSpec
from inchworm.errors import Position
from inchworm.model.geometry import Cell, add
from inchworm.model.grounding import Schema, WorldMasks, build_schemas, canonical_schemas
from inchworm.model.problem import Problem

SEVERITIES = ("error", "warning", "note")
CACO = VARIANTS["caco"]


@dataclass(frozen=True)
class Finding:
    """One line of ``actions check``: where in the pack, how grave (error, warning or note), and what."""

    where: Position
    severity: str  # one of SEVERITIES
    message: str

    def __str__(self) -> str:
        return f"{self.where}: {self.severity}: {self.message}"


@dataclass(frozen=True)
class Report:
    """All findings of one check, the room they were found in, and how many actions were checked."""

    findings: tuple[Finding, ...]
    room: str  # where the actions were checked, as the summary says it
    actions: int

    def count(self, severity: str) -> int:
        return sum(f.severity == severity for f in self.findings)

    def summary(self) -> str:
        counts = ", ".join(_plural(self.count(s), s) for s in SEVERITIES)
        return f"checked {self.actions} actions {self.room}: {counts}"


def local_text(vec: Vec) -> str:
    """A local offset as the DSL writes it: ``+4u -1w``, or ``0``."""
    parts = [f"{value:+d}{unit}" for unit, value in (("u", vec.u), ("v", vec.v), ("w", vec.w)) if value]
    return " ".join(parts) or "0"


def frame_tag(schema: Schema) -> str:
    return schema.name[len(schema.spec) + 1:]


@dataclass(frozen=True)
class _Need:
    """One precondition of a layout, for the relaxation: a fact at a world offset of the origin."""

    kind: str  # "pose", "transit", "supported" or "occupied"
    offset: Cell
    local: str  # where the spec says it, in the mover's local frame


NAMES = {"pose": ("a robot in transit on its start cells 0..3u", ""),
         "transit": ("a robot in transit at", "robots in transit at"),
         "supported": ("a supported connector at", "supported connectors at"),
         "occupied": ("a connector at", "connectors at")}


def _phrase(needs: list[_Need]) -> str:
    """Needs as a message says them: "... on its start cells 0..3u and supported connectors at +1u -1w, +2u -1w"."""
    parts = []
    for kind, (one, many) in NAMES.items():
        places = [n.local for n in needs if n.kind == kind]
        if kind == "pose" and places:
            parts.append(one)
        elif places:
            parts.append(f"{one if len(places) == 1 else many} {', '.join(places)}")
    return " and ".join(parts)


def _needs(layout: Layout, spec: ActionSpec) -> list[_Need]:
    schema = layout.action.schema
    needs = [] if layout.before is None else [_Need("pose", layout.before[0], "0..3u")]
    needs += [_Need("transit", c, local_text(Vec(u=k))) for k, c in enumerate(layout.mover)]
    needs += [_Need("supported", c, local_text(spec.supported[k])) for k, c in enumerate(layout.supported)]
    needs += [_Need("occupied", c, local_text(spec.occupied[schema.occupied.index(c)])) for c in layout.occupied]
    return needs


def _holds(reach: Reach, need: _Need, origins: np.ndarray, angle: int | None) -> np.ndarray:
    """Per origin: whether the relaxation ever reaches the needed fact there."""
    space = reach.space
    at = origins + space.delta(need.offset)
    if need.kind == "pose":
        return reach.poses[at * space.angles + angle]
    supported = reach.fixed[at] | reach.structure[at]
    if need.kind == "supported":
        return supported
    return reach.transit[at] if need.kind == "transit" else supported | reach.transit[at]


def why_dead(problem: Problem, reach: Reach, layout: Layout, spec: ActionSpec, masks: WorldMasks) -> str | None:
    """Why a layout never fires: the first precondition no build ever meets, in the spec's terms.

    None when it fits nowhere in the grid (or, for an insertion, there is no aperture along its axis).
    """
    if layout.draws and problem.robots == 0:
        return "no robot waits outside"
    origins = np.flatnonzero(fit_mask(problem, layout, reach.space, masks))
    if not len(origins):
        return None
    angle = None if layout.before is None else layout.before[1]
    needs = _needs(layout, spec)
    for need in needs:
        if not _holds(reach, need, origins, angle).any():
            return f"no action of the packs ever puts {_phrase([need])} where the action fits"
    together = np.ones(len(origins), dtype=bool)
    for number, need in enumerate(needs):
        together &= _holds(reach, need, origins, angle)
        if not together.any():
            earlier = [n for n in needs[:number] if n.kind != "transit"]
            return f"no build has {_phrase([need])} together with {_phrase(earlier)}"
    return "wherever its grips are there, it would enter or sweep a rail or placed structure"


def _dead_reason(problem: Problem, reach: Reach, layouts: list[Layout], spec: ActionSpec, masks: WorldMasks) -> str:
    """The reason of the first frame that fits in the grid, naming the frame."""
    if not layouts:
        return "one of its free cells is one of the mover's own cells"
    for layout in layouts:
        reason = why_dead(problem, reach, layout, spec, masks)
        if reason is not None:
            return f"{reason} (frame {frame_tag(layout.action.schema)})"
    if spec.draws_robot:
        return "there is no aperture along any of its axes"
    return "it fits in the grid in none of its frames"


def _plural(count: int, word: str) -> str:
    return f"{count:,} {word}{'' if count == 1 else 's'}"


def _by_spec(actions: tuple, key) -> dict[str, list]:
    grouped: dict[str, list] = {}
    for item in actions:
        grouped.setdefault(key(item).spec, []).append(item)
    return grouped


def _dead_and_operators(specs: tuple[ActionSpec, ...], actions: tuple[LiftedAction, ...], problem: Problem,
                        given: bool) -> list[Finding]:
    """Per action: an error (default room) or warning (a problem given) when it never applies, else a note
    with its ground operators and the frames that never apply."""
    reach = relaxed_reach(problem, actions, CACO)
    masks = WorldMasks.of(problem, reach.space.pad)
    applies = {layout.action.name: (layout, len(origins)) for layout, origins in zip(reach.layouts, reach.origins)}
    room = describe(problem)
    starts = any(s.draws_robot for s in specs)
    findings = []
    for spec, lifted in _by_spec(actions, lambda a: a.schema).items():
        spec_ = next(s for s in specs if s.name == spec)
        counts = {a.name: applies.get(a.name, (None, 0))[1] for a in lifted}
        total = sum(counts.values())
        if total == 0 and starts:
            layouts = [applies[a.name][0] for a in lifted if a.name in applies]
            reason = _dead_reason(problem, reach, layouts, spec_, masks)
            verb = f"never applies {room}" if given else f"can never be applied, not even {room}"
            findings.append(Finding(spec_.source, "warning" if given else "error", f"action '{spec}' {verb}: {reason}"))
            continue
        dead = [frame_tag(a.schema) for a in lifted if counts[a.name] == 0]
        never = f"; {len(dead)} of its frames never apply ({', '.join(dead)})" if dead and total else ""
        findings.append(Finding(spec_.source, "note", f"action '{spec}' adds {_plural(total, 'ground operator')} "
                                                      f"({len(lifted)} lifted, caco) {room}{never}"))
    return findings


def _behaviour(schema: Schema) -> tuple:
    """The ground behaviour: ``Schema.key()`` without the spec's name."""
    return schema.key()[1:]


def _redundant(specs: tuple[ActionSpec, ...], actions: tuple[LiftedAction, ...]) -> list[Finding]:
    """A warning per action some of whose ground behaviours an earlier action already has."""
    first: dict[tuple, Schema] = {}
    by_spec = _by_spec(actions, lambda a: a.schema)
    findings = []
    for spec in specs:
        mine = [a.schema for a in by_spec.get(spec.name, [])]
        same = [(s, first[_behaviour(s)]) for s in mine if _behaviour(s) in first]
        for schema in mine:
            first.setdefault(_behaviour(schema), schema)
        if not same:
            continue
        others = sorted({o.spec for _, o in same})
        where = ", ".join(f"'{o}' at {next(s.source for s in specs if s.name == o)}" for o in others)
        pairs = ", ".join(f"{s.name} as {o.name}" for s, o in same[:4]) + (
            f" and {len(same) - 4} more" if len(same) > 4 else "")
        head = (f"action '{spec.name}' is redundant: each of its {len(mine)} frames behaves" if len(same) == len(mine)
                else f"{len(same)} of the {len(mine)} frames of action '{spec.name}' behave")
        findings.append(Finding(spec.source, "warning", f"{head} exactly as {where} ({pairs}): "
                                                       "they add nothing but names"))
    return findings


def _folded(specs: tuple[ActionSpec, ...]) -> list[Finding]:
    """A note per action two of whose frames fold into one canonical action (a symmetric move)."""
    findings = []
    for spec in specs:
        schemas = build_schemas((spec,))
        kept = canonical_schemas(schemas)
        if len(kept) == len(schemas):
            continue
        folded = [s for s in schemas if s not in kept]
        twins = {_behaviour(k): k for k in kept}
        pairs = ", ".join(f"{frame_tag(s)} as {frame_tag(twins[_behaviour(s)])}" for s in folded)
        findings.append(Finding(spec.source, "note", f"action '{spec.name}': {len(folded)} of its {len(schemas)} "
                                                     f"frames fold into others in the canonical variants ({pairs})"))
    return findings


def _motion(before: tuple[Cell, ...], after: tuple[Cell, ...]) -> tuple[frozenset, frozenset]:
    return frozenset(before), frozenset(after)


def _inverse_motion(schema: Schema) -> tuple[frozenset, frozenset]:
    """The move back, from the mover's final cells (its new canonical origin) to its start cells."""
    low = min(schema.after)
    back = (-low[0], -low[1], -low[2])
    return _motion(tuple(add(c, back) for c in schema.after), tuple(add(c, back) for c in schema.before))


def _no_inverse(specs: tuple[ActionSpec, ...], actions: tuple[LiftedAction, ...]) -> list[Finding]:
    """A note per transit action with frames no transit action undoes (information: robots may need to go back)."""
    moves = [a.schema for a in actions if not a.schema.draws_robot and not a.schema.becomes_structure]
    motions = {_motion(s.before, s.after) for s in moves}
    findings = []
    for spec, mine in _by_spec(tuple(moves), lambda s: s).items():
        missing = [frame_tag(s) for s in mine if _inverse_motion(s) not in motions]
        if not missing:
            continue
        which = "" if len(missing) == len(mine) else f" in {len(missing)} of its {len(mine)} frames ({', '.join(missing)})"
        where = next(s.source for s in specs if s.name == spec)
        findings.append(Finding(where, "note", f"action '{spec}' has no inverse among the transit actions{which}: "
                                               "none moves the robot from where it ends back to where it started"))
    return findings


def check(specs: tuple[ActionSpec, ...], problem: Problem | None = None) -> Report:
    """Every finding on the packs' actions, on ``problem`` or the default room, in pack order."""
    room = default_room(specs) if problem is None else problem
    actions = lifted_actions(specs, CACO)
    findings = _dead_and_operators(specs, actions, room, problem is not None)
    if not any(s.draws_robot for s in specs) and specs:
        findings.append(Finding(specs[0].source, "error", "no action of these packs draws a robot (as paper's "
                                                          "insert does), so no build can start: check them "
                                                          "together with a pack that has one"))
    findings += _redundant(specs, actions) + _folded(specs) + _no_inverse(specs, actions)
    order = {s.name: i for i, s in enumerate(specs)}
    spec_of = {s.source: s.name for s in specs}
    findings.sort(key=lambda f: (order[spec_of[f.where]], SEVERITIES.index(f.severity)))
    return Report(tuple(findings), describe(room, long=True), len(specs))
