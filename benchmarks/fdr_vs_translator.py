"""Direct FDR against Fast Downward's translator, side by side on the same CaCo problems.

For each GS: an empty GS^3 room, one aperture at (0, 0, 1) along x, a seeded random reach
target on the floor, robots = GS up to GS=15 (the paper's PDDL setting) and 100 beyond (its
Figure 6). Our generator runs in a fresh process several times (median of the generation
time measured inside, and of the process's wall time with interpreter start and imports);
the translator runs once on the CaCo PDDL with a time and a memory limit, its failures
recorded. LAMA then searches both outputs. Writes a CSV and a PNG under
benchmarks/results/ and the table into docs/fdr.md.

Two sets: ``paper`` (the paper's actions; on an empty floor the structure cannot rise, so
the reachable task stays flat) and ``stress`` (paper + bridge actions: the structure climbs,
every cell of the room is reachable and the task grows with GS^3).

    python benchmarks/fdr_vs_translator.py [--set paper|stress] [--sizes 8 10] [--ours-only 40] [--quick]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import random
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
DOC = ROOT / "docs" / "fdr.md"
BEGIN, END = "<!-- benchmark:begin -->", "<!-- benchmark:end -->"
sys.path.insert(0, str(ROOT / "benchmarks"))


def problem_text(gs: int, robots: int, seed: int) -> str:
    rng = random.Random(seed * 1000 + gs)
    target = [rng.randrange(gs // 2, gs), rng.randrange(0, gs), 0]
    return (f"grid: {gs}\nrobots: {robots}\napertures: [{{at: [0, 0, 1], axis: x}}]\n"
            f"goal: {{reach: {target}}}\n")


def robots_for(gs: int) -> int:
    return gs if gs <= 15 else 100


SETS = {  # packs, sizes for both, sizes for ours only, largest GS searched
    "paper": (("paper",), [8, 10, 12, 15, 20, 25, 30], [40, 50, 60], 60),
    "stress": (("paper", "bridge"), [8, 10, 12, 15, 20], [25, 30, 40, 50, 60], 30),
}


def generate(problem: str, sas: str, packs: str) -> None:
    """Child mode: load, write output.sas, print the generation time, peak RSS and sizes as JSON."""
    import resource

    from inchworm.compiler.fdr import write_fdr
    from inchworm.compiler.variants import VARIANTS, lifted_actions
    from inchworm.dsl.packs import load_actions
    from inchworm.model.problem import load_problem

    start = time.perf_counter()
    task = load_problem(problem)
    actions = lifted_actions(load_actions(tuple(packs.split(","))), VARIANTS["caco"])
    loaded = time.perf_counter()
    with open(sas, "w", encoding="utf-8") as out:
        stats = write_fdr(task, actions, VARIANTS["caco"], out)
    seconds = time.perf_counter() - loaded
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps({"seconds": seconds, "parse": loaded - start, "peak_mb": peak_mb, **stats.as_dict()}))


def run_ours(problem: Path, sas: Path, repeats: int, packs: tuple[str, ...]) -> dict:
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        done = subprocess.run([sys.executable, __file__, "--generate", str(problem), str(sas), ",".join(packs)],
                              capture_output=True, text=True, check=True)
        wall = time.perf_counter() - start
        runs.append({**json.loads(done.stdout), "wall": wall})
    return {
        "seconds": statistics.median(r["seconds"] for r in runs),
        "parse": statistics.median(r["parse"] for r in runs),
        "wall": statistics.median(r["wall"] for r in runs),
        "peak_mb": max(r["peak_mb"] for r in runs),
        "variables": runs[0]["variables"],
        "operators": runs[0]["operators"],
    }


def _log_value(log: str, pattern: str) -> str:
    found = re.findall(pattern, log)
    return found[-1] if found else ""


def search(sas: Path, time_limit: float, memory_mb: int) -> dict:
    from inchworm.errors import PlannerError
    from inchworm.planner.fast_downward import run_planner

    try:
        result = run_planner([sas], "lama", time_limit, memory_mb)
    except PlannerError as error:
        return {"status": str(error).split(" after")[0].replace("Fast Downward reached its ", ""),
                "seconds": "", "plan": ""}
    return {"status": "solved" if result.plan is not None else "no plan",
            "seconds": round(result.seconds, 2),
            "search_s": _log_value(result.log, r"Search time: ([\d.]+)s"),
            "plan": "" if result.plan is None else len(result.plan),
            "state_bytes": _log_value(result.log, r"Bytes per state: (\d+)")}


def measure(gs: int, args: argparse.Namespace, translator: bool) -> dict:
    from inchworm.compiler import pddl
    from inchworm.compiler.variants import VARIANTS, lifted_actions
    from inchworm.dsl.packs import load_actions
    from inchworm.model.problem import load_problem
    from inchworm.compiler.translator import run_translator

    packs, _, _, search_max = SETS[args.set]
    robots = robots_for(gs)
    row: dict = {"gs": gs, "robots": robots, "points": gs ** 3}
    with tempfile.TemporaryDirectory(prefix="fdr-bench-") as work:
        work = Path(work)
        problem = work / "problem.yaml"
        problem.write_text(problem_text(gs, robots, args.seed))
        ours_sas = work / "ours.sas"
        ours = run_ours(problem, ours_sas, args.repeats, packs)
        row.update({"ours_s": round(ours["seconds"], 4), "ours_parse_s": round(ours["parse"], 3),
                    "ours_process_s": round(ours["wall"], 3),
                    "ours_peak_mb": round(ours["peak_mb"], 1), "ours_variables": ours["variables"],
                    "ours_operators": ours["operators"], "ours_sas_mb": round(ours_sas.stat().st_size / 2**20, 2)})
        if gs <= search_max:
            found = search(ours_sas, args.search_limit, args.memory_limit)
            row.update({f"ours_search_{k}": v for k, v in found.items()})
        if not translator:
            return row
        variant = VARIANTS["caco"]
        actions = lifted_actions(load_actions(packs), variant)
        task = load_problem(problem)
        (work / "domain.pddl").write_text(pddl.domain_text(actions, variant))
        (work / "problem.pddl").write_text(pddl.problem_text(task, variant))
        theirs_sas = work / "theirs.sas"
        translated = run_translator(work / "domain.pddl", work / "problem.pddl", args.time_limit,
                                    args.memory_limit, keep_sas=theirs_sas)
        row.update({"translator": translated.status, "translator_s": round(translated.seconds, 2),
                    "translator_peak_mb": round(translated.peak_mb, 1)})
        if translated.summary is not None:
            row.update({"translator_variables": translated.summary.variables,
                        "translator_operators": translated.summary.operators,
                        "translator_sas_mb": round(theirs_sas.stat().st_size / 2**20, 2),
                        "ratio": round(translated.seconds / ours["seconds"], 1),
                        "ratio_process": round(translated.seconds / ours["wall"], 1)})
            if gs <= search_max:
                found = search(theirs_sas, args.search_limit, args.memory_limit)
                row.update({f"translator_search_{k}": v for k, v in found.items()})
    return row


COLUMNS = ["gs", "robots", "points", "ours_s", "ours_parse_s", "ours_process_s", "ours_peak_mb", "ours_variables", "ours_operators",
           "ours_sas_mb", "ours_search_status", "ours_search_seconds", "ours_search_search_s", "ours_search_plan",
           "ours_search_state_bytes", "translator", "translator_s", "translator_peak_mb", "translator_variables",
           "translator_operators", "translator_sas_mb", "ratio", "ratio_process", "translator_search_status",
           "translator_search_seconds", "translator_search_search_s", "translator_search_plan",
           "translator_search_state_bytes"]


def write_csv(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def read_csv(path: Path) -> list[dict]:
    """Rows written by ``write_csv``, numbers parsed back."""
    def number(text: str):
        for kind in (int, float):
            try:
                return kind(text)
            except ValueError:
                pass
        return text

    with open(path, newline="", encoding="utf-8") as handle:
        return [{k: number(v) for k, v in row.items() if v != ""} for row in csv.DictReader(handle)]


def _cell(row: dict, key: str, unit: str = "") -> str:
    value = row.get(key, "")
    return "–" if value in ("", None) else f"{value}{unit}"


def _seconds(value: float) -> str:
    return f"{value * 1000:.0f} ms" if value < 1 else f"{value:.2f} s"


def markdown(rows: list[dict], meta: dict) -> str:
    packs = " + ".join(SETS[meta["set"]][0])
    lines = [
        f"Set `{meta['set']}` (actions: {packs}). Machine: {meta['machine']}. Load average (1/5/15 min) when it "
        f"ended: {meta['load']}.",
        "",
        f"Ours: median of {meta['repeats']} fresh processes; *generation* is measured inside the process from the "
        "parsed problem and actions to `output.sas` on disk (grounding, relaxed exploration, writing), *process* "
        "is the whole child's wall time (interpreter start, imports, parsing the YAML problem and action specs). Translator: `python -m fast_downward.translate` "
        f"once, limits {meta['time_limit']:.0f} s and {meta['memory_limit']} MB. Search: LAMA (`lama-first`) on "
        f"each output, limit {meta['search_limit']:.0f} s, memory {meta['memory_limit']} MB; time is the whole "
        "search process, plan in steps.",
        "",
        "| GS | robots | ours: generation | ours: process | ours: peak MB | ours: vars / ops | translator | "
        "translator: peak MB | translator: vars / ops | speed-up (generation / process) | LAMA on ours | "
        "LAMA on translator's |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        translator = "–" if "translator" not in r else (
            _seconds(r["translator_s"]) if r["translator"] == "ok"
            else f"{r['translator']} ({_seconds(r['translator_s'])})")
        ratio = "–" if not r.get("ratio") else f"{r['ratio']}× / {r['ratio_process']}×"
        tr_ops = "–" if not r.get("translator_operators") else f"{r['translator_variables']} / {r['translator_operators']}"
        lama = lambda p: "–" if not r.get(f"{p}_search_status") else (  # noqa: E731
            f"{_seconds(r[f'{p}_search_seconds'])}, {r[f'{p}_search_plan']} steps"
            if r[f"{p}_search_status"] == "solved"
            else r[f"{p}_search_status"])
        lines.append(
            f"| {r['gs']} | {r['robots']} | {_seconds(r['ours_s'])} | {_seconds(r['ours_process_s'])} | "
            f"{r['ours_peak_mb']} | {r['ours_variables']} / {r['ours_operators']} | {translator} | "
            f"{_cell(r, 'translator_peak_mb')} | {tr_ops} | {ratio} | {lama('ours')} | {lama('translator')} |")
    return "\n".join(lines)


def plot(rows: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (times, memory) = plt.subplots(1, 2, figsize=(11, 4.2))
    gs = [r["gs"] for r in rows]
    translated = [r for r in rows if r.get("translator") == "ok"]
    failed = [r for r in rows if r.get("translator") not in (None, "ok")]
    times.plot(gs, [r["ours_s"] for r in rows], "o-", label="ours: generation")
    times.plot(gs, [r["ours_process_s"] for r in rows], "s--", label="ours: whole process")
    times.plot([r["gs"] for r in translated], [r["translator_s"] for r in translated], "^-", label="translator")
    if failed:
        times.plot([r["gs"] for r in failed], [r["translator_s"] for r in failed], "rx", ms=10,
                   label="translator: limit reached")
    times.set(xlabel="grid size GS", ylabel="seconds", yscale="log", title=f"Writing output.sas (CaCo, {title})")
    times.legend()
    memory.plot(gs, [r["ours_peak_mb"] for r in rows], "o-", label="ours")
    memory.plot([r["gs"] for r in translated], [r["translator_peak_mb"] for r in translated], "^-", label="translator")
    if failed:
        memory.plot([r["gs"] for r in failed], [r["translator_peak_mb"] for r in failed], "rx", ms=10,
                    label="translator: limit reached")
    memory.set(xlabel="grid size GS", ylabel="peak RSS (MB)", yscale="log", title="Peak memory")
    memory.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def update_doc(table: str, name: str) -> None:
    """Replace the text between this set's markers in docs/fdr.md (appended when missing)."""
    begin, end = BEGIN.replace("benchmark", f"benchmark:{name}"), END.replace("benchmark", f"benchmark:{name}")
    text = DOC.read_text(encoding="utf-8") if DOC.exists() else "# Direct FDR\n"
    if begin not in text:
        text += f"\n{begin}\n{end}\n"
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    DOC.write_text(f"{head}{begin}\n{table}\n{end}{tail}", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--set", choices=sorted(SETS), default="paper")
    parser.add_argument("--sizes", type=int, nargs="+", help="grid sizes run by both generators")
    parser.add_argument("--ours-only", type=int, nargs="*", help="grid sizes run by ours only")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--time-limit", type=float, default=600, help="translator time limit (s)")
    parser.add_argument("--memory-limit", type=int, default=12000, help="translator and search memory limit (MB)")
    parser.add_argument("--search-limit", type=float, default=300, help="LAMA time limit (s)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--quick", action="store_true", help="a smoke run: GS 8 and 10, one repeat, short limits")
    parser.add_argument("--no-doc", action="store_true", help="do not rewrite the table in docs/fdr.md")
    parser.add_argument("--output", type=Path, default=None, help="default: benchmarks/results (a temporary "
                        "directory with --quick)")
    parser.add_argument("--render", action="store_true",
                        help="rebuild the plot and the docs table from the set's CSV, without running")
    parser.add_argument("--generate", nargs=3, metavar=("PROBLEM", "SAS", "PACKS"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.generate:
        generate(*args.generate)
        return 0
    if args.render:
        name = f"fdr_vs_translator_{args.set}"
        render(read_csv(RESULTS / f"{name}.csv"), json.loads((RESULTS / f"{name}.json").read_text()), RESULTS / name,
               doc=True)
        return 0
    _, sizes, ours_only, _ = SETS[args.set]
    args.sizes = sizes if args.sizes is None else args.sizes
    args.ours_only = ours_only if args.ours_only is None else args.ours_only
    if args.quick:
        args.sizes, args.ours_only, args.repeats = [8, 10], [], 1
        args.time_limit, args.search_limit = 60, 60
    if args.output is None:
        args.output = Path(tempfile.mkdtemp(prefix="fdr-bench-")) if args.quick else RESULTS
    from machine import describe

    rows = []
    for gs in args.sizes + args.ours_only:
        row = measure(gs, args, translator=gs in args.sizes)
        rows.append(row)
        print("  ".join(f"{k}={row[k]}" for k in COLUMNS if k in row), flush=True)
    meta = {"set": args.set, "machine": describe(), "load": " / ".join(f"{x:.1f}" for x in os.getloadavg()),
            "repeats": args.repeats, "time_limit": args.time_limit, "memory_limit": args.memory_limit,
            "search_limit": args.search_limit, "seed": args.seed}
    args.output.mkdir(parents=True, exist_ok=True)
    stem = args.output / (f"fdr_vs_translator_{args.set}" + ("_quick" if args.quick else ""))
    write_csv(rows, stem.with_suffix(".csv"))
    stem.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
    render(rows, meta, stem, doc=not (args.quick or args.no_doc))
    return 0


def render(rows: list[dict], meta: dict, stem: Path, doc: bool) -> None:
    plot(rows, stem.with_suffix(".png"), " + ".join(SETS[meta["set"]][0]))
    table = markdown(rows, meta)
    print(table)
    print(f"wrote {stem}.csv, .json and .png")
    if doc:
        update_doc(table, meta["set"])


if __name__ == "__main__":
    sys.exit(main())
