"""The assembly planner against Fast Downward on the full task, side by side in one run.

Every (task, planner) runs in a fresh interpreter, so peak memory is that run's own
(the planner process and, for Fast Downward, its search process). Fast Downward reads
our direct FDR (``--via fdr``, its fastest route here) with LAMA; on the small set A*
with h^max gives the optimum that plan lengths are compared with.

    python benchmarks/assembly.py                 # the full set, 60 s per run
    python benchmarks/assembly.py --set small     # the sizes Fast Downward may solve
"""

from __future__ import annotations

import argparse
import csv
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from assembly_tasks import BenchTask, task_set, write  # noqa: E402
from machine import describe  # noqa: E402

RESULTS = HERE / "results"
RUNS = {  # name: (planner, search)
    "auto": ("auto", "lama"),  # both at once, the shorter plan (benchmarks/portfolio.py)
    "assembly": ("assembly", "lama"),
    "fd-lama": ("fd", "lama"),
    "fd-astar-hmax": ("fd", "astar-hmax"),
}


def run_one(problem: str, actions: list[str], planner: str, search: str, limit: float) -> dict:
    """In this process: plan once and report the outcome, the plan length and the peak memory."""
    return plan_once(problem, actions, planner, search, limit)[0]


def plan_once(problem: str, actions: list[str], planner: str, search: str, limit: float):
    """``run_one``'s row, the plan result or the error the planner raised, and the loaded task (None when
    loading failed)."""
    import inchworm

    start = time.monotonic()
    answer = task = None
    try:
        task = inchworm.load(problem, actions)
        answer = task.plan(planner=planner, search=search, via="fdr", time_limit=limit, started=start)  # as the CLI
        outcome, length = "solved", answer.length
    except inchworm.LimitError as error:
        outcome, length, answer = "limit", None, error
    except inchworm.NoPlanError as error:
        outcome, length, answer = "no plan", None, error
    except inchworm.InchwormError as error:
        outcome, length, answer = f"error: {error}", None, error
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return {"outcome": outcome, "length": length, "seconds": round(time.monotonic() - start, 2),
            "peak_mb": round(max(own, children), 1)}, answer, task


def measure(task: BenchTask, path: Path, run: str, limit: float, script: str = __file__, grace: float = 120) -> dict:
    """One (task, run) in a fresh interpreter: ``script --one ...`` prints its row; ``grace`` seconds past the
    limit before the child counts as stuck."""
    planner, search = RUNS[run]
    command = [sys.executable, script, "--one", str(path), planner, search, str(limit), *task.actions]
    start = time.monotonic()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=limit + grace)
        row = json.loads(done.stdout.strip().splitlines()[-1])
    except (subprocess.TimeoutExpired, IndexError, json.JSONDecodeError):
        row = {"outcome": "limit", "length": None, "seconds": round(time.monotonic() - start, 2), "peak_mb": None}
    return {"task": task.name, "family": task.family, "gs": task.gs, "run": run, **row}


def markdown(rows: list[dict], runs: list[str]) -> str:
    by = {(r["task"], r["run"]): r for r in rows}
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    head = "| task | GS | " + " | ".join(f"{r} (s, MB, steps)" for r in runs) + " |"
    lines = [head, "|" + "---|" * (2 + len(runs))]
    for name in tasks:
        first = next(r for r in rows if r["task"] == name)
        cells = []
        for run in runs:
            r = by.get((name, run))
            if r is None:
                cells.append("")
            elif r["outcome"] == "solved":
                cells.append(f"{r['seconds']:.1f}, {r['peak_mb']:.0f}, {r['length']}")
            else:
                cells.append(f"{r['outcome']} ({r['seconds']:.0f} s)")
        lines.append(f"| {name} | {first['gs']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def summary(rows: list[dict]) -> str:
    by = {(r["task"], r["run"]): r for r in rows}
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    solved = {run: sum(1 for t in tasks if by.get((t, run), {}).get("outcome") == "solved") for run in RUNS}
    both = [t for t in tasks if all(by.get((t, r), {}).get("outcome") == "solved" for r in ("assembly", "fd-lama"))]
    lines = ["solved: " + ", ".join(f"{run} {n}/{len(tasks)}" for run, n in solved.items() if any(
        (t, run) in by for t in tasks))]
    fd_only = [t for t in tasks if by.get((t, "fd-lama"), {}).get("outcome") == "solved"
               and by.get((t, "assembly"), {}).get("outcome") != "solved"]
    lines.append(f"solved by fd-lama but not by assembly: {fd_only or 'none'}")
    if both:
        speed = [by[(t, "fd-lama")]["seconds"] / max(by[(t, "assembly")]["seconds"], 0.01) for t in both]
        lines.append(f"where both solve ({len(both)}): median time ratio fd-lama / assembly {statistics.median(speed):.1f}x")
    optimal = [t for t in tasks if by.get((t, "fd-astar-hmax"), {}).get("outcome") == "solved"
               and by.get((t, "assembly"), {}).get("outcome") == "solved"]
    if optimal:
        ratio = [by[(t, "assembly")]["length"] / by[(t, "fd-astar-hmax")]["length"] for t in optimal]
        lines.append(f"plan length against A*+hmax's optimum ({len(optimal)} tasks): median {statistics.median(ratio):.2f}, "
                     f"max {max(ratio):.2f}")
        lama = [by[(t, "fd-lama")]["length"] / by[(t, "fd-astar-hmax")]["length"] for t in optimal
                if by.get((t, "fd-lama"), {}).get("outcome") == "solved"]
        if lama:
            lines.append(f"LAMA against the optimum: median {statistics.median(lama):.2f}, max {max(lama):.2f}")
    peaks = [r["peak_mb"] for r in rows if r["run"] == "assembly" and r["peak_mb"]]
    if peaks:
        lines.append(f"assembly peak memory: max {max(peaks):.0f} MB")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--set", choices=("small", "full"), default="full")
    parser.add_argument("--limit", type=float, default=60.0, help="wall-clock seconds per run")
    parser.add_argument("--fd-limit", type=float, default=None, help="seconds per Fast Downward run (default --limit)")
    parser.add_argument("--runs", nargs="+", default=None, choices=sorted(RUNS))
    parser.add_argument("--one", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        problem, planner, search, limit, *actions = args.one
        print(json.dumps(run_one(problem, actions, planner, search, float(limit))))
        return 0
    runs = args.runs or (["assembly", "fd-lama", "fd-astar-hmax"] if args.set == "small" else ["assembly", "fd-lama"])
    tasks = task_set(args.set)
    directory = RESULTS / f"assembly-{args.set}"
    rows = []
    print(f"# {describe()}", flush=True)
    for task in tasks:
        path = write(task, directory)
        for run in runs:
            limit = args.limit if run == "assembly" or args.fd_limit is None else args.fd_limit
            row = measure(task, path, run, limit)
            rows.append(row)
            print(f"{task.name:28} {run:14} {row['outcome']:10} {row['seconds']:7.1f} s "
                  f"{row['peak_mb'] or 0:7.0f} MB  {row['length'] or '':>6}", flush=True)
    RESULTS.mkdir(exist_ok=True)
    with open(RESULTS / f"assembly-{args.set}.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    table = markdown(rows, runs) + "\n\n" + summary(rows)
    (RESULTS / f"assembly-{args.set}.md").write_text(f"Machine: {describe()}\n\n{table}\n", encoding="utf-8")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
