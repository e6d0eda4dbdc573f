"""Makespan against plan length: how much parallel schedules shorten a build.

For each task a planner (``--planner``: the assembly planner by default, Fast Downward via
the direct FDR with ``fd``) finds a plan, the simulator accepts it, and
``inchworm.simulator.schedule`` groups it into ASAP time steps. Two baselines run beside it
in the same run: the sequential plan (one step per time step, makespan = plan length) and,
for the assembly planner, the same search without its pipelining pass
(``PlanOptions(pipeline=False)``: every robot's first shortest path, in the search's order).
The table gives the robots the plan uses, plan length, makespan and their ratio (target:
<= 0.5 with 10 or more robots), the unpipelined makespan, utilisation, the widest time step,
and the cost of scheduling (schedule and check) next to a plain replay (medians of 3 runs).

Tasks: examples/bridge.yaml and examples/cube.yaml, two cubes side by side at GS 15, floor
targets near the far corner of GS^3 rooms, and the bridge, a cube and two cubes placed
GS/3 cells from the aperture in GS rooms (the generators of benchmarks/assembly_tasks.py).

    python benchmarks/schedule.py [--planner assembly|auto|fd] [--sizes 30 40 50 60] [--time-limit 300] [--only floor]
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
import time
from fnmatch import fnmatch
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
sys.path.insert(0, str(ROOT / "benchmarks"))

import inchworm  # noqa: E402
from assembly_tasks import BenchTask, bridge, cube, cubes, reach, write  # noqa: E402
from inchworm.errors import InchwormError  # noqa: E402
from inchworm.planner import PLANNERS  # noqa: E402
from inchworm.simulator import replay  # noqa: E402
from inchworm.simulator.schedule import schedule_plan  # noqa: E402
from machine import describe  # noqa: E402

FIELDS = ("task", "family", "gs", "planner", "status", "robots", "plan_length", "makespan", "ratio", "utilisation",
          "max_parallel", "plan_s", "unpipelined_plan_length", "unpipelined_makespan", "unpipelined_plan_s",
          "pipeline_gain", "schedule_s", "replay_s", "schedule_vs_replay")


def example(name: str, family: str) -> tuple[str, str, int, Path, tuple[str, ...]]:
    path = ROOT / "examples" / f"{name}.yaml"
    problem = inchworm.load(path, ("paper", "bridge"))
    return name, family, max(problem.problem.size), path, ("paper", "bridge")


def generated(task: BenchTask, directory: Path) -> tuple[str, str, int, Path, tuple[str, ...]]:
    return task.name, task.family, task.gs, write(task, directory), task.actions


def task_list(sizes: list[int], directory: Path) -> list[tuple[str, str, int, Path, tuple[str, ...]]]:
    tasks = [example("bridge", "bridge over a wall"), example("cube", "cube by poses"),
             generated(cubes(15, 2), directory)]
    for gs in sizes:
        line, far = (gs - 2, 0, 0), (gs * 9 // 10, gs * 9 // 10, 0)
        tasks += [generated(reach(gs, target, "floor target", ("paper",)), directory) for target in (line, far)]
    for gs in sizes:
        tasks += [generated(bridge(gs, 5), directory), generated(cube(gs, gs // 3), directory),
                  generated(cubes(gs, 2, distance=gs // 3), directory)]
    return tasks


def median_seconds(run, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def measure(name: str, family: str, gs: int, path: Path, packs: tuple[str, ...], planner: str,
            time_limit: float) -> dict:
    row = {"task": name, "family": family, "gs": gs, "planner": planner}
    task = inchworm.load(path, packs)
    try:
        result = task.plan(planner=planner, via="fdr", time_limit=time_limit, memory_limit=4000)
    except InchwormError as error:
        return {**row, "status": type(error).__name__ + ": " + str(error).splitlines()[0][:80]}
    steps = list(result.steps)
    schedule, checked = schedule_plan(task.problem, steps, task.variant.name)
    assert checked.ok, checked.reason
    figures = schedule.summary()
    if planner != "fd" and result.planner == "assembly":
        try:
            plain = task.plan(planner=planner, via="fdr", time_limit=time_limit, memory_limit=4000, pipeline=False)
        except InchwormError as error:
            row["unpipelined_plan_s"] = type(error).__name__
        else:
            before = task.schedule(plain).summary()
            row |= {"unpipelined_plan_length": before["plan_length"], "unpipelined_makespan": before["makespan"],
                    "unpipelined_plan_s": round(plain.seconds, 2),
                    "pipeline_gain": round(before["makespan"] / figures["makespan"], 3)}
    scheduling = median_seconds(lambda: schedule_plan(task.problem, steps))
    replaying = median_seconds(lambda: replay(task.problem, steps))
    return {**row, "status": "ok", "robots": figures["robots"], "plan_length": figures["plan_length"],
            "makespan": figures["makespan"], "ratio": figures["makespan_ratio"],
            "utilisation": figures["utilisation"], "max_parallel": figures["max_parallel"],
            "plan_s": round(result.seconds, 2), "schedule_s": round(scheduling, 4), "replay_s": round(replaying, 4),
            "schedule_vs_replay": round(scheduling / replaying, 2) if replaying else ""}


def table(rows: list[dict]) -> str:
    head = ("task", "robots", "plan", "makespan", "ratio", "unpipelined makespan", "util.", "widest", "plan s",
            "schedule s", "replay s", "x")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"| {r['task']} | {r['status']} |" + " |" * (len(head) - 2))
            continue
        before = r.get("unpipelined_makespan", "")
        lines.append(f"| {r['task']} | {r['robots']} | {r['plan_length']} | {r['makespan']} | {r['ratio']:.2f} | "
                     f"{before} | {r['utilisation']:.2f} | {r['max_parallel']} | {r['plan_s']} | {r['schedule_s']} | "
                     f"{r['replay_s']} | {r['schedule_vs_replay']} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planner", default="assembly", choices=sorted(PLANNERS))
    parser.add_argument("--sizes", type=int, nargs="*", default=[30, 40, 50, 60])
    parser.add_argument("--time-limit", type=float, default=300)
    parser.add_argument("--only", nargs="+", default=None, metavar="PATTERN",
                        help="keep the tasks whose name matches one of these shell patterns "
                             "(bridge, cube, 'floor-gs30-*', 'cubes2-*')")
    parser.add_argument("--csv", type=Path, default=None)
    args = parser.parse_args()
    out = args.csv or RESULTS / f"schedule_{args.planner}.csv"
    print(f"machine: {describe()} (shared with other work: timings are indicative)")
    rows = []
    with tempfile.TemporaryDirectory(prefix="inchworm-schedule-bench-") as scratch:
        for name, family, gs, path, packs in task_list(args.sizes, Path(scratch)):
            if args.only and not any(fnmatch(name, pattern) for pattern in args.only):
                continue
            row = measure(name, family, gs, path, packs, args.planner, args.time_limit)
            print(row, flush=True)
            rows.append(row)
            out.parent.mkdir(parents=True, exist_ok=True)
            with open(out, "w", newline="", encoding="utf-8") as handle:
                writer = csv.DictWriter(handle, FIELDS)
                writer.writeheader()
                writer.writerows(rows)
    print(table(rows))
    big = [r for r in rows if r["status"] == "ok" and r["robots"] >= 10]
    if big:
        print(f"median makespan ratio with 10 or more robots: {statistics.median(r['ratio'] for r in big):.2f} "
              f"over {len(big)} tasks (target <= 0.50); above 0.50: "
              f"{', '.join(r['task'] for r in big if r['ratio'] > 0.5) or 'none'}")
    gains = [r["pipeline_gain"] for r in rows if r.get("pipeline_gain")]
    if gains:
        print(f"pipelining: median unpipelined / pipelined makespan {statistics.median(gains):.3f} "
              f"(max {max(gains):.3f}) over {len(gains)} tasks")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
