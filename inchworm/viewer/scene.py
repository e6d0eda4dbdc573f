"""The meshcat scene of a problem and its plan: static parts, robot layers, HUD panels, animation.

States ``0..N`` (``N`` steps) are the animation's frames, one per second. Each robot
appearance (same cells, same kind) lives for a span of states; spans are cut along a
segment tree over ``0..N`` and the robots of each tree node are merged into one mesh per
colour class. A state is then drawn by the nodes on one root-to-leaf path: at most
``3 * (ceil(log2(N + 1)) + 1)`` robot buffers, and each robot is stored in
``O(log N)`` nodes, so long plans with hundreds of robots stay small and fast. The
animation only toggles the ``visible`` property of these buffers.

Each frame also names the problem in force, so a timeline can change its site: failed
robots and closed apertures are drawn once per run of frames that holds them (a repair
shows the original plan, the fault, then the repaired plan on one page), and may carry its statics: the
structure is then coloured by connector utilisation (``inchworm view --statics``), one colour per vertex.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Hashable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import meshcat
import meshcat.animation
import meshcat.geometry as g
import numpy as np
import trimesh

from inchworm.model.geometry import Cell
from inchworm.model.problem import Problem
from inchworm.model.state import State, goal_reached
from inchworm.viewer import meshes, palette
from inchworm.viewer.hud import Panel, legend_panel, text_panel, utilisation_panel
from inchworm.viewer.meshes import FOV, frame_camera
from inchworm.viewer.palette import Style
from inchworm.viewer.statics import StepStatics, robot_levels

STEPS_PER_SECOND = 1
ROOT = "/meshcat/inchworm"
CAMERA = "/Cameras/default/rotated/<object>"
HUD = CAMERA + "/inchworm_hud"
SCENE_SIZE = 3.0  # the longest grid side, in meshcat units: the range meshcat's lights are made for
HUD_DISTANCE = 0.05  # in front of the camera, nearer than any scene object (the near plane is 0.01)
HUD_REFERENCE_HEIGHT = 800  # viewport pixels at which a panel pixel is one screen pixel
HUD_MAX_WIDTH = 1000  # panels shrink to fit a viewport with aspect 1.25
HUD_MARGIN = 12
APERTURE_THICKNESS = 0.96

K = TypeVar("K", bound=Hashable)


@dataclass(frozen=True)
class Part:
    """One merged mesh or set of line segments, visible in states ``frames`` (None: always)."""

    path: str
    style: Style
    mesh: trimesh.Trimesh | None = None
    segments: np.ndarray | None = None
    frames: tuple[int, int] | None = None
    colours: np.ndarray | None = None  # an rgb per vertex of ``mesh``, drawn instead of the style's colour


@dataclass(frozen=True)
class HudPart:
    """A panel in front of the camera, its centre ``y_px`` pixels above the viewport's centre."""

    path: str
    panel: Panel
    y_px: float
    scale: float
    frames: tuple[int, int] | None = None


@dataclass(frozen=True)
class Scene:
    """Everything the viewer draws: the parts, one title per state, the heads-up panels and the camera."""

    name: str
    steps: int
    parts: tuple[Part, ...]
    hud: tuple[HudPart, ...]
    titles: tuple[str, ...]  # one per state
    target: tuple[float, float, float]  # lattice point the camera looks at (meshcat's orbit centre)
    camera: tuple[float, float, float]  # camera position relative to the target, lattice units, z up
    scale: float  # meshcat units per lattice unit

    def visible(self, state: int) -> list[Part]:
        return [p for p in self.parts if p.frames is None or p.frames[0] <= state <= p.frames[1]]


@dataclass(frozen=True)
class Frame:
    """One state of the animation: the robots, the problem in force (its failed robots, closed apertures and goal),
    the heading of its label, an optional line under the counts and optionally its statics."""

    problem: Problem
    state: State
    heading: str
    note: str = ""
    statics: StepStatics | None = None


def appearances(frames: Sequence[Collection[K]]) -> list[tuple[K, int, int]]:
    """Every run of frames in which a key is present: (key, first frame, last frame), in order of first frame."""
    result = []
    open_: dict[K, int] = {}
    for index, present in enumerate(frames):
        for key in [k for k in open_ if k not in present]:
            result.append((key, open_.pop(key), index - 1))
        for key in present:
            open_.setdefault(key, index)
    last = len(frames) - 1
    result.extend((key, first, last) for key, first in open_.items())
    return sorted(result, key=lambda s: (s[1], s[2]))


def spans(states: Sequence[State]) -> list[tuple[tuple[Cell, ...], bool, int, int]]:
    """Every robot appearance: (cells, structure, first state, last state)."""
    found = appearances([{(r.cells, r.structure) for r in state.robots} for state in states])
    return sorted(((*key, first, last) for key, first, last in found), key=lambda s: (s[2], s[3], s[0]))


def level_spans(levels: Sequence[dict[tuple[Cell, ...], tuple[int, ...]]]) -> list[tuple[tuple, int, int]]:
    """Every appearance of a structure robot in one set of colour steps: ((cells, steps), first state, last state)."""
    found = appearances([set(state.items()) for state in levels])
    return sorted(found, key=lambda s: (s[1], s[2], s[0]))


def utilised_parts(levels: Sequence[dict[tuple[Cell, ...], tuple[int, ...]]]) -> list[Part]:
    """The structure robots of every state coloured by utilisation, merged per segment-tree node, a colour per
    vertex."""
    steps = len(levels) - 1
    layers: dict[tuple[int, int], list[tuple[tuple[Cell, ...], tuple[int, ...]]]] = {}
    for key, first, last in level_spans(levels):
        for node in cover(first, last, 0, steps):
            layers.setdefault(node, []).append(key)
    parts = []
    for (low, high), robots in sorted(layers.items()):
        connectors = np.array([[palette.level_rgb(level) for level in steps_] for _, steps_ in robots])
        bridges = np.array([[palette.level_rgb(max(steps_))] * 3 for _, steps_ in robots])
        mesh, colours = meshes.coloured_bars([cells for cells, _ in robots], connectors, bridges)
        parts.append(Part(f"{ROOT}/robots/{low:04d}-{high:04d}/utilised", palette.UTILISED, mesh, frames=(low, high),
                          colours=colours))
    return parts


def cover(first: int, last: int, low: int, high: int) -> list[tuple[int, int]]:
    """The segment-tree nodes over ``low..high`` whose union is ``first..last``."""
    if first <= low and high <= last:
        return [(low, high)]
    middle = (low + high) // 2
    nodes = []
    if first <= middle:
        nodes += cover(first, last, low, middle)
    if last > middle:
        nodes += cover(first, last, middle + 1, high)
    return nodes


def robot_parts(states: Sequence[State], statics: Sequence[StepStatics] | None = None) -> list[Part]:
    """The robots of every state, merged per segment-tree node and colour class; with ``statics`` (one per state)
    the structure robots are coloured by utilisation."""
    steps = len(states) - 1
    layers: dict[tuple[int, int], dict[bool, list[tuple[Cell, ...]]]] = {}
    for cells, structure, first, last in spans(states):
        if structure and statics is not None:
            continue
        for node in cover(first, last, 0, steps):
            layers.setdefault(node, {True: [], False: []})[structure].append(cells)
    parts = []
    for (low, high), kinds in sorted(layers.items()):
        path = f"{ROOT}/robots/{low:04d}-{high:04d}"
        for structure, style, name in ((True, palette.STRUCTURE, "structure"), (False, palette.TRANSIT, "transit")):
            if kinds[structure]:
                parts.append(Part(f"{path}/{name}", style, meshes.robot_bodies(kinds[structure]), frames=(low, high)))
        heads = kinds[True] + kinds[False]
        parts.append(Part(f"{path}/connector1", palette.CONNECTOR1, meshes.robot_heads(heads), frames=(low, high)))
    if statics is not None:
        parts += utilised_parts([robot_levels(state, s) for state, s in zip(states, statics)])
    return parts


def world_parts(problem: Problem, site: bool = True) -> list[Part]:
    """What never changes: grid bounds and floor, rails, obstacles, the goal; and, with ``site``, the apertures and
    failed robots."""
    rails = [a.rail() for a in problem.apertures]
    goal = problem.goal
    parts = [
        Part(f"{ROOT}/world/bounds", palette.BOUNDS, segments=meshes.grid_bounds(problem.size)),
        Part(f"{ROOT}/world/floor", palette.FLOOR, segments=meshes.floor_lines(problem.size)),
        Part(f"{ROOT}/world/rails", palette.RAIL, meshes.robots_mesh(rails)),
    ]
    if site:
        parts += site_parts([problem])
    if problem.terrain_obstacles:
        parts.append(Part(f"{ROOT}/world/obstacles", palette.OBSTACLE, meshes.cell_surface(problem.terrain_obstacles)))
    for index, surface in enumerate(problem.terrain.surfaces):
        style = palette.TERRAIN if surface.role == "obstacle" else palette.GOAL_SHAPE
        parts.append(Part(f"{ROOT}/world/terrain/{index:02d}", style, meshes.surface_mesh(surface)))
    if goal.reach is not None:
        target = trimesh.creation.icosphere(subdivisions=1, radius=0.32)
        target.apply_translation(goal.reach)
        parts.append(Part(f"{ROOT}/world/goal_target", palette.GOAL_TARGET, target))
        parts.append(Part(f"{ROOT}/world/goal_reach", palette.GOAL_REACH, meshes.cubes(problem.reach_cells(), 0.36)))
    if goal.occupied or goal.poses:
        marks = meshes.merge([meshes.cubes(goal.occupied, 0.5), meshes.pose_boxes(goal.poses, 0.95)])
        parts.append(Part(f"{ROOT}/world/goal_cells", palette.GOAL_CELLS, marks))
    return parts


def site_parts(problems: Sequence[Problem]) -> list[Part]:
    """The apertures, open or closed, and the failed robots of the problem in force in each frame.

    What holds in every frame is drawn once (``world/apertures``, ``world/failed``); what holds in
    a run of frames gets its own part (``site/FIRST-LAST/failed``), shown by the animation.
    """
    last = len(problems) - 1
    found = appearances([dict.fromkeys([("closed_apertures" if a.closed else "apertures", a.pose) for a in p.apertures]
                                       + [("failed", r.cells) for r in p.failed]) for p in problems])
    groups: dict[tuple[int, int, str], list] = {}
    for (kind, item), first, final in found:
        groups.setdefault((first, final, kind), []).append(item)
    parts = []
    for (first, final, kind), items in groups.items():
        whole = (first, final) == (0, last)
        path = f"{ROOT}/world/{kind}" if whole else f"{ROOT}/site/{first:04d}-{final:04d}/{kind}"
        frames = None if whole else (first, final)
        if kind == "failed":
            parts.append(Part(path, palette.FAILED, meshes.robots_mesh(items), frames=frames))
        elif kind == "apertures":
            parts.append(Part(path, palette.APERTURE, segments=meshes.pose_edges(items, APERTURE_THICKNESS),
                              frames=frames))
        else:
            crossed = np.concatenate([meshes.pose_edges(items, APERTURE_THICKNESS),
                                      meshes.pose_crosses(items, APERTURE_THICKNESS)])
            parts.append(Part(path, palette.CLOSED_APERTURE, segments=crossed, frames=frames))
    return parts


def _framed_cells(problem: Problem, states: Sequence[State]) -> list[Cell]:
    cells: list[Cell] = [c for s in states for r in s.robots for c in r.cells]
    cells += [c for r in problem.failed for c in r.cells]
    for aperture in problem.apertures:
        cells += list(aperture.pose.cells()) + list(aperture.rail())
    goal = problem.goal
    cells += ([goal.reach] if goal.reach is not None else []) + list(goal.occupied)
    cells += [c for p in goal.poses for c in p.cells()]
    return cells or [(0, 0, 0), tuple(s - 1 for s in problem.size)]


def _state_line(problem: Problem, state: State) -> str:
    structure = sum(r.structure for r in state.robots)
    line = f"{structure} structure · {len(state.robots) - structure} transit · {len(state.outside)} outside"
    line += f" · {len(problem.failed)} failed" if problem.failed else ""
    return line + (" · goal reached" if goal_reached(problem, state) else "")


def _legend_styles(problem: Problem, site: Sequence[Problem] = (), statics: bool = False) -> list[Style]:
    """What the legend lists: the kinds of thing drawn for ``problem``, with the failed robots and apertures of the
    problems in force in later frames (``site``); with ``statics`` the utilisation scale stands for structure."""
    problems = [problem, *site]
    apertures = [a for p in problems for a in p.apertures]
    styles = [] if statics else [palette.STRUCTURE]
    styles += [palette.TRANSIT, palette.CONNECTOR1]
    styles += [palette.FAILED] if any(p.failed for p in problems) else []
    styles += [palette.RAIL]
    styles += [palette.APERTURE] if any(not a.closed for a in apertures) else []
    styles += [palette.CLOSED_APERTURE] if any(a.closed for a in apertures) else []
    if problem.terrain_obstacles:
        styles.append(palette.OBSTACLE)
    roles = {s.role for s in problem.terrain.surfaces}
    styles += [palette.TERRAIN] if "obstacle" in roles else []
    if problem.goal.reach is not None:
        styles += [palette.GOAL_TARGET, palette.GOAL_REACH]
    if problem.goal.occupied or problem.goal.poses:
        styles.append(palette.GOAL_CELLS)
    styles += [palette.GOAL_SHAPE] if "goal" in roles else []
    return styles + [palette.BOUNDS]


def plan_frames(problem: Problem, states: Sequence[State], labels: Sequence[str], unit: str = "step",
                statics: Sequence[StepStatics] | None = None) -> list[Frame]:
    """The frames of a plan's states (or a schedule's: ``unit`` is then "time step"), headed by the step's label,
    with each state's ``statics`` when given."""
    name = Path(problem.path).name
    steps = len(states) - 1
    return [Frame(problem, state, f"{name}: initial state" if index == 0 else
                  f"{name}: {unit} {index}/{steps}  {labels[index - 1]}",
                  statics=statics[index] if statics is not None else None) for index, state in enumerate(states)]


def utilisation_parts(frames: Sequence[Frame], bottom: float) -> tuple[list[HudPart], float]:
    """Each frame's utilisation scale, peak and worst joint, bottom edge at ``bottom``; and the height above them."""
    steps = len(frames) - 1
    parts, top = [], bottom
    for index, frame in enumerate(frames):
        if frame.statics is None:
            continue
        panel = utilisation_panel(frame.statics.peak, frame.statics.lines())
        scale = min(1.0, HUD_MAX_WIDTH / panel.width)
        parts.append(HudPart(f"{HUD}/statics/{index:04d}", panel, bottom + panel.height * scale / 2, scale,
                             (index, index) if steps else None))
        top = max(top, bottom + panel.height * scale + HUD_MARGIN / 2)
    return parts, top


def hud_parts(frames: Sequence[Frame], styles: Sequence[Style]) -> tuple[list[HudPart], list[str]]:
    """The legend of ``styles``, the frames' utilisation scales if any, and one label per frame, stacked from the
    bottom of the view; and the page titles."""
    steps = len(frames) - 1
    legend, label_bottom = legend_part(styles)
    statics, label_bottom = utilisation_parts(frames, label_bottom)
    parts = [legend, *statics]
    titles = []
    for index, frame in enumerate(frames):
        lines = [frame.heading, _state_line(frame.problem, frame.state)] + ([frame.note] if frame.note else [])
        parts.append(label_part(index, lines, label_bottom, (index, index) if steps else None))
        titles.append(f"inchworm · {frame.heading}")
    return parts, titles


def legend_part(styles: Sequence[Style]) -> tuple[HudPart, float]:
    """The legend at the bottom of the view, and the height above the view's centre where labels start."""
    legend = legend_panel(styles)
    scale = min(1.0, HUD_MAX_WIDTH / legend.width)
    y = -HUD_REFERENCE_HEIGHT / 2 + HUD_MARGIN + legend.height * scale / 2
    return HudPart(f"{HUD}/legend", legend, y, scale), y + legend.height * scale / 2 + HUD_MARGIN / 2


def label_part(index: int, lines: Sequence[str], bottom: float, frames: tuple[int, int] | None) -> HudPart:
    """The label of state ``index``: ``lines`` on a panel whose bottom edge is at ``bottom``."""
    panel = text_panel(lines)
    scale = min(1.0, HUD_MAX_WIDTH / panel.width)
    return HudPart(f"{HUD}/labels/{index:04d}", panel, bottom + panel.height * scale / 2, scale, frames)


def build_scene(problem: Problem, states: Sequence[State], labels: Sequence[str], unit: str = "step",
                statics: Sequence[StepStatics] | None = None) -> Scene:
    """Everything to draw for ``states`` (the initial state first) reached by the steps (or time steps) ``labels``,
    the structure coloured by ``statics`` (one per state) when given."""
    return timeline_scene(problem, plan_frames(problem, states, labels, unit, statics))


def timeline_scene(world: Problem, frames: Sequence[Frame]) -> Scene:
    """Everything to draw for ``frames``: ``world`` gives the grid, rails, obstacles, terrain and goal, each frame's
    problem its apertures and failed robots."""
    problems = [f.problem for f in frames]
    states = [f.state for f in frames]
    statics = [f.statics for f in frames]
    coloured = all(s is not None for s in statics)
    hud, titles = hud_parts(frames, _legend_styles(world, problems, coloured))
    top = max(p.y_px + p.panel.height * p.scale / 2 for p in hud) + HUD_REFERENCE_HEIGHT / 2
    target, camera = frame_camera(np.array(_framed_cells(world, states), dtype=float), top / HUD_REFERENCE_HEIGHT)
    parts = world_parts(world, site=False) + site_parts(problems) + robot_parts(states, statics if coloured else None)
    return Scene(Path(world.path).name, len(frames) - 1, tuple(parts), tuple(hud), tuple(titles),
                 tuple(float(c) for c in target), tuple(float(c) for c in camera), SCENE_SIZE / max(world.size))


def _material(style: Style, vertex_colours: bool = False) -> g.Material:
    translucent = style.opacity < 1
    return g.MeshPhongMaterial(color=0xFFFFFF if vertex_colours else style.hex, opacity=style.opacity,
                               transparent=translucent, depthWrite=not translucent, flatShading=True, shininess=20,
                               vertexColors=vertex_colours)


def _keys(frames: tuple[int, int], steps: int) -> list[tuple[int, bool]]:
    first, last = frames
    times = sorted({t for t in (0, first, last + 1, steps) if 0 <= t <= steps})
    return [(t, first <= t <= last) for t in times]


def camera_position(scene: Scene) -> list[float]:
    """Where the camera stands in meshcat's camera frame (y up), the target being the origin."""
    x, y, z = (c * scene.scale for c in scene.camera)
    return [x, z, -y]


def _hud_unit() -> float:
    """The length, at HUD_DISTANCE in front of the camera, that one reference pixel spans."""
    return 2 * HUD_DISTANCE * math.tan(math.radians(FOV / 2)) / HUD_REFERENCE_HEIGHT


def _hud_object(part: HudPart) -> g.Mesh:
    unit = _hud_unit()
    size = [part.panel.width * part.scale * unit, part.panel.height * part.scale * unit, 1e-6]
    texture = g.ImageTexture(g.PngImage(part.panel.png), wrap=[1001, 1001])
    material = g.MeshBasicMaterial(map=texture, transparent=True, side=0, depthTest=False, depthWrite=False)
    return g.Mesh(g.Box(size), material)


def draw(vis: meshcat.Visualizer, scene: Scene) -> None:
    """Send the scene and its animation to a meshcat server."""
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", list(palette.BACKGROUND_TOP))
    vis["/Background"].set_property("bottom_color", list(palette.BACKGROUND_BOTTOM))
    transform = np.diag([scene.scale] * 3 + [1.0])
    transform[:3, 3] = -scene.scale * np.array(scene.target)
    vis[ROOT].set_transform(transform)
    for part in scene.parts:
        if part.segments is not None:
            points = part.segments.reshape(-1, 3).T.astype(np.float32)
            vis[part.path].set_object(g.LineSegments(g.PointsGeometry(points), g.LineBasicMaterial(color=part.style.hex)))
        elif part.mesh is not None and len(part.mesh.faces):
            geometry = g.TriangularMeshGeometry(part.mesh.vertices, part.mesh.faces, color=part.colours)
            vis[part.path].set_object(geometry, _material(part.style, part.colours is not None))
    vis[CAMERA].set_property("fov", FOV)
    vis[CAMERA].set_property("position", camera_position(scene))
    for part in scene.hud:
        vis[part.path].set_object(_hud_object(part))
        vis[part.path].set_transform(_translation([0.0, part.y_px * _hud_unit(), -HUD_DISTANCE]))
    # The animation alone sets ``visible`` on these nodes: three.js's mixer writes a value only
    # when it changes, so any other write (meshcat replays the animation first) would stick.
    animated = [(p.path, p.frames) for p in scene.parts if p.frames is not None]
    animated += [(p.path, p.frames) for p in scene.hud if p.frames is not None]
    if scene.steps:
        animation = meshcat.animation.Animation(default_framerate=STEPS_PER_SECOND)
        for path, frames in animated:
            for time, value in _keys(frames, scene.steps):
                with animation.at_frame(vis, time) as frame:
                    frame[path].set_property("visible", "boolean", value)
        vis.set_animation(animation, play=True, repetitions=1)


def _translation(offset: Sequence[float]) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = offset
    return matrix
