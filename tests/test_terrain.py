"""Terrain: meshes and heightmaps to cells (known solids, ties, a naive reference), the
problem file's forms and their errors, the examples planned, the mesh drawn in the page."""

from __future__ import annotations

import io
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import inchworm
import trimesh
from PIL import Image

from conftest import EXAMPLES, run_cli
from inchworm.cli.main import main
from inchworm.errors import ExitCode
from inchworm.model.problem import load_problem
from inchworm.model.terrain import heightmap_cells, shell, solid, voxelise
from inchworm.viewer import palette
from inchworm.viewer.browser import Browser

sys.path.insert(0, str(EXAMPLES))
import make_terrain  # noqa: E402  (the examples' generator script)


def _problem(tmp_path: Path, obstacles: str, grid: str = "[20, 20, 20]", goal: str = "reach: [19, 19, 0]",
             extra: str = "", aperture: str = "[0, 0, 1]", robots: int = 2) -> Path:
    path = tmp_path / "site.yaml"
    path.write_text(f"grid: {grid}\nrobots: {robots}\napertures:\n  - {{at: {aperture}, axis: x}}\n"
                    f"obstacles:\n{obstacles}\n{extra}goal:\n  {goal}\n")
    return path


def _cells(grid: np.ndarray) -> set[tuple[int, int, int]]:
    return set(map(tuple, np.argwhere(grid).tolist()))


def _refused(path: Path, capsys, location: str, fragment: str) -> str:
    """Loading ``path`` from the command line fails with one line ``LOCATION: ...fragment...``, exit 2."""
    code = main(["compile", str(path), "-o", str(path.parent / "out")])
    err = capsys.readouterr().err
    assert code == ExitCode.BAD_INPUT, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{path}:{location}: "), err
    assert fragment in lines[0], lines[0]
    assert not (path.parent / "out").exists()
    return lines[0]


# --- voxelisation of known solids ---------------------------------------------------------


@pytest.mark.parametrize("low, high", [((2.5, 3.5, -0.5), (7.5, 9.5, 4.5)), ((2, 4, 0), (7, 9, 4))])
def test_a_box_mesh_gives_exactly_the_box_cells(low, high):
    mesh = trimesh.creation.box(bounds=[low, high])
    cells = _cells(voxelise(mesh.triangles, (20, 20, 20), watertight=True))
    first, last = np.ceil(low).astype(int), np.floor(high).astype(int)
    expected = {(x, y, z) for x in range(first[0], last[0] + 1) for y in range(first[1], last[1] + 1)
                for z in range(first[2], last[2] + 1)}
    assert cells == expected


def test_a_sphere_holds_its_volume_within_two_percent():
    radius, centre = 11.3, np.array([15.2, 14.7, 15.1])
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=radius)
    sphere.apply_translation(centre)
    inside = solid(sphere.triangles, (31, 31, 31)).sum()
    assert inside == pytest.approx(sphere.volume, rel=0.02)
    assert sphere.volume == pytest.approx(4 / 3 * math.pi * radius**3, rel=0.002)
    # the whole rule adds the points closer than half a cell outside: the sphere grown by 1/2
    blocked = voxelise(sphere.triangles, (31, 31, 31), watertight=True).sum()
    assert blocked == pytest.approx(4 / 3 * math.pi * (radius + 0.5) ** 3, rel=0.02)


def test_rays_through_edges_and_vertices_count_once():
    """An octahedron with its vertices on lattice points: many vertical lines pass exactly
    through its edges and vertices; off the surface, inside is |x| + |y| + |z| < r."""
    r, c = 5, np.array([8, 8, 8])
    mesh = trimesh.Trimesh(np.array([[r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0], [0, 0, r], [0, 0, -r]]) + c,
                           [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    assert mesh.is_watertight and mesh.volume > 0
    points = np.argwhere(np.ones((17, 17, 17), dtype=bool))
    norm = np.abs(points - c).sum(axis=1).reshape(17, 17, 17)
    inside = solid(mesh.triangles, (17, 17, 17))
    assert np.array_equal(inside[norm != r], (norm < r)[norm != r])
    flipped = trimesh.Trimesh(mesh.vertices, mesh.faces[:, ::-1])  # inside-out: the winding is -1
    assert np.array_equal(solid(flipped.triangles, (17, 17, 17))[norm != r], (norm < r)[norm != r])


@pytest.mark.slow
def test_the_rule_equals_a_signed_distance_over_every_point():
    """The naive reference: trimesh's signed distance of every lattice point (positive inside)."""
    torus = trimesh.creation.torus(major_radius=6.2, minor_radius=2.3, major_sections=48, minor_sections=20)
    torus.apply_transform(trimesh.transformations.rotation_matrix(0.7, [1, 2, 0.5]))
    torus.apply_translation([10.3, 9.8, 10.1])
    size = (21, 20, 21)
    points = np.argwhere(np.ones(size, dtype=bool)).astype(float)
    reference = (trimesh.proximity.signed_distance(torus, points) > -0.5).reshape(size)
    assert np.array_equal(voxelise(torus.triangles, size, watertight=True), reference)


def test_an_open_sheet_blocks_one_layer_and_hollow_pipes_stay_hollow():
    sheet = trimesh.Trimesh([[0.7, 0.7, 3.2], [9.3, 0.7, 3.2], [9.3, 9.3, 3.2], [0.7, 9.3, 3.2]], [[0, 1, 2], [0, 2, 3]])
    cells = _cells(shell(sheet.triangles, (12, 12, 12)))
    assert cells == {(x, y, 3) for x in range(1, 10) for y in range(1, 10)}
    pipe = trimesh.creation.annulus(r_min=3, r_max=4, height=30, sections=64)
    pipe.apply_translation([8, 8, 5])  # axis along z, longer than the grid: its ends are dropped
    grid = voxelise(pipe.triangles, (16, 16, 10), watertight=pipe.is_watertight)
    assert pipe.is_watertight and not grid[8, 8].any() and grid[8, 12].all() and not grid[8, 15].any()


def test_a_dense_torus_blocks_its_volume_grown_by_half_a_cell():
    torus = trimesh.creation.torus(major_radius=10, minor_radius=4, major_sections=250, minor_sections=100)
    torus.apply_translation([15, 15, 15])
    assert len(torus.faces) == 50_000
    grid = voxelise(torus.triangles, (30, 30, 30), watertight=True)
    grown = 2 * math.pi**2 * 10 * 4.5**2  # the torus grown by half a cell
    assert grid.sum() == pytest.approx(grown, rel=0.03)


# --- heightmaps ---------------------------------------------------------------------------


def test_heightmap_is_indexed_x_then_y_and_leaves_the_rest_free(tmp_path):
    heights = np.array([[0, 1, 2], [3, 0, 1]], dtype=np.int64)  # 2 along x, 3 along y
    np.save(tmp_path / "ground.npy", heights)
    problem = load_problem(_problem(tmp_path, "  - {heightmap: ground.npy}", grid="[6, 5, 4]", goal="reach: [5, 4, 3]", aperture="[2, 4, 1]"))
    expected = {(x, y, z) for x in range(2) for y in range(3) for z in range(heights[x][y])}
    assert problem.obstacles == expected
    assert _cells(heightmap_cells(heights, (6, 5, 4))) == expected


def test_float_heights_round_up_and_png_rows_count_from_the_bottom(tmp_path):
    np.save(tmp_path / "ground.npy", np.array([[0.2, 1.0], [1.5, 2.000000001]]))
    problem = load_problem(_problem(tmp_path, "  - {heightmap: ground.npy}", grid="[6, 5, 4]", goal="reach: [5, 4, 3]", aperture="[2, 4, 1]"))
    assert problem.obstacles == {(0, 0, 0), (0, 1, 0), (1, 0, 0), (1, 0, 1), (1, 1, 0), (1, 1, 1)}
    image = np.array([[0, 10], [20, 30], [0, 50]], dtype=np.uint8)  # 3 rows (y from the top), 2 columns (x)
    Image.fromarray(image, mode="L").save(tmp_path / "ground.png")
    problem = load_problem(_problem(tmp_path, "  - {heightmap: ground.png, scale: 0.1}", grid="[6, 5, 6]",
                                    goal="reach: [5, 4, 3]", aperture="[2, 4, 1]"))
    heights = {(x, y): sum(1 for c in problem.obstacles if c[:2] == (x, y)) for x in range(2) for y in range(3)}
    assert heights == {(0, 0): 0, (1, 0): 5, (0, 1): 2, (1, 1): 3, (0, 2): 0, (1, 2): 1}


# --- the problem file ---------------------------------------------------------------------


def test_mesh_in_metres_is_scaled_and_offset_and_kept_for_the_viewer(tmp_path):
    trimesh.creation.box(bounds=[[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]]).export(tmp_path / "crate.ply")
    path = _problem(tmp_path, "  - {mesh: crate.ply, scale: 10, offset: [4, 5, 0]}\n  - {cells: [[0, 9, 0]]}")
    problem = load_problem(path)
    crate = {(x, y, z) for x in range(4, 8) for y in range(5, 8) for z in range(0, 2)}
    assert problem.obstacles == crate | {(0, 9, 0)}
    (surface,) = problem.terrain.surfaces
    assert surface.source == "crate.ply" and surface.role == "obstacle"
    assert np.allclose(surface.vertices.min(axis=0), [4, 5, 0]) and np.allclose(surface.vertices.max(axis=0), [7, 7, 1])
    assert problem.terrain.voxelise_seconds > 0


def test_goal_shape_is_its_surface_points(tmp_path):
    trimesh.creation.box(bounds=[[0, 0, 0], [0.2, 0.2, 0.3]]).export(tmp_path / "tower.stl")
    problem = load_problem(_problem(tmp_path, "  - {cells: [[19, 19, 19]]}",
                                    goal="occupied: {mesh: tower.stl, scale: 10, offset: [5, 5, 0]}", robots=10))
    box = {(x, y, z) for x in range(5, 8) for y in range(5, 8) for z in range(4)}
    assert set(problem.goal.occupied) == box - {(6, 6, 1), (6, 6, 2)}
    assert [s.role for s in problem.terrain.surfaces] == ["goal"]


def test_non_watertight_mesh_warns_in_one_line_and_keeps_the_shell(tmp_path, capsys):
    box = trimesh.creation.box(bounds=[[4, 4, 0], [8, 8, 3]])
    box.update_faces(np.arange(len(box.faces)) > 1)  # drop two triangles: a hole in one face
    box.export(tmp_path / "open.stl")
    path = _problem(tmp_path, "  - {mesh: open.stl}")
    assert main(["compile", str(path), "-o", str(tmp_path / "out")]) == ExitCode.OK
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{path}:6:12: warning: mesh 'open.stl' is not watertight"), lines
    obstacles = load_problem(path).obstacles
    capsys.readouterr()
    assert (4, 6, 1) in obstacles and (5, 6, 1) not in obstacles and (3, 6, 1) not in obstacles


def test_apertures_and_structure_on_terrain_are_refused_with_the_cell(tmp_path, capsys):
    np.save(tmp_path / "ground.npy", np.array([[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 3]]))
    path = _problem(tmp_path, "  - {heightmap: ground.npy}", extra="structure:\n  - {at: [1, 5, 1], axis: x}\n")
    _refused(path, capsys, "8:5", "meets an obstacle at [1, 5, 1]")
    trimesh.creation.box(bounds=[[1.5, -0.5, -0.5], [2.5, 0.5, 0.5]]).export(tmp_path / "rock.stl")
    path = _problem(tmp_path, "  - {mesh: rock.stl}")
    _refused(path, capsys, "4:5", "the aperture's rail meets an obstacle at [2, 0, 0]")


def _write_mesh(tmp_path: Path, name: str, content: bytes | trimesh.Trimesh) -> None:
    if isinstance(content, trimesh.Trimesh):
        content.export(tmp_path / name)
    else:
        (tmp_path / name).write_bytes(content)


@pytest.mark.parametrize("name, content, obstacle, token, fragment", [
    ("a.stl", None, "{mesh: missing.stl}", "missing", "cannot read mesh 'missing.stl': no such file"),
    ("bad.stl", b"solid x\n  facet normal oops\nendsolid\n" * 3, "{mesh: bad.stl}", "bad", "mesh 'bad.stl'"),
    ("bad.glb", b"\x00\x01garbage" * 10, "{mesh: bad.glb}", "bad", "cannot read mesh 'bad.glb'"),
    ("empty.obj", b"# nothing here\n", "{mesh: empty.obj}", "empty", "mesh 'empty.obj' holds no triangles"),
    ("far.stl", trimesh.creation.box(bounds=[[3, 3, 3], [4, 4, 4]]), "{mesh: far.stl, offset: [30, 0, 0]}", "far",
     "misses the grid [20, 20, 20]: in lattice units it spans [33, 3, 3] to [34, 4, 4]"),
    ("far.stl", trimesh.creation.box(bounds=[[3, 3, 3], [4, 4, 4]]), "{mesh: far.stl, scale: -1}", "-1",
     "scale must be positive"),
    ("far.stl", trimesh.creation.box(bounds=[[3, 3, 3], [4, 4, 4]]), "{mesh: far.stl, offset: [1, 2]}", "[1, 2]",
     "offset must be three numbers"),
    ("far.stl", trimesh.creation.box(bounds=[[3, 3, 3], [4, 4, 4]]), "{mesh: far.stl, scal: 2}", "scal",
     "unknown field 'scal' in an obstacle"),
    ("far.stl", trimesh.creation.box(bounds=[[3, 3, 3], [4, 4, 4]]), "{mesh: far.stl, box: {min: [1, 1, 1], max: [2, 2, 2]}}",
     "{", "an obstacle is one of"),
    ("g.npy", np.zeros((21, 3)), "{heightmap: g.npy}", "g.npy", "heightmap 'g.npy' is 21 by 3, larger than the grid's 20 by 20"),
    ("g.npy", np.array([[1.0, -2.0]]), "{heightmap: g.npy}", "g.npy", "negative height -2.0 at [0][1]"),
    ("g.npy", np.array([[1.0], [np.nan]]), "{heightmap: g.npy}", "g.npy", "holds nan at [1][0]: heights must be finite"),
    ("g.npy", np.array([1.0, 2.0]), "{heightmap: g.npy}", "g.npy", "must be a 2D array indexed [x][y], not of shape [2]"),
    ("g.npy", np.array([[{"a": 1}]], dtype=object), "{heightmap: g.npy}", "g.npy", "cannot read heightmap 'g.npy'"),
    ("g.npy", np.zeros((2, 2)), "{heightmap: g.npy, offset: [0, 0, 1]}", "offset", "'offset' does not apply to a 'heightmap'"),
    ("g.png", Image.new("L", (3, 3)), "{heightmap: g.png}", "g.png", "a PNG heightmap needs 'scale:'"),
    ("g.png", Image.new("RGB", (3, 3)), "{heightmap: g.png, scale: 1}", "g.png", "must be a grayscale PNG, not mode RGB"),
    ("g.tif", b"", "{heightmap: g.tif}", "g.tif", "heightmap 'g.tif' must be a .npy or .png file"),
])
def test_bad_terrain_is_one_line_on_the_offending_key(tmp_path, capsys, name, content, obstacle, token, fragment):
    """``token`` is where the message points: the offending key or value on the obstacle's line (line 6)."""
    if isinstance(content, np.ndarray):
        np.save(tmp_path / name, content, allow_pickle=True)
    elif isinstance(content, Image.Image):
        content.save(tmp_path / name)
    elif content is not None:
        _write_mesh(tmp_path, name, content)
    _refused(_problem(tmp_path, f"  - {obstacle}"), capsys, f"6:{5 + obstacle.index(token)}", fragment)


def test_bad_goal_shapes_are_refused(tmp_path, capsys):
    trimesh.creation.box(bounds=[[0, 0, 0], [0.3, 0.3, 0.3]]).export(tmp_path / "arch.stl")
    path = _problem(tmp_path, "  - {cells: [[19, 19, 19]]}", goal="occupied: {mesh: arch.stl, scale: 10, offset: [18, 0, 0]}")
    _refused(path, capsys, "8:20", "the goal shape 'arch.stl' reaches outside the grid [20, 20, 20]")
    path = _problem(tmp_path, "  - {cells: [[19, 19, 19]]}", goal="occupied: {mesh: arch.stl, scael: 10}")
    _refused(path, capsys, "8:30", "unknown field 'scael' in a goal shape")


# --- the examples -------------------------------------------------------------------------


def test_the_committed_scans_are_what_the_script_writes():
    """Same pixels and the same solid (triangle order may vary with scipy's convex hulls)."""
    outputs = make_terrain.outputs()
    assert np.array_equal(np.asarray(Image.open(EXAMPLES / "ridge.png")),
                          np.asarray(Image.open(io.BytesIO(outputs["ridge.png"])))), "run examples/make_terrain.py"
    committed = trimesh.load(EXAMPLES / "pipe.stl")
    fresh = trimesh.load(io.BytesIO(outputs["pipe.stl"]), file_type="stl")
    assert len(committed.faces) == len(fresh.faces) and np.allclose(committed.bounds, fresh.bounds, atol=1e-6)
    assert committed.volume == pytest.approx(fresh.volume, rel=1e-6) and committed.area == pytest.approx(fresh.area, rel=1e-6)


def _crosses_the_pipe(cells: set) -> bool:
    """Some connector stands above the pipe (x 8-11, up to z 3): the structure bridges over it."""
    return any(8 <= x <= 11 and z >= 4 for x, _, z in cells)


def _through_the_pass(cells: set) -> bool:
    """Some connector lies in the ridge's pass (x 5-8, y 5-8), the only way to the target."""
    return any(5 <= x <= 8 and 5 <= y <= 8 for x, y, _ in cells)


@pytest.mark.parametrize("example, packs, cells, route", [("pipe.yaml", ["paper", "bridge"], 77, _crosses_the_pipe),
                                                          ("terrain.yaml", ["paper"], 64, _through_the_pass)])
@pytest.mark.slow
def test_the_examples_plan_with_the_readme_commands(tmp_path, example, packs, cells, route):
    done = run_cli("plan", EXAMPLES / example, "--actions", *packs, "--via", "fdr", "--time-limit", "120",
                   "-o", tmp_path, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "accepted by the simulator" in done.stdout and done.stderr == ""
    task = inchworm.load(EXAMPLES / example, packs)
    replayed = task.validate(tmp_path / "plan.txt")
    assert replayed.ok and route({c for r in replayed.states[-1].robots for c in r.cells})
    stats = run_cli("stats", EXAMPLES / example, "--actions", *packs, "--json", timeout=120)
    assert stats.returncode == 0, stats.stderr
    report = json.loads(stats.stdout)
    assert report["obstacle_cells"] == cells and report["terrain_meshes"] == 1
    assert 0 < report["voxelise_seconds"] < 2


@pytest.mark.slow
@pytest.mark.browser
def test_the_page_draws_the_terrain_mesh_translucent_over_its_cells(tmp_path):
    page = tmp_path / "pipe.html"
    mesh = tmp_path / "pipe.glb"
    done = run_cli("view", EXAMPLES / "pipe.yaml", "--html", page, "--mesh", mesh, "--no-serve", timeout=120)
    assert done.returncode == 0, done.stderr
    faces = len(load_problem(EXAMPLES / "pipe.yaml").terrain.surfaces[0].faces)
    with Browser(1280, 800) as browser:
        browser.open(page.as_uri())
        browser.evaluate("inchworm.ready")
        found = browser.evaluate("""(() => {
            var out = {};
            viewer.scene.traverse(o => { if (o.isMesh && o.parent && o.parent.parent && o.parent.parent.name === 'terrain')
                out[o.parent.name] = [o.geometry.index ? o.geometry.index.count / 3 : 0, o.material.opacity,
                                      o.material.transparent, o.material.color.getHex()]; });
            var obstacles = viewer.scene.getObjectByName('obstacles');
            return {terrain: out, obstacles: !!obstacles};
        })()""")
    assert found["obstacles"]
    assert found["terrain"] == {"00": [faces, palette.TERRAIN.opacity, True, palette.TERRAIN.hex]}
    exported = trimesh.load(mesh, force="mesh", process=False)
    vertices = load_problem(EXAMPLES / "pipe.yaml").terrain.surfaces[0].vertices
    assert len(exported.faces) == faces  # no plan: only the terrain, in lattice units
    assert np.allclose(exported.bounds, [vertices.min(axis=0), vertices.max(axis=0)], atol=1e-5)
    rgba = [*(round(255 * c) for c in palette.TERRAIN.rgb), round(255 * palette.TERRAIN.opacity)]
    assert exported.visual.vertex_colors[0].tolist() == rgba
