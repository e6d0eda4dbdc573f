"""How fast a provably unreachable goal is answered: the relaxation's "no plan" beside Fast Downward's translator.

Two sets of tasks, each unreachable with its packs:

- ``high``: an empty GS^3 room, one aperture at (0, 0, 1) along x, the target in the middle of
  the room, ``paper`` alone (its structure never rises off the floor), GS 10-150;
- ``sealed``: the same room with ``paper`` + ``bridge`` (whose structure fills the room), the
  target inside a sealed hollow box of obstacles, GS 8-40.

For each task: ``unreachable_reason`` (what ``plan`` runs before searching; loading excluded,
median of ``--repeats``, wall-clock and this process's CPU time: on a shared machine the CPU
time is what an idle one would take), the same without open supports (``loose_s``: the looser
fixpoint that prunes the FDR, the pre-check until open supports came), and once Fast Downward's translator on the CaCo PDDL of the same task
with a time limit (the time it takes before any search could start). Prints a table and
writes benchmarks/results/reach.csv.

    python benchmarks/reach.py [--quick] [--repeats 3] [--translator-limit 300] [--translator-gs 20]
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
sys.path.insert(0, str(ROOT))

from inchworm import limits  # noqa: E402
from inchworm.compiler.reach import unreachable_reason  # noqa: E402
from inchworm.compiler.translator import run_translator  # noqa: E402
from inchworm.task import load  # noqa: E402

SETS = {"high": (("paper",), [10, 15, 20, 40, 60, 100, 150]), "sealed": (("paper", "bridge"), [8, 10, 12, 20, 30, 40])}
QUICK = {"high": [10, 20, 60, 100, 150], "sealed": [8, 12, 20]}
BIG = {"grid_cells": 4_000_000, "ground_operators": 400_000_000}


def problem_text(family: str, gs: int) -> str:
    middle = gs // 2
    text = f"grid: {gs}\nrobots: {gs}\napertures: [{{at: [0, 0, 1], axis: x}}]\n"
    if family == "sealed":
        low, high = [middle - 2] * 3, [middle + 2] * 3
        shell = [[x, y, z] for x in range(low[0], high[0] + 1) for y in range(low[1], high[1] + 1)
                 for z in range(low[2], high[2] + 1) if max(abs(x - middle), abs(y - middle), abs(z - middle)) == 2]
        text += "obstacles:\n  - {cells: " + str(shell) + "}\n"
    return text + f"goal: {{reach: [{middle}, {middle}, {middle}]}}\n"


def measure(family: str, gs: int, packs: tuple[str, ...], repeats: int, translator_limit: float,
            translator_gs: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="inchworm-reach-bench-") as work, limits.using(**BIG):
        path = Path(work) / f"{family}{gs}.yaml"
        path.write_text(problem_text(family, gs))
        task = load(path, packs)
        times, cpu, line = [], [], None
        for _ in range(repeats):
            start, start_cpu = time.perf_counter(), time.process_time()
            line = unreachable_reason(task.problem, task.specs, seconds=None)
            times.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
        if line is None:
            raise AssertionError(f"{family} GS {gs}: the relaxation did not prove the goal unreachable")
        loose = []
        for _ in range(repeats):
            start = time.perf_counter()
            unreachable_reason(task.problem, task.specs, seconds=None, open_support=False)
            loose.append(time.perf_counter() - start)
        seconds, status = None, f"not run (GS > {translator_gs})"
        if gs <= translator_gs:
            domain, problem = task.write_pddl(work)
            run = run_translator(domain, problem, time_limit=translator_limit, memory_limit_mb=6000)
            seconds, status = round(run.seconds, 2), run.status
    ours = statistics.median(times)
    return {"family": family, "gs": gs, "packs": "+".join(packs), "relaxation_s": round(ours, 3),
            "relaxation_cpu_s": round(statistics.median(cpu), 3), "loose_s": round(statistics.median(loose), 3),
            "translator_s": seconds, "translator_status": status,
            "ratio": round(seconds / ours, 1) if status == "ok" else None, "reason": line}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer sizes of the sealed set")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--translator-limit", type=float, default=300.0, metavar="S")
    parser.add_argument("--translator-gs", type=int, default=20, metavar="GS",
                        help="run the translator up to this size (beyond, it runs out of any sensible time)")
    args = parser.parse_args()
    rows = []
    print(f"{'task':<14} {'packs':<13} {'relaxation s':>12} {'(CPU s)':>8} {'loose s':>8} {'translator s':>13}  ratio")
    for family, (packs, sizes) in SETS.items():
        for gs in (QUICK[family] if args.quick else sizes):
            row = measure(family, gs, packs, args.repeats, args.translator_limit, args.translator_gs)
            rows.append(row)
            status = row["translator_status"]
            shown = f"{row['translator_s']:.2f}" if status == "ok" else \
                status if row["translator_s"] is None else f">{row['translator_s']:.0f} ({status})"
            ratio = f"{row['ratio']}x" if row["ratio"] is not None else "-"
            print(f"{family + ' GS ' + str(gs):<14} {row['packs']:<13} {row['relaxation_s']:>12.3f} "
                  f"{row['relaxation_cpu_s']:>8.3f} {row['loose_s']:>8.3f} {shown:>13}  {ratio}", flush=True)
    ratios = [r["ratio"] for r in rows if r["ratio"] is not None]
    print(f"median relaxation {statistics.median(r['relaxation_s'] for r in rows):.3f} s "
          f"(without open supports {statistics.median(r['loose_s'] for r in rows):.3f} s), "
          f"slowest {max(r['relaxation_s'] for r in rows):.3f} s; median ratio "
          f"{round(statistics.median(ratios), 1) if ratios else '-'}x where the translator finished")
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / "reach.csv"
    with open(out, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
