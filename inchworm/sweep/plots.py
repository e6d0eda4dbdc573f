"""The paper's figures from ``results.csv``: Figure 5a-c (coverage, translation and search failures
by cell, variant and search) and Figure 6 (coverage against grid size), as PNG files; a Markdown summary."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

from inchworm.files import open_atomic

VARIANT_ORDER = ("caco", "ncaco", "canco", "ncanco")
CONFIG_FIELDS = ("planner", "search", "via", "packs")
SEARCH_FAILURES = ("search_time_limit", "search_memory_limit")
FIGURE5 = (  # file, outcomes counted, y label, title
    ("figure5a_coverage.png", ("solved",), "coverage (% solved)", "a) coverage"),
    ("figure5b_translation_failures.png", ("translate_failed",), "% failed in generation/translation",
     "b) translation failures"),
    ("figure5c_search_failures.png", SEARCH_FAILURES, "% failed in search (time or memory limit)",
     "c) search failures"),
)
FIGURE6 = "figure6_coverage.png"


def _cell(row: dict) -> tuple[int, int, str]:
    return int(row["gs"]), int(row["robots"]), row["goal"]


def _cell_label(cell: tuple[int, int, str], goals: int) -> str:
    gs, robots, goal = cell
    return f"GS{gs}_A{robots}" + (f"\n{goal}" if goals > 1 else "")


def _config(row: dict) -> tuple[str, ...]:
    return tuple(row[f] for f in CONFIG_FIELDS)


def _config_label(config: tuple[str, ...], varying: list[int]) -> str:
    return " ".join(config[i] for i in varying) or config[1]


def _varying(configs: list[tuple[str, ...]]) -> list[int]:
    """The config fields that differ in this sweep, for short labels."""
    return [i for i in range(len(CONFIG_FIELDS)) if len({c[i] for c in configs}) > 1]


def _variants(rows: list[dict]) -> list[str]:
    present = {r["variant"] for r in rows}
    return [v for v in VARIANT_ORDER if v in present] + sorted(present - set(VARIANT_ORDER))


def share(rows: list[dict], outcomes: tuple[str, ...]) -> float:
    """Percentage of rows whose outcome is one of ``outcomes``."""
    return 100.0 * sum(r["outcome"] in outcomes for r in rows) / len(rows) if rows else 0.0


def _groups(rows: list[dict], key) -> dict:
    groups: dict = defaultdict(list)
    for row in rows:
        groups[key(row)].append(row)
    return groups


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(figure, path: Path) -> Path:
    with open_atomic(path, "wb") as handle:
        figure.savefig(handle, format="png", dpi=110)
    return path


def figure5(rows: list[dict], outdir: Path, title: str) -> list[Path]:
    plt = _pyplot()
    configs = sorted({_config(r) for r in rows})
    varying = _varying(configs)
    cells = sorted({_cell(r) for r in rows})
    goals = len({c[2] for c in cells})
    variants = _variants(rows)
    by_key = _groups(rows, lambda r: (_config(r), _cell(r), r["variant"]))
    width = 0.8 / max(1, len(variants))
    written = []
    for name, outcomes, ylabel, panel in FIGURE5:
        panel_width = max(3.5, 0.3 * len(cells) * (len(variants) + 1))
        figure, axes = plt.subplots(1, max(1, len(configs)), figsize=(1 + panel_width * max(1, len(configs)), 4.2),
                                    squeeze=False, sharey=True)
        for axis, config in zip(axes[0], configs):
            for k, variant in enumerate(variants):
                values = [share(by_key.get((config, cell, variant), []), outcomes) for cell in cells]
                present = [bool(by_key.get((config, cell, variant))) for cell in cells]
                xs = [i + (k - (len(variants) - 1) / 2) * width for i in range(len(cells))]
                shown = [(x, v) for x, v, p in zip(xs, values, present) if p]
                axis.bar([x for x, _ in shown], [v for _, v in shown], width, label=variant)
                for x, v in shown:
                    if v == 0:  # a run with no success, told apart from a cell not run
                        axis.text(x, 1, "0", ha="center", va="bottom", fontsize=7)
            axis.set_xticks(range(len(cells)), [_cell_label(c, goals) for c in cells], fontsize=8)
            axis.set_ylim(0, 105)
            axis.set_title(f"{panel}: {_config_label(config, varying)}", fontsize=10)
            axis.grid(axis="y", alpha=0.3)
        axes[0][0].set_ylabel(ylabel)
        figure.legend(*axes[0][0].get_legend_handles_labels(), loc="lower center", ncol=len(variants), fontsize=8)
        figure.suptitle(title, fontsize=10)
        figure.tight_layout(rect=(0, 0.07, 1, 1))
        written.append(_save(figure, outdir / name))
        plt.close(figure)
    return written


def figure6(rows: list[dict], outdir: Path, title: str) -> Path:
    plt = _pyplot()
    series = _groups(rows, lambda r: (r["variant"], _config(r), int(r["robots"]), r["goal"]))
    configs = sorted({_config(r) for r in rows})
    varying = _varying(configs)
    robot_counts = len({key[2] for key in series})
    figure, axis = plt.subplots(figsize=(6.4, 4.2))
    for (variant, config, robots, goal), members in sorted(series.items()):
        by_gs = _groups(members, lambda r: int(r["gs"]))
        sizes = sorted(by_gs)
        label = " ".join([variant, _config_label(config, varying)] + ([f"A={robots}"] if robot_counts > 1 else []))
        axis.plot(sizes, [share(by_gs[gs], ("solved",)) for gs in sizes], "o-", label=label)
    axis.set(xlabel="grid size GS", ylabel="coverage (% solved)", ylim=(0, 105), title=title)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    path = _save(figure, outdir / FIGURE6)
    plt.close(figure)
    return path


def summary_table(rows: list[dict]) -> str:
    """Per cell, variant and config: jobs, solved, translation and search failures, other, median times."""
    lines = ["| GS | A | goal | variant | planner | search | via | packs | jobs | solved | no plan | "
             "translate failed | search failed | error | median ground s | median search s | median peak MB |",
             "|---:|---:|---|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    groups = _groups(rows, lambda r: (_cell(r), VARIANT_ORDER.index(r["variant"]) if r["variant"] in VARIANT_ORDER
                                      else 9, r["variant"], _config(r)))
    for (cell, _, variant, config), members in sorted(groups.items()):
        count = {o: sum(r["outcome"] == o for r in members) for o in
                 ("solved", "no_plan", "translate_failed", "error")}
        search_failed = sum(r["outcome"] in SEARCH_FAILURES for r in members)
        lines.append(f"| {cell[0]} | {cell[1]} | {cell[2]} | {variant} | " + " | ".join(config) +
                     f" | {len(members)} | {count['solved']} | {count['no_plan']} | {count['translate_failed']} | "
                     f"{search_failed} | {count['error']} | {_median(members, 'ground_seconds')} | "
                     f"{_median(members, 'search_seconds')} | {_median(members, 'peak_mb')} |")
    return "\n".join(lines) + "\n"


def _median(rows: list[dict], column: str) -> str:
    values = sorted(float(r[column]) for r in rows if r.get(column) not in ("", None))
    if not values:
        return ""
    middle = len(values) // 2
    value = values[middle] if len(values) % 2 else (values[middle - 1] + values[middle]) / 2
    return f"{value:.2f}" if value < 100 else f"{value:.0f}"


def write_figures(rows: list[dict], outdir: Path, title: str) -> list[Path]:
    """All four PNG files and ``summary.md``, also when ``rows`` is empty (an empty figure says so)."""
    written = figure5(rows, outdir, title) + [figure6(rows, outdir, title)]
    with open_atomic(outdir / "summary.md") as handle:
        handle.write(summary_table(rows))
    return written + [outdir / "summary.md"]
