"""Run a sweep on Dask: a local cluster of one-thread worker processes, or the scheduler at an address.

Results are written from the client as they arrive, one complete row each; jobs whose id is
already in ``DIR/results.csv`` are skipped, so rerunning the command resumes the sweep.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from inchworm.errors import InputError, Position
from inchworm.files import write_atomic
from inchworm.sweep.instances import instances, write_instances
from inchworm.sweep.jobs import Job, jobs
from inchworm.sweep.plots import write_figures
from inchworm.sweep.results import append_row, finished, make_row, plan_path, read_rows, start
from inchworm.sweep.spec import Sweep, load_sweep
from inchworm.sweep.worker import run_job

CONNECT_TIMEOUT = "20s"


@dataclass(frozen=True)
class SweepReport:
    """What a sweep run did: jobs in all, skipped as done, run now, and the files written."""

    sweep: Sweep
    total: int  # jobs in the sweep
    skipped: int  # already in results.csv
    ran: int  # finished in this run
    interrupted: bool
    written: tuple[Path, ...]  # results.csv, figures, summary


@contextmanager
def dask_client(scheduler: str | None, workers: int) -> Iterator:
    """A client on the scheduler at ``scheduler``, or on a local cluster of ``workers`` processes."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as error:
            raise InputError(Position("--scheduler", 1, 1),
                             f"cannot reach the Dask scheduler at {scheduler}: {error}") from None
        with client:
            yield client
        return
    # memory_limit=0: the per-job limit is the child's rlimit; Dask's nanny only sees the worker itself
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, memory_limit=0, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="job", file=sys.stderr, disable=not enabled, dynamic_ncols=True)


def _record(outdir: Path, results: Path, job: Job, result: dict) -> str:
    if result.get("plan"):
        write_atomic(plan_path(outdir, job.id), result["plan"])
    append_row(results, make_row(job, result))
    return result["outcome"]


def _run(client, todo: list[Job], outdir: Path, results: Path, progress: bool) -> int:
    """Submit every job; record each as it finishes. Returns how many were recorded."""
    from distributed import as_completed

    futures = {client.submit(run_job, job, key=f"inchworm-{job.id}", pure=False): job for job in todo}
    solved = recorded = 0
    with _progress(len(todo), progress) as bar:
        try:
            for future in as_completed(futures):
                job = futures[future]
                try:
                    result = future.result()
                except Exception as error:  # a worker lost beyond Dask's retries: recorded, the sweep goes on
                    result = {"outcome": "error", "phase": "", "reason": f"Dask: {type(error).__name__}: {error}"}
                solved += _record(outdir, results, job, result) == "solved"
                recorded += 1
                bar.update(1)
                bar.set_postfix(solved=solved, refresh=False)
        finally:
            client.cancel(list(futures), force=True)
    return recorded


def run_sweep(path: Path | str, outdir: Path | str, scheduler: str | None = None, workers: int = 1,
              progress: bool = True) -> SweepReport:
    """Run (or resume) the sweep in ``path``; write instances, results, figures and summary in ``outdir``."""
    sweep = load_sweep(path)
    outdir = Path(outdir)
    items = instances(sweep)
    everything = jobs(sweep, items)
    ids = {job.id for job in everything}
    results = outdir / "results.csv"
    done = finished(results) & ids
    todo = [job for job in everything if job.id not in done]
    where = scheduler or f"a local cluster of {workers} worker{'s' * (workers != 1)}"
    print(f"{sweep.name}: {len(everything)} job{'s' * (len(everything) != 1)}, "
          f"{len(everything) - len(todo)} already in {results}, "
          f"{len(todo)} to run on {where}", file=sys.stderr, flush=True)
    ran, interrupted = 0, False
    if todo:
        try:
            with dask_client(scheduler, workers) as client:  # connected before anything is written
                write_instances(items, outdir)
                start(results)
                ran = _run(client, todo, outdir, results, progress)
        except KeyboardInterrupt:
            interrupted = True
            ran = len(finished(results) & ids) - len(done)
    write_instances(items, outdir)
    start(results)
    rows = [r for r in read_rows(results) if r["id"] in ids]
    written = write_figures(rows, outdir, f"{sweep.name} ({len(rows)} of {len(everything)} jobs)")
    return SweepReport(sweep, len(everything), len(everything) - len(todo), ran, interrupted,
                       (results, *written))
