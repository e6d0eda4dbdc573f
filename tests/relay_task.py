"""The relay: a placement that grips a second robot waiting in transit behind the rider, so no plan delivers
robots one at a time and only Fast Downward solves it. Shared by tests/test_assembly.py, tests/test_portfolio.py
and benchmarks/portfolio.py (kept free of heavy imports for the benchmark)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

RELAY = """\
name: brace
description: A rider with another robot right behind it steps forward and down, bracing on it.
employable: [x, y]
displacement: "+4u -1w"
axis: "+u"
supported: "0..3u -1w"
occupied: "-1u"
free: "4..7u"
becomes: structure
"""
RELAY_PROBLEM = """\
grid: [16, 3, 3]
robots: 3
apertures: [{at: [0, 1, 1], axis: x}]
structure: [{at: [4, 1, 0], axis: x}]
goal:
  robots: [{at: [8, 1, 0], axis: x}]
"""


def relay(directory: Path) -> tuple[Path, Path]:
    """The relay problem and its pack (brace, insert, traverse) written into ``directory``."""
    pack = directory / "relay"
    pack.mkdir(parents=True, exist_ok=True)
    (pack / "brace.yaml").write_text(RELAY)
    for name in ("insert", "traverse"):
        (pack / f"{name}.yaml").write_text((ROOT / "inchworm" / "actions" / "paper" / f"{name}.yaml").read_text())
    problem = directory / "relay.yaml"
    problem.write_text(RELAY_PROBLEM)
    return problem, pack
