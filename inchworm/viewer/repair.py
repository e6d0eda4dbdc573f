"""A repair on one page: the original plan up to the fault, the site with its failed robots, the repaired plan.

``inchworm repair PROBLEM PLAN --at K --fail ROBOT ... -o DIR`` writes ``DIR/repair.json``,
the site after step K with the faults (``site.yaml``) and the plan from there (``plan.txt``).
``inchworm view DIR`` reads them back here: the original plan is replayed for K steps on the
original problem, the repaired plan from the site, and both are checked before anything is
drawn. The timeline is states 0..K, the fault (the site, its failed robots in their colour),
then the repaired plan's states numbered on from K (docs/viewer.md, "A repair").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from inchworm.compiler.task import CompiledTask, compile_task
from inchworm.compiler.variants import VARIANTS
from inchworm.dsl.jsonfile import locate, parse_json
from inchworm.dsl.source import read_text
from inchworm.errors import ExitCode, InputError, PlanRejected, Position, quote
from inchworm.model.geometry import Cell
from inchworm.model.problem import Problem, load_problem
from inchworm.model.state import State, Step
from inchworm.simulator import replay
from inchworm.simulator.schedule_file import is_schedule_file, read_schedule

if TYPE_CHECKING:
    from inchworm.viewer.scene import Frame, Scene
    from inchworm.viewer.server import Server

REPAIR_FILE = "repair.json"
FIELDS = ("problem", "plan", "actions", "variant", "at", "failed", "jammed", "site", "repaired",
          "kept", "replanned", "lost")


@dataclass(frozen=True)
class Repair:
    """A repair directory read and checked: both tasks, the faults, and the states of both plans."""

    original: CompiledTask
    site: CompiledTask
    at: int
    failed: tuple[str, ...]
    jammed: tuple[int, ...]
    before: tuple[State, ...]  # the original plan's states 0..at
    before_labels: tuple[str, ...]
    after: tuple[State, ...]  # the site's state, then one per repaired step
    after_labels: tuple[str, ...]
    kept: int
    replanned: int
    lost: tuple[str, ...]


class _Fields:
    """The values of repair.json, each refused with the position of its key."""

    def __init__(self, directory: Path, text: str, file: str, data: dict[str, Any]) -> None:
        self.directory, self.text, self.file, self.data = directory, text, file, data

    def fail(self, keys: Sequence[str | int], message: str) -> InputError:
        return InputError(locate(self.text, self.file, list(keys)), message)

    def string(self, key: str) -> str:
        value = self.data[key]
        if not isinstance(value, str) or not value:
            raise self.fail([key], f"'{key}' must be a non-empty string")
        return value

    def path(self, key: str) -> Path:
        """A file named by ``key``: absolute, or relative to the repair's directory."""
        path = Path(self.string(key))
        path = path if path.is_absolute() else self.directory / path
        if not path.is_file():
            raise self.fail([key], f"'{key}': no such file {quote(str(path))}")
        return path

    def count(self, key: str, what: str) -> int:
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise self.fail([key], f"'{key}' must be {what}, a whole number from 0")
        return value

    def strings(self, key: str, what: str, empty: bool = True) -> tuple[str, ...]:
        items = self.data[key]
        if not isinstance(items, list) or not (empty or items):
            raise self.fail([key], f"'{key}' must be a list of {what}" + ("" if empty else ", at least one"))
        for index, item in enumerate(items):
            if not isinstance(item, str) or not item:
                raise self.fail([key, index], f"'{key}' must be a list of {what}: this is not a name")
        return tuple(items)

    def indices(self, key: str) -> tuple[int, ...]:
        items = self.data[key]
        if not isinstance(items, list):
            raise self.fail([key], f"'{key}' must be a list of aperture indices (0, 1, ...)")
        for index, item in enumerate(items):
            if isinstance(item, bool) or not isinstance(item, int) or item < 0:
                raise self.fail([key, index], f"'{key}' must be a list of aperture indices (0, 1, ...)")
        return tuple(items)


def _fields(directory: Path) -> _Fields:
    path = directory / REPAIR_FILE
    text = read_text(path, "repair file")
    data = parse_json(text, str(path))
    fields = _Fields(directory, text, str(path), data if isinstance(data, dict) else {})
    if not isinstance(data, dict):
        raise fields.fail([], "a repair file is a JSON object (docs/viewer.md, 'A repair')")
    missing = [key for key in FIELDS if key not in data]
    if missing:
        raise fields.fail([], f"'{missing[0]}' is missing: a repair file has {', '.join(FIELDS)}")
    return fields


def _compile(fields: _Fields, problem: Path, actions: tuple[str, ...], variant: str) -> CompiledTask:
    """The original task; an unknown pack is refused at its name in repair.json."""
    try:
        return compile_task(problem, actions, variant)
    except InputError as error:
        where = error.where.file if isinstance(error.where, Position) else str(error.where)
        if where in actions:
            raise fields.fail(["actions", actions.index(where)], error.message) from None
        raise


def _robots(cells: Sequence[tuple[Cell, ...]]) -> dict[frozenset[Cell], tuple[Cell, ...]]:
    return {frozenset(c): c for c in cells}


def _describe(cells: tuple[Cell, ...]) -> str:
    ends = sorted((cells[0], cells[-1]))
    return f"({','.join(map(str, ends[0]))})..({','.join(map(str, ends[1]))})"


def _check_site(fields: _Fields, original: Problem, site: Problem, state: State, at: int) -> None:
    """The site must be the original problem's, with the robots where step ``at`` left them."""
    name = Path(site.path).name
    for what, mine, theirs in (("grid", site.size, original.size), ("goal", site.goal, original.goal),
                               ("obstacles", site.terrain_obstacles, original.terrain_obstacles),
                               ("apertures", [a.pose for a in site.apertures], [a.pose for a in original.apertures])):
        if mine != theirs:
            raise fields.fail(["site"], f"{name} is not a site of {Path(original.path).name}: its {what} differ")
    plan = _robots([r.cells for r in state.robots])
    before_failed = {frozenset(r.cells) for r in original.failed}
    stands = _robots([p.cells() for p in site.structure] + [r.cells for r in site.transit]
                     + [r.cells for r in site.failed if frozenset(r.cells) not in before_failed])
    extra = [cells for key, cells in plan.items() if key not in stands]
    if extra:
        raise fields.fail(["site"], f"after step {at} of the plan a robot stands at {_describe(extra[0])}, "
                                    f"where {name} has none")
    extra = [cells for key, cells in stands.items() if key not in plan]
    if extra:
        raise fields.fail(["site"], f"{name} has a robot at {_describe(extra[0])}, where step {at} of the plan "
                                    "left none")


def _check_faults(fields: _Fields, site: Problem, state: State, at: int, failed: tuple[str, ...],
                  jammed: tuple[int, ...]) -> None:
    name = Path(site.path).name
    dead = {r.name: r.cells for r in site.failed}
    robots = {r.name: r.cells for r in state.robots}
    for index, robot in enumerate(failed):
        if robot not in dead:
            raise fields.fail(["failed", index], f"{robot} is not a failed robot of {name}")
        if robot not in robots:
            raise fields.fail(["failed", index], f"{robot} is not on the lattice after step {at}")
        if frozenset(robots[robot]) != frozenset(dead[robot]):
            raise fields.fail(["failed", index], f"{name} has failed robot {robot} at {_describe(dead[robot])}, "
                                                 f"not where the plan left it, {_describe(robots[robot])}")
    for index, aperture in enumerate(jammed):
        if aperture >= len(site.apertures):
            raise fields.fail(["jammed", index], f"'jammed' holds aperture indices, from 0: {name} has "
                                                 f"{len(site.apertures)} apertures, so no index {aperture}")
        if not site.apertures[aperture].closed:
            raise fields.fail(["jammed", index], f"aperture {aperture + 1} (index {aperture}) is not closed in {name}")


def _replayed(problem: Problem, steps: list[Step], plan: Path, upto: int | None = None) -> tuple[State, ...]:
    """The states of the first ``upto`` steps (else of all, which must reach the goal); raises PlanRejected."""
    result = replay(problem, steps[:upto], require_goal=upto is None)
    if not result.ok:
        raise PlanRejected(result, [s.label for s in steps], str(plan))
    return result.states


def _plan_steps(task: CompiledTask, plan: Path) -> list[Step]:
    """A plan file's steps, or a schedule's in its order (time step by time step), as ``inchworm repair`` counts them."""
    if is_schedule_file(plan):
        return [step for layer in read_schedule(plan, task.reader(), task.variant.name).layers for step in layer]
    return task.reader().read(plan)


def read_repair(directory: str | Path) -> Repair:
    """The repair in ``directory`` (its repair.json, site and plans), checked; bad input raises InputError, a plan
    the simulator refuses PlanRejected."""
    directory = Path(directory)
    fields = _fields(directory)
    problem, plan = fields.path("problem"), fields.path("plan")
    actions = fields.strings("actions", "action pack names", empty=False)
    variant = fields.string("variant")
    if variant not in VARIANTS:
        raise fields.fail(["variant"], f"unknown variant {quote(variant)} (known: {', '.join(sorted(VARIANTS))})")
    at = fields.count("at", "the number of original steps applied")
    failed = fields.strings("failed", "robot names")
    jammed = fields.indices("jammed")
    site_file, repaired = fields.path("site"), fields.path("repaired")
    kept, replanned = fields.count("kept", "a number of steps"), fields.count("replanned", "a number of steps")
    lost = fields.strings("lost", "robot names")
    original = _compile(fields, problem, actions, variant)
    steps = _plan_steps(original, plan)
    if at > len(steps):
        raise fields.fail(["at"], f"step {at} is past the end of the plan, which has {len(steps)} steps")
    before = _replayed(original.problem, steps, plan, at)
    site = CompiledTask(load_problem(site_file), original.specs, original.variant, original.actions, original.physics)
    _check_site(fields, original.problem, site.problem, before[-1], at)
    _check_faults(fields, site.problem, before[-1], at, failed, jammed)
    repair_steps = site.reader().read(repaired)
    after = _replayed(site.problem, repair_steps, repaired)
    return Repair(original, site, at, failed, jammed, before, tuple(s.label for s in steps[:at]),
                  after, tuple(s.label for s in repair_steps), kept, replanned, lost)


def _fault(repair: Repair) -> str:
    """``r3 fails``, ``r3, r5 fail, aperture 2 jams``: apertures by their number in the problem file, from 1, as
    ``inchworm repair --jam`` takes them."""
    said = []
    if repair.failed:
        said.append(", ".join(repair.failed) + (" fails" if len(repair.failed) == 1 else " fail"))
    if repair.jammed:
        numbers = ", ".join(str(index + 1) for index in repair.jammed)
        said.append(f"aperture {numbers} jams" if len(repair.jammed) == 1 else f"apertures {numbers} jam")
    return ", ".join(said) or "the site as it stands"


def repair_frames(repair: Repair) -> list[Frame]:
    """States 0..K of the original plan, the fault (the site), and the repaired plan's states, numbered on from K."""
    from inchworm.viewer.scene import Frame

    original, site, at = repair.original.problem, repair.site.problem, repair.at
    name = Path(original.path).name
    total, repaired = at + len(repair.after_labels), len(repair.after_labels)
    frames = [Frame(original, repair.before[0], f"{name}: initial state")]
    frames += [Frame(original, state, f"{name}: step {k}/{total}  {label}")
               for k, (state, label) in enumerate(zip(repair.before[1:], repair.before_labels), 1)]
    lost = ", ".join(repair.lost) or "none"
    note = f"repair: {repair.kept} step{'s' * (repair.kept != 1)} kept, {repair.replanned} replanned, robots lost: {lost}"
    frames.append(Frame(site, repair.after[0], f"{name}: step {at}: {_fault(repair)}", note))
    frames += [Frame(site, state, f"{name}: step {at + j}/{total}  repaired {j}/{repaired}  {label}")
               for j, (state, label) in enumerate(zip(repair.after[1:], repair.after_labels), 1)]
    return frames


def repair_scene(directory: str | Path) -> Scene:
    """The scene of the repair in ``directory``: one timeline through the fault, on the original problem's world."""
    from inchworm.viewer.scene import timeline_scene

    repair = read_repair(directory)
    return timeline_scene(repair.original.problem, repair_frames(repair))


def show_repair(directory: str | Path, html: str | Path | None = None, png: str | Path | None = None) -> Server:
    """A live meshcat viewer of the repair in ``directory``, writing its page or PNG when asked; ``.stop()`` it."""
    from inchworm.viewer.browser import chromium
    from inchworm.viewer.command import present

    if png is not None:
        chromium()
    return present(repair_scene(directory), html, png)


def view_repair(directory: str | Path, html: str | None = None, png: str | None = None,
                no_serve: bool = False) -> int:
    """``inchworm view DIR``: the files first, then the live server until Ctrl-C (unless ``no_serve``)."""
    from inchworm.viewer.browser import chromium
    from inchworm.viewer.command import present, serve

    repair = read_repair(directory)
    if png is not None:
        chromium()
    if no_serve and html is None and png is None:
        return ExitCode.OK
    from inchworm.viewer.scene import timeline_scene

    scene = timeline_scene(repair.original.problem, repair_frames(repair))
    server = present(scene, html, png)
    try:
        return ExitCode.OK if no_serve else serve(server, scene)
    finally:
        server.stop()
