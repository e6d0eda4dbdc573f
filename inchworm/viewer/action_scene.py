"""The meshcat scene of one action: every world frame it compiles to, side by side, before and after.

Each lifted action of the spec in the canonical variant (``traverse_px``, ``traverse_pz_nx``,
...) is drawn on its own small lattice, the box around every cell its schema touches and one
cell more, offset from its neighbours. State 0 shows the mover before the action, state 1
after it; the cells the schema asks to be supported, occupied or free keep their colours in
both. A label above each lattice names its lifted action. Every cell comes from the compiled
schemas (``inchworm.model.grounding``), never from the YAML.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import meshcat
import meshcat.geometry as g
import numpy as np

from inchworm.dsl.spec import ActionSpec
from inchworm.model.geometry import Cell, Pose, add, pose_of
from inchworm.model.grounding import Schema
from inchworm.viewer import meshes, palette
from inchworm.viewer.hud import Panel, text_panel
from inchworm.viewer.palette import Style
from inchworm.viewer.scene import (
    HUD_REFERENCE_HEIGHT,
    ROOT,
    SCENE_SIZE,
    HudPart,
    Part,
    Scene,
    draw,
    frame_camera,
    label_part,
    legend_part,
)

GAP = 2  # empty lattice units between two neighbouring lattices
PAD = 1  # lattice units around the cells of a schema
LABEL_HEIGHT = 1.2  # lattice units
LABEL_FONT = 40  # pixels of the label's texture
FREE_EDGE = 0.9
GRIP_EDGE = 0.62
STATES = ("before", "after")
ASPECT = 1.25  # width / height the layout of many lattices aims at: the narrowest view frame_camera fits
VIEW_DIRECTION = (0.6, -1.0, 0.6)  # more frontal than a problem's view: the lattices stand in rows and columns


@dataclass(frozen=True)
class FrameView:
    """One lifted action on its own lattice; a schema offset ``o`` is the scene cell ``o + shift``."""

    number: int  # 1-based, as ``--frame`` counts
    schema: Schema
    shift: Cell
    low: Cell  # the lattice's extreme connector points, in scene cells
    high: Cell

    @property
    def name(self) -> str:
        return self.schema.name

    def place(self, offsets: Sequence[Cell]) -> tuple[Cell, ...]:
        return tuple(add(o, self.shift) for o in offsets)


@dataclass(frozen=True)
class Label:
    """A text panel standing in the scene, facing the camera, centred on ``centre`` (lattice units)."""

    path: str
    text: str
    panel: Panel
    centre: tuple[float, float, float]
    height: float


@dataclass(frozen=True)
class ActionScene:
    """An action drawn in every world frame it folds into: the frames, their labels and the scene."""

    spec: ActionSpec
    frames: tuple[FrameView, ...]
    labels: tuple[Label, ...]
    scene: Scene


def _bounds(cells: Sequence[Cell]) -> tuple[np.ndarray, np.ndarray]:
    array = np.array(cells, dtype=int).reshape(-1, 3)
    return array.min(axis=0), array.max(axis=0)


@lru_cache(maxsize=256)
def _label_panel(text: str) -> Panel:
    return text_panel([text], size=LABEL_FONT)


def _label_width(panel: Panel) -> float:
    return LABEL_HEIGHT * panel.width / panel.height


def _columns(count: int, pitch_x: int, pitch_z: int) -> int:
    """The number of columns whose layout's aspect (width / height) comes nearest to ASPECT."""
    return min(range(1, count + 1), key=lambda c: abs(math.log(c * pitch_x / (-(-count // c) * pitch_z) / ASPECT)))


def layout(schemas: Sequence[Schema], numbers: Sequence[int]) -> tuple[FrameView, ...]:
    """The lattices in rows along x, rows stacked downwards along z, each centred in a slot of one size."""
    boxes = [_bounds(s.all_offsets()) for s in schemas]
    sizes = [high - low + 1 + 2 * PAD for low, high in boxes]
    widths = [max(size[0], math.ceil(_label_width(_label_panel(s.name)))) for s, size in zip(schemas, sizes)]
    pitch_x = max(widths) + GAP
    pitch_z = max(int(size[2]) for size in sizes) + GAP + math.ceil(LABEL_HEIGHT)
    columns = _columns(len(schemas), pitch_x, pitch_z)
    views = []
    for index, (schema, (low, _), size) in enumerate(zip(schemas, boxes, sizes)):
        row, column = divmod(index, columns)
        corner = np.array([column * pitch_x + (pitch_x - GAP - size[0]) // 2, -(size[1] // 2), -row * pitch_z])
        shift = corner + PAD - low
        views.append(FrameView(numbers[index], schema, _cell(shift), _cell(corner), _cell(corner + size - 1)))
    return tuple(views)


def _cell(values: np.ndarray) -> Cell:
    return (int(values[0]), int(values[1]), int(values[2]))


def _offset_segments(segments: np.ndarray, corner: Cell) -> np.ndarray:
    return segments + np.array(corner, dtype=float)


def frame_parts(view: FrameView) -> list[Part]:
    """The lattice, the required cells and the mover (before: state 0, after: state 1) of one frame."""
    path = f"{ROOT}/frames/{view.name}"
    size = tuple(h - l + 1 for l, h in zip(view.low, view.high))
    parts = [
        Part(f"{path}/bounds", palette.BOUNDS, segments=_offset_segments(meshes.grid_bounds(size), view.low)),
        Part(f"{path}/floor", palette.FLOOR, segments=_offset_segments(meshes.floor_lines(size), view.low)),
    ]
    if view.schema.draws_robot:
        aperture = Pose(view.place([(0, 0, 0)])[0], view.schema.aperture_axis or 0)
        parts.append(Part(f"{path}/aperture", palette.APERTURE, segments=meshes.pose_edges([aperture], 0.96)))
    return parts + _required_parts(view, path) + _mover_parts(view, path)


def _required_parts(view: FrameView, path: str) -> list[Part]:
    """The cells that must be supported, occupied or free; a free cell the mover ends on shows before it only."""
    schema, entered = view.schema, set(view.schema.after)
    parts = []
    for name, cells, style, edge, frames in (
            ("supported", schema.supported, palette.MUST_SUPPORT, GRIP_EDGE, None),
            ("occupied", schema.occupied, palette.MUST_OCCUPY, GRIP_EDGE, None),
            ("free", [c for c in schema.free if c not in entered], palette.MUST_FREE, FREE_EDGE, None),
            ("entered", [c for c in schema.free if c in entered], palette.MUST_FREE, FREE_EDGE, (0, 0))):
        if cells:
            parts.append(Part(f"{path}/{name}", style, meshes.cubes(view.place(cells), edge), frames=frames))
    return parts


def _mover_parts(view: FrameView, path: str) -> list[Part]:
    """The mover in each state, connector 1 apart, and in the other state the outline of where it was (or goes)."""
    schema = view.schema
    final = palette.STRUCTURE if schema.becomes_structure else palette.TRANSIT
    parts = []
    for state, (cells, style) in enumerate(((schema.before, palette.TRANSIT), (schema.after, final))):
        if not cells:
            continue
        robot, shown, other = [view.place(cells)], (state, state), (1 - state, 1 - state)
        parts += [
            Part(f"{path}/{STATES[state]}/body", style, meshes.robot_bodies(robot), frames=shown),
            Part(f"{path}/{STATES[state]}/connector1", palette.CONNECTOR1, meshes.robot_heads(robot), frames=shown),
            Part(f"{path}/{STATES[state]}/outline", palette.OTHER_POSE,
                 segments=meshes.pose_edges([pose_of(robot[0])], 1.02), frames=other),
        ]
    return parts


def frame_label(view: FrameView) -> Label:
    """The lifted action's name, centred above the lattice's top at its front."""
    panel = _label_panel(view.name)
    centre = ((view.low[0] + view.high[0]) / 2, view.low[1] - 0.5, view.high[2] + 0.5 + LABEL_HEIGHT / 2)
    return Label(f"{ROOT}/labels/{view.name}", view.name, panel, centre, LABEL_HEIGHT)


def legend_styles(spec: ActionSpec, schemas: Sequence[Schema]) -> list[Style]:
    """What the scene draws, in the legend's order."""
    styles = [palette.TRANSIT] + ([palette.STRUCTURE] if spec.becomes_structure else []) + [palette.CONNECTOR1]
    for style, used in ((palette.MUST_SUPPORT, any(s.supported for s in schemas)),
                        (palette.MUST_OCCUPY, any(s.occupied for s in schemas)),
                        (palette.MUST_FREE, any(s.free for s in schemas)),
                        (palette.APERTURE, spec.draws_robot)):
        styles += [style] if used else []
    return styles + [palette.OTHER_POSE, palette.BOUNDS]


def _heading(spec: ActionSpec, views: Sequence[FrameView], total: int, state: int) -> list[str]:
    kind = "structure" if spec.becomes_structure else "transit"
    shown = f"frame {views[0].number} of {total}" if len(views) < total else f"{total} world frames"
    lines = [f"{spec.name}: {STATES[state]}  ({shown}, canonical variant; the mover becomes {kind})"]
    return lines + textwrap.wrap(" ".join(spec.description.split()), 110)[:2]


def hud_parts(spec: ActionSpec, views: Sequence[FrameView], total: int) -> tuple[list[HudPart], list[str]]:
    """The legend at the bottom of the view and, above it, one heading per state; and the page titles."""
    legend, bottom = legend_part(legend_styles(spec, [v.schema for v in views]))
    headings = [label_part(state, _heading(spec, views, total, state), bottom, (state, state))
                for state in range(len(STATES))]
    return [legend, *headings], [f"inchworm · {spec.name}: {name}" for name in STATES]


def build_action_scene(spec: ActionSpec, schemas: tuple[Schema, ...], numbers: Sequence[int]) -> ActionScene:
    """The scene of the frames ``numbers`` (1-based) of ``schemas``, the lifted actions of ``spec``."""
    chosen = [schemas[n - 1] for n in numbers]
    views = layout(chosen, numbers)
    labels = tuple(frame_label(v) for v in views)
    parts = [p for v in views for p in frame_parts(v)]
    hud, titles = hud_parts(spec, views, len(schemas))
    corners = [c for v in views for c in (v.low, v.high)]
    corners += [(lb.centre[0], lb.centre[1], lb.centre[2] + lb.height / 2) for lb in labels]
    top = max(p.y_px + p.panel.height * p.scale / 2 for p in hud) + HUD_REFERENCE_HEIGHT / 2
    target, camera = frame_camera(np.array(corners, dtype=float), top / HUD_REFERENCE_HEIGHT, VIEW_DIRECTION)
    low, high = _bounds([v.low for v in views] + [v.high for v in views])
    scene = Scene(spec.name, 1, tuple(parts), tuple(hud), tuple(titles), tuple(float(c) for c in target),
                  tuple(float(c) for c in camera), SCENE_SIZE / float(max(high - low + 1)))
    return ActionScene(spec, views, labels, scene)


def _facing_camera(centre: Sequence[float]) -> np.ndarray:
    """A transform that stands a panel at ``centre`` facing the default camera, upright."""
    back = np.array(VIEW_DIRECTION) / np.linalg.norm(VIEW_DIRECTION)
    right = np.cross(-back, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -back)
    matrix = np.eye(4)
    matrix[:3, :3] = np.column_stack([right, up, back])
    matrix[:3, 3] = centre
    return matrix


def draw_action(vis: meshcat.Visualizer, action: ActionScene) -> None:
    """Send the scene, its animation and the frame labels to a meshcat server."""
    draw(vis, action.scene)
    for label in action.labels:
        size = [label.height * label.panel.width / label.panel.height, label.height, 1e-6]
        texture = g.ImageTexture(g.PngImage(label.panel.png), wrap=[1001, 1001])
        material = g.MeshBasicMaterial(map=texture, transparent=True, side=0)  # FrontSide: the mirrored back is culled
        vis[label.path].set_object(g.Mesh(g.Box(size), material))
        vis[label.path].set_transform(_facing_camera(label.centre))
