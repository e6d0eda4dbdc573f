"""``inchworm actions view``: the scene's geometry read from the compiled schemas, the page in headless Chromium, the CLI.

The expected cells below are worked out by hand from the YAML specs and the frame rules of
docs/authoring.md ("The local frame"), not from the code under test.
"""

from __future__ import annotations

import io
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import assert_refused, run_cli
from PIL import Image

from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.dsl.packs import load_actions
from inchworm.errors import InputError
from inchworm.model.geometry import add
from inchworm.viewer import palette
from inchworm.viewer.action_command import action_scene
from inchworm.viewer.action_scene import ActionScene, FrameView, legend_styles
from inchworm.viewer.browser import Browser

PACKS = ("paper", "bridge")
SIZE = (1280, 800)
X = [(k, 0, 0) for k in range(4)]


def _shifted(cells, delta):
    return [add(c, delta) for c in cells]


# Offsets from the mover's canonical origin: before, after (connector order), supported, free.
EXPECTED = {
    "traverse_px": (X, _shifted(X, (1, 0, 0)), _shifted(X, (1, 0, -1)), [(4, 0, 0)]),
    "traverse_nx": ([(3, 0, 0), (2, 0, 0), (1, 0, 0), (0, 0, 0)], [(2, 0, 0), (1, 0, 0), (0, 0, 0), (-1, 0, 0)],
                    [(k, 0, -1) for k in (2, 1, 0, -1)], [(-1, 0, 0)]),
    # u = +z, w = +x: a rider climbing the east face of a column, stepping up onto its top.
    "place_line_pz_px": ([(0, 0, k) for k in range(4)], [(-1, 0, k) for k in range(4, 8)],
                         [(-1, 0, k) for k in range(4)],
                         [(0, 0, k) for k in range(4, 8)] + [(-1, 0, k) for k in range(4, 8)]),
    # bridge: the rider swings down past the line's end and hangs head down, connector 1 on top.
    "hang_px": (X, [(3, 0, -2), (3, 0, -3), (3, 0, -4), (3, 0, -5)], _shifted(X, (0, 0, -1)),
                [(4, 0, k) for k in range(-5, 1)] + [(3, 0, k) for k in range(-5, -1)]),
    "insert_px": ((), X, _shifted(X, (0, 0, -1)), X),  # the aperture pose must be free
}


@pytest.fixture(scope="module")
def specs():
    return load_actions(PACKS)


@pytest.fixture(scope="module")
def scenes(specs) -> dict[str, ActionScene]:
    return {spec.name: action_scene(PACKS, spec.name) for spec in specs}


def _view(scenes, name: str) -> FrameView:
    return next(v for a in scenes.values() for v in a.frames if v.name == name)


def _part(action: ActionScene, view: FrameView, leaf: str):
    return next((p for p in action.scene.parts if p.path.endswith(f"/frames/{view.name}/{leaf}")), None)


def _box_centres(mesh) -> set[tuple[int, int, int]]:
    """The centres of the boxes of a merged box mesh (8 vertices each), rounded to cells."""
    centres = np.asarray(mesh.vertices).reshape(-1, 8, 3).mean(axis=1)
    return {tuple(round(c) for c in centre) for centre in centres if np.allclose(centre, np.round(centre))}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_frame_draws_the_schema_cells_where_the_spec_puts_them(scenes, name):
    action = next(a for a in scenes.values() if any(v.name == name for v in a.frames))
    view = _view(scenes, name)
    before, after, supported, free = EXPECTED[name]
    schema = view.schema
    assert list(schema.before) == list(before) and list(schema.after) == list(after)
    assert set(schema.supported) == set(supported) and set(schema.free) == set(free)
    if before:
        head = _part(action, view, "before/connector1")
        assert _box_centres(head.mesh) == {view.place(before)[0]} and head.frames == (0, 0)
        body = _part(action, view, "before/body")
        assert set(view.place(before[1:])) <= _box_centres(body.mesh) and body.style == palette.TRANSIT
    else:
        assert _part(action, view, "before/body") is None and _part(action, view, "aperture") is not None
    head, body = _part(action, view, "after/connector1"), _part(action, view, "after/body")
    assert _box_centres(head.mesh) == {view.place(after)[0]} and head.frames == body.frames == (1, 1)
    assert set(view.place(after[1:])) <= _box_centres(body.mesh)
    final = palette.STRUCTURE if schema.becomes_structure else palette.TRANSIT
    assert body.style == final
    assert _box_centres(_part(action, view, "supported").mesh) == set(view.place(supported))
    swept = [c for c in free if c not in after]
    entered = [c for c in free if c in after]
    for leaf, cells, frames in (("free", swept, None), ("entered", entered, (0, 0))):
        part = _part(action, view, leaf)
        assert (part is None) if not cells else (_box_centres(part.mesh) == set(view.place(cells))
                                                 and part.frames == frames and part.style == palette.MUST_FREE)


def test_every_action_shows_one_labelled_lattice_per_lifted_name(specs, scenes):
    lifted = lifted_actions(specs, VARIANTS["caco"])
    assert sum(len(a.frames) for a in scenes.values()) == len(lifted) == 79
    for spec in specs:
        action = scenes[spec.name]
        names = [a.name for a in lifted if a.schema.spec == spec.name]
        assert [v.name for v in action.frames] == names
        assert [lb.text for lb in action.labels] == names
        assert [v.number for v in action.frames] == list(range(1, len(names) + 1))
        boxes = [(np.array(v.low), np.array(v.high)) for v in action.frames]
        for index, (low, high) in enumerate(boxes):
            view = action.frames[index]
            cells = np.array(view.place(view.schema.all_offsets()))
            assert np.all(cells > low) and np.all(cells < high), f"{view.name}: a cell on or off its lattice's edge"
            for other_low, other_high in boxes[index + 1:]:
                assert np.any(high < other_low) or np.any(other_high < low), f"{view.name} overlaps a lattice"
            label = action.labels[index]
            assert low[0] <= label.centre[0] <= high[0] and label.centre[2] > high[2]
        assert action.scene.steps == 1 and action.scene.titles == (f"inchworm · {spec.name}: before",
                                                                   f"inchworm · {spec.name}: after")


def test_frame_option_keeps_one_frame_and_refuses_numbers_out_of_range(specs):
    names = [a.name for a in lifted_actions(specs, VARIANTS["caco"]) if a.schema.spec == "place_right_angle"]
    one = action_scene(PACKS, "place_right_angle", frame=3)
    assert [(v.number, v.name) for v in one.frames] == [(3, names[2])]
    assert {p.path.split("/frames/")[1].split("/")[0] for p in one.scene.parts if "/frames/" in p.path} == {names[2]}
    for bad in (0, len(names) + 1):
        with pytest.raises(InputError, match=rf"--frame {bad}: action 'place_right_angle' compiles to 8 frames"):
            action_scene(PACKS, "place_right_angle", frame=bad)


def test_legend_lists_what_the_scene_draws(scenes, write_file):
    styles = {name: legend_styles(a.spec, [v.schema for v in a.frames]) for name, a in scenes.items()}
    assert palette.STRUCTURE in styles["place_line"] and palette.STRUCTURE not in styles["traverse"]
    assert palette.APERTURE in styles["insert"] and palette.APERTURE not in styles["hang"]
    assert all(palette.MUST_OCCUPY not in s for s in styles.values())
    pack = write_file("grip/reach.yaml", """
        name: reach_over
        employable: [x]
        displacement: "+1u"
        supported: "1..4u -1w"
        occupied: "5u"
        becomes: transit
    """).parent
    action = action_scene((str(pack),), "reach_over")
    assert palette.MUST_OCCUPY in legend_styles(action.spec, [v.schema for v in action.frames])
    for view in action.frames:
        assert _box_centres(_part(action, view, "occupied").mesh) == set(view.place(view.schema.occupied))
        assert view.schema.occupied == (add(view.schema.before[0], tuple(5 * c for c in view.schema.frame.u.vector)),)


def test_unknown_action_and_bad_frame_are_one_line_exit_2(tmp_path):
    page = tmp_path / "levitate.html"
    assert_refused(run_cli("actions", "view", "levitate", "--html", page, "--no-serve"), "levitate:1:1",
                   "no such action")
    assert not page.exists()
    refused = run_cli("actions", "view", "hang", "--actions", "paper", "bridge", "--frame", "5", "--no-serve")
    line = assert_refused(refused, re.match(r"\S+hang\.yaml:\d+:\d+", refused.stderr.strip())[0], "--frame 5")
    assert "compiles to 4 frames, numbered 1 to 4" in line


# --- the page in headless Chromium -----------------------------------------------------------

def _near(image: np.ndarray, style: palette.Style, distance: float = 0.1) -> int:
    """Pixels within ``distance`` (RGB in 0..1) of the style's colour."""
    return int(np.sum(np.linalg.norm(image - np.array(style.rgb), axis=-1) < distance))


def _split(png: bytes, action: ActionScene) -> tuple[np.ndarray, np.ndarray]:
    """The 3D part of a screenshot (above every panel) and the legend's band."""
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float) / 255
    assert image.shape[:2] == (SIZE[1], SIZE[0])
    half = SIZE[1] / 2
    top = max(p.y_px + p.panel.height * p.scale / 2 for p in action.scene.hud)
    legend = next(p for p in action.scene.hud if p.path.endswith("/legend"))
    legend_top = legend.y_px + legend.panel.height * legend.scale / 2
    return image[:int(half - top)], image[int(half - legend_top):]


@pytest.mark.browser
@pytest.mark.slow
def test_page_draws_the_mover_the_legend_colours_and_animates(tmp_path, scenes):
    page = tmp_path / "place_line.html"
    done = run_cli("actions", "view", "place_line", "--html", page, "--no-serve", timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == f"wrote {page}", done.stderr
    action = scenes["place_line"]
    with Browser(*SIZE) as browser:
        browser.open(page.as_uri())
        assert browser.evaluate("inchworm.ready.then(() => inchworm.steps)") == 1
        shots = {}
        for state in (0, 1):
            assert browser.evaluate(f"inchworm.seek({state})") == state
            shots[state] = _split(browser.screenshot(), action)
            assert browser.evaluate("document.title") == f"inchworm · place_line: {('before', 'after')[state]}"
        schemes = {url.split(":", 1)[0] for url in browser.requests()}
    assert schemes <= {"file", "data"}
    (before, legend), (after, _) = shots[0], shots[1]
    for style in (palette.TRANSIT, palette.CONNECTOR1, palette.MUST_SUPPORT, palette.MUST_FREE):
        assert _near(before, style) > 500, f"{style.label} is not drawn before the action"
    assert _near(before, palette.STRUCTURE) == 0 and _near(after, palette.TRANSIT) == 0
    assert _near(after, palette.STRUCTURE) > 1000, "the mover is structure after place_line"
    assert _near(after, palette.MUST_SUPPORT) > 500
    for style in legend_styles(action.spec, [v.schema for v in action.frames]):
        if style.opacity == 1 and not style.lines:
            assert _near(legend, style, 0.05) >= 200, f"{style.label}'s swatch is missing from the legend"


@pytest.mark.browser
@pytest.mark.slow
def test_png_of_an_insertion_shows_the_state_before_it(tmp_path):
    png = tmp_path / "insert.png"
    done = run_cli("actions", "view", "insert", "--png", png, "--no-serve", timeout=120)
    assert done.returncode == 0, done.stderr
    action = action_scene(("paper",), "insert")
    scene, _ = _split(png.read_bytes(), action)
    assert _near(scene, palette.MUST_SUPPORT) > 300 and _near(scene, palette.APERTURE, 0.15) > 50
    assert _near(scene, palette.MUST_FREE, 0.2) > 300, "the aperture pose must be free"
    assert _near(scene, palette.TRANSIT) == 0, "the PNG shows the state before the robot is drawn in"


@pytest.mark.browser
@pytest.mark.slow
def test_live_server_shows_every_frame_then_stops_on_ctrl_c():
    command = [sys.executable, "-m", "inchworm.cli.main", "actions", "view", "hang", "--actions", *PACKS]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline()
        url = re.search(r"http://127\.0\.0\.1:\d+/\S*", line)[0]
        with Browser(*SIZE) as browser:
            browser.open(url)
            frames = "Object.keys(viewer.scene_tree.find(['meshcat', 'inchworm', 'frames']).children)"
            deadline = time.monotonic() + 30
            while len(browser.evaluate(frames) or []) < 4:
                assert time.monotonic() < deadline, "the live page received no frames"
                time.sleep(0.2)
            assert sorted(browser.evaluate(frames)) == sorted(["hang_px", "hang_nx", "hang_py", "hang_ny"])
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=15) == 0 and "stopped" in process.stdout.read()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def test_the_legend_stays_and_one_heading_per_state_follows_the_animation(scenes):
    hud = scenes["traverse"].scene.hud
    assert [(p.path.rsplit("/", 1)[1], p.frames) for p in hud] == [("legend", None), ("0000", (0, 0)), ("0001", (1, 1))]
