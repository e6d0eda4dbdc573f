"""Voxelising 100,000-face meshes into a GS=60 grid: inchworm's vectorised rule against trimesh's
own ``contains`` over every lattice point, side by side in the same run.

Meshes (lattice units, inside a 60^3 grid): a torus of exactly 100,000 faces, and a
"boulder", a UV sphere of about 100,000 faces with seeded radial bumps. Ours runs several
times (median; the shell and inside tests separately); the baseline runs once, as
``mesh.contains`` in batches of 2,000 points over all 216,000 lattice points (trimesh with
rtree, no embree), or on ``--baseline-points`` seeded random lattice points with its time
scaled to the grid; its inside points are compared with ours point for point. Writes
benchmarks/results/voxelise.csv and the table into docs/model.md.

    python benchmarks/voxelise.py [--repeats 5] [--baseline-points N] [--no-doc]

The figures in docs/model.md were taken with ``--baseline-points 3000``: over all points the
baseline takes most of an hour per mesh here (and gigabytes of memory).
"""

from __future__ import annotations

import argparse
import csv
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import trimesh

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
DOC = ROOT / "docs" / "model.md"
BEGIN, END = "<!-- voxelise:begin -->", "<!-- voxelise:end -->"
GS = 60
BATCH = 2_000
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from inchworm.model.terrain import shell, solid  # noqa: E402
from machine import describe  # noqa: E402


def torus() -> trimesh.Trimesh:
    mesh = trimesh.creation.torus(major_radius=20, minor_radius=8, major_sections=500, minor_sections=100)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(0.4, [1, 1, 0]))
    mesh.apply_translation([30.2, 29.7, 30.1])
    return mesh


def boulder() -> trimesh.Trimesh:
    mesh = trimesh.creation.uv_sphere(radius=1.0, count=[159, 159])
    rng = np.random.default_rng(60)
    directions = mesh.vertices / np.linalg.norm(mesh.vertices, axis=1)[:, None]
    bumps = sum(a * np.sin(directions @ rng.normal(size=3) * f + rng.uniform(0, 6.3))
                for a, f in ((0.08, 3), (0.04, 7), (0.02, 15)))
    mesh.vertices = directions * (24 * (1 + bumps))[:, None] * [1.0, 0.8, 0.6] + [30.1, 29.8, 26.3]
    return mesh


MESHES = {"torus": torus, "boulder": boulder}


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def ours(mesh: trimesh.Trimesh, repeats: int) -> dict:
    triangles = mesh.triangles
    size = (GS, GS, GS)
    shells, solids, totals = [], [], []
    for _ in range(repeats):
        started = time.perf_counter()
        near = shell(triangles, size)
        middle = time.perf_counter()
        inside = solid(triangles, size)
        blocked = near | inside
        done = time.perf_counter()
        shells.append(middle - started)
        solids.append(done - middle)
        totals.append(done - started)
    return {"seconds": statistics.median(totals), "shell_seconds": statistics.median(shells),
            "inside_seconds": statistics.median(solids), "inside": inside, "cells": int(blocked.sum())}


def baseline(mesh: trimesh.Trimesh, points: np.ndarray) -> tuple[float, np.ndarray]:
    started = time.perf_counter()
    inside = np.concatenate([mesh.contains(points[i:i + BATCH]) for i in range(0, len(points), BATCH)])
    return time.perf_counter() - started, inside


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--baseline-points", type=int, default=None,
                        help="time the baseline on this many seeded random lattice points and scale up (default: all)")
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()

    lattice = np.argwhere(np.ones((GS, GS, GS), dtype=bool))
    meshes = {name: make() for name, make in MESHES.items()}
    assert all(m.is_watertight for m in meshes.values())
    mine_all = {name: ours(mesh, args.repeats) for name, mesh in meshes.items()}
    mine_peak = peak_mb()  # before any baseline ran
    rows = []
    for name, mesh in meshes.items():
        mine = mine_all[name]
        if args.baseline_points:
            chosen = np.random.default_rng(1).choice(len(lattice), args.baseline_points, replace=False)
        else:
            chosen = np.arange(len(lattice))
        seconds, inside = baseline(mesh, lattice[chosen].astype(float))
        scaled = seconds * len(lattice) / len(chosen)
        ours_inside = mine["inside"].reshape(-1)[chosen]
        rows.append({
            "mesh": name, "faces": len(mesh.faces), "grid": GS, "lattice_points": len(lattice),
            "ours_seconds": round(mine["seconds"], 3), "ours_shell_seconds": round(mine["shell_seconds"], 3),
            "ours_inside_seconds": round(mine["inside_seconds"], 3), "ours_peak_mb": round(mine_peak),
            "obstacle_cells": mine["cells"], "inside_points": int(mine["inside"].sum()),
            "baseline_points": len(chosen), "baseline_seconds": round(scaled, 1),
            "baseline_measured": "all points" if len(chosen) == len(lattice) else f"{len(chosen)} points, scaled",
            "baseline_peak_mb": round(peak_mb()),
            "speedup": round(scaled / mine["seconds"], 1),
            "inside_agreement": f"{int(np.sum(ours_inside == inside))}/{len(chosen)}",
        })
        print(rows[-1], flush=True)

    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / "voxelise.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    table = [
        f"Measured by `python benchmarks/voxelise.py` on a shared 2-core machine (other jobs were running: "
        f"treat the times as upper bounds) — {describe()}, trimesh {trimesh.__version__}. "
        f"Ours: median of {args.repeats} runs; baseline: trimesh's `contains` once, in batches of {BATCH:,} points.",
        "",
        "| mesh | faces | GS | ours (s) | shell / inside (s) | obstacle cells | trimesh `contains` (s) | ratio | inside points agree | peak MB: ours / after the baseline |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        table.append(f"| {r['mesh']} | {r['faces']:,} | {r['grid']} | {r['ours_seconds']} | {r['ours_shell_seconds']} / "
                     f"{r['ours_inside_seconds']} | {r['obstacle_cells']:,} | {r['baseline_seconds']} "
                     f"({r['baseline_measured']}) | {r['speedup']}x | {r['inside_agreement']} | "
                     f"{r['ours_peak_mb']} / {r['baseline_peak_mb']} |")
    text = "\n".join(table)
    print(text)
    if not args.no_doc:
        doc = DOC.read_text(encoding="utf-8")
        head, rest = doc.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        DOC.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}", encoding="utf-8")
        print(f"wrote {DOC}")
    print(f"wrote {RESULTS / 'voxelise.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
