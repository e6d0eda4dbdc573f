"""The site in the viewer: failed robots and closed apertures, and a repair on one page (``inchworm view DIR``).

The repair directories are written here the way ``inchworm repair`` writes them: the
reach10 plan replayed K steps on a room with two apertures, ``site_after`` with the faults,
``site_text``, the assembly planner from the site, and repair.json. Chromium is required.
"""

from __future__ import annotations

import colorsys
import io
import json
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import EXAMPLES, assert_refused, child_processes, run_cli
from PIL import Image
from test_viewer import REACH10_LABELS, REACH10_PLAN

import inchworm
from inchworm.errors import InputError, PlanRejected
from inchworm.model.problem import load_problem
from inchworm.model.site import site_after, site_text
from inchworm.processes import alive
from inchworm.simulator import initial_state, replay
from inchworm.simulator.schedule_file import dumps
from inchworm.viewer import meshes, palette
from inchworm.viewer.browser import Browser
from inchworm.viewer.repair import read_repair, repair_scene
from inchworm.viewer.scene import Scene, build_scene

SIZE = (1280, 800)
AT = 8  # r3 stands on the line after step 8 (it entered at step 6)
TWO_DOORS = (EXAMPLES / "reach10.yaml").read_text().replace(
    "  - {at: [0, 0, 1], axis: x}\n", "  - {at: [0, 0, 1], axis: x}\n  - {at: [0, 9, 1], axis: x}\n")
# reach8's pillar, a failed robot on the floor and a closed second aperture.
PILLAR_SITE = """\
grid: 8
robots: 4
apertures:
  - {at: [0, 1, 1], axis: x}
  - {at: [0, 6, 1], axis: x, closed: true}
obstacles:
  - {box: {min: [5, 0, 0], max: [5, 4, 7]}}
failed:
  - {name: f1, at: [1, 3, 0], axis: x}
goal:
  reach: [7, 6, 0]
"""
PILLAR_CELLS = 5 * 8
HALF = meshes.CONNECTOR / 2


@pytest.fixture(scope="module")
def repair_dir(tmp_path_factory) -> Path:
    """r3 fails after step 8 of the reach10 plan and aperture 1 jams; the rest planned from the site."""
    root = tmp_path_factory.mktemp("repair")
    problem, plan = root / "two-doors.yaml", root / "original-plan.txt"
    problem.write_text(TWO_DOORS)
    plan.write_text(REACH10_PLAN)
    task = inchworm.load(problem)
    state = replay(task.problem, task.steps(plan)[:AT], require_goal=False).states[-1]
    out = root / "out"
    out.mkdir()
    (out / "site.yaml").write_text(site_text(site_after(task.problem, state, failed=["r3"], jammed=[1])))
    repaired = inchworm.load(out / "site.yaml").plan(planner="assembly")
    (out / "plan.txt").write_text(repaired.text())
    fields = {"problem": str(problem), "plan": str(plan), "actions": ["paper"], "variant": "caco", "at": AT,
              "failed": ["r3"], "jammed": [1], "site": "site.yaml", "repaired": "plan.txt", "kept": 0,
              "replanned": repaired.length, "lost": ["r3"]}
    (out / "repair.json").write_text(json.dumps(fields, indent=1))
    return out


@pytest.fixture(scope="module")
def repaired_labels(repair_dir) -> list[str]:
    return (repair_dir / "plan.txt").read_text().splitlines()


def _part(scene: Scene, path: str):
    found = [p for p in scene.parts if p.path.endswith(path)]
    assert len(found) == 1, [p.path for p in scene.parts]
    return found[0]


def _label_text(scene: Scene, frame: int) -> tuple[str, ...]:
    return next(p for p in scene.hud if p.path.endswith(f"/labels/{frame:04d}")).panel.text


def _expected_titles(labels: list[str]) -> list[str]:
    total = AT + len(labels)
    titles = ["two-doors.yaml: initial state"]
    titles += [f"two-doors.yaml: step {k}/{total}  {REACH10_LABELS[k - 1]}" for k in range(1, AT + 1)]
    titles += ["two-doors.yaml: step 8: r3 fails, aperture 2 jams"]  # index 1: the second, as --jam 2 names it
    titles += [f"two-doors.yaml: step {AT + j}/{total}  repaired {j}/{len(labels)}  {label}"
               for j, label in enumerate(labels, 1)]
    return ["inchworm · " + t for t in titles]


# --- the scene -------------------------------------------------------------------------------


def test_a_site_draws_failed_robots_as_robots_and_closed_apertures_crossed(tmp_path):
    (tmp_path / "pillar.yaml").write_text(PILLAR_SITE)
    problem = load_problem(tmp_path / "pillar.yaml")
    scene = build_scene(problem, [initial_state(problem)], [])
    obstacles, failed = _part(scene, "world/obstacles"), _part(scene, "world/failed")
    assert obstacles.mesh.volume == pytest.approx(PILLAR_CELLS), "the failed robot is no obstacle voxel"
    assert failed.style == palette.FAILED and failed.frames is None
    assert failed.mesh.volume == pytest.approx(meshes.robot_volume())
    cells = np.array(problem.failed[0].cells, dtype=float)
    assert failed.mesh.bounds == pytest.approx(np.array([cells.min(axis=0) - HALF, cells.max(axis=0) + HALF]))
    open_, closed = _part(scene, "world/apertures"), _part(scene, "world/closed_apertures")
    assert open_.style == palette.APERTURE and len(open_.segments) == 12
    assert closed.style == palette.CLOSED_APERTURE and len(closed.segments) == 12 + 8, "outline and cross"
    assert closed.segments[:, :, 1].min() > 5 and open_.segments[:, :, 1].max() < 2
    legend = next(p for p in scene.hud if p.path.endswith("/legend")).panel.text
    assert {palette.FAILED.label, palette.CLOSED_APERTURE.label, palette.OBSTACLE.label} <= set(legend)
    assert _label_text(scene, 0)[1] == "0 structure · 0 transit · 4 outside · 1 failed"


def test_a_problem_without_a_site_draws_no_failed_robot_or_closed_aperture():
    problem = load_problem(EXAMPLES / "reach8.yaml")
    scene = build_scene(problem, [initial_state(problem)], [])
    assert not [p for p in scene.parts if p.style in (palette.FAILED, palette.CLOSED_APERTURE)]
    legend = next(p for p in scene.hud if p.path.endswith("/legend")).panel.text
    assert palette.FAILED.label not in legend and palette.CLOSED_APERTURE.label not in legend
    assert "failed" not in _label_text(scene, 0)[1]


def test_repair_timeline_runs_through_the_fault(repair_dir, repaired_labels):
    scene = repair_scene(repair_dir)
    last = AT + 1 + len(repaired_labels)
    assert scene.steps == last and len(scene.titles) == last + 1
    assert list(scene.titles) == _expected_titles(repaired_labels)
    failed = _part(scene, "/failed")
    assert failed.frames == (AT + 1, last) and failed.style == palette.FAILED
    assert failed.mesh.volume == pytest.approx(meshes.robot_volume())
    assert _part(scene, "/closed_apertures").frames == (AT + 1, last)
    apertures = [p for p in scene.parts if p.style == palette.APERTURE]
    assert {p.frames: len(p.segments) for p in apertures} == {(0, AT): 12, None: 12}, "aperture 1 open until it jams"
    assert "failed" not in _label_text(scene, AT)[1] and _label_text(scene, AT + 1)[1].endswith("· 1 failed")
    assert _label_text(scene, AT + 1)[2] == f"repair: 0 steps kept, {len(repaired_labels)} replanned, robots lost: r3"
    assert _label_text(scene, last)[1].endswith("· 1 failed · goal reached")
    transit = {k: sum(len(p.mesh.faces) for p in scene.visible(k) if p.style == palette.TRANSIT) for k in (AT, AT + 1)}
    assert transit[AT] > 0 and transit[AT + 1] == 0, "r3 is a transit robot until it fails"


# --- repair.json refused -----------------------------------------------------------------------


def _rewrite(directory: Path, target: Path, **changes) -> str:
    """A copy of the repair in ``target`` with repair.json's fields changed (None: left out); the new text."""
    shutil.copytree(directory, target)
    fields = json.loads((directory / "repair.json").read_text())
    for key, value in changes.items():
        if value is None:
            del fields[key]
        else:
            fields[key] = value
    text = json.dumps(fields, indent=1)
    (target / "repair.json").write_text(text)
    return text


def _at(text: str, needle: str) -> str:
    """``LINE:COL`` of the point marked ``|`` in the first ``needle`` in ``text`` (a string's position is its first
    character, inside the quotes)."""
    before, _, after = needle.partition("|")
    offset = text.index(before + after) + len(before)
    line = text.count("\n", 0, offset) + 1
    return f"{line}:{offset - text.rfind(chr(10), 0, offset)}"


@pytest.mark.parametrize(("changes", "needle", "fragment"), [
    ({"site": None}, None, "'site' is missing"),
    ({"lost": None}, None, "'lost' is missing"),
    ({"at": -1}, '"at": |-1', "'at' must be the number of original steps applied"),
    ({"at": True}, '"at": |true', "'at' must be the number"),
    ({"at": 13}, '"at": |13', "step 13 is past the end of the plan, which has 12 steps"),
    ({"at": 7}, '"site": "|site.yaml"',
     "after step 7 of the plan a robot stands at (4,0,1)..(4,3,1), where site.yaml has none"),
    ({"failed": "r3"}, '"failed": "|r3"', "'failed' must be a list of robot names"),
    ({"failed": ["r9"]}, '"|r9"', "r9 is not a failed robot of site.yaml"),
    ({"jammed": [4]}, '"jammed": [\n  |4', "site.yaml has 2 apertures, so no index 4"),
    ({"jammed": [0]}, '"jammed": [\n  |0', "aperture 1 (index 0) is not closed in site.yaml"),
    ({"variant": "cacao"}, '"|cacao"', "unknown variant 'cacao'"),
    ({"actions": ["nopack"]}, '"|nopack"', "no such action pack"),
    ({"actions": []}, '"actions": |[]', "'actions' must be a list of action pack names, at least one"),
    ({"site": "elsewhere.yaml"}, '"|elsewhere.yaml"', "'site': no such file"),
    ({"kept": "none"}, '"|none"', "'kept' must be a number of steps"),
])
def test_bad_repair_fields_are_refused_at_their_position(repair_dir, tmp_path, changes, needle, fragment):
    bad = tmp_path / "bad"
    text = _rewrite(repair_dir, bad, **changes)
    where = "1:1" if needle is None else _at(text, needle)
    with pytest.raises(InputError) as refused:
        read_repair(bad)
    assert str(refused.value).startswith(f"{bad / 'repair.json'}:{where}: "), str(refused.value)
    assert fragment in str(refused.value)


def test_malformed_and_missing_repair_files_are_one_line(repair_dir, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(repair_dir, bad)
    (bad / "repair.json").write_text('{"at": 8,\n "failed": [}\n')
    with pytest.raises(InputError, match=re.escape(f"{bad / 'repair.json'}:2:13: malformed JSON")):
        read_repair(bad)
    (bad / "repair.json").write_text("[]")
    with pytest.raises(InputError, match="1:1: a repair file is a JSON object"):
        read_repair(bad)
    (bad / "repair.json").unlink()
    with pytest.raises(InputError, match=re.escape(f"{bad / 'repair.json'}:1:1: cannot read repair file")):
        read_repair(bad)


def test_a_schedule_as_the_original_plan_is_taken_step_by_step_in_its_order(repair_dir, repaired_labels, tmp_path):
    """``inchworm repair`` takes a schedule too; its ``at`` then counts the steps of the first time steps."""
    fields = json.loads((repair_dir / "repair.json").read_text())
    schedule = tmp_path / "schedule.json"
    schedule.write_text(dumps(inchworm.load(fields["problem"]).schedule(Path(fields["plan"]))))
    moved = tmp_path / "moved"
    _rewrite(repair_dir, moved, plan=str(schedule))
    repair = read_repair(moved)
    assert repair.before_labels == tuple(REACH10_LABELS[:AT])  # time steps [1] [2] [3] [4] [5, 6] [7] [8] ...
    assert list(repair_scene(moved).titles) == _expected_titles(repaired_labels)


def test_a_repaired_plan_that_does_not_fit_the_site_is_rejected_like_validate(repair_dir, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(repair_dir, bad)
    (bad / "plan.txt").write_text(REACH10_PLAN)  # the original plan counts 10 robots outside, the site has 7
    with pytest.raises(PlanRejected) as rejected:
        read_repair(bad)
    assert str(rejected.value).startswith(f"{bad / 'plan.txt'}: step 1 {REACH10_LABELS[0]}: ")


@pytest.mark.slow
def test_view_of_a_bad_repair_directory_is_one_line_exit_2(repair_dir, tmp_path):
    bad = tmp_path / "bad"
    where = _at(_rewrite(repair_dir, bad, failed=["r9"]), '"|r9"')
    assert_refused(run_cli("view", bad, "--no-serve", timeout=60), f"{bad / 'repair.json'}:{where}",
                   "r9 is not a failed robot of site.yaml")
    refused = run_cli("view", repair_dir, "--plan", repair_dir / "plan.txt", "--no-serve", timeout=60)
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1
    assert "--plan does not go with a repair directory" in refused.stderr


# --- in headless Chromium -----------------------------------------------------------------------


def _hue_pixels(png: bytes, scene: Scene) -> dict[str, int]:
    """Pixels of each robot colour (hue within 12 degrees, saturated and lit) above every panel of the view."""
    image = Image.open(io.BytesIO(png)).convert("RGB")
    assert image.size == SIZE
    top = max(p.y_px + p.panel.height * p.scale / 2 for p in scene.hud)
    hsv = np.asarray(image.convert("HSV"), dtype=float)[:int(SIZE[1] / 2 - top)] / 255
    hue, strong = hsv[..., 0] * 360, (hsv[..., 1] > 0.5) & (hsv[..., 2] > 0.3)
    counts = {}
    for style in (palette.STRUCTURE, palette.TRANSIT, palette.FAILED):
        expected = colorsys.rgb_to_hsv(*style.rgb)[0] * 360
        counts[style.label] = int(np.sum(strong & (np.abs((hue - expected + 180) % 360 - 180) < 12)))
    return counts


def _colour(browser: Browser, *path: str) -> list[str]:
    """The colours of the materials of the meshcat object at ``path`` under /meshcat/inchworm."""
    found = json.dumps(["meshcat", "inchworm", *path])
    return browser.evaluate(f"(function () {{ var colours = []; viewer.scene_tree.find({found}).object.traverse("
                            "function (o) { if (o.material) colours.push(o.material.color.getHexString()); });"
                            " return colours; })()")


def _hex(style: palette.Style) -> str:
    return f"{style.hex:06x}"


@pytest.mark.slow
@pytest.mark.browser
def test_site_page_shows_the_failed_robot_in_its_colour(repair_dir, tmp_path):
    page = tmp_path / "site.html"
    done = run_cli("view", repair_dir / "site.yaml", "--html", page, "--no-serve", timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == f"wrote {page}", done.stderr
    problem = load_problem(repair_dir / "site.yaml")
    scene = build_scene(problem, [initial_state(problem)], [])
    with Browser(*SIZE) as browser:
        browser.open(page.as_uri())
        assert browser.evaluate("inchworm.ready.then(() => inchworm.steps)") == 0
        assert _colour(browser, "world", "failed") == [_hex(palette.FAILED)]
        assert _colour(browser, "world", "closed_apertures") == [_hex(palette.CLOSED_APERTURE)]
        counts = _hue_pixels(browser.screenshot(), scene)
        schemes = {url.split(":", 1)[0] for url in browser.requests()}
    assert schemes <= {"file", "data"}
    assert 1500 < counts[palette.FAILED.label] < 0.1 * SIZE[0] * SIZE[1]
    assert counts[palette.STRUCTURE.label] > 1500 and counts[palette.TRANSIT.label] == 0


def _spans(node: str, state: int) -> bool:
    """Whether an animated node (``0009-0024/failed``, ``labels/0003``) belongs to ``state``."""
    group, leaf = node.split("/")
    low, high = (int(leaf),) * 2 if group == "labels" else map(int, group.split("-"))
    return low <= state <= high


@pytest.mark.slow
@pytest.mark.browser
def test_repair_page_plays_the_plan_the_fault_and_the_repair(repair_dir, repaired_labels, tmp_path):
    page = tmp_path / "repair.html"
    done = run_cli("view", repair_dir, "--html", page, "--no-serve", timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == f"wrote {page}", done.stderr
    scene = repair_scene(repair_dir)
    last = AT + 1 + len(repaired_labels)
    with Browser(*SIZE) as browser:
        browser.open(page.as_uri())
        assert browser.evaluate("inchworm.ready.then(() => inchworm.steps)") == last
        assert browser.evaluate("inchworm.titles") == _expected_titles(repaired_labels)
        nodes = browser.evaluate("viewer.animator.actions.map(a => a.getRoot().parent.name + '/' + a.getRoot().name)")
        assert {f"{AT + 1:04d}-{last:04d}/failed", f"{AT + 1:04d}-{last:04d}/closed_apertures",
                f"0000-{AT:04d}/apertures"} <= set(nodes)
        assert _colour(browser, "site", f"{AT + 1:04d}-{last:04d}", "failed") == [_hex(palette.FAILED)]
        counts = {}
        for state in (last, AT, 0, AT + 1):
            assert browser.evaluate(f"inchworm.seek({state})") == state
            shown = browser.evaluate("viewer.animator.actions.map(a => a.getRoot().visible)")
            assert shown == [_spans(node, state) for node in nodes], f"wrong buffers shown at state {state}"
            title = _expected_titles(repaired_labels)[state]
            assert browser.evaluate("document.title") == " ".join(title.split()), "a title's spaces collapse"
            counts[state] = _hue_pixels(browser.screenshot(), scene)
    failed, transit, structure = palette.FAILED.label, palette.TRANSIT.label, palette.STRUCTURE.label
    assert counts[0][failed] == counts[AT][failed] == 0
    assert counts[AT][transit] > 1500, "r3 in transit before it fails"
    assert counts[AT + 1][failed] > 1500 and counts[AT + 1][transit] == 0
    assert counts[last][failed] > 1500 and counts[last][structure] > 1.5 * counts[AT + 1][structure]


@pytest.mark.slow
@pytest.mark.browser
def test_repair_png_shows_the_repaired_build_and_the_failed_robot(repair_dir, tmp_path):
    png = tmp_path / "repair.png"
    done = run_cli("view", repair_dir, "--png", png, "--no-serve", timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == f"wrote {png}", done.stderr
    counts = _hue_pixels(png.read_bytes(), repair_scene(repair_dir))
    assert counts[palette.FAILED.label] > 1500 and counts[palette.STRUCTURE.label] > 6000
    assert counts[palette.TRANSIT.label] == 0


@pytest.mark.slow
def test_exported_mesh_of_a_site_holds_its_failed_robot(tmp_path):
    (tmp_path / "pillar.yaml").write_text(PILLAR_SITE)
    out = tmp_path / "site.glb"
    done = run_cli("view", tmp_path / "pillar.yaml", "--mesh", out, "--no-serve", timeout=60)
    assert done.returncode == 0, done.stderr
    mesh = trimesh.load(out, force="mesh")
    assert mesh.volume == pytest.approx(meshes.robot_volume(), rel=1e-4)
    colours = {tuple(c[:3]) for c in mesh.visual.face_colors}
    assert colours == {tuple(round(255 * c) for c in palette.FAILED.rgb)}


@pytest.mark.slow
@pytest.mark.browser
def test_live_server_shows_the_repair_then_stops(repair_dir, repaired_labels):
    command = [sys.executable, "-m", "inchworm.cli.main", "view", str(repair_dir)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines: list[str] = []
        reader = threading.Thread(target=lambda: lines.append(process.stdout.readline()), daemon=True)
        reader.start()
        reader.join(60)
        assert lines and re.search(r"http://127\.0\.0\.1:\d+/", lines[0]), f"no URL: {lines}"
        last = AT + 1 + len(repaired_labels)
        with Browser(*SIZE) as browser:
            browser.open(re.search(r"http://\S+", lines[0])[0])
            labels = ("Object.keys(viewer.scene_tree.find(['Cameras', 'default', 'rotated', '<object>', "
                      "'inchworm_hud', 'labels']).children).length")
            deadline = time.monotonic() + 30
            while browser.evaluate(labels) < last + 1 or not _colour(browser, "site", f"{AT + 1:04d}-{last:04d}",
                                                                     "failed"):
                assert time.monotonic() < deadline, "the live page did not receive the repair"
                time.sleep(0.2)
            assert _colour(browser, "site", f"{AT + 1:04d}-{last:04d}", "failed") == [_hex(palette.FAILED)]
        servers = child_processes(process.pid)
        assert servers, "the meshcat server runs as a child process"
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=15) == 0
        assert all(not alive(pid) for pid in servers), "the meshcat server was left running"
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
