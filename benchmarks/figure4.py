"""Reproduce the paper's Figure 4: grounded operators and state size by grid size and variant.

For GS = 8..15 (robots = GS, as in the paper) every variant is compiled to PDDL and grounded
by Fast Downward's translator, with a time and a memory limit; runs that hit a limit are
recorded as failures. Writes a CSV, a Markdown table and a PNG plot.

    python benchmarks/figure4.py [--sizes 8 9 10] [--time-limit 600] [--memory-limit 12000]
"""

from __future__ import annotations

import argparse
import csv
import random
import sys
import tempfile
import time
from pathlib import Path

from inchworm.compiler import pddl
from inchworm.compiler.stats import fact_bits, grounded_operators, paper_state_bits
from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.dsl.packs import load_actions
from inchworm.dsl.source import parse_yaml
from inchworm.model.problem import Problem, parse_problem
from inchworm.compiler.translator import run_translator

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe  # noqa: E402

PAPER_RATIOS_GS10 = {"ncaco": 1.62, "canco": 28.73, "ncanco": 40.03}
ORDER = ("caco", "ncaco", "canco", "ncanco")


def benchmark_problem(gs: int, robots: int, seed: int) -> Problem:
    """The paper's setting: an empty GS^3 room, one aperture, a seeded random target on the floor."""
    rng = random.Random(seed * 1000 + gs)
    target = [rng.randrange(gs // 2, gs), rng.randrange(0, gs), 0]
    text = (f"grid: {gs}\nrobots: {robots}\napertures: [{{at: [0, 0, 1], axis: x}}]\n"
            f"goal: {{reach: {target}}}\n")
    return parse_problem(parse_yaml(text, f"gs{gs}.yaml"))


def run(sizes: list[int], time_limit: float, memory_limit: int, seed: int) -> list[dict]:
    specs = load_actions(("paper",))
    rows: list[dict] = []
    for gs in sizes:
        problem = benchmark_problem(gs, gs, seed)
        for name in ORDER:
            variant = VARIANTS[name]
            actions = lifted_actions(specs, variant)
            with tempfile.TemporaryDirectory() as work:
                domain, task = Path(work) / "domain.pddl", Path(work) / "problem.pddl"
                start = time.perf_counter()
                domain.write_text(pddl.domain_text(actions, variant))
                task.write_text(pddl.problem_text(problem, variant))
                write_seconds = time.perf_counter() - start
                translated = run_translator(domain, task, time_limit, memory_limit)
            summary = translated.summary
            row = {
                "gs": gs, "robots": gs, "variant": name, "status": translated.status,
                "lifted_operators": len(actions),
                "geometric_operators": grounded_operators(problem, actions, variant),
                "translator_operators": summary.operators if summary else "",
                "translator_variables": summary.variables if summary else "",
                "translator_state_bits": summary.state_bits if summary else "",
                "state_bytes": (summary.state_bits + 7) // 8 if summary else "",
                "fact_bits": fact_bits(problem, variant),
                "paper_state_bits": paper_state_bits(variant, gs),
                "translator_seconds": round(translated.seconds, 2),
                "translator_peak_mb": round(translated.peak_mb, 1),
                "pddl_write_seconds": round(write_seconds, 3),
            }
            rows.append(row)
            print(" ".join(f"{k}={v}" for k, v in row.items()), flush=True)
    return rows


def ratio_rows(rows: list[dict]) -> list[tuple[int, str, str]]:
    """Grounded-operator ratios against CaCo at each GS, where both were grounded."""
    result = []
    for gs in sorted({r["gs"] for r in rows}):
        base = next((r for r in rows if r["gs"] == gs and r["variant"] == "caco" and r["status"] == "ok"), None)
        for name in ORDER[1:]:
            other = next((r for r in rows if r["gs"] == gs and r["variant"] == name), None)
            if base and other and other["status"] == "ok":
                result.append((gs, name, f"{other['translator_operators'] / base['translator_operators']:.2f}"))
            elif other:
                result.append((gs, name, other["status"]))
    return result


def markdown(rows: list[dict], machine: str) -> str:
    lines = [f"Machine: {machine}.", "",
             "| GS | variant | status | lifted ops | translator ops | FDR vars | state bits (FD) | "
             "facts (ours) | paper Eq. (1) | translate s | peak MB |",
             "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['gs']} | {r['variant']} | {r['status']} | {r['lifted_operators']} | "
                     f"{r['translator_operators']} | {r['translator_variables']} | {r['translator_state_bits']} | "
                     f"{r['fact_bits']} | {r['paper_state_bits']} | {r['translator_seconds']} | "
                     f"{r['translator_peak_mb']} |")
    lines += ["", "Grounded-operator ratios against CaCo (translator's counts); the paper's at GS=10: "
              "NCaCo 1.62, CaNCo 28.73, NCaNCo 40.03.", "",
              "| GS | variant | ratio | paper (GS=10) |", "|---:|---|---:|---:|"]
    for gs, name, ratio in ratio_rows(rows):
        paper = PAPER_RATIOS_GS10[name] if gs == 10 else ""
        lines.append(f"| {gs} | {name} | {ratio} | {paper} |")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (ops, memory) = plt.subplots(1, 2, figsize=(11, 4.2))
    for name in ORDER:
        done = [r for r in rows if r["variant"] == name and r["status"] == "ok"]
        failed = [r for r in rows if r["variant"] == name and r["status"] != "ok"]
        line, = ops.plot([r["gs"] for r in done], [r["translator_operators"] for r in done], "o-", label=name)
        memory.plot([r["gs"] for r in done], [r["translator_peak_mb"] for r in done], "o-", label=name,
                    color=line.get_color())
        for axis in (ops, memory):
            for r in failed:
                axis.axvline(r["gs"], color=line.get_color(), linestyle=":", alpha=0.6)
    ops.set(yscale="log", xlabel="grid size GS", ylabel="grounded operators (translator)",
            title="a) operators (dotted: limit reached)")
    memory.set(yscale="log", xlabel="grid size GS", ylabel="translator peak memory (MB)", title="b) memory")
    ops.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(range(8, 16)))
    parser.add_argument("--time-limit", type=float, default=600.0, help="seconds per translation")
    parser.add_argument("--memory-limit", type=int, default=12000, help="MB per translation (paper: 12 GB)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    args = parser.parse_args()
    rows = run(args.sizes, args.time_limit, args.memory_limit, args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "figure4.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    table = markdown(rows, describe())
    (args.out / "figure4.md").write_text(table)
    plot(rows, args.out / "figure4.png")
    print(table)


if __name__ == "__main__":
    main()
