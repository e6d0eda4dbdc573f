"""``inchworm sweep SWEEP.yaml -o DIR [--scheduler tcp://HOST:PORT] [--workers N]``."""

from __future__ import annotations

import argparse
import sys

from inchworm.errors import ExitCode, InputError, Position


def cmd_sweep(args: argparse.Namespace) -> int:
    from inchworm.sweep.runner import run_sweep

    if args.workers < 1:
        raise InputError(Position("--workers", 1, 1), f"the local cluster needs at least 1 worker, not {args.workers}")
    report = run_sweep(args.sweep, args.output, args.scheduler, args.workers, progress=not args.no_progress)
    results, *figures = report.written
    if report.interrupted:
        print(f"interrupted: {report.skipped + report.ran} of {report.total} jobs in {results}; "
              "run the same command again to resume", file=sys.stderr)
        return ExitCode.INTERRUPTED
    print(f"{report.sweep.name}: {report.ran} job{'s' * (report.ran != 1)} run, "
          f"{report.skipped} skipped (already done), {report.total} in {results}")
    print("wrote " + ", ".join(map(str, figures)))
    return ExitCode.OK
