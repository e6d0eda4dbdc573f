"""The build-order search's open list: greedy by estimate, with type-based exploration once greedy stalls.

Greedy best-first search stalls on plateaus. The scaffold chain is a relaxation, and a route
it counts may be blocked (a post no rider can climb, a beam a failed robot lies on). The
estimate then stays the same over thousands of builds that only add robots beside the
blocked route, while a new route must place several robots before its estimate is lower.
After ``STALL`` expansions without a lower estimate, every other build comes from a bucket
of builds of one type (estimate, robots delivered), the type drawn at random: type-based
exploration (Xie, Müller and Holte, AAAI 2014). It spreads effort over routes of every
length, and the first build with a lower estimate puts greedy back in charge.
"""

from __future__ import annotations

import heapq
import itertools
import random
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from inchworm.planner.assembly.builds import Build

STALL = 64  # greedy expansions without a lower estimate before exploration starts
SEED = 0  # the draws are seeded: the same task gives the same plan


@dataclass(frozen=True, order=True)
class Entry:
    """A queued build: its estimate (exact when its transit paths were computed) and its place in the queue."""

    value: float
    rank: tuple[int, ...]
    order: int
    build: Build = field(compare=False)
    exact: bool = field(compare=False)


@dataclass
class Frontier:
    """The greedy queue, and the same builds by type for exploration; ``rank`` breaks ties between equal
    estimates."""

    rank: Callable[[Build], tuple[int, ...]]
    explore: bool = True
    heap: list[Entry] = field(default_factory=list)
    types: dict[tuple[float, int], list[Entry]] = field(default_factory=dict)
    best: float = float("inf")
    stalled: int = 0  # greedy expansions since the estimate last fell
    turn: int = 0
    order: itertools.count = field(default_factory=itertools.count)
    rng: random.Random = field(default_factory=lambda: random.Random(SEED))

    def push(self, value: float, build: Build) -> None:
        """Queue a new build, for greedy and in its type's bucket."""
        entry = Entry(value, self.rank(build), next(self.order), build, False)
        heapq.heappush(self.heap, entry)
        if self.explore:
            self.types.setdefault((round(value, 6), build.delivered), []).append(entry)

    def requeue(self, value: float, build: Build, exact: bool = False) -> None:
        """Queue a build taken out again under a worse estimate, for greedy only (its bucket still holds it)."""
        heapq.heappush(self.heap, Entry(value, self.rank(build), next(self.order), build, exact))

    def pop(self) -> tuple[Entry, bool] | None:
        """The next entry, and whether it was drawn for exploration; None when both queues are empty."""
        self.turn += 1
        if self.types and (not self.heap or (self.stalled >= STALL and self.turn % 2)):
            key = self.rng.choice(list(self.types))
            bucket = self.types[key]
            k = self.rng.randrange(len(bucket))
            bucket[k], bucket[-1] = bucket[-1], bucket[k]
            entry = bucket.pop()
            if not bucket:
                del self.types[key]
            return entry, True
        if self.heap:
            return heapq.heappop(self.heap), False
        return None

    def expanded(self, value: float, explored: bool) -> None:
        """Count a greedy expansion at ``value`` towards a stall (exploration's own do not count)."""
        if value < self.best - 1e-9:
            self.best, self.stalled = value, 0
        elif not explored:
            self.stalled += 1
