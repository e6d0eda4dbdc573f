"""Planning within capacity (issue 22, part 4): the assembly planner with and without ``statics``.

Over the assembly benchmark's builds (cubes, bridges, high and floor targets; the builds it
has no plan for are left out), with the default physics, each build is planned twice by the
assembly planner with the same wall-clock limit: without statics (today's plan, then
``check_states`` on every state it passes through: does it break?) and with ``statics=True``
(does it answer, and how long, how long a plan, how high the peak utilisation against the
plan without). The targets: a plan within capacity for >= 90 % of the builds, in a median of
at most 2x the time without.

    python benchmarks/statics.py              # the full set (60 s per run)
    python benchmarks/statics.py --quick      # the smaller builds
    python benchmarks/statics.py --fresh      # tasks not tuned on: new seeds, mirrored and moved builds
"""

from __future__ import annotations

import argparse
import csv
import random
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import inchworm  # noqa: E402
from assembly_tasks import BenchTask, bridge, cube, cubes, floor, high, mirrored, write  # noqa: E402
from inchworm.errors import LimitError, NoPlanError  # noqa: E402
from machine import describe  # noqa: E402

RESULTS = HERE / "results"
TARGETS = "a plan within capacity for >= 90 % of the builds; median time <= 2x the time without statics"


def fresh() -> list[BenchTask]:
    """Builds the strain weight was not tuned on: high targets of new seeds, bridges and a cube mirrored
    (crossed along y), cubes moved."""
    return [high(15, random.Random(11)), high(15, random.Random(13)), high(30, random.Random(12)),
            mirrored(bridge(20, 3)), mirrored(bridge(20, 5)), mirrored(cube(10, 0)), cube(20, 6), cube(14, 2)]


def builds(quick: bool) -> list[BenchTask]:
    """The assembly benchmark's builds that the assembly planner plans (docs/assembly.md), small ones when quick."""
    rng = random.Random(7)
    if quick:
        return [cube(10, 0), cube(10, 0, "cells"), cube(14, 4), bridge(13, 5), bridge(20, 3), bridge(20, 5),
                high(10, rng), high(12, rng), high(15, random.Random(7)), floor(10, rng), floor(12, rng), floor(15, rng)]
    full = random.Random(7)
    tasks = [cube(10, 0), cube(10, 0, "cells"), cube(20, 10), cube(20, 10, "cells"), cube(40, 25), cubes(20, 2)]
    tasks += [bridge(20, 5), bridge(20, 3), bridge(60, 5)]
    tasks += [high(15, full), high(30, full), high(30, full), high(60, full)]
    tasks += [floor(30, full), floor(50, full), floor(100, full), floor(100, full)]
    return tasks


def run(task: inchworm.Task, statics: bool, limit: float) -> dict:
    """One planning call: its outcome, time, length and the peak utilisation over its states."""
    started = time.monotonic()
    try:
        result = task.plan(planner="assembly", time_limit=limit, statics=statics)
    except (LimitError, NoPlanError) as error:
        kind = "limit" if isinstance(error, LimitError) else "no plan"
        return {"outcome": kind, "seconds": time.monotonic() - started, "steps": "", "peak": "", "breaks": "",
                "reason": str(error)[:200]}
    seconds = time.monotonic() - started
    report = task.statics(result)
    return {"outcome": "plan", "seconds": seconds, "steps": result.length, "peak": report.peak,
            "breaks": not report.ok, "reason": report.reason()}


def measure(bench: BenchTask, directory: Path, limit: float) -> dict:
    task = inchworm.load(write(bench, directory), actions=list(bench.actions))
    without, within = run(task, False, limit), run(task, True, limit)
    row = {"task": bench.name, "family": bench.family, "gs": bench.gs}
    row.update({f"without_{k}": v for k, v in without.items()})
    row.update({f"statics_{k}": v for k, v in within.items()})
    return row


def _cell(row: dict, side: str) -> str:
    if row[f"{side}_outcome"] != "plan":
        return f"{row[f'{side}_outcome']} ({row[f'{side}_seconds']:.0f} s)"
    return f"{row[f'{side}_seconds']:.1f}, {row[f'{side}_steps']}, {row[f'{side}_peak']:.2f}"


def table(rows: list[dict]) -> list[str]:
    lines = ["| task | GS | without (s, steps, peak) | breaks | statics (s, steps, peak) | time ratio |",
             "|---|---|---|---|---|---|"]
    for row in rows:
        both = row["without_outcome"] == "plan" and row["statics_outcome"] == "plan"
        ratio = f"{row['statics_seconds'] / row['without_seconds']:.2f}" if both else ""
        breaks = "yes" if row["without_breaks"] is True else "no" if row["without_outcome"] == "plan" else ""
        lines.append(f"| {row['task']} | {row['gs']} | {_cell(row, 'without')} | {breaks} | {_cell(row, 'statics')} "
                     f"| {ratio} |")
    return lines


def summary(rows: list[dict]) -> list[str]:
    planned = [r for r in rows if r["without_outcome"] == "plan"]
    broken = [r for r in planned if r["without_breaks"] is True]
    within = [r for r in planned if r["statics_outcome"] == "plan" and r["statics_breaks"] is False]
    ratios = [r["statics_seconds"] / r["without_seconds"] for r in within]
    lengths = [r["statics_steps"] / r["without_steps"] for r in within]
    lines = [f"builds planned without statics: {len(planned)}; their plans that break: {len(broken)} "
             f"({', '.join(r['task'] for r in broken) or 'none'})",
             f"planned within capacity with statics: {len(within)}/{len(planned)} "
             f"({100 * len(within) / max(1, len(planned)):.0f} %); of the broken: "
             f"{sum(1 for r in broken if r in within)}/{len(broken)}"]
    if within:
        lines += [f"time with / without: median {statistics.median(ratios):.2f}x, max {max(ratios):.2f}x",
                  f"plan length with / without: median {statistics.median(lengths):.2f}x, max {max(lengths):.2f}x",
                  f"peak utilisation with statics: median {statistics.median(r['statics_peak'] for r in within):.2f}, "
                  f"max {max(r['statics_peak'] for r in within):.2f}"]
    return lines + [f"targets: {TARGETS}"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the smaller builds only")
    parser.add_argument("--fresh", action="store_true", help="builds not tuned on: new seeds, mirrored, moved")
    parser.add_argument("--limit", type=float, default=60.0, help="wall-clock seconds per planning call")
    parser.add_argument("--output", default=None, help="CSV path (default benchmarks/results/statics[-quick].csv)")
    args = parser.parse_args(argv)
    print(f"# {describe()}", flush=True)
    directory = RESULTS / "statics"
    rows = []
    for bench in fresh() if args.fresh else builds(args.quick):
        rows.append(measure(bench, directory, args.limit))
        print(table(rows)[-1], flush=True)
    name = "statics-fresh" if args.fresh else "statics-quick" if args.quick else "statics"
    output = Path(args.output) if args.output else RESULTS / f"{name}.csv"
    with open(output, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print("\n".join(table(rows) + [""] + summary(rows)))
    print(f"wrote {output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
