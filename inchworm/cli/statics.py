"""``validate --statics`` and ``stats --plan``: a plan's frame after every step, against the connectors' capacities."""

from __future__ import annotations

from pathlib import Path

from inchworm.errors import ExitCode, InchwormError
from inchworm.dsl.physics import CAPACITY
from inchworm.simulator import Replay
from inchworm.statics.check import StaticsReport, check_states, service_check
from inchworm.task import Task


class OverCapacity(InchwormError):
    """A valid plan whose structure would break: ``PLAN: step N (action): connector ... at 143 % of ...``."""

    exit_code = ExitCode.PLAN_REJECTED


def plan_steps(task: Task, plan: str | Path) -> list:
    """The steps of a plan file, or of a schedule's time steps in order (every state between them is checked)."""
    from inchworm.simulator.schedule_file import is_schedule_file, read_schedule

    if is_schedule_file(plan):
        return [step for layer in read_schedule(plan, task.reader(), task.variant.name).layers for step in layer]
    return task.steps(Path(plan))


def checked_statics(task: Task, plan: str | Path, replay: Replay | None = None) -> StaticsReport:
    """The statics of a valid plan (its ``replay`` when the caller has made it), raising OverCapacity at its first
    overloaded state or under the service load."""
    steps = plan_steps(task, plan)
    states = (replay if replay is not None else task.validate(steps)).states
    report = check_states(task.problem, states, task.physics)
    if not report.ok:
        raise OverCapacity(f"{plan}: {report.reason([s.label for s in steps])}")
    if task.physics.service_load > 0:
        peak, overload, where = service_check(task.problem, states[-1], task.physics)
        if peak > CAPACITY and overload is not None and where is not None:
            raise OverCapacity(f"{plan}: the finished structure under a service load of "
                               f"{task.physics.service_load:g} N at ({where[0]}, {where[1]}, {where[2]}): "
                               f"{overload.text()}")
    return report


def statics_line(report: StaticsReport) -> str:
    """``statics: peak utilisation 88 % after step 12 (connector ...)``."""
    where = "at the start" if report.peak_step == 0 else f"after step {report.peak_step}"
    worst = report.worst[report.peak_step]
    return f"statics: peak utilisation {report.peak * 100:.0f} % {where}" + (f" ({worst.text()})" if worst else "")


def statics_figures(task: Task, plan: str | Path) -> dict[str, object]:
    """What ``stats --plan`` adds: the plan's length and its peak utilisation, where and at which connector."""
    steps = plan_steps(task, plan)
    report = task.statics(steps, str(plan))
    worst = report.worst[report.peak_step]
    return {"plan_steps": len(steps), "peak_utilisation": round(report.peak, 4), "peak_step": report.peak_step,
            "peak_connector": list(worst.connector) if worst else None,
            "peak_capacity": worst.capacity if worst else None,
            "first_overloaded_step": report.failed_step}
