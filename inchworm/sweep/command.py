"""``inchworm sweep SWEEP.yaml -o DIR [--scheduler tcp://HOST:PORT] [--workers N]``."""

from __future__ import annotations

import argparse
import sys

from inchworm.errors import ExitCode

INTERRUPTED = 130  # the shell's code for a SIGINT; the results so far are complete rows


def cmd_sweep(args: argparse.Namespace) -> int:
    from inchworm.sweep.runner import run_sweep

    report = run_sweep(args.sweep, args.output, args.scheduler, args.workers, progress=not args.no_progress)
    results, *figures = report.written
    if report.interrupted:
        print(f"interrupted: {report.skipped + report.ran} of {report.total} jobs in {results}; "
              "run the same command again to resume", file=sys.stderr)
        return INTERRUPTED
    print(f"{report.sweep.name}: {report.ran} jobs run, {report.skipped} skipped (already done), "
          f"{report.total} in {results}")
    print("wrote " + ", ".join(map(str, figures)))
    return ExitCode.OK
