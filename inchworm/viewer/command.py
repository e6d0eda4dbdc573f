"""``inchworm view PROBLEM.yaml [--plan PLAN] [--html FILE] [--mesh FILE] [--png FILE] [--no-serve]``."""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
import time
from pathlib import Path

from typing import TYPE_CHECKING

from inchworm.cli.main import Task, report_rejection
from inchworm.errors import ExitCode, InputError, Position
from inchworm.files import write_atomic
from inchworm.simulator import State, initial_state, replay
from inchworm.viewer.browser import Browser, chromium

if TYPE_CHECKING:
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
    with tempfile.TemporaryDirectory(prefix="inchworm-view-") as scratch:
        file = Path(scratch) / "scene.html"
        file.write_text(page, encoding="utf-8")
        with Browser(*size) as browser:
            browser.open(file.as_uri())
            browser.evaluate(f"inchworm.ready.then(() => inchworm.seek({state!r}))")
            return browser.screenshot()


def _states(task: Task, plan: str | None) -> tuple[list[State], list[str]] | None:
    """The states the plan goes through and its step labels; None (reported) when it is rejected."""
    if plan is None:
        return [initial_state(task.problem)], []
    steps = task.reader().read(plan)
    labels = [s.label for s in steps]
    result = replay(task.problem, steps)
    if not result.ok:
        report_rejection(result, labels, str(plan))
        return None
    return list(result.states), labels


def _export(state: State, path: Path, source: str) -> None:
    """Write the robots of the final state as a mesh in lattice units."""
    from inchworm.viewer.meshes import coloured_robots

    mesh = coloured_robots([r.cells for r in state.robots if r.structure],
                           [r.cells for r in state.robots if not r.structure])
    if not len(mesh.faces):
        raise InputError(Position(source, 1, 1), "the final state holds no robot to export")
    _write(path, mesh.export(file_type=MESH_FORMATS[path.suffix.lower()]))


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _serve(server: Server, scene: Scene) -> ExitCode:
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


def view(args: argparse.Namespace) -> int:
    task = Task.load(args)
    mesh_path = _mesh_target(args.mesh)
    walked = _states(task, args.plan)
    if walked is None:
        return ExitCode.PLAN_REJECTED
    states, labels = walked
    if args.png is not None:
        chromium()
    if mesh_path is not None:
        _export(states[-1], mesh_path, args.plan or args.problem)
    files = args.html is not None or args.png is not None
    if args.no_serve and not files:
        return ExitCode.OK
    from inchworm.viewer.page import standalone
    from inchworm.viewer.scene import build_scene, draw
    from inchworm.viewer.server import start as start_server

    scene = build_scene(task.problem, states, labels)
    server = start_server()
    try:
        draw(server.vis, scene)
        if files:
            page = standalone(server.vis.static_html(), scene)
            if args.html is not None:
                _write(Path(args.html), page)
            if args.png is not None:
                _write(Path(args.png), screenshot(page))
        return ExitCode.OK if args.no_serve else _serve(server, scene)
    finally:
        server.stop()
