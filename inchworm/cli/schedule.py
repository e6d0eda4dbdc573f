"""``inchworm schedule PROBLEM PLAN [-o FILE] [--csv]``, ``plan --schedule`` and ``validate SCHEDULE.json``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from inchworm.errors import ExitCode, PlanRejected
from inchworm.files import write_atomic
from inchworm.simulator.schedule import Schedule
from inchworm.simulator.schedule_file import dumps, read_schedule, to_csv, validate_schedule
from inchworm.task import Task, load


def key_value_lines(figures: dict) -> list[str]:
    """``key  value`` lines, keys padded to one width (as ``inchworm stats`` prints)."""
    width = max(len(k) for k in figures)
    return [f"{key:<{width}}  {value}" for key, value in figures.items()]


def write_schedule(schedule: Schedule, path: Path, as_csv: bool = False) -> Path:
    return write_atomic(path, to_csv(schedule) if as_csv else dumps(schedule))


def write_plan_schedule(task: Task, steps, outdir: Path) -> Path:
    """``--schedule``: the plan's schedule in OUTDIR/schedule.json, its summary printed."""
    schedule = task.schedule(steps)
    path = write_schedule(schedule, outdir / "schedule.json")
    print(summary_line(schedule))
    return path


def summary_line(schedule: Schedule) -> str:
    figures = schedule.summary()
    return (f"schedule: makespan {figures['makespan']} for {figures['plan_length']} steps "
            f"(ratio {figures['makespan_ratio']}), {figures['robots']} robots, utilisation {figures['utilisation']}")


def cmd_schedule(args: argparse.Namespace) -> int:
    task = load(args.problem, tuple(args.actions), args.variant)
    schedule = task.schedule(Path(args.plan), args.plan)
    target = args.output or ("schedule.csv" if args.csv else "schedule.json")
    if target == "-":
        sys.stdout.write(to_csv(schedule) if args.csv else dumps(schedule))
        return ExitCode.OK
    print(f"wrote {write_schedule(schedule, Path(target), args.csv)}")
    print("\n".join(key_value_lines(schedule.summary())))
    return ExitCode.OK


def validate_schedule_file(task: Task, path: str | Path) -> int:
    """``validate`` given a schedule: every interleaving of each time step valid, the goal reached."""
    file = read_schedule(path, task.reader(), task.variant.name)
    schedule, checked = validate_schedule(task.problem, file, task.variant.name)
    if not checked.ok:
        raise PlanRejected(checked.as_replay(), [], str(path))
    print(f"{path}: valid schedule, {schedule.plan_length} steps in {schedule.makespan} time steps reach the goal "
          "in every interleaving")
    print("\n".join(key_value_lines(schedule.summary())))
    return ExitCode.OK
