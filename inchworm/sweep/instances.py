"""Instances of a sweep, drawn deterministically from its seed, as ordinary problem files.

The paper's setting: an empty GS x GS x GS room, robots entering through one aperture at
``[0, 0, 1]`` along x (its rail lies on the floor), and a random goal in the far half of the room.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

from inchworm.files import write_atomic
from inchworm.model.geometry import ROBOT_LENGTH
from inchworm.sweep.spec import GoalGenerator, Sweep

APERTURE = "{at: [0, 0, 1], axis: x}"
RAIL = frozenset((x, 0, 0) for x in range(ROBOT_LENGTH))


@dataclass(frozen=True)
class Instance:
    """One seeded problem of a sweep: its grid size, robots, goal generator and file text."""

    name: str  # also the file's stem in DIR/instances/
    gs: int
    robots: int
    goal: str  # the generator's name
    index: int
    text: str  # the problem file


def _far_half(rng: random.Random, gs: int, heights: int) -> tuple[int, int, int]:
    """A random cell with x in the far half of the room (away from the aperture), off the rail."""
    while True:
        cell = (rng.randrange(gs // 2, gs), rng.randrange(gs), rng.randrange(heights))
        if cell not in RAIL:
            return cell


def _goal(rng: random.Random, gs: int, generator: GoalGenerator) -> str:
    if generator.kind == "reach-floor":
        return f"{{reach: {list(_far_half(rng, gs, 1))}}}"
    if generator.kind == "reach-3d":
        return f"{{reach: {list(_far_half(rng, gs, gs))}}}"
    cells: list[tuple[int, int, int]] = []
    while len(cells) < min(generator.cells, (gs - gs // 2) * gs):
        cell = _far_half(rng, gs, 1)
        if cell not in cells:
            cells.append(cell)
    return "{occupied: [" + ", ".join(str(list(c)) for c in sorted(cells)) + "]}"


def make_instance(sweep: Sweep, gs: int, robots: int, generator: GoalGenerator, index: int) -> Instance:
    name = f"gs{gs}-a{robots}-{generator.name}-s{sweep.seed}-{index}"
    rng = random.Random(f"inchworm-sweep:{sweep.seed}:{gs}:{robots}:{generator.name}:{index}")
    text = (f"# inchworm sweep {sweep.name}: GS={gs}, {robots} robots, {generator.name} goal, "
            f"seed {sweep.seed}, instance {index}\n"
            f"grid: {gs}\nrobots: {robots}\napertures: [{APERTURE}]\ngoal: {_goal(rng, gs, generator)}\n")
    return Instance(name, gs, robots, generator.name, index, text)


def instances(sweep: Sweep) -> list[Instance]:
    """Every instance of the sweep, in a stable order: cell (grid, robots), goal generator, index."""
    return [make_instance(sweep, gs, robots, generator, i) for gs, robots in sweep.cells
            for generator in sweep.goals for i in range(sweep.instances)]


def write_instances(items: list[Instance], outdir: Path) -> Path:
    folder = outdir / "instances"
    for item in items:
        path = folder / f"{item.name}.yaml"
        if not path.exists() or path.read_text(encoding="utf-8") != item.text:
            write_atomic(path, item.text)
    return folder
