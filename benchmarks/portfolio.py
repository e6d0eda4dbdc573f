"""``auto`` beside the assembly planner and Fast Downward (LAMA, ``--via fdr``) alone, in one run.

Every (task, planner) runs in a fresh interpreter (``assembly.measure``) with the same wall-clock
limit. The checks are issue 18's: ``auto`` answers whenever either planner alone answers, and
its plan is at most 1.25 times the shorter of the two. The tasks are quick ones of
``assembly_tasks.py`` and one that only Fast Downward solves (a placement that grips a second
robot waiting in transit, tests/test_assembly.py).

    python benchmarks/portfolio.py               # 30 s per run
    python benchmarks/portfolio.py --limit 60
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from assembly import RESULTS, markdown, measure  # noqa: E402
from assembly_tasks import BenchTask, bridge, cube, reach, write  # noqa: E402
from machine import describe  # noqa: E402

RUNS = ["auto", "assembly", "fd-lama"]
RATIO = 1.25  # auto's plan against the shorter of the two planners' plans
sys.path.insert(0, str(HERE.parent / "tests"))

from relay_task import relay as relay_files  # noqa: E402


def relay(directory: Path) -> BenchTask:
    """Only Fast Downward solves it: the assembly planner delivers one robot at a time (tests/test_assembly.py)."""
    import yaml

    problem, pack = relay_files(directory)
    return BenchTask("relay-gs16", "two robots in transit", 16, yaml.safe_load(problem.read_text()), (str(pack),))


def task_set(directory: Path) -> list[BenchTask]:
    """Quick tasks of assembly_tasks.py (the same targets as its seeded draws), and the relay."""
    return [cube(10, 0), cube(10, 0, "cells"), bridge(20, 5),
            reach(8, (6, 6, 3), "high 3D target", ("paper", "bridge")),
            reach(10, (5, 4, 8), "high 3D target", ("paper", "bridge")),
            reach(15, (10, 7, 10), "high 3D target", ("paper", "bridge")),
            reach(12, (8, 10, 0), "floor target", ("paper",)), reach(30, (18, 15, 0), "floor target", ("paper",)),
            relay(directory)]


def checks(rows: list[dict]) -> str:
    by = {(r["task"], r["run"]): r for r in rows}
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    solved = lambda t, run: by[(t, run)]["outcome"] == "solved"  # noqa: E731
    missed = [t for t in tasks if not solved(t, "auto") and (solved(t, "assembly") or solved(t, "fd-lama"))]
    ratios = {}
    for t in tasks:
        alone = [by[(t, run)]["length"] for run in ("assembly", "fd-lama") if solved(t, run)]
        if alone and solved(t, "auto"):
            ratios[t] = by[(t, "auto")]["length"] / min(alone)
    over = [f"{t} ({r:.2f})" for t, r in ratios.items() if r > RATIO]
    counts = ", ".join(f"{run} {sum(solved(t, run) for t in tasks)}/{len(tasks)}" for run in RUNS)
    return "\n".join([
        f"answered: {counts}",
        f"auto answers whenever either answers: {'yes' if not missed else 'no, missed ' + ', '.join(missed)}",
        f"auto's plan <= {RATIO}x the shorter of the two: {'yes' if not over else 'no: ' + ', '.join(over)}"
        + (f" (max {max(ratios.values()):.2f})" if ratios else ""),
    ])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--limit", type=float, default=30.0, help="wall-clock seconds per run")
    args = parser.parse_args(argv)
    directory = RESULTS / "portfolio"
    rows = []
    print(f"# {describe()}", flush=True)
    for task in task_set(directory):
        path = write(task, directory)
        for run in RUNS:
            row = measure(task, path, run, args.limit)
            rows.append(row)
            print(f"{task.name:22} {run:9} {row['outcome']:10} {row['seconds']:6.1f} s {row['length'] or '':>6}",
                  flush=True)
    with open(RESULTS / "portfolio.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    table = markdown(rows, RUNS) + "\n\n" + checks(rows)
    (RESULTS / "portfolio.md").write_text(f"Machine: {describe()}, {args.limit:g} s per run\n\n{table}\n",
                                          encoding="utf-8")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
