"""The schedule file (``schedule.json``, docs/schedules.md): written, read and checked against the simulator.

``to_json``/``dumps`` write what ``simulator/schedule.py`` builds; ``read_schedule`` reads a
file back into simulator steps, refusing bad input in one located line; ``validate_schedule``
checks its time steps and the robots and cells it names.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Protocol

from inchworm.dsl.jsonfile import locate, parse_json
from inchworm.dsl.source import read_text
from inchworm.errors import InputError, Position
from inchworm.model.geometry import Cell
from inchworm.model.problem import Problem
from inchworm.model.state import Step
from inchworm.simulator.schedule import FORMAT, Schedule, ScheduleCheck, Scheduled, build_schedule


def _cells(cells: tuple[Cell, ...]) -> list[list[int]]:
    return [list(c) for c in cells]


def _entry_json(entry: Scheduled) -> dict:
    return {"step": entry.step, "robot": entry.robot, "action": entry.action,
            "before": _cells(entry.before), "after": _cells(entry.after), "structure": entry.structure}


def to_json(schedule: Schedule) -> dict:
    """The schedule as the JSON object documented in docs/schedules.md."""
    makespan = schedule.makespan
    return {
        "format": FORMAT,
        "problem": schedule.problem,
        "variant": schedule.variant,
        **schedule.summary(),
        "time_steps": [{"time": time, "actions": [_entry_json(e) for e in actions]}
                       for time, actions in enumerate(schedule.time_steps, 1)],
        "timelines": {
            line.robot: {"busy": line.busy, "first": line.first, "last": line.last,
                         "utilisation": round(line.busy / makespan, 4),
                         "actions": [{"time": e.time, "step": e.step, "action": e.action} for e in line.entries]}
            for line in schedule.timelines()
        },
    }


def dumps(schedule: Schedule) -> str:
    """The JSON text: indented, one action per line, so diffs and error positions stay readable."""
    data = to_json(schedule)
    one = lambda value: json.dumps(value, separators=(", ", ": "))  # noqa: E731
    lines = ["{"]
    for key in [k for k in data if k not in ("time_steps", "timelines")]:
        lines.append(f"  {one(key)}: {one(data[key])},")
    lines.append('  "time_steps": [')
    for n, time_step in enumerate(data["time_steps"]):
        lines.append(f'    {{"time": {time_step["time"]}, "actions": [')
        actions = [f"      {one(a)}" for a in time_step["actions"]]
        lines.append(",\n".join(actions))
        lines.append("    ]}" + ("," if n + 1 < len(data["time_steps"]) else ""))
    lines.append("  ],")
    lines.append('  "timelines": {')
    robots = [f"    {one(robot)}: {one(line)}" for robot, line in data["timelines"].items()]
    lines.append(",\n".join(robots))
    lines.append("  }")
    lines.append("}")
    return "\n".join(line for line in lines if line) + "\n"


def from_json(data: dict) -> Schedule:
    """The schedule a ``to_json`` object describes (its derived figures are recomputed)."""
    time_steps = tuple(
        tuple(Scheduled(a["step"], item["time"], a["action"], a["robot"], tuple(map(tuple, a["before"])),
                        tuple(map(tuple, a["after"])), a["structure"]) for a in item["actions"])
        for item in data["time_steps"])
    return Schedule(data["problem"], data["variant"], time_steps)


CSV_FIELDS = ("time", "step", "robot", "action", "name", "before", "after", "structure")


def to_csv(schedule: Schedule) -> str:
    """One row per step, in time order; cells as ``x y z`` joined by ``;``, connector 1 first."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_FIELDS)
    cells = lambda cs: ";".join(" ".join(map(str, c)) for c in cs)  # noqa: E731
    for e in schedule.entries():
        writer.writerow([e.time, e.step, e.robot, e.action, e.name, cells(e.before), cells(e.after),
                         str(e.structure).lower()])
    return buffer.getvalue()


def is_schedule_file(path: Path | str) -> bool:
    """A schedule is JSON (its first character ``{``); a plan file starts with ``(`` or ``;``."""
    try:
        with open(path, encoding="utf-8") as handle:
            head = handle.read(4096).lstrip()
    except (OSError, UnicodeDecodeError):
        return False
    return head.startswith("{")


class StepReader(Protocol):
    """Anything that reads one ground action of a plan into a simulator step (``PlanReader``)."""

    def step(self, line: str, where: Position) -> Step: ...


@dataclass(frozen=True)
class ScheduleFile:
    """A schedule read from a file: its steps per time step and what the file says of each."""

    path: str
    layers: tuple[tuple[Step, ...], ...]
    numbers: tuple[tuple[int, ...], ...]
    claims: tuple[tuple[dict, ...], ...]  # the file's robot/before/after/structure per step
    data: dict


def read_schedule(path: Path | str, reader: StepReader, variant: str | None = None) -> ScheduleFile:
    """Read a schedule file's time steps into simulator steps; bad input raises ``InputError``.

    ``variant``: the one the reader reads, refused when the file says it was made for another.
    """
    path = str(path)
    text = read_text(path, "schedule")
    data = parse_json(text, path)

    def fail(keys: Sequence[str | int], message: str) -> InputError:
        return InputError(locate(text, path, keys), message)

    if not isinstance(data, dict) or not isinstance(data.get("time_steps"), list):
        raise fail([], "a schedule is a JSON object with a list 'time_steps' (see docs/schedules.md)")
    if data.get("format", FORMAT) != FORMAT:
        raise fail(["format"], f"unknown schedule format '{data['format']}' (expected '{FORMAT}')")
    if variant is not None and data.get("variant", variant) != variant:
        raise fail(["variant"], f"the schedule is for variant '{data['variant']}', not {variant}: "
                                f"pass --variant {data['variant']}")
    layers, numbers, claims = [], [], []
    count = 0
    for t, item in enumerate(data["time_steps"]):
        where = ["time_steps", t]
        if not isinstance(item, dict) or not isinstance(item.get("actions"), list):
            raise fail(where, "a time step is an object with a list 'actions'")
        if item.get("time", t + 1) != t + 1:
            raise fail(where + ["time"], f"time steps are numbered 1, 2, ...: expected {t + 1}")
        steps, step_numbers, step_claims = [], [], []
        for k, action in enumerate(item["actions"]):
            spot = where + ["actions", k]
            if not isinstance(action, dict) or not isinstance(action.get("action"), str):
                raise fail(spot, "an action is an object with the ground action as text in 'action'")
            try:
                steps.append(reader.step(action["action"], Position(path, 1, 1)))
            except InputError as error:
                raise fail(spot + ["action"], error.message) from None
            count += 1
            number = action.get("step", count)
            if isinstance(number, bool) or not isinstance(number, int) or number < 1:
                raise fail(spot + ["step"], "'step' must be a plan step number (1, 2, ...)")
            step_numbers.append(number)
            step_claims.append({k: action[k] for k in ("robot", "before", "after", "structure") if k in action})
        layers.append(tuple(steps))
        numbers.append(tuple(step_numbers))
        claims.append(tuple(step_claims))
    flat = [n for layer in numbers for n in layer]
    if sorted(flat) != list(range(1, len(flat) + 1)):
        raise fail(["time_steps"], "the 'step' numbers must be 1 to the number of steps, each once")
    return ScheduleFile(path, tuple(layers), tuple(numbers), tuple(claims), data)


def claim_mismatch(schedule: Schedule, claims: Sequence[Sequence[dict]]) -> tuple[Scheduled, str] | None:
    """The first step whose robot or cells in the file differ from the simulator's, and how."""
    for actions, layer_claims in zip(schedule.time_steps, claims):
        for entry, claim in zip(actions, layer_claims):
            actual = _entry_json(entry)
            for key, value in claim.items():
                if value != actual[key]:
                    said, given = json.dumps(value), json.dumps(actual[key])
                    return entry, f"the schedule says {key} {said}, the simulator gives {given}"
    return None


def validate_schedule(problem: Problem, file: ScheduleFile, variant: str = "") -> tuple[Schedule, ScheduleCheck]:
    """Check a schedule file: its time steps (``check_schedule``), then the robots and cells it names."""
    schedule, checked = build_schedule(problem, file.layers, file.numbers, variant)
    if checked.ok:
        mismatch = claim_mismatch(schedule, file.claims)
        if mismatch is not None:
            entry, why = mismatch
            position = schedule.entries().index(entry) + 1
            checked = replace(checked, failed_time=entry.time, failed_step=position,
                              reason=f"time step {entry.time}, step {entry.step} {entry.action}: {why}")
    return schedule, checked
