"""Repair against planning from scratch on the same site, in one run (issue 19's benchmark).

The builds are the assembly benchmark's at GS 20-60 (cubes, two cubes, bridges, high and
floor targets), with copies that have a second aperture for the jam faults. Each build is
planned once with the assembly planner; then seeded random faults are applied after a
random step K:

- ``transit``: one robot in transit fails where it stands;
- ``two``: two robots in transit fail, after a time step of the plan's parallel schedule where
  two or more are moving (the plan taken in the schedule's order, as ``repair --at K`` takes
  a schedule file);
- ``placement``: a placement fails: the robot that was to be placed at step K+1 dies at
  the pose it started from;
- ``jam``: one of two apertures jams.

For every fault the same site (the state after step K with the fault) is planned three
times with the same planner and limit: ``repair`` (keeps the plan's steps that still apply,
redelivers the robots lost, plans the rest with the first plan found), ``scratch`` (``plan``
on the site file, as a user would today: the assembly planner's search for a shorter plan and
its re-timing included) and ``first`` (the site planned with the first plan found, as repair
plans: where repair's speed comes from its own work and where from skipping the search for
a shorter plan). An answer is a plan the simulator accepts from the site, or a "no plan"
backed by the relaxation's proof. ``--planner auto`` plans the sites as the commands do by
default (Fast Downward beside the assembly planner; ``scratch`` then waits for the second
plan as ``plan`` does).

    python benchmarks/repair.py                 # all builds, 3 faults of each kind per build
    python benchmarks/repair.py --quick         # three builds, one fault of each kind
    python benchmarks/repair.py --per-kind 1 --limit 30 --planner auto --output benchmarks/results/repair-auto.csv
"""

from __future__ import annotations

import argparse
import csv
import random
import statistics
import sys
import time
from dataclasses import dataclass
from itertools import accumulate
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import inchworm  # noqa: E402
from assembly_tasks import BenchTask, bridge, cube, cubes, floor, high, write  # noqa: E402
from inchworm.errors import LimitError, NoPlanError  # noqa: E402
from inchworm.planner.repair import Faults, site_with_faults  # noqa: E402
from inchworm.simulator.schedule import asap_times, check_schedule, group  # noqa: E402
from machine import describe  # noqa: E402

RESULTS = HERE / "results"
KINDS = ("transit", "two", "placement", "jam")
TARGETS = "answered >= 95 %; median repair time <= 1 s and <= 25 % of scratch; repaired length <= 1.25x scratch (median)"


def with_second_aperture(task: BenchTask) -> BenchTask:
    """The same build with a second aperture at the far side of the x = 0 wall."""
    problem = dict(task.problem)
    size = problem["grid"] if isinstance(problem["grid"], list) else [problem["grid"]] * 3
    problem["apertures"] = list(problem["apertures"]) + [{"at": [0, size[1] - 1, 1], "axis": "x"}]
    return BenchTask(task.name + "-2ap", task.family + ", two apertures", task.gs, problem, task.actions)


def builds(quick: bool) -> list[BenchTask]:
    rng = random.Random(7)
    if quick:
        return [bridge(20, 5), cube(20, 10), floor(30, rng)]
    found = [cube(20, 10), cubes(20, 2), cube(40, 25), bridge(20, 5), bridge(20, 3), bridge(60, 5)]
    found += [high(30, rng), high(30, rng), high(60, rng), floor(30, rng), floor(50, rng)]
    return found


def transit_at(result, k: int) -> list[str]:
    return [r.name for r in result.states[k].robots if not r.structure]


@dataclass(frozen=True)
class Ordered:
    """A plan's steps in one order, the states they pass through, and the counts of steps a fault may follow."""

    steps: tuple
    states: tuple
    after: tuple[int, ...]

    @property
    def length(self) -> int:
        return len(self.steps)


def in_time_steps(problem, steps) -> Ordered:
    """The plan in its parallel schedule's order (``inchworm schedule``'s): after a time step, several robots
    may be in transit."""
    layers = group(steps, asap_times(steps))
    checked = check_schedule(problem, layers)
    assert checked.ok, checked.reason
    return Ordered(tuple(s for layer in layers for s in layer), checked.states,
                   tuple(accumulate(len(layer) for layer in layers)))


def draw_faults(result, kind: str, rng: random.Random, apertures: int, scheduled: Ordered
                ) -> tuple[int, Faults, tuple] | None:
    """A seeded fault of ``kind`` after a random step, with the steps it breaks (``two``: in the schedule's
    order, after a random time step), or None when the plan offers none of that kind."""
    steps = range(1, result.length)
    if kind == "transit":
        options = [k for k in steps if transit_at(result, k)]
        k = rng.choice(options) if options else None
        return None if k is None else (k, Faults(fail=(rng.choice(transit_at(result, k)),)), result.steps)
    if kind == "two":
        options = [k for k in scheduled.after[:-1] if len(transit_at(scheduled, k)) >= 2]
        k = rng.choice(options) if options else None
        return None if k is None else (k, Faults(fail=tuple(rng.sample(transit_at(scheduled, k), 2))),
                                       scheduled.steps)
    if kind == "placement":
        options = [k for k in steps if result.steps[k].action.schema.becomes_structure
                   and not result.steps[k].action.schema.draws_robot]
        if not options:
            return None
        k = rng.choice(options)
        mover = result.states[k].occupancy()[result.steps[k].action.before[0]]
        return k, Faults(fail=(mover.name,)), result.steps
    if apertures < 2:
        return None
    return rng.randrange(1, result.length), Faults(jam=(rng.randrange(1, apertures + 1),)), result.steps


def answer(run) -> dict:
    """Run ``run`` (a repair or a plan from the site) and say what it gave."""
    start = time.monotonic()
    try:
        steps = run()
    except NoPlanError as error:
        return {"outcome": "no plan (proof)" if error.proof else "no plan (search)", "seconds": time.monotonic() - start,
                "length": "", "reason": str(error)[:160]}
    except LimitError as error:
        return {"outcome": "limit", "seconds": time.monotonic() - start, "length": "", "reason": str(error)[:160]}
    return {"outcome": "plan", "seconds": time.monotonic() - start, "length": len(steps), "reason": ""}


def answered(row: dict) -> bool:
    return row["outcome"] in ("plan", "no plan (proof)")


def run_faults(task: BenchTask, directory: Path, per_kind: int, limit: float, rng: random.Random,
               planner: str = "assembly", two_rng: random.Random | None = None) -> list[dict]:
    """Plan ``task``, break it with seeded faults, and plan each site three ways. ``two`` faults draw from
    ``two_rng``, so that the other kinds' draws stay those of runs without them."""
    path = write(task, directory)
    loaded = inchworm.load(path, task.actions)
    started = time.monotonic()
    try:
        result = loaded.plan(planner="assembly", time_limit=limit)
    except (NoPlanError, LimitError) as error:
        print(f"{task.name}: no plan to break ({str(error)[:100]}): skipped", flush=True)
        return []
    print(f"{task.name}: planned {result.length} steps in {time.monotonic() - started:.1f} s", flush=True)
    rows = []
    kinds = KINDS if len(loaded.problem.apertures) > 1 else KINDS[:3]
    scheduled = in_time_steps(loaded.problem, result.steps)
    for kind in kinds:
        for _ in range(per_kind):
            drawn = draw_faults(result, kind, (two_rng or rng) if kind == "two" else rng, len(loaded.problem.apertures),
                                scheduled)
            if drawn is None:
                continue
            k, faults, plan = drawn
            site = site_with_faults(loaded, list(plan), k, faults)[0]
            fixed: dict = {}

            def repair():
                done = loaded.repair(list(plan), at=k, fail=faults.fail, jam=faults.jam, planner=planner,
                                     time_limit=limit)
                fixed["done"], fixed["kept"], fixed["replanned"] = done, done.kept, done.replanned
                return done.steps

            def scratch():
                return loaded.at_site(site).plan(planner=planner, time_limit=limit).steps

            def first():
                return loaded.at_site(site).plan(planner=planner, time_limit=limit, improve=False,
                                                 pipeline=False).steps

            mine, theirs, quick = answer(repair), answer(scratch), answer(first)
            if "done" in fixed:  # checked again from its own site file, outside the time measured
                assert loaded.at_site(fixed["done"].site).validate(fixed["done"].steps).ok
            fault = ", ".join([f"fail {n}" for n in faults.fail] + [f"jam {j}" for j in faults.jam])
            row = {"task": task.name, "gs": task.gs, "kind": kind, "at": k, "fault": fault,
                   "plan_length": result.length, "remaining": result.length - k,
                   "repair_outcome": mine["outcome"], "repair_s": round(mine["seconds"], 3),
                   "repair_length": mine["length"], "kept": fixed.get("kept", ""),
                   "replanned": fixed.get("replanned", ""),
                   "scratch_outcome": theirs["outcome"], "scratch_s": round(theirs["seconds"], 3),
                   "scratch_length": theirs["length"], "first_outcome": quick["outcome"],
                   "first_s": round(quick["seconds"], 3), "first_length": quick["length"],
                   "reason": mine["reason"] or theirs["reason"]}
            rows.append(row)
            print(f"  {kind:<9} at {k:>4} {fault:<16} repair {mine['outcome']:<15} {mine['seconds']:6.2f} s "
                  f"{str(mine['length']):>5} steps (kept {fixed.get('kept', '-')}) | scratch {theirs['outcome']:<15} "
                  f"{theirs['seconds']:6.2f} s {str(theirs['length']):>5} steps | first {quick['seconds']:6.2f} s "
                  f"{str(quick['length']):>5} steps", flush=True)
    return rows


def summary(rows: list[dict]) -> list[str]:
    total = len(rows)
    lines = []
    for run in ("repair", "scratch", "first"):
        ok = sum(answered({"outcome": r[f"{run}_outcome"]}) for r in rows)
        plans = sum(r[f"{run}_outcome"] == "plan" for r in rows)
        proofs = sum(r[f"{run}_outcome"] == "no plan (proof)" for r in rows)
        times = [r[f"{run}_s"] for r in rows if r[f"{run}_outcome"] == "plan"]
        median = f"{statistics.median(times):.2f} s" if times else "-"
        lines.append(f"{run}: answered {ok}/{total} ({100 * ok / max(total, 1):.0f} %: {plans} plans, {proofs} proven "
                     f"no plan), median time of plans {median}")
    for other in ("scratch", "first"):
        both = [r for r in rows if r["repair_outcome"] == "plan" and r[f"{other}_outcome"] == "plan"]
        if both:
            time_ratio = statistics.median(r["repair_s"] / max(r[f"{other}_s"], 1e-9) for r in both)
            length_ratio = statistics.median(r["repair_length"] / max(r[f"{other}_length"], 1) for r in both)
            lines.append(f"where repair and {other} both plan ({len(both)}): median repair/{other} time "
                         f"{time_ratio:.2f}, median repair/{other} length {length_ratio:.2f}")
    for kind in KINDS:
        of_kind = [r for r in rows if r["kind"] == kind]
        if of_kind:
            ok = sum(answered({"outcome": r["repair_outcome"]}) for r in of_kind)
            lines.append(f"  {kind}: repair answered {ok}/{len(of_kind)}")
    lines.append(f"targets: {TARGETS}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="three builds, one fault of each kind")
    parser.add_argument("--per-kind", type=int, default=None, help="faults of each kind per build (default 3)")
    parser.add_argument("--limit", type=float, default=60.0, help="wall-clock seconds per planning call")
    parser.add_argument("--seed", type=int, default=19)
    parser.add_argument("--planner", choices=("assembly", "auto"), default="assembly",
                        help="who plans the sites, in all three runs (the builds to break: the assembly planner)")
    parser.add_argument("--output", default=None, help="CSV path (default benchmarks/results/repair[-quick].csv)")
    args = parser.parse_args(argv)
    per_kind = args.per_kind or (1 if args.quick else 3)
    rng, two_rng = random.Random(args.seed), random.Random(args.seed + 1)
    directory = RESULTS / "repair"
    print(f"# {describe()}", flush=True)
    rows: list[dict] = []
    for task in builds(args.quick):
        for variant in (task, with_second_aperture(task)):
            rows += run_faults(variant, directory, per_kind, args.limit, rng, args.planner, two_rng)
    output = Path(args.output) if args.output else RESULTS / ("repair-quick.csv" if args.quick else "repair.csv")
    with output.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print("\n".join(summary(rows)))
    print(f"wrote {output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
