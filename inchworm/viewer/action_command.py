"""``inchworm actions view NAME [--actions PACK...] [--html FILE | --png FILE] [--frame K] [--no-serve]``."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

from inchworm.errors import ExitCode

if TYPE_CHECKING:
    from inchworm.viewer.action_scene import ActionScene


def action_scene(packs: tuple[str, ...], name: str, frame: int | None = None) -> ActionScene:
    """The scene of action ``name`` of ``packs``: all its frames, or the ``frame``-th (1-based)."""
    from inchworm.dsl.packs import load_actions
    from inchworm.viewer.action_scene import action_frames, build_action_scene, select_frame

    spec, schemas = action_frames(load_actions(packs), name)
    return build_action_scene(spec, schemas, select_frame(spec, schemas, frame))


def view_action(packs: tuple[str, ...], name: str, html: str | None = None, png: str | None = None,
                frame: int | None = None, no_serve: bool = False) -> int:
    """The command: the page or PNG (of the state before the action) first, then the live server until Ctrl-C
    (unless ``no_serve``).

    meshcat's server boots in its own process while this one builds the scene.
    """
    from inchworm.viewer.browser import chromium
    from inchworm.viewer.server import start as start_server

    if png is not None:
        chromium()
    if no_serve and html is None and png is None:
        action_scene(packs, name, frame)
        return ExitCode.OK
    with ThreadPoolExecutor(max_workers=1) as pool:
        booting = pool.submit(start_server)
        try:
            action = action_scene(packs, name, frame)
        except BaseException:
            booting.result().stop()
            raise
        server = booting.result()
    from inchworm.viewer.action_scene import draw_action
    from inchworm.viewer.command import present, serve

    present(action.scene, Path(html) if html else None, Path(png) if png else None,
            lambda vis, _: draw_action(vis, action), server, png_state=0)
    try:
        return ExitCode.OK if no_serve else serve(server, action.scene)
    finally:
        server.stop()
