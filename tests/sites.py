"""Random sites as they stand: a small room, a random walk, then some robots failed and apertures jammed.

Shared by tests/test_fdr.py (our FDR against the translator's on sites) and tests/test_reach.py
(the relaxation against exhaustive search on sites). Every site is written as a problem file
and loaded back, so the loader's checks (powered structure, gripped transit robots) hold.
"""

from __future__ import annotations

import random
from dataclasses import replace
from pathlib import Path

from inchworm.authoring.differential import random_walk
from inchworm.errors import InputError
from inchworm.model.geometry import neighbours
from inchworm.model.problem import Goal, Problem, load_problem
from inchworm.model.site import site_after, site_text
from inchworm.model.state import State, goal_reached, initial_state


def room(rng: random.Random) -> str:
    """8-9 by 3-4 by 3, two apertures on the x = 0 wall (z = 1), sometimes a line of structure to turn on."""
    x, y = rng.randint(8, 9), rng.randint(3, 4)
    text = (f"grid: [{x}, {y}, 3]\nrobots: {rng.randint(2, 3)}\napertures:\n"
            f"  - {{at: [0, 0, 1], axis: x}}\n  - {{at: [0, {y - 1}, 1], axis: x}}\n")
    if rng.random() < 0.4:
        text += "structure:\n  - {at: [4, 0, 0], axis: " + ("y}\n" if y == 4 else "x}\n")
    return text + f"goal:\n  reach: [{x - 1}, {y // 2}, 0]\n"


def _goal(rng: random.Random, problem: Problem, start: State, state: State) -> Goal:
    """Near what a walk on the site reached from ``start`` (so often reachable), or anywhere."""
    before = {c for r in start.robots for c in r.cells}
    cells = [c for r in state.robots for c in r.cells if c not in before]
    size = problem.size
    anywhere = (rng.randrange(size[0]), rng.randrange(size[1]), rng.randrange(size[2]))
    kind = rng.choice(("reach", "reach", "occupied", "robots"))
    if kind == "robots":
        movers = [r.pose for r in state.robots if r.pose not in {m.pose for m in start.robots}]
        return Goal(poses=(rng.choice(movers),)) if movers and rng.random() < 0.7 else Goal(reach=anywhere)
    near = rng.choice(cells) if cells and rng.random() < 0.7 else anywhere
    if kind == "occupied":
        return Goal(occupied=(near,))
    targets = [c for c in neighbours(near) if problem.inside(c)]
    return Goal(reach=rng.choice(targets) if targets else near)


def random_site(rng: random.Random, specs, path: Path) -> Problem | None:
    """A site with transit robots (often failed ones and closed apertures too) whose goal does not hold yet,
    or None when the draw fails."""
    path.write_text(room(rng))
    try:
        problem = load_problem(path)
    except InputError:
        return None
    state = initial_state(problem)
    for _, state in random_walk(problem, specs, state, rng.randint(2, 10), rng):
        pass
    on_lattice = [r.name for r in state.robots]
    failed = [name for name in on_lattice if rng.random() < 0.25]
    jammed = [i for i in range(len(problem.apertures)) if rng.random() < 0.35]
    site = site_after(problem, state, failed, jammed, str(path))
    start = later = initial_state(site)
    for _, later in random_walk(site, specs, later, rng.randint(1, 8), rng):
        pass
    path.write_text(site_text(replace(site, goal=_goal(rng, site, start, later))))
    try:
        loaded = load_problem(path)
    except InputError:
        return None
    return loaded if loaded.transit and not goal_reached(loaded, initial_state(loaded)) else None


def random_sites(count: int, seed: int, specs, directory: Path):
    """``count`` loadable random sites, each with at least one transit robot."""
    rng = random.Random(seed)
    made = 0
    while made < count:
        site = random_site(rng, specs, directory / f"site{made}.yaml")
        if site is not None:
            made += 1
            yield site
