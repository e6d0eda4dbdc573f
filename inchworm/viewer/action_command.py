"""``inchworm actions view NAME [--actions PACK...] [--html FILE] [--png FILE] [--frame K] [--no-serve]``."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.dsl.packs import load_actions
from inchworm.dsl.spec import ActionSpec
from inchworm.errors import ExitCode, InputError, Position

if TYPE_CHECKING:
    from inchworm.model.grounding import Schema
    from inchworm.viewer.action_scene import ActionScene


def action_frames(specs: tuple[ActionSpec, ...], name: str) -> tuple[ActionSpec, tuple[Schema, ...]]:
    """The spec called ``name`` and the schema of each lifted action it compiles to (canonical variant)."""
    spec = next((s for s in specs if s.name == name), None)
    if spec is None:
        raise InputError(Position(name, 1, 1), "no such action in the packs given")
    lifted = lifted_actions(specs, VARIANTS["caco"])
    return spec, tuple(a.schema for a in lifted if a.schema.spec == name)


def select_frame(spec: ActionSpec, schemas: tuple[Schema, ...], number: int | None) -> tuple[int, ...]:
    """The 1-based numbers of the frames to show: all, or only ``number``."""
    if number is None:
        return tuple(range(1, len(schemas) + 1))
    if not 1 <= number <= len(schemas):
        raise InputError(spec.source, f"--frame {number}: action '{spec.name}' compiles to {len(schemas)} "
                                      f"frame{'s' * (len(schemas) > 1)}, numbered 1 to {len(schemas)}")
    return (number,)


def action_scene(packs: tuple[str, ...], name: str, frame: int | None = None) -> ActionScene:
    """The scene of action ``name`` of ``packs``: all its frames, or the ``frame``-th (1-based)."""
    from inchworm.viewer.action_scene import build_action_scene

    spec, schemas = action_frames(load_actions(packs), name)
    return build_action_scene(spec, schemas, select_frame(spec, schemas, frame))


def view_action(packs: tuple[str, ...], name: str, html: str | None = None, png: str | None = None,
                frame: int | None = None, no_serve: bool = False) -> int:
    """The command: the page or PNG (of the state before the action) first, then the live server until Ctrl-C
    (unless ``no_serve``).

    A bad name or frame is refused before anything heavy is imported; then meshcat's server
    boots in its own process while this one builds the scene.
    """
    from inchworm.viewer.browser import chromium

    spec, schemas = action_frames(load_actions(packs), name)
    numbers = select_frame(spec, schemas, frame)
    if png is not None:
        chromium()
    if no_serve and html is None and png is None:
        return ExitCode.OK
    from inchworm.viewer.action_scene import build_action_scene, draw_action
    from inchworm.viewer.command import present, serve
    from inchworm.viewer.server import start as start_server

    with ThreadPoolExecutor(max_workers=1) as pool:
        booting = pool.submit(start_server)
        try:
            action = build_action_scene(spec, schemas, numbers)
        except BaseException:
            booting.result().stop()
            raise
        server = booting.result()
    present(action.scene, Path(html) if html else None, Path(png) if png else None,
            lambda vis, _: draw_action(vis, action), server, png_state=0)
    try:
        return ExitCode.OK if no_serve else serve(server, action.scene)
    finally:
        server.stop()
