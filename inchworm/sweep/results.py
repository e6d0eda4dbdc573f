"""``DIR/results.csv``: one complete row per finished job, appended as results arrive.

Each row goes out in one ``write`` on an ``O_APPEND`` descriptor and is synced, so an
interrupted sweep leaves whole rows; a torn last line (a crash mid-write) is cut on the next run.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from inchworm.errors import InputError, Position
from inchworm.sweep.jobs import Job

OUTCOMES = ("solved", "no_plan", "translate_failed", "search_time_limit", "search_memory_limit", "error")
JOB_COLUMNS = ("id", "instance", "gs", "robots", "goal", "variant", "planner", "search", "via", "packs",
               "time_limit", "memory_limit")
RESULT_COLUMNS = ("outcome", "phase", "reason", "ground_seconds", "search_seconds", "total_seconds", "peak_mb",
                  "plan_length", "operators", "variables", "worker")
COLUMNS = JOB_COLUMNS + RESULT_COLUMNS


def make_row(job: Job, result: dict) -> dict:
    row = {column: getattr(job, column) for column in JOB_COLUMNS}
    row["packs"] = "+".join(job.packs)
    for column in RESULT_COLUMNS:
        value = result.get(column)
        row[column] = round(value, 3) if isinstance(value, float) else ("" if value is None else value)
    row["reason"] = " ".join(str(row["reason"]).split())
    return row


def _cut_torn_tail(path: Path) -> None:
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as handle:
            handle.truncate(data.rfind(b"\n") + 1)


def start(path: Path) -> None:
    """The file with its header, when there is none yet."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.stat().st_size == 0:
        _append(path, ",".join(COLUMNS) + "\n")


def finished(path: Path) -> set[str]:
    """The ids already recorded, after checking the header and cutting a torn last line."""
    if not path.exists() or path.stat().st_size == 0:
        return set()
    _cut_torn_tail(path)
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.reader(handle)
        header = next(reader, [])
        if tuple(header) != COLUMNS:
            raise InputError(Position(str(path), 1, 1), "these results have other columns than this version "
                             "of inchworm writes: choose another output directory")
        return {line[0] for line in reader if line}


def _append(path: Path, text: str) -> None:
    descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        os.write(descriptor, text.encode("utf-8"))
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def append_row(path: Path, row: dict) -> None:
    buffer = io.StringIO()
    csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n").writerow(row)
    _append(path, buffer.getvalue())


def read_rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def plan_path(outdir: Path, job_id: str) -> Path:
    return outdir / "plans" / (job_id.replace("/", "__") + ".txt")
