"""``inchworm view --statics``: the colour scale, the scene's colours per connector, the page and the PNG in Chromium.

The problem is a cantilever: three structure robots along x from a rail, and a plan that
carries a fourth robot out to the tip and places it there. The root joint, connector (4,0,1)
of s1 against the rail's (3,0,1), goes over capacity at step 5 (the rider) and ends at 157 %.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from conftest import run_cli
import inchworm
from inchworm.statics import check
from inchworm.statics.check import check_states
from inchworm.viewer import meshes, palette
from inchworm.viewer.browser import Browser
from inchworm.viewer.scene import build_scene
from inchworm.viewer.statics import analyse_states

CANTILEVER = """\
grid: [24, 3, 4]
robots: 3
apertures:
  - {at: [0, 0, 2], axis: x}
structure:
  - {at: [4, 0, 1], axis: x}
  - {at: [8, 0, 1], axis: x}
  - {at: [12, 0, 1], axis: x}
goal:
  robots: [{at: [16, 0, 1], axis: x}]
"""
# Found by `inchworm plan --planner assembly`; the simulator accepts it.
PLAN = "(insert_px x0 x1 x2 x3 y0 z1 z2 n3 n2)\n" + "".join(
    f"(traverse_px {' '.join(f'x{i + k}' for k in range(5))} y0 z1 z2)\n" for i in range(12)) + \
    "(place_line_px x12 x13 x14 x15 x16 x17 x18 x19 y0 z1 z2)\n"
ROOT = (4, 0, 1)  # s1's connector on the rail: the worst joint throughout
SIZE = (1280, 800)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("cantilever")
    (folder / "cantilever.yaml").write_text(CANTILEVER)
    (folder / "plan.txt").write_text(PLAN)
    return folder / "cantilever.yaml", folder / "plan.txt"


@pytest.fixture(scope="module")
def replayed(files):
    task = inchworm.load(files[0])
    result = task.validate(files[1])
    assert result.ok, result.reason
    return task, list(result.states)


def _rgb255(level: int) -> np.ndarray:
    return np.array([round(255 * c) for c in palette.level_rgb(level)])


def _chroma(rgb) -> np.ndarray:
    rgb = np.asarray(rgb, dtype=float)
    return rgb / max(rgb.sum(), 1.0)


def _nearest_level(pixel) -> int:
    """The step of the scale whose colour, lit or not, is nearest to a pixel's (by chromaticity)."""
    top = round(palette.UTILISATION_TOP / palette.UTILISATION_STEP)
    return min(range(top + 1), key=lambda level: np.abs(_chroma(pixel) - _chroma(_rgb255(level))).sum())


def test_colour_scale_is_fixed_and_over_capacity_is_its_own_colour():
    level = palette.utilisation_level
    assert [level(v) for v in (0.0, 0.01, 0.05, 0.5, 0.999, 1.0)] == [0, 1, 1, 10, 20, 20]
    assert [level(v) for v in (1.0000001, 1.05, 1.5, 7.0)] == [21, 21, 30, 30]
    assert not palette.overloaded(20) and all(palette.overloaded(k) for k in range(21, 31))
    assert palette.level_rgb(20) == palette.utilisation_rgb(1.0) == pytest.approx((215 / 255, 48 / 255, 39 / 255))
    assert palette.utilisation_rgb(9.0) == palette.utilisation_rgb(1.5)
    reds = [palette.level_rgb(k)[0] - palette.level_rgb(k)[1] for k in range(11, 21)]
    assert reds == sorted(reds), "within capacity the colours run on towards red"
    blues = [palette.level_rgb(k)[2] for k in range(20, 22)]
    assert blues[1] > blues[0] + 0.3, "just over capacity turns magenta, away from the red at 100 %"
    lightness = [sum(palette.level_rgb(k)) for k in range(21, 31)]
    assert lightness == sorted(lightness, reverse=True), "over capacity darkens towards 150 %"


def test_cantilever_root_joint_goes_over_capacity(replayed):
    task, states = replayed
    report = check_states(task.problem, states, task.physics)
    assert len(states) == 15 and report.failed_step == 5
    assert report.peaks[0] < 1.0 < report.peaks[14]
    worst = report.worst[14]
    assert (worst.connector, worst.robot) == (ROOT, "s1")


def test_scene_colours_each_connector_and_keeps_transit_blue(replayed, monkeypatch):
    task, states = replayed
    built = []
    original = check.Stiffness

    def counted(*args):
        built.append(1)
        return original(*args)

    monkeypatch.setattr(check, "Stiffness", counted)
    statics = analyse_states(task.problem, states, task.physics)
    assert len(built) == 2, "one stiffness per structure: three robots, then four"
    report = check_states(task.problem, states, task.physics)
    assert [s.peak for s in statics] == pytest.approx(report.peaks)
    scene = build_scene(task.problem, states, [""] * 14, statics=statics)
    assert all(p.style is not palette.STRUCTURE for p in scene.parts)

    def colour_at(state: int, cell) -> set[int]:
        found = set()
        for part in scene.visible(state):
            if part.colours is None:
                continue
            near = np.all(np.abs(part.mesh.vertices - cell) < 0.5, axis=1)
            found |= {_nearest_exact(c) for c in part.colours[near]}
        return found

    assert colour_at(14, ROOT) == {palette.utilisation_level(report.peaks[14])} == {30}
    assert colour_at(0, ROOT) == {palette.utilisation_level(report.peaks[0])} == {18}
    assert colour_at(0, (12, 0, 1)) == {palette.utilisation_level(statics[0].utilisation[(12, 0, 1)])}
    assert colour_at(0, (15, 0, 1)) == colour_at(0, (12, 0, 1)), "a connector in no joint takes its robot's peak"
    rider = next(r for r in states[7].robots if not r.structure)
    transit = [p for p in scene.visible(7) if p.style is palette.TRANSIT]
    assert len(transit) == 1 and np.allclose(transit[0].mesh.vertices, meshes.robot_bodies([rider.cells]).vertices)
    legend = scene.hud[0].panel.text
    assert "structure robot" not in legend and "transit robot" in legend
    panels = [p for p in scene.hud if "/statics/" in p.path]
    assert [p.frames for p in panels] == [(k, k) for k in range(15)]
    assert panels[14].panel.text == ("connector utilisation", "peak 157 % · over capacity",
                                     f"worst: {report.worst[14].text()}")
    assert panels[0].panel.text[1] == "peak 88 %"


def _nearest_exact(rgb) -> int:
    matches = [k for k in range(31) if np.allclose(palette.level_rgb(k), rgb, atol=1e-6)]
    assert len(matches) == 1, rgb
    return matches[0]


def test_statics_with_a_repair_directory_is_refused(tmp_path):
    (tmp_path / "repair.json").write_text("{}")
    done = run_cli("view", tmp_path, "--statics", "--no-serve")
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "--statics does not go with a repair directory" in done.stderr


def _screen_point(browser: Browser, cell) -> tuple[int, int]:
    """Where the page draws a lattice point, in pixels from the top left."""
    matrices = browser.evaluate("""(() => {
        var root = viewer.scene_tree.find(['meshcat', 'inchworm']).object, camera = viewer.camera;
        root.updateMatrixWorld(true); camera.updateMatrixWorld(true);
        return [root.matrixWorld, camera.matrixWorldInverse, camera.projectionMatrix].map(m => Array.from(m.elements));
    })()""")
    world, view, projection = (np.array(m).reshape(4, 4).T for m in matrices)
    point = projection @ view @ world @ np.array([*cell, 1.0])
    x, y = point[:2] / point[3]
    return round((x + 1) / 2 * SIZE[0]), round((1 - y) / 2 * SIZE[1])


def _exact_pixels(image: np.ndarray, level: int) -> int:
    return int(np.sum(np.abs(image - _rgb255(level)).max(axis=2) <= 3))


@pytest.mark.slow
@pytest.mark.browser
def test_page_shows_the_scale_and_the_overload_on_the_root_robot(files, replayed, tmp_path):
    page = tmp_path / "cantilever.html"
    done = run_cli("view", files[0], "--plan", files[1], "--statics", "--html", page, "--no-serve", timeout=120)
    assert done.returncode == 0, done.stderr
    _, states = replayed
    rider = next(r for r in states[7].robots if not r.structure)
    with Browser(*SIZE) as browser:
        browser.open(page.as_uri())
        assert browser.evaluate("inchworm.ready.then(() => inchworm.steps)") == 14
        panels = browser.evaluate("Object.keys(viewer.scene_tree.find(['Cameras', 'default', 'rotated', '<object>', "
                                  "'inchworm_hud', 'statics']).children).length")
        assert panels == 15
        shots = {}
        for state in (14, 0, 7):
            assert browser.evaluate(f"inchworm.seek({state})") == state
            image = np.asarray(Image.open(io.BytesIO(browser.screenshot())).convert("RGB")).astype(int)
            points = {name: _screen_point(browser, cell) for name, cell in
                      (("root", ROOT), ("middle", (9, 0, 1)), ("rider", rider.cells[2]))}
            shots[state] = image, {name: image[y, x] for name, (x, y) in points.items()}
    for state in (0, 7, 14):
        image, _ = shots[state]
        for level in (1, 10, 20, 21, 30):  # the scale is on the page in every state
            assert _exact_pixels(image, level) >= 150, f"state {state}: colour step {level} missing from the scale"
    assert palette.overloaded(_nearest_level(shots[14][1]["root"])), "the root robot is drawn over capacity"
    assert not palette.overloaded(_nearest_level(shots[0][1]["root"]))
    assert 14 <= _nearest_level(shots[0][1]["root"]) <= 20, "88 % is drawn near red"
    assert _nearest_level(shots[0][1]["middle"]) < _nearest_level(shots[0][1]["root"])
    rider_pixel = shots[7][1]["rider"]
    assert np.abs(_chroma(rider_pixel) - _chroma([47, 123, 232])).sum() < 0.1, "the rider keeps transit blue"


@pytest.mark.slow
@pytest.mark.browser
def test_png_shows_the_scale_and_the_overloaded_structure(files, replayed, tmp_path):
    png = tmp_path / "cantilever.png"
    done = run_cli("view", files[0], "--plan", files[1], "--statics", "--png", png, "--no-serve", timeout=120)
    assert done.returncode == 0, done.stderr
    image = np.asarray(Image.open(png).convert("RGB")).astype(int)
    assert image.shape[:2] == (SIZE[1], SIZE[0])
    for level in (1, 10, 20, 21, 30):
        assert _exact_pixels(image, level) >= 150, f"colour step {level} missing from the PNG's scale"
    task, states = replayed
    scene = build_scene(task.problem, states, [""] * 14, statics=analyse_states(task.problem, states, task.physics))
    hud_top = SIZE[1] / 2 - max(p.y_px + p.panel.height * p.scale / 2 for p in scene.hud)
    above = image[: int(hud_top) - 2]
    chroma = above / np.maximum(above.sum(axis=2, keepdims=True), 1)
    overload = np.abs(chroma - _chroma(_rgb255(30))).sum(axis=2) < 0.08
    assert overload.sum() > 800, "the final state's root robot is drawn in the overload colour"
