"""Fast Downward configurations, the wall-clock limit and the unified-planning export, measured.

1. Plan length and time of ``lama``, ``lama-anytime`` (under a time limit) and the optimal
   ``astar-hmax`` on the examples and seeded rooms (figure4.py's generator).
2. The wall-clock limit: elapsed time of ``plan`` under ``--time-limit L`` against the old
   behaviour in the same run (Fast Downward's own ``--overall-time-limit``, a CPU limit).
3. ``task.to_up()`` against unified-planning's ``PDDLReader`` on the same files.

Writes benchmarks/results/fd_configs_{lengths,limits,up}.csv and prints the tables.

    python benchmarks/fd_configs.py [--anytime-limit 60] [--repeats 3] [--parts up limits lengths]
"""

from __future__ import annotations

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import inchworm
from inchworm.errors import InchwormError
from inchworm.planner.fast_downward import driver_path
from inchworm.task import Task

sys.path.insert(0, str(Path(__file__).resolve().parent))
from figure4 import benchmark_problem  # noqa: E402
from machine import describe  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"


def _room(gs: int, seed: int, work: Path) -> Path:
    problem = benchmark_problem(gs, gs, seed)
    path = work / f"gs{gs}-s{seed}.yaml"
    path.write_text(f"grid: {gs}\nrobots: {gs}\napertures: [{{at: [0, 0, 1], axis: x}}]\n"
                    f"goal: {{reach: {list(problem.goal.reach)}}}\n")
    return path


def _tasks(work: Path) -> dict[str, Task]:
    examples = ROOT / "examples"
    tasks = {name: inchworm.load(examples / f"{name}.yaml") for name in ("reach8", "reach10")}
    for gs, seed in ((12, 1), (12, 2), (14, 1)):
        tasks[f"gs{gs}-s{seed}"] = inchworm.load(_room(gs, seed, work))
    tasks["bridge"] = inchworm.load(examples / "bridge.yaml", ("paper", "bridge"))
    return tasks


def lengths(tasks: dict[str, Task], anytime_limit: float) -> list[dict]:
    rows = []
    for name, task in tasks.items():
        found: dict[str, int] = {}
        for search, limit in (("lama", 300), ("lama-anytime", anytime_limit), ("astar-hmax", 120)):
            start = time.monotonic()
            try:
                result = task.plan(search=search, time_limit=limit)
                length, status = result.length, "stopped at the limit" if "stopped" in result.detail else "ok"
                found[search] = length
            except InchwormError as error:
                length, status = None, type(error).__name__
            rows.append({"problem": name, "search": search, "time_limit_s": limit, "length": length,
                         "seconds": round(time.monotonic() - start, 2), "status": status})
        optimal = found.get("astar-hmax")
        for row in rows[-3:]:
            row["ratio_to_optimal"] = round(row["length"] / optimal, 3) if optimal and row["length"] else None
    return rows


def _old_cpu_limit(domain: Path, problem: Path, limit: float) -> float:
    """The old run_planner: Fast Downward's --overall-time-limit alone, which counts CPU seconds."""
    with tempfile.TemporaryDirectory() as work:
        start = time.monotonic()
        subprocess.run([sys.executable, str(driver_path()), "--overall-time-limit", f"{int(limit)}s",
                        str(domain), str(problem), "--search", "astar(blind())"], cwd=work,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.monotonic() - start


def limits(task: Task, repeats: int, work: Path) -> list[dict]:
    domain, problem = task.write_pddl(work / "limits")
    rows = []
    for limit in (3, 10, 20):
        ours, old = [], []
        for _ in range(repeats):
            start = time.monotonic()
            try:
                task.plan(search="astar-blind", time_limit=limit)
            except InchwormError:
                pass
            ours.append(time.monotonic() - start)
            old.append(_old_cpu_limit(domain, problem, limit))
        rows.append({"time_limit_s": limit, "repeats": repeats,
                     "wall_clock_median_s": round(statistics.median(ours), 2),
                     "wall_clock_max_s": round(max(ours), 2),
                     "old_cpu_limit_median_s": round(statistics.median(old), 2),
                     "old_cpu_limit_max_s": round(max(old), 2),
                     "overshoot_ratio_new": round(statistics.median(ours) / limit, 3),
                     "overshoot_ratio_old": round(statistics.median(old) / limit, 3)})
    return rows


def up_export(repeats: int, work: Path) -> list[dict]:
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import get_environment

    get_environment().credits_stream = None
    rows = []
    for variant, packs in (("caco", ("paper",)), ("ncanco", ("paper", "bridge"))):
        task = inchworm.load(ROOT / "examples" / "reach6.yaml", packs, variant)
        domain, problem = task.write_pddl(work / f"up-{variant}")
        ours, theirs = [], []
        for _ in range(repeats):
            start = time.monotonic()
            exported = task.to_up()
            ours.append(time.monotonic() - start)
            start = time.monotonic()
            read = PDDLReader().parse_problem(str(domain), str(problem))
            theirs.append(time.monotonic() - start)
        assert exported == read
        rows.append({"variant": variant, "packs": "+".join(packs), "actions": len(task.actions),
                     "to_up_median_s": round(statistics.median(ours), 2),
                     "pddl_reader_median_s": round(statistics.median(theirs), 2),
                     "speedup": round(statistics.median(theirs) / statistics.median(ours), 1)})
    return rows


def _table(rows: list[dict]) -> str:
    keys = list(rows[0])
    widths = {k: max(len(k), *(len(str(r[k])) for r in rows)) for k in keys}
    lines = ["  ".join(f"{k:<{widths[k]}}" for k in keys)]
    lines += ["  ".join(f"{str(r[k]):<{widths[k]}}" for k in keys) for r in rows]
    return "\n".join(lines)


def _write(rows: list[dict], name: str) -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / f"fd_configs_{name}.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"\n{name} (benchmarks/results/fd_configs_{name}.csv)\n{_table(rows)}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--anytime-limit", type=float, default=60)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--parts", nargs="+", choices=("up", "limits", "lengths"), default=["up", "limits", "lengths"])
    args = parser.parse_args()
    print(describe(), flush=True)
    with tempfile.TemporaryDirectory() as scratch:
        work = Path(scratch)
        tasks = _tasks(work)
        if "up" in args.parts:
            _write(up_export(args.repeats, work), "up")
        if "limits" in args.parts:  # blind A* needs over 40 s on the bridge: every limit strikes
            _write(limits(tasks["bridge"], args.repeats, work), "limits")
        if "lengths" in args.parts:
            _write(lengths(tasks, args.anytime_limit), "lengths")


if __name__ == "__main__":
    main()
