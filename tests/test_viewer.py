"""The viewer: meshes, the scene's buffers, the page in real headless Chromium, exports, the live server.

Chromium is required (CI installs Debian's ``chromium``): without it these tests fail, they
never skip.
"""

from __future__ import annotations

import colorsys
import io
import math
import random
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from conftest import EXAMPLES, child_processes, run_cli
import inchworm
from inchworm.model.geometry import Pose
from inchworm.model.problem import load_problem
from inchworm.simulator import Robot, State, replay
from inchworm.viewer import meshes, palette
from inchworm.processes import alive
from inchworm.viewer.browser import Browser
from inchworm.viewer.scene import build_scene, cover, robot_parts

REACH10 = EXAMPLES / "reach10.yaml"
REACH6 = EXAMPLES / "reach6.yaml"
# Found by `inchworm plan examples/reach10.yaml` (lama); the simulator accepts it.
REACH10_PLAN = """\
(insert_px x0 x1 x2 x3 y0 z0 z1 n10 n9)
(place_right_angle_px_ny x0 x1 x2 x3 x4 y0 y1 y2 y3 z0 z1)
(insert_px x0 x1 x2 x3 y0 z0 z1 n9 n8)
(traverse_right_angle_px_ny x0 x1 x2 x3 x4 y0 y1 y2 y3 z0 z1)
(place_line_py x4 y0 y1 y2 y3 y4 y5 y6 y7 z0 z1)
(insert_px x0 x1 x2 x3 y0 z0 z1 n8 n7)
(traverse_right_angle_px_ny x0 x1 x2 x3 x4 y0 y1 y2 y3 z0 z1)
(traverse_py x4 y0 y1 y2 y3 y4 z0 z1)
(traverse_py x4 y1 y2 y3 y4 y5 z0 z1)
(traverse_py x4 y2 y3 y4 y5 y6 z0 z1)
(traverse_py x4 y3 y4 y5 y6 y7 z0 z1)
(place_right_angle_py_nx x4 x5 x6 x7 y4 y5 y6 y7 y8 z0 z1)
"""
REACH10_LABELS = REACH10_PLAN.splitlines()
SIZE = (1280, 800)


def _task(problem: Path) -> inchworm.Task:
    return inchworm.load(problem)


@pytest.fixture(scope="module")
def plan10(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("plans") / "reach10.txt"
    path.write_text(REACH10_PLAN)
    return path


@pytest.fixture(scope="module")
def states10(plan10):
    task = _task(REACH10)
    result = replay(task.problem, task.reader().read(plan10))
    assert result.ok, result.reason
    return result.states


@pytest.fixture(scope="module")
def page10(plan10, tmp_path_factory) -> Path:
    """The standalone page of reach10 and its plan, written by the command a user runs."""
    page = tmp_path_factory.mktemp("page") / "reach10.html"
    done = run_cli("view", REACH10, "--plan", plan10, "--html", page, "--no-serve", timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"wrote {page}"
    return page


def colour_pixels(png: bytes) -> dict[str, int]:
    """How many pixels show a lit surface of each robot colour (hue within 12 degrees)."""
    image = Image.open(io.BytesIO(png))
    assert image.size == SIZE
    hsv = np.asarray(image.convert("RGB").convert("HSV"), dtype=float) / 255
    hue, strong = hsv[..., 0] * 360, (hsv[..., 1] > 0.5) & (hsv[..., 2] > 0.3)
    counts = {}
    for name, style in (("structure", palette.STRUCTURE), ("transit", palette.TRANSIT)):
        expected = colorsys.rgb_to_hsv(*style.rgb)[0] * 360
        counts[name] = int(np.sum(strong & (np.abs((hue - expected + 180) % 360 - 180) < 12)))
    return counts


# --- meshes and the scene's buffers -------------------------------------------------------


def test_robot_mesh_is_four_connectors_with_connector1_apart():
    cells = [(3, 1, 0), (2, 1, 0), (1, 1, 0), (0, 1, 0)]
    body, head = meshes.robot_bodies([cells]), meshes.robot_heads([cells])
    half = meshes.CONNECTOR / 2
    assert head.bounds == pytest.approx(np.array([[3 - half, 1 - half, -half], [3 + half, 1 + half, half]]))
    assert body.bounds[1, 0] == pytest.approx(3 - meshes.CONNECTOR / 2)
    assert body.volume + head.volume == pytest.approx(meshes.robot_volume())


def test_obstacle_surface_leaves_shared_faces_out():
    surface = meshes.cell_surface([(0, 0, 0), (1, 0, 0), (1, 1, 0)])
    assert len(surface.faces) == 2 * (3 * 6 - 2 * 2)
    assert surface.volume == pytest.approx(3.0)


def test_segment_tree_cover_is_an_exact_partition():
    rng = random.Random(5)
    for _ in range(300):
        steps = rng.randint(0, 40)
        first = rng.randint(0, steps)
        last = rng.randint(first, steps)
        nodes = cover(first, last, 0, steps)
        covered = sorted(t for low, high in nodes for t in range(low, high + 1))
        assert covered == list(range(first, last + 1))
        assert len(nodes) <= 2 * math.ceil(math.log2(steps + 1) + 1)


def test_each_state_draws_exactly_its_robots_in_few_buffers(states10):
    problem = load_problem(REACH10)
    scene = build_scene(problem, states10, REACH10_LABELS)
    cells = states10[-1].robots[0].cells
    per_robot, per_head = len(meshes.robots_mesh([cells]).faces), len(meshes.robot_heads([cells]).faces)
    bound = 3 * (math.ceil(math.log2(len(states10))) + 1)
    for index, state in enumerate(states10):
        robots = [p for p in scene.visible(index) if "/robots/" in p.path]
        assert len(robots) <= bound
        assert sum(len(p.mesh.faces) for p in robots) == per_robot * len(state.robots)
        structure = sum(len(p.mesh.faces) for p in robots if p.style == palette.STRUCTURE)
        assert structure == (per_robot - per_head) * sum(r.structure for r in state.robots)


def test_hundreds_of_robots_stay_few_buffers_and_small():
    robots = [Robot(f"r{i}", Pose((0, i % 40, i // 40), 0).cells(), True) for i in range(300)]
    states = [State(tuple(robots[:k]), ()) for k in range(301)]
    started = time.monotonic()
    parts = robot_parts(states)
    assert time.monotonic() - started < 10
    for k in (0, 1, 150, 300):
        visible = [p for p in parts if p.frames[0] <= k <= p.frames[1]]
        assert len(visible) <= 3 * (math.ceil(math.log2(301)) + 1)
        assert sum(len(p.mesh.faces) for p in visible) == k * len(meshes.robots_mesh([robots[0].cells]).faces)
    stored = sum(len(p.mesh.faces) for p in parts) / len(meshes.robots_mesh([robots[0].cells]).faces)
    assert stored < 300 * (math.log2(301) + 2)


# --- the page in real headless Chromium ---------------------------------------------------


def _spans_state(node: str, state: int) -> bool:
    """Whether an animated node (``0004-0007/structure``, ``labels/0003``) belongs to ``state``."""
    group, leaf = node.split("/")
    low, high = (int(leaf),) * 2 if group == "labels" else map(int, group.split("-"))
    return low <= state <= high


@pytest.mark.slow
@pytest.mark.browser
def test_page_draws_robots_animates_and_stays_offline(page10):
    with Browser(*SIZE) as browser:
        browser.open(page10.as_uri())
        assert browser.evaluate("inchworm.ready.then(() => inchworm.steps)") == 12
        later = browser.evaluate("new Promise(done => setTimeout(() => done(viewer.animator.time), 1500))")
        assert later > 1.0, "the animation plays by itself"
        nodes = browser.evaluate("viewer.animator.actions.map(a => a.getRoot().parent.name + '/' + a.getRoot().name)")
        assert len(nodes) == len(set(nodes)) and sum(n.startswith("labels/") for n in nodes) == 13
        shots, titles = {}, {}
        for state in (7, 0, 12, 1, 5, 2, 11, 3):  # out of order: seeking must not depend on the path
            assert browser.evaluate(f"inchworm.seek({state})") == state
            shown = browser.evaluate("viewer.animator.actions.map(a => a.getRoot().visible)")
            assert shown == [_spans_state(node, state) for node in nodes], f"wrong buffers shown at state {state}"
            if state in (0, 1, 2, 12):
                shots[state] = colour_pixels(browser.screenshot())
                titles[state] = browser.evaluate("document.title")
        schemes = {url.split(":", 1)[0] for url in browser.requests()}
    assert schemes <= {"file", "data"}, f"the page made network requests: {sorted(schemes)}"
    base = shots[0]  # no robot yet: only the legend's swatches have robot colours
    area = SIZE[0] * SIZE[1]
    grown = {k: {c: shots[k][c] - base[c] for c in base} for k in shots}
    assert 2000 < grown[1]["transit"] < 0.25 * area and grown[1]["structure"] < 100
    assert 2000 < grown[2]["structure"] < 0.25 * area and grown[2]["transit"] < 100
    assert grown[12]["structure"] > 2 * grown[2]["structure"] and grown[12]["transit"] < 100
    assert titles[0].endswith("reach10.yaml: initial state")
    assert REACH10_LABELS[0] in titles[1] and REACH10_LABELS[-1] in titles[12]


@pytest.mark.slow
@pytest.mark.browser
def test_png_command_shows_the_final_structure(plan10, tmp_path):
    png = tmp_path / "reach10.png"
    done = run_cli("view", REACH10, "--plan", plan10, "--png", png, "--no-serve", timeout=120)
    assert done.returncode == 0, done.stderr
    counts = colour_pixels(png.read_bytes())
    assert counts["structure"] > 6000 and counts["transit"] < 1000


# --- exported meshes -----------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".glb", ".stl", ".obj"])
def test_exported_mesh_has_the_final_robots_volume_and_bounds(plan10, states10, tmp_path, suffix):
    out = tmp_path / f"final{suffix}"
    done = run_cli("view", REACH10, "--plan", plan10, "--mesh", out, "--no-serve", timeout=120)
    assert done.returncode == 0, done.stderr
    mesh = trimesh.load(out, force="mesh")
    final = states10[-1].robots
    assert mesh.volume == pytest.approx(len(final) * meshes.robot_volume(), rel=1e-4)
    cells = np.array([c for r in final for c in r.cells], dtype=float)
    half = meshes.CONNECTOR / 2
    assert mesh.bounds == pytest.approx(np.array([cells.min(axis=0) - half, cells.max(axis=0) + half]), abs=1e-4)


def test_unknown_mesh_suffix_is_one_line_bad_input(tmp_path):
    done = run_cli("view", REACH6, "--mesh", tmp_path / "final.ply", "--no-serve")
    assert done.returncode == 2
    assert re.fullmatch(r".*final\.ply:1:1: unknown mesh format '\.ply'.*\n", done.stderr)


# --- bad plans and the live server ---------------------------------------------------------


@pytest.mark.slow
def test_bad_plan_is_reported_like_validate_before_any_server(plan10, tmp_path):
    bad = tmp_path / "bad.txt"
    lines = REACH10_LABELS[:1] + REACH10_LABELS[2:]  # the second insertion finds the aperture taken
    bad.write_text("\n".join(lines) + "\n")
    validated = run_cli("validate", REACH10, bad)
    viewed = run_cli("view", REACH10, "--plan", bad, timeout=30)  # would serve until Ctrl-C if it got that far
    assert validated.returncode == viewed.returncode == 4
    assert viewed.stderr == validated.stderr and viewed.stderr.count("\n") == 1
    assert "step 2 (insert_px" in viewed.stderr and viewed.stdout == ""


def _first_line(process: subprocess.Popen, timeout: float) -> str:
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.append(process.stdout.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    assert lines and lines[0], "the viewer printed no URL in time"
    return lines[0]


@pytest.mark.slow
@pytest.mark.browser
def test_live_server_serves_the_scene_on_loopback_then_stops(plan10):
    command = [sys.executable, "-m", "inchworm.cli.main", "view", str(REACH10), "--plan", str(plan10)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = re.search(r"http://\S+", _first_line(process, 30))[0]
        host, port = re.match(r"http://([\d.]+):(\d+)/", url).groups()
        assert host == "127.0.0.1"
        with urllib.request.urlopen(url, timeout=10) as reply:
            assert reply.status == 200 and b"MeshCat" in reply.read()
        with pytest.raises(OSError):  # bound to 127.0.0.1 alone, not to every address
            socket.create_connection(("127.0.0.2", int(port)), timeout=2).close()
        with Browser(*SIZE) as browser:
            browser.open(url)
            groups = "viewer.scene_tree.find(['meshcat', 'inchworm', 'robots']).object.children.length"
            deadline = time.monotonic() + 20
            while browser.evaluate(groups) == 0:
                assert time.monotonic() < deadline, "the live page received no robots"
                time.sleep(0.2)
            labels = browser.evaluate(
                "Object.keys(viewer.scene_tree.find(['Cameras', 'default', 'rotated', '<object>', "
                "'inchworm_hud', 'labels']).children).length")
            assert labels == 13
            time.sleep(1.0)  # the plan plays on the live page too
            moment = browser.evaluate("[viewer.animator.time, viewer.animator.actions.map("
                                      "a => [a.getRoot().parent.name + '/' + a.getRoot().name, a.getRoot().visible])]")
            state = min(12, math.floor(moment[0] + 1e-6))
            assert moment[0] > 0.5 and all(shown == _spans_state(node, state) for node, shown in moment[1])
        servers = child_processes(process.pid)
        assert servers, "the meshcat server runs as a child process"
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=15) == 0
        assert "stopped" in process.stdout.read()
        assert all(not alive(pid) for pid in servers), "the meshcat server was left running"
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
