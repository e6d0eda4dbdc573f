"""The statics engine's speed against OpenSeesPy's on the same frames, and a 2,000-step plan checked (issue 22).

Two families of structures powered from a rail, 100 to 1,500 robots, their states built
directly:

- ``frame``: a 3D frame of 6 x 6 columns standing on the floor, 5 connectors apart, joined
  at the top of every storey by beams along x and y (96 robots a storey);
- ``wall``: rows of 40 robots along x stacked on the floor.

For each, our ``analyse`` (assembly, factorisation, contacts, joint forces) and OpenSeesPy's
(model built through its Python calls, then a linear static analysis with UmfPack or
SparseSYM; ``tests/opensees_frame.py``) run on the same ``StaticModel`` in the same process:
medians of the repeats, the ratio, and the largest relative disagreement of displacements
and joint forces (rows ``solve`` of the CSV). Then ``check_states`` over synthetic 2,000-step plans: a frame built robot
by robot in placement order, every placement preceded by moves of a rider lying on the
beams (a transit step keeps the structure and its factorisation; rows ``plan``).

    python benchmarks/statics_solve.py            # all sizes, 3 repeats
    python benchmarks/statics_solve.py --quick    # up to 500 robots, 1 repeat, one 2,000-step plan
"""

from __future__ import annotations

import argparse
import csv
import random
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

from inchworm.dsl.physics import DEFAULT_PHYSICS  # noqa: E402
from inchworm.dsl.source import parse_yaml  # noqa: E402
from inchworm.model.geometry import Cell, Pose  # noqa: E402
from inchworm.model.problem import Problem, parse_problem  # noqa: E402
from inchworm.model.state import Robot, State  # noqa: E402
from inchworm.statics.check import check_states  # noqa: E402
from inchworm.statics.frame import static_model  # noqa: E402
from inchworm.statics.solve import analyse  # noqa: E402
from machine import describe  # noqa: E402
from opensees_frame import held_nodes, interface_forces, solve_opensees  # noqa: E402

RESULTS = HERE / "results"
PHYSICS = DEFAULT_PHYSICS
TARGETS = "analysis of 1,000 robots < 1 s; a 2,000-step plan checked < 60 s; agreement with OpenSees <= 1e-6 relative"
FRAME_STOREYS = (1, 3, 5, 11, 16)  # 96, 288, 480, 1056, 1536 robots
WALL_ROWS = (3, 6, 12, 25, 38)  # 120, 240, 480, 1000, 1520 robots
SIDE = 6


def site(size: tuple[int, int, int]) -> Problem:
    text = f"grid: {list(size)}\nrobots: 0\napertures: [{{at: [0, 0, 1], axis: x}}]\ngoal: {{reach: [{size[0] - 1}, 0, 0]}}\n"
    return parse_problem(parse_yaml(text, "statics-bench.yaml"))


def frame_poses(storeys: int, side: int = SIDE) -> list[tuple[Cell, int]]:
    """Storey by storey, column by column: each robot touches the rail or a robot placed before it."""
    poses: list[tuple[Cell, int]] = []
    for level in range(storeys):
        for i in range(side):
            for j in range(side):
                poses.append(((4 + 5 * i, 5 * j, 4 * level), 2))
                if i + 1 < side:
                    poses.append(((5 + 5 * i, 5 * j, 4 * level + 3), 0))
                if j + 1 < side:
                    poses.append(((4 + 5 * i, 5 * j + 1, 4 * level + 3), 1))
    return poses


def frame_site(storeys: int, side: int = SIDE) -> Problem:
    return site((5 * side + 4, 5 * side, 4 * storeys + 2))


def wall_poses(rows: int, columns: int = 40) -> list[tuple[Cell, int]]:
    return [((4 + 4 * c, 0, r), 0) for r in range(rows) for c in range(columns)]


def state_of(poses: list[tuple[Cell, int]], riders: tuple[Robot, ...] = ()) -> State:
    placed = tuple(Robot(f"s{i}", Pose(origin, axis).cells(), True) for i, (origin, axis) in enumerate(poses, 1))
    return State(placed + riders, ())


def timed(run, repeats: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - started)
    return statistics.median(times), result


def disagreement(model, ours, theirs) -> float:
    worst = float(np.abs(ours.displacement - theirs.displacement).max() / np.abs(theirs.displacement).max())
    forces = interface_forces(theirs.joint_forces)
    floor = PHYSICS.weight * PHYSICS.pitch
    for name in ("moment", "torsion", "shear", "tension"):
        scale = max(float(np.abs(forces[name]).max()), floor)
        worst = max(worst, float(np.abs(getattr(ours, name) - forces[name]).max()) / scale)
    return worst


def solve_row(family: str, problem: Problem, poses: list[tuple[Cell, int]], repeats: int) -> dict:
    state = state_of(poses)
    model_s, model = timed(lambda: static_model(problem, state, PHYSICS), repeats)
    ours_s, ours = timed(lambda: analyse(model, PHYSICS), repeats)
    held = held_nodes(model, ours.released)
    row = {"family": family, "robots": len(poses), "nodes": model.size, "dof": 6 * int((~held).sum()),
           "contacts": int(model.resting.sum()), "released": len(ours.released), "model_s": round(model_s, 4),
           "ours_s": round(ours_s, 4)}
    for system in ("UmfPack", "SparseSYM"):
        total_s, theirs = timed(lambda: solve_opensees(model, PHYSICS, held, system), repeats)
        row[f"opensees_{system.lower()}_s"] = round(total_s, 4)
        row[f"opensees_{system.lower()}_analyse_s"] = round(theirs.analyse_seconds, 4)
        row[f"disagreement_{system.lower()}"] = f"{disagreement(model, ours, theirs):.1e}"
    row["ratio_ours_to_best_opensees"] = round(ours_s / min(row["opensees_umfpack_s"], row["opensees_sparsesym_s"]), 3)
    row["peak_utilisation"] = round(ours.peak, 4)
    return row


def plan_states(storeys: int, steps: int, seed: int) -> tuple[Problem, list[State], int]:
    """The states of a synthetic plan of ``steps`` steps building the frame: placements, each after rider moves."""
    rng = random.Random(seed)
    problem = frame_site(storeys)
    poses = frame_poses(storeys)
    placements = min(len(poses), steps)
    moves = steps - placements
    states = [state_of([])]
    for k in range(placements):
        for _ in range(moves // placements + (k < moves % placements)):
            states.append(state_of(poses[:k], (rider(rng, poses[:k]),) if k else ()))
        states.append(state_of(poses[:k + 1]))
    return problem, states, placements


def rider(rng: random.Random, poses: list[tuple[Cell, int]]) -> Robot:
    """A robot in transit lying on one of the beams placed so far (or on the first column's top)."""
    beams = [origin for origin, axis in poses if axis != 2]
    if not beams:
        x, y, z = poses[0][0]
        return Robot("r1", Pose((x, y, z + 4), 2).cells(), False)
    origin = rng.choice(beams)
    axis = next(axis for o, axis in poses if o == origin)
    return Robot("r1", Pose((origin[0], origin[1], origin[2] + 1), axis).cells(), False)


def plan_row(storeys: int, steps: int, seed: int) -> dict:
    problem, states, placements = plan_states(storeys, steps, seed)
    started = time.perf_counter()
    report = check_states(problem, states, PHYSICS)
    seconds = time.perf_counter() - started
    return {"robots": placements, "steps": len(states) - 1, "placements": placements,
            "transit_steps": len(states) - 1 - placements, "seconds": round(seconds, 2),
            "ms_per_step": round(1000 * seconds / (len(states) - 1), 2), "peak_utilisation": round(report.peak, 4)}


def write(path: Path, rows: list[dict]) -> None:
    fields = list(dict.fromkeys(key for row in rows for key in row))
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, restval="")
        writer.writeheader()
        writer.writerows(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="up to 500 robots, 1 repeat, one plan")
    parser.add_argument("--repeats", type=int, default=None, help="timed runs per solver and size (default 3)")
    parser.add_argument("--steps", type=int, default=2000, help="steps of each synthetic plan")
    parser.add_argument("--seed", type=int, default=22)
    args = parser.parse_args(argv)
    repeats = args.repeats or (1 if args.quick else 3)
    sizes = 3 if args.quick else len(FRAME_STOREYS)
    print(f"# {describe()}", flush=True)
    rows = []
    print(f"{'family':<6} {'robots':>6} {'dof':>6} {'ours s':>7} {'umfpack s':>9} {'sparsesym s':>11} "
          f"{'ratio':>6} {'disagree':>8}", flush=True)
    cases = [("frame", frame_site(s), frame_poses(s)) for s in FRAME_STOREYS[:sizes]]
    cases += [("wall", site((4 * 40 + 8, 3, r + 2)), wall_poses(r)) for r in WALL_ROWS[:sizes]]
    for family, problem, poses in cases:
        row = solve_row(family, problem, poses, repeats)
        rows.append({"kind": "solve", **row})
        print(f"{family:<6} {row['robots']:>6} {row['dof']:>6} {row['ours_s']:>7.3f} {row['opensees_umfpack_s']:>9.3f} "
              f"{row['opensees_sparsesym_s']:>11.3f} {row['ratio_ours_to_best_opensees']:>6.2f} "
              f"{max(row['disagreement_umfpack'], row['disagreement_sparsesym'], key=float):>8}", flush=True)
    for storeys in ((3,) if args.quick else (3, 11)):
        row = plan_row(storeys, args.steps, args.seed)
        rows.append({"kind": "plan", "family": "frame", **row})
        print(f"plan: {row['steps']} steps ({row['placements']} placements, {row['transit_steps']} transit) checked "
              f"in {row['seconds']:.1f} s ({row['ms_per_step']:.1f} ms a step), peak {row['peak_utilisation']:.2f}",
              flush=True)
    output = RESULTS / ("statics_solve-quick.csv" if args.quick else "statics_solve.csv")
    write(output, rows)
    print(f"targets: {TARGETS}")
    print(f"wrote {output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
