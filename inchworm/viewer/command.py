"""``inchworm view PROBLEM.yaml [--plan PLAN] [--statics] [--html FILE] [--mesh FILE] [--png FILE] [--no-serve]``."""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path

from typing import TYPE_CHECKING

from inchworm.errors import ExitCode, InputError, PlanRejected, Position
from inchworm.files import scratch_directory, write_atomic
from inchworm.simulator import State, initial_state, replay
from inchworm.simulator.schedule import Schedule, build_schedule, time_step_states
from inchworm.simulator.schedule_file import is_schedule_file, read_schedule, validate_schedule
from inchworm.viewer.browser import Browser, chromium

if TYPE_CHECKING:
    from meshcat import Visualizer

    from inchworm.model.problem import Problem
    from inchworm.task import PlanLike, Task
    from inchworm.viewer.scene import Scene
    from inchworm.viewer.server import Server

PNG_SIZE = (1280, 800)
MESH_FORMATS = {".glb": "glb", ".stl": "stl", ".obj": "obj"}  # suffix: trimesh file type


def _mesh_target(name: str | None) -> Path | None:
    if name is None:
        return None
    path = Path(name)
    if path.suffix.lower() not in MESH_FORMATS:
        formats = ", ".join(MESH_FORMATS)
        raise InputError(Position(name, 1, 1), f"unknown mesh format '{path.suffix}': the file name must end in {formats}")
    return path


def _write(path: Path, content: str | bytes) -> None:
    try:
        write_atomic(path, content)
    except OSError as error:
        raise InputError(Position(str(path), 1, 1), f"cannot write: {error.strerror or error}") from None
    print(f"wrote {path}")


def screenshot(page: str, state: int | str = "end", size: tuple[int, int] = PNG_SIZE) -> bytes:
    """A PNG of the standalone ``page`` at ``state``, taken by headless Chromium."""
    with scratch_directory("view") as scratch:
        file = Path(scratch) / "scene.html"
        file.write_text(page, encoding="utf-8")
        with Browser(*size) as browser:
            browser.open(file.as_uri())
            browser.evaluate(f"inchworm.ready.then(() => inchworm.seek({state!r}))")
            return browser.screenshot()


def _states(task: Task, plan: PlanLike | None, name: str = "the plan") -> tuple[list[State], list[str], str]:
    """The states the plan (or schedule) goes through, a label per step, and what a step is; raises PlanRejected."""
    if plan is None:
        return [initial_state(task.problem)], [], "step"
    if isinstance(plan, Schedule) or isinstance(plan, (str, Path)) and is_schedule_file(plan):
        return _schedule_states(task, plan)
    steps = task.steps(plan)
    labels = [s.label for s in steps]
    result = replay(task.problem, steps)
    if not result.ok:
        raise PlanRejected(result, labels, name)
    return list(result.states), labels, "step"


def _schedule_states(task: Task, source: Schedule | str | Path) -> tuple[list[State], list[str], str]:
    """One state per time step of a schedule (or a schedule file), checked as ``validate`` checks it."""
    if isinstance(source, Schedule):
        layers = [task.steps([e.action for e in actions]) for actions in source.time_steps]
        numbers = [[e.step for e in actions] for actions in source.time_steps]
        schedule, checked = build_schedule(task.problem, layers, numbers, task.variant.name)
    else:
        file = read_schedule(source, task.reader(), task.variant.name)
        schedule, checked = validate_schedule(task.problem, file, task.variant.name)
    if not checked.ok:
        raise PlanRejected(checked.as_replay(), [], "the schedule" if isinstance(source, Schedule) else str(source))
    labels = []
    for actions in schedule.time_steps:
        moves = [f"{e.robot} {e.name}" for e in actions]
        shown = ", ".join(moves[:4]) + (f" +{len(moves) - 4} more" if len(moves) > 4 else "")
        labels.append(f"(makespan {schedule.makespan})  {len(moves)} action{'s' * (len(moves) > 1)}: {shown}")
    return time_step_states(schedule, checked), labels, "time step"


def _export(problem: Problem, state: State, path: Path, source: str) -> None:
    """Write the robots of the final state, the failed ones, and the problem's terrain meshes, as one mesh in lattice
    units."""
    import trimesh

    from inchworm.viewer.meshes import coloured_robots, coloured_surfaces

    robots = coloured_robots([r.cells for r in state.robots if r.structure],
                             [r.cells for r in state.robots if not r.structure], [r.cells for r in problem.failed])
    parts = [m for m in [robots, *coloured_surfaces(problem.terrain.surfaces)] if len(m.faces)]
    if not parts:
        raise InputError(Position(source, 1, 1), "the final state holds no robot (and the problem no mesh) to export")
    mesh = trimesh.util.concatenate(parts)
    _write(path, mesh.export(file_type=MESH_FORMATS[path.suffix.lower()]))


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def serve(server: Server, scene: Scene) -> ExitCode:
    """Keep the server up until Ctrl-C (or SIGTERM)."""
    print(f"meshcat is showing {scene.name} at {server.web_url}")
    print("press Ctrl-C to stop the server", flush=True)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        while server.alive():
            time.sleep(0.25)
    except KeyboardInterrupt:
        print("stopped")
        return ExitCode.OK
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"the meshcat server stopped: {server.output[-1] if server.output else 'no output'}", file=sys.stderr)
    return ExitCode.INTERNAL


def _present(task: Task, states: list[State], labels: list[str], html: str | Path | None,
             png: str | Path | None, unit: str = "step", statics: bool = False) -> tuple[Server, Scene]:
    """Start meshcat's server, draw the scene (the structure coloured by utilisation with ``statics``), and write
    the page or its screenshot when asked."""
    from inchworm.viewer.scene import build_scene
    from inchworm.viewer.statics import analyse_states

    analysed = analyse_states(task.problem, states, task.physics) if statics else None
    scene = build_scene(task.problem, states, labels, unit, analysed)
    return present(scene, html, png), scene


def present(scene: Scene, html: str | Path | None, png: str | Path | None,
            paint: Callable[[Visualizer, Scene], None] | None = None, server: Server | None = None,
            png_state: int | str = "end") -> Server:
    """``paint`` the scene (``scene.draw`` by default) on ``server`` (or a new meshcat server); write the page,
    or the PNG of state ``png_state``."""
    from inchworm.viewer.page import standalone
    from inchworm.viewer.scene import draw
    from inchworm.viewer.server import start as start_server

    server = server or start_server()
    try:
        (paint or draw)(server.vis, scene)
        if html is not None or png is not None:
            page = standalone(server.vis.static_html(), scene)
            if html is not None:
                _write(Path(html), page)
            if png is not None:
                _write(Path(png), screenshot(page, png_state))
    except BaseException:
        server.stop()
        raise
    return server


def show(task: Task, plan: PlanLike | None = None, html: str | Path | None = None,
         png: str | Path | None = None, statics: bool = False) -> Server:
    """The API's view: a live meshcat viewer of the task and the plan's states (or a schedule's time steps),
    with ``statics`` the structure coloured by connector utilisation.

    Returns the running ``Server`` (in Jupyter it displays the viewer inline); ``.stop()`` it when done.
    """
    if png is not None:
        chromium()
    states, labels, unit = _states(task, plan)
    return _present(task, states, labels, html, png, unit, statics)[0]


def view(task: Task, plan: str | None = None, html: str | None = None, mesh: str | None = None,
         png: str | None = None, no_serve: bool = False, statics: bool = False) -> int:
    """The ``view`` command: files first, then the live server until Ctrl-C (unless ``no_serve``)."""
    mesh_path = _mesh_target(mesh)
    states, labels, unit = _states(task, Path(plan) if plan else None, str(plan))
    if png is not None:
        chromium()
    if mesh_path is not None:
        _export(task.problem, states[-1], mesh_path, plan or task.problem.path)
    if no_serve and html is None and png is None:
        return ExitCode.OK
    server, scene = _present(task, states, labels, html, png, unit, statics)
    try:
        return ExitCode.OK if no_serve else serve(server, scene)
    finally:
        server.stop()
