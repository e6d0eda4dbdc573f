"""The jobs of a sweep: one planner run on one instance, keyed by a stable id; each is one Dask task."""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass

from inchworm.sweep.instances import Instance
from inchworm.sweep.spec import Sweep


@dataclass(frozen=True)
class Job:
    """One planner run of a sweep: an instance with a variant, planner, search and packs."""

    id: str
    instance: str
    gs: int
    robots: int
    goal: str
    variant: str
    planner: str
    search: str
    via: str
    packs: tuple[str, ...]
    time_limit: float
    memory_limit: int
    problem_text: str  # sent along, so that workers need no shared file system

    def message(self) -> dict:
        """What the child process reads on stdin (JSON)."""
        return asdict(self)


def job_id(instance: str, variant: str, planner: str, search: str, via: str, packs: tuple[str, ...],
           time_limit: float, memory_limit: int) -> str:
    """Everything that decides a result, readable: a rerun with other limits is another job."""
    return (f"{instance}/{variant}/{planner}/{search}/{via}/{'+'.join(packs)}/"
            f"t{time_limit:g}-m{memory_limit}")


def jobs(sweep: Sweep, items: list[Instance]) -> list[Job]:
    """Instances outermost, so that a partial sweep covers whole cells of the figures first."""
    result = []
    limits = sweep.limits
    for item, packs, planner, search, via, variant in itertools.product(
            items, sweep.packs, sweep.planners, sweep.searches, sweep.vias, sweep.variants):
        result.append(Job(job_id(item.name, variant, planner, search, via, packs, limits.time, limits.memory),
                          item.name, item.gs, item.robots, item.goal, variant, planner, search, via, packs,
                          limits.time, limits.memory, item.text))
    return result
