"""``inchworm state PROBLEM PLAN --at K`` and ``inchworm repair PROBLEM PLAN --at K [faults]`` (docs/repair.md)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from inchworm.errors import ExitCode, PlanRejected
from inchworm.files import write_atomic
from inchworm.model.geometry import parse_cell
from inchworm.model.site import site_text
from inchworm.simulator.schedule_file import is_schedule_file
from inchworm.task import Task, load

REPAIR_FILES = ("site.yaml", "domain.pddl", "problem.pddl", "output.sas", "plan.txt", "repair.json", "schedule.json")


def _task(args: argparse.Namespace) -> Task:
    return load(args.problem, tuple(args.actions), args.variant)


def cmd_state(args: argparse.Namespace) -> int:
    task = _task(args)
    unit = "time step" if is_schedule_file(args.plan) else "step"
    target = args.output
    site = task.state_at(Path(args.plan), args.at, path=target if target not in (None, "-") else "")
    text = site_text(site, f"the site after {unit} {args.at} of {args.plan}, from {args.problem}")
    if target in (None, "-"):
        sys.stdout.write(text)
    else:
        print(f"wrote {write_atomic(Path(target), text)}: {_census(site)}")
    return ExitCode.OK


def _census(site) -> str:
    return (f"{len(site.structure)} structure, {len(site.transit)} in transit, {len(site.failed)} failed, "
            f"{site.robots} outside")


def cmd_repair(args: argparse.Namespace) -> int:
    from inchworm.planner.base import PlanOptions

    task = _task(args)
    outdir = Path(args.output)
    for stale in REPAIR_FILES:  # never leave an old repair looking like this one
        (outdir / stale).unlink(missing_ok=True)
    # Fast Downward's input stays in a temporary directory: it may be of the state after the kept steps, not the site
    options = PlanOptions(planner=args.planner, time_limit=args.time_limit, memory_limit=args.memory_limit,
                          progress=sys.stderr.isatty() and not args.quiet)
    fixed = task.repair(Path(args.plan), args.at, fail=args.fail, fail_at=args.fail_at, jam=args.jam,
                        options=options)
    site = task.at_site(fixed.site)
    checked = site.validate(fixed.steps)
    if not checked.ok:
        raise PlanRejected(checked, [s.label for s in fixed.steps], "the repaired plan")
    unit = "time step" if is_schedule_file(args.plan) else "step"
    comment = (f"the site after {unit} {args.at} of {args.plan}, from {args.problem}, with the faults of "
               f"'inchworm repair': robots failed {', '.join(fixed.failed) or 'none'}, apertures closed "
               f"{', '.join(str(j + 1) for j in fixed.jammed) or 'none'}")
    site_file = write_atomic(outdir / "site.yaml", site_text(fixed.site, comment))
    written = [site_file, *site.write_pddl(outdir)]
    written.append(write_atomic(outdir / "plan.txt", "".join(s.label + "\n" for s in fixed.steps)))
    record = {"problem": str(Path(args.problem).resolve()), "plan": str(Path(args.plan).resolve()),
              "actions": list(args.actions), "variant": args.variant, "at": fixed.at,
              "failed": list(fixed.failed), "jammed": list(fixed.jammed), "site": "site.yaml", "repaired": "plan.txt",
              "kept": fixed.kept, "replanned": fixed.replanned, "lost": list(fixed.failed),
              "seconds": round(fixed.seconds, 3), "planner": fixed.planner}
    written.append(write_atomic(outdir / "repair.json", json.dumps(record, indent=2) + "\n"))
    print(fixed.summary() + ", accepted by the simulator")
    if args.schedule:
        from inchworm.cli.schedule import write_plan_schedule

        written.append(write_plan_schedule(site, fixed.steps, outdir))
    print("wrote " + ", ".join(map(str, written)))
    return ExitCode.OK


def cell_option(text: str) -> tuple[int, int, int]:
    """``X,Y,Z``: a lattice cell on the command line."""
    cell = parse_cell(text)
    if cell is None:
        raise argparse.ArgumentTypeError(f"expected a cell X,Y,Z (three whole numbers), not {text!r}")
    return cell


def step_number(text: str) -> int:
    """``K``: a number of steps (0 is the start)."""
    if not text.strip().isdigit() or len(text) > 12:
        raise argparse.ArgumentTypeError(f"expected a step number 0, 1, 2, ..., not {text!r}")
    return int(text)
