"""``inchworm reach``: the reach map in meshcat, live, as a standalone page or a PNG; and its counts.

The scene is the problem's world (bounds, rails, apertures, obstacles, the goal marked, as
``view`` draws them) and one small cube per reachable point: one colour for what ``--actions``
reach, a second for the points ``--compare`` packs add. It is a one-state ``Scene``, drawn,
paged and photographed by the same functions as ``view``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from inchworm.compiler.reach import ReachMap, missing_parts, pack_label, reach_map, reason
from inchworm.compiler.task import CompiledTask, compile_task
from inchworm.errors import ExitCode
from inchworm.model.problem import Problem
from inchworm.viewer import meshes, palette
from inchworm.viewer.browser import chromium
from inchworm.viewer.command import present, serve
from inchworm.viewer.palette import Style
from inchworm.viewer.scene import (
    HUD_REFERENCE_HEIGHT, ROOT, SCENE_SIZE, HudPart, Part, Scene, _framed_cells, _legend_styles, frame_camera,
    label_part, legend_part, world_parts,
)

POINT = 0.34  # edge of the cube drawn on a reachable point


@dataclass(frozen=True)
class Layer:
    """Reachable points drawn in one colour: ``label`` names the packs."""

    label: str
    style: Style
    cells: np.ndarray  # (n, 3)


@dataclass(frozen=True)
class Comparison:
    """The reach with ``--actions`` and, when compared, with the extra packs too."""

    problem: Problem
    base_packs: str
    base: ReachMap
    extra_packs: str | None = None
    extended: ReachMap | None = None

    @property
    def added(self) -> np.ndarray:
        """Points the extra packs reach and the base does not, (n, 3)."""
        if self.extended is None:
            return np.zeros((0, 3), dtype=np.int64)
        return np.argwhere(self.extended.points & ~self.base.points)

    def layers(self) -> list[Layer]:
        layers = [Layer(f"reachable with {self.base_packs}", palette.REACH, self.base.coords())]
        if self.extended is not None:
            layers.append(Layer(f"added by {self.extra_packs}", palette.REACH_ADDED, self.added))
        return layers

    def lines(self) -> list[str]:
        """The counts and the goal's verdict, one line per map."""
        cells = int(np.prod(self.problem.size))
        lines = [f"{self.base_packs}: {self.base.count} reachable points of {cells}; "
                 + self._goal(self.base, self.base_packs)]
        if self.extended is not None:
            both = f"{self.base_packs}+{self.extra_packs}"
            lines.append(f"{both}: {self.extended.count} reachable points, {len(self.added)} added by "
                         f"{self.extra_packs}; " + self._goal(self.extended, both))
        return lines

    def short_lines(self) -> list[str]:
        """The counts and verdicts as the picture labels them."""
        def verdict(found: ReachMap) -> str:
            return "goal unreachable" if missing_parts(self.problem, found) else "goal reachable"

        lines = [f"{self.base_packs}: {self.base.count} points · {verdict(self.base)}"]
        if self.extended is not None:
            lines.append(f"{self.base_packs}+{self.extra_packs}: {self.extended.count} points "
                         f"(+{len(self.added)} by {self.extra_packs}) · {verdict(self.extended)}")
        return lines

    def _goal(self, found: ReachMap, packs: str) -> str:
        missing = missing_parts(self.problem, found)
        if not missing:
            return "goal reachable (the relaxation does not rule it out)"
        return "goal unreachable: " + reason(self.problem, found, missing, packs).removeprefix("no plan: ")


def _reach(task: CompiledTask) -> ReachMap:
    return reach_map(task.problem, task.actions, task.variant)


def compare(problem: str | Path, actions: list[str], variant: str, extra: list[str] | None) -> Comparison:
    task = compile_task(problem, tuple(actions), variant)
    if not extra:
        return Comparison(task.problem, pack_label(task.specs), _reach(task))
    more = compile_task(problem, tuple(actions) + tuple(extra), variant)
    extra_label = "+".join(dict.fromkeys(Path(e).name for e in extra))
    return Comparison(task.problem, pack_label(task.specs), _reach(task), extra_label, _reach(more))


def _hud(name: str, comparison: Comparison, styles: list[Style]) -> list[HudPart]:
    legend, bottom = legend_part(styles)
    return [legend, label_part(0, [f"{name}: the reach map"] + comparison.short_lines(), bottom, None)]


def build_reach_scene(comparison: Comparison) -> Scene:
    """The world, the goal and the reachable points, one colour per layer, with a legend naming the packs."""
    problem = comparison.problem
    name = Path(problem.path).name
    layers = [replace(layer, style=replace(layer.style, label=layer.label)) for layer in comparison.layers()]
    parts = world_parts(problem)
    parts += [Part(f"{ROOT}/reach/{index}", layer.style, meshes.cubes(map(tuple, layer.cells), POINT))
              for index, layer in enumerate(layers) if len(layer.cells)]
    styles = [layer.style for layer in layers] + [s for s in _legend_styles(problem)
                                                  if s not in (palette.STRUCTURE, palette.TRANSIT, palette.CONNECTOR1)]
    hud = _hud(name, comparison, styles)
    top = max(p.y_px + p.panel.height * p.scale / 2 for p in hud) + HUD_REFERENCE_HEIGHT / 2
    cells = _framed_cells(problem, []) + [tuple(c) for layer in layers for c in layer.cells.tolist()]
    target, camera = frame_camera(np.array(cells, dtype=float), top / HUD_REFERENCE_HEIGHT)
    title = f"inchworm · {name}: reach map · " + " · ".join(comparison.short_lines())
    return Scene(name, 0, tuple(parts), tuple(hud), (title,), tuple(float(c) for c in target),
                 tuple(float(c) for c in camera), SCENE_SIZE / max(problem.size))


def reach_command(problem: str, actions: list[str], variant: str, extra: list[str] | None,
                  html: str | None = None, png: str | None = None, no_serve: bool = False) -> int:
    """Print the counts; then write the page or the PNG, and serve the scene until Ctrl-C unless ``no_serve``."""
    if png is not None:
        chromium()
    comparison = compare(problem, actions, variant, extra)
    for line in comparison.lines():
        print(line)
    if no_serve and html is None and png is None:
        return ExitCode.OK
    scene = build_reach_scene(comparison)
    server = present(scene, html, png, png_state=0)
    try:
        return ExitCode.OK if no_serve else serve(server, scene)
    finally:
        server.stop()
