"""The reach map and the 'no plan' reason: the boxed fixpoint, the one line, and that the reason holds."""

from __future__ import annotations

import colorsys
import io
import json
import random
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from conftest import EXAMPLES, run_cli
from sites import random_sites
import inchworm
from inchworm.compiler.reach import (
    boxed_reach,
    canonical_poses,
    crop,
    first_reach_poses,
    missing_parts,
    reach_map,
    unreachable_reason,
)
from inchworm.compiler.reachability import relaxed_reach
from inchworm.errors import ExitCode, InputError, LimitError, NoPlanError
from inchworm.model.geometry import Pose
from inchworm.planner import PlanOptions, find_plan
from inchworm.planner.fast_downward import plan_task
from inchworm.viewer import palette
from inchworm.viewer.browser import Browser

PACKS = (("paper",), ("paper", "bridge"))
CHECKED = 20  # unreachable random tasks searched exhaustively


def _aperture(rng: random.Random, size: list[int]) -> list[int]:
    """An entry pose: on a wall at z = 1 mostly, anywhere it fits otherwise (along x or y)."""
    along = rng.randrange(2)
    if rng.random() < 0.7:
        at = [0, 0, 1]
        at[1 - along] = rng.randrange(size[1 - along])
    else:
        at = [rng.randrange(0, size[i] - (3 if i == along else 0)) for i in range(2)] + [rng.randrange(1, size[2])]
    return at + [along]


def _cell(rng: random.Random, size: list[int]) -> list[int]:
    return [rng.randrange(s) for s in size]


def _near(rng: random.Random, size: list[int], around: list[int]) -> list[int]:
    """A random cell, within 3 steps of each coordinate of ``around`` half the time."""
    if rng.random() < 0.5:
        return _cell(rng, size)
    return [min(max(around[i] + rng.randint(-1, 3), 0), size[i] - 1) for i in range(3)]


def _goal(rng: random.Random, size: list[int], around: list[int]) -> str:
    kind = rng.choice(("reach", "reach", "occupied", "robots"))
    if kind == "reach":
        return f"  reach: {_near(rng, size, around)}\n"
    if kind == "occupied":
        return "  occupied: [" + ", ".join(str(_near(rng, size, around)) for _ in range(rng.randint(1, 2))) + "]\n"
    axis = rng.randrange(2)
    origin = _near(rng, [s - (3 if i == axis else 0) for i, s in enumerate(size)], around)
    return f"  robots: [{{at: {origin}, axis: {'xyz'[axis]}}}]\n"


def random_problem(rng: random.Random) -> str:
    """A small room: GS 4-6 per side, random obstacles, one or two apertures, one goal part."""
    size = [rng.randint(4, 6) for _ in range(3)]
    text = f"grid: {size}\nrobots: {rng.randint(1, 3)}\napertures:\n"
    apertures = [_aperture(rng, size) for _ in range(rng.choice((1, 1, 2)))]
    text += "".join(f"  - {{at: {a[:3]}, axis: {'xyz'[a[3]]}}}\n" for a in apertures)
    cells = [_cell(rng, size) for _ in range(rng.randint(0, 6))]
    if cells:
        text += "obstacles:\n  - {cells: [" + ", ".join(map(str, cells)) + "]}\n"
    return text + "goal:\n" + _goal(rng, size, apertures[0][:3])


def random_tasks(count: int, seed: int, directory: Path):
    """Loadable random tasks (problems the loader refuses are skipped), each with one of PACKS."""
    rng = random.Random(seed)
    made = 0
    while made < count:
        path = directory / f"random{made}.yaml"
        path.write_text(random_problem(rng))
        try:
            task = inchworm.load(path, rng.choice(PACKS))
        except InputError:
            continue
        made += 1
        yield task


def _grid(reach, mask: np.ndarray) -> np.ndarray:
    p = reach.space.pad
    return mask.reshape(reach.space.shape)[p:-p, p:-p, p:-p]


@pytest.mark.parametrize("name", ["bridge", "cube", "pipe", "reach8", "terrain"])
def test_the_box_gives_the_whole_grids_fixpoint(name):
    for packs in PACKS:
        task = inchworm.load(EXAMPLES / f"{name}.yaml", packs)
        boxed, _ = boxed_reach(task.problem, task.actions, task.variant)
        whole = relaxed_reach(task.problem, task.actions, task.variant, open_support=True)
        assert boxed.complete and whole.complete
        found = reach_map(task.problem, task.actions, task.variant)  # open supports, as the pre-check
        assert np.array_equal(found.transit, _grid(whole, whole.transit))
        assert np.array_equal(found.structure & ~_grid(whole, whole.fixed), _grid(whole, whole.structure))
        assert found.count > 0


@pytest.mark.parametrize("name", ["bridge", "cube"])
def test_every_variant_reaches_the_same_points_and_poses(name):
    """Why the pre-check may run in CaCo alone: the variants fold and name, they do not move differently."""
    for packs in PACKS:
        maps = [inchworm.load(EXAMPLES / f"{name}.yaml", packs, v).reach_map() for v in ("caco", "ncaco", "canco", "ncanco")]
        for other in maps[1:]:
            assert np.array_equal(other.transit, maps[0].transit)
            assert np.array_equal(other.structure, maps[0].structure)
            assert np.array_equal(other.poses, maps[0].poses)


def test_the_bridge_with_paper_alone_gives_the_reason():
    task = inchworm.load(EXAMPLES / "bridge.yaml", ["paper"])
    assert unreachable_reason(task.problem, task.specs) == (
        "no plan: no connector can reach any point next to (11, 4, 0) with paper from the aperture at (0, 0, 1); "
        "nearest reachable: (7, 4, 0) (4 steps away)")
    task = inchworm.load(EXAMPLES / "bridge.yaml", ["paper", "bridge"])
    assert unreachable_reason(task.problem, task.specs) is None


def test_a_pose_goal_names_the_nearest_pose_along_its_axis():
    task = inchworm.load(EXAMPLES / "cube.yaml", ["paper"])
    line = unreachable_reason(task.problem, task.specs)
    assert line.startswith("no plan: no robot can lie at the goal pose (4, 0, 1) along z (and 7 more goal parts) "
                           "with paper from the aperture at (0, 0, 1); nearest reachable pose along z: none"), line


@pytest.mark.fd
@pytest.mark.slow
def test_every_goal_called_unreachable_has_no_plan_by_exhaustive_search(tmp_path):
    """Fast Downward's blind A* through the translator, never our FDR (it prunes with the same relaxation)."""
    confirmed, by_robots, reachable, open_ = 0, 0, 0, 0
    for task in random_tasks(50, seed=18, directory=tmp_path):
        line = unreachable_reason(task.problem, task.specs, seconds=None)
        if line is None:
            reachable += 1
            continue
        if confirmed + open_ == CHECKED:
            continue
        assert line.startswith("no plan: ") and "\n" not in line
        options = PlanOptions(planner="fd", search="astar-blind", via="pddl", time_limit=30)
        try:
            found = plan_task(task, options)
        except NoPlanError:
            confirmed += 1
            by_robots += "can be placed" in line
            continue
        except LimitError:
            open_ += 1
            continue
        raise AssertionError(f"{task.problem.path}: called unreachable ({line}), but Fast Downward found "
                             f"{len(found.steps)} steps:\n" + Path(task.problem.path).read_text())
    assert confirmed >= CHECKED - 3 and reachable >= 8 and by_robots >= 3, (confirmed, by_robots, reachable, open_)


def test_plan_refuses_an_unreachable_goal_in_one_line_with_exit_1(tmp_path):
    done = run_cli("plan", EXAMPLES / "bridge.yaml", "-o", tmp_path / "out", "--time-limit", "60", timeout=120)
    assert done.returncode == ExitCode.NO_PLAN, done.stdout + done.stderr
    assert done.stderr.strip() == ("no plan: no connector can reach any point next to (11, 4, 0) with paper "
                                   "from the aperture at (0, 0, 1); nearest reachable: (7, 4, 0) (4 steps away)")
    assert not (tmp_path / "out" / "plan.txt").exists()


def test_stats_and_the_api_count_the_same_points():
    task = inchworm.load(EXAMPLES / "bridge.yaml", ["paper", "bridge"])
    assert task.reach_map().count == 342
    done = run_cli("stats", EXAMPLES / "bridge.yaml", "--actions", "paper", "bridge", "--json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["reachable_points"] == 342


@pytest.mark.slow
def test_reach_prints_the_counts_and_what_bridge_adds():
    done = run_cli("reach", EXAMPLES / "bridge.yaml", "--compare", "bridge", "--no-serve")
    assert done.returncode == 0, done.stderr
    base, both = done.stdout.splitlines()
    assert base.startswith("paper: 76 reachable points of 455; goal unreachable: no connector can reach any point "
                           "next to (11, 4, 0) with paper from the aperture at (0, 0, 1)")
    assert both == "paper+bridge: 342 reachable points, 266 added by bridge; goal reachable " \
                   "(the relaxation does not rule it out)"


def _hue_pixels(png: bytes, style) -> int:
    """Pixels of a lit surface in ``style``'s hue (within 10 degrees)."""
    image = Image.open(io.BytesIO(png)).convert("RGB").convert("HSV")
    hsv = np.asarray(image, dtype=float) / 255
    hue, strong = hsv[..., 0] * 360, (hsv[..., 1] > 0.45) & (hsv[..., 2] > 0.3)
    expected = colorsys.rgb_to_hsv(*style.rgb)[0] * 360
    return int(np.sum(strong & (np.abs((hue - expected + 180) % 360 - 180) < 10)))


@pytest.mark.browser
@pytest.mark.slow
def test_the_page_draws_the_points_and_the_legend_in_both_colours(tmp_path):
    pages = {}
    for name, extra in (("paper", ()), ("compare", ("--compare", "bridge"))):
        page = tmp_path / f"{name}.html"
        done = run_cli("reach", EXAMPLES / "bridge.yaml", *extra, "--html", page, "--no-serve", timeout=120)
        assert done.returncode == 0, done.stderr
        pages[name] = page
    shots, titles = {}, {}
    with Browser(1280, 800) as browser:
        for name, page in pages.items():
            browser.open(page.as_uri())
            browser.evaluate("inchworm.ready")
            shots[name] = {s.label: _hue_pixels(browser.screenshot(), s) for s in (palette.REACH, palette.REACH_ADDED)}
            titles[name] = browser.evaluate("document.title")
        schemes = {url.split(":", 1)[0] for url in browser.requests()}
    assert schemes <= {"file", "data"}
    reach, added = palette.REACH.label, palette.REACH_ADDED.label
    assert shots["paper"][reach] > 3000 and shots["paper"][added] < 50, shots
    assert shots["compare"][reach] > 2000 and shots["compare"][added] > 3 * shots["compare"][reach], shots
    assert "paper: 76 points · goal unreachable" in titles["paper"]
    assert "paper+bridge: 342 points (+266 by bridge) · goal reachable" in titles["compare"]


@pytest.mark.slow
def test_a_high_target_at_gs_100_is_refused_before_any_search(tmp_path):
    """paper never leaves the floor: the pre-check answers in about a CPU second, where the translator
    alone would take minutes on this million-cell task (benchmarks/reach.py)."""
    problem = tmp_path / "high100.yaml"
    problem.write_text("grid: 100\nrobots: 100\napertures: [{at: [0, 0, 1], axis: x}]\ngoal: {reach: [50, 50, 50]}\n")
    done = run_cli("plan", problem, "--planner", "fd", "--time-limit", "120", "-o", tmp_path / "out", timeout=200)
    assert done.returncode == ExitCode.NO_PLAN, done.stdout + done.stderr
    assert done.stderr.strip() == ("no plan: no connector can reach any point next to (50, 50, 50) with paper from "
                                   "the aperture at (0, 0, 1); nearest reachable: (50, 50, 1) (49 steps away)")


@pytest.mark.slow
def test_the_authoring_table_is_what_reach_counts():
    """docs/authoring.md, "What bridge adds to paper": every example's row, recomputed."""
    doc = (EXAMPLES.parent / "docs" / "authoring.md").read_text()
    section = doc.split("### What bridge adds to paper", 1)[1].split("\n#", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    assert sorted(r.split("`")[1] for r in rows) == sorted(p.name for p in EXAMPLES.glob("*.yaml"))
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        paper = inchworm.load(EXAMPLES / cells[0].strip("`"), ["paper"])
        both = inchworm.load(EXAMPLES / cells[0].strip("`"), ["paper", "bridge"])
        base, more = paper.reach_map(), both.reach_map()
        counts = [int(c.strip("*").replace(",", "")) for c in cells[2:5]]
        assert counts == [base.count, more.count, int((more.points & ~base.points).sum())], row
        verdicts = ["no" if missing_parts(t.problem, m) else "yes" for t, m in ((paper, base), (both, more))]
        assert cells[5:7] == verdicts, row


# --- sites: transit robots start reached, closed apertures insert nothing, failed robots block -----

CLOSED_ON_SITE = """
grid: [9, 1, 3]
robots: 2
apertures:
  - {at: [0, 0, 1], axis: x, closed: true}
structure:
  - {at: [4, 0, 0], axis: x}
transit:
  - {name: t1, at: [0, 0, 1], axis: x}
"""
WALK = [f"(traverse_px x{i} x{i + 1} x{i + 2} x{i + 3} x{i + 4} y0 z0 z1)" for i in range(4)]


def _site(tmp_path: Path, text: str, name: str = "site.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return inchworm.load(path, ["paper"])


def test_all_apertures_closed_but_a_transit_robot_can_still_reach_the_goal(tmp_path):
    task = _site(tmp_path, CLOSED_ON_SITE + "goal:\n  reach: [8, 0, 1]\n")
    assert unreachable_reason(task.problem, task.specs) is None
    assert task.validate(WALK).ok
    found = task.reach_map()
    assert found.holds((7, 0, 1)) and not found.holds((8, 0, 2)) and found.has_pose(Pose((4, 0, 1), 0))


def test_all_apertures_closed_and_nothing_on_site_can_reach_the_goal(tmp_path):
    blocked = CLOSED_ON_SITE + "failed:\n  - {name: f1, at: [4, 0, 1], axis: x}\n"
    task = _site(tmp_path, blocked + "goal:\n  reach: [8, 0, 2]\n")
    assert unreachable_reason(task.problem, task.specs) == (
        "no plan: no connector can reach any point next to (8, 0, 2) with paper from the aperture at (0, 0, 1) "
        "(closed) and transit robot t1; nearest reachable: (7, 0, 0) (3 steps away)")
    assert not task.validate(WALK[:1]).ok
    open_ = _site(tmp_path, blocked.replace(", closed: true", "") + "goal:\n  reach: [8, 0, 2]\n", "open.yaml")
    assert unreachable_reason(open_.problem, open_.specs) is not None  # robots entering would be stuck behind it too


def test_a_goal_held_by_a_failed_robot_is_the_reason_before_the_relaxation(tmp_path):
    task = _site(tmp_path, CLOSED_ON_SITE + "failed:\n  - {name: f1, at: [4, 0, 1], axis: x}\n"
                 "goal:\n  occupied: [[5, 0, 1]]\n")
    line = "no plan: goal cell [5, 0, 1] is held by failed robot f1"
    assert unreachable_reason(task.problem, task.specs) == line
    with pytest.raises(NoPlanError, match=re.escape(line)):
        find_plan(task, PlanOptions(planner="fd", time_limit=60))


@pytest.mark.fd
@pytest.mark.slow
def test_every_site_goal_called_unreachable_has_no_plan_by_exhaustive_search(tmp_path):
    """Random sites (transit robots, failed robots, closed apertures): no task the relaxation calls unreachable
    has a plan (blind A* through the translator must exhaust it), and some it calls reachable do."""
    confirmed, planned, failed, closed = 0, 0, 0, 0
    specs = inchworm.load(EXAMPLES / "reach8.yaml", ["paper"]).specs
    for problem in random_sites(24, 11, specs, tmp_path):
        failed += bool(problem.failed)
        closed += any(a.closed for a in problem.apertures)
        task = inchworm.load(problem.path, ["paper"])
        line = unreachable_reason(task.problem, task.specs, seconds=None)
        options = PlanOptions(planner="fd", search="astar-blind", via="pddl", time_limit=30)
        try:
            found = plan_task(task, options)
        except NoPlanError:
            assert line is None or (line.startswith("no plan: ") and "\n" not in line)
            confirmed += line is not None
            continue
        except LimitError:
            continue
        if line is not None:
            raise AssertionError(f"{task.problem.path}: called unreachable ({line}), but Fast Downward found "
                                 f"{len(found.steps)} steps:\n" + Path(task.problem.path).read_text())
        planned += 1
    assert confirmed >= 8 and planned >= 8 and failed >= 3 and closed >= 6, (confirmed, planned, failed, closed)


# One line robot, one robot in transit on it, and a robot dead on the only aperture: nobody else comes in.
SHUT_OUT = """
grid: [17, 3, 5]
robots: 6
apertures:
  - {at: [0, 0, 1], axis: x}
structure:
  - {name: r1, at: [4, 0, 0], axis: x}
transit:
  - {name: r3, at: [4, 0, 1], axis: x}
failed:
"""
BLIND = PlanOptions(planner="fd", search="astar-blind", via="pddl", time_limit=60)


@pytest.mark.fd
def test_a_robot_dead_on_the_only_aperture_leaves_too_few_robots_to_place(tmp_path, cli):
    """The goal takes two more line robots; only the one in transit is left. Blind search exhausts the site;
    one robot's worth nearer, it plans; with the dead robot off the aperture, robots enter and nothing is proven."""
    dead = "  - {name: r2, at: [0, 0, 1], axis: x}\n"
    far = _site(tmp_path, SHUT_OUT + dead + "goal:\n  reach: [15, 0, 0]\n", "far.yaml")
    line = ("no plan: reaching any point next to (15, 0, 0) with paper takes more than 1 robot placed as structure, "
            "and only 1 robot can be placed (transit robot r3; none of the 6 outside can enter by the aperture at "
            "(0, 0, 1)); nearest reachable with them: (11, 0, 0) (4 steps away)")
    assert unreachable_reason(far.problem, far.specs) == line
    with pytest.raises(NoPlanError) as exhausted:
        plan_task(far, BLIND)
    assert exhausted.value.proof
    run = cli("plan", far.problem.path, "-o", tmp_path / "out", "--time-limit", "30")
    assert run.returncode == ExitCode.NO_PLAN and run.stderr.strip().splitlines() == [line], run.stderr
    near = _site(tmp_path, SHUT_OUT + dead + "goal:\n  reach: [11, 0, 0]\n", "near.yaml")
    assert unreachable_reason(near.problem, near.specs) is None
    assert near.validate(plan_task(near, BLIND).steps).ok
    aside = _site(tmp_path, SHUT_OUT + "  - {name: r2, at: [12, 2, 0], axis: x}\ngoal:\n  reach: [15, 0, 0]\n",
                  "aside.yaml")
    assert unreachable_reason(aside.problem, aside.specs) is None


@pytest.mark.fd
def test_more_goal_poses_left_than_robots_to_place_has_no_plan(tmp_path):
    """Two goal poses: the transit robot's own, and the next line robot's; the aperture closed."""
    text = SHUT_OUT.replace("axis: x}\nstructure", "axis: x, closed: true}\nstructure").replace("failed:\n", "")
    task = _site(tmp_path, text + "goal:\n  robots:\n    - {at: [8, 0, 0], axis: x}\n"
                 "    - {at: [4, 0, 1], axis: x}\n")
    assert unreachable_reason(task.problem, task.specs) == (
        "no plan: 2 goal poses are not held by the structure, and only 1 robot can be placed (transit robot r3; "
        "none of the 6 outside can enter by the aperture at (0, 0, 1))")
    with pytest.raises(NoPlanError) as exhausted:
        plan_task(task, BLIND)
    assert exhausted.value.proof
    one = _site(tmp_path, text + "goal:\n  robots:\n    - {at: [8, 0, 0], axis: x}\n", "one.yaml")
    assert unreachable_reason(one.problem, one.specs) is None
    assert one.validate(plan_task(one, BLIND).steps).ok


def test_the_box_gives_the_whole_grids_fixpoint_on_a_site(tmp_path):
    """The box spans the transit robots and keeps closed apertures closed and failed robots in place (paper's
    box leaves out the room's upper part)."""
    line = "".join(f"  - {{at: [{x}, 6, 0], axis: x}}\n" for x in range(4, 29, 4))
    text = ("grid: [36, 12, 24]\nrobots: 2\napertures:\n  - {at: [0, 6, 1], axis: x, closed: true}\n"
            f"structure:\n{line}transit:\n  - {{name: t1, at: [28, 6, 1], axis: x}}\n"
            "failed:\n  - {name: f1, at: [20, 6, 1], axis: x}\ngoal:\n  reach: [35, 6, 1]\n")
    task = _site(tmp_path, text)
    boxed, _ = boxed_reach(task.problem, task.actions, task.variant)
    assert boxed.space.size[2] < task.problem.size[2]
    whole = relaxed_reach(task.problem, task.actions, task.variant, open_support=True)
    found = reach_map(task.problem, task.actions, task.variant)
    assert np.array_equal(found.transit, _grid(whole, whole.transit))
    assert np.array_equal(found.structure & ~_grid(whole, whole.fixed), _grid(whole, whole.structure))
    assert found.holds((31, 6, 1)) and not found.holds((20, 6, 1))
    cropped = crop(task.problem, np.array([0, 2, 0]), np.array([35, 10, 10]))
    assert [a.closed for a in cropped.apertures] == [True] and cropped.apertures[0].pose.origin == (0, 4, 1)
    assert cropped.transit[0].cells[0] == (28, 4, 1) and cropped.failed[0].cells[0] == (20, 4, 1)


# A placement that failed at the end of the floor line: the robot lies dead on it, and nothing can ride past.
DEAD_ON_THE_LINE = """
grid: [17, 5, 7]
robots: 8
apertures:
  - {at: [0, 0, 1], axis: x}
structure:
  - {name: s1, at: [4, 0, 0], axis: x}
  - {name: s2, at: [8, 0, 0], axis: x}
failed:
  - {name: f1, at: [9, 0, 1], axis: x}
goal:
  robots:
    - {at: [13, 0, 0], axis: x}
"""


@pytest.mark.fd
@pytest.mark.slow
def test_a_robot_stands_only_on_structure_that_does_not_go_on_into_it(tmp_path):
    """Posts and beams still rise past the dead robot, and posts hang back down to the floor beyond it, but no
    floor line lies there to ride on: a rider's supports are post tops, not post cells it would share. Without
    that rule the relaxation lets riders lie on four posts' cells side by side and proves nothing; blind A*
    through the translator exhausts the site."""
    path = tmp_path / "dead.yaml"
    path.write_text(DEAD_ON_THE_LINE)
    task = inchworm.load(path, ["paper", "bridge"])
    line = ("no plan: no robot can lie at the goal pose (13, 0, 0) along x with paper+bridge from the aperture at "
            "(0, 0, 1); nearest reachable pose along x: (13, 0, 4) (4 steps away)")
    assert unreachable_reason(task.problem, task.specs, seconds=None) == line
    loose = relaxed_reach(task.problem, task.actions, task.variant)
    tight = relaxed_reach(task.problem, task.actions, task.variant, open_support=True)
    assert tight.structure.sum() < loose.structure.sum()
    assert _lies_along_x(loose, task.variant, (13, 0, 0)) and not _lies_along_x(tight, task.variant, (13, 0, 0))
    with pytest.raises(NoPlanError) as exhausted:
        plan_task(task, PlanOptions(planner="fd", search="astar-blind", via="pddl", time_limit=240))
    assert exhausted.value.proof


def _lies_along_x(reach, variant, origin: tuple[int, int, int]) -> bool:
    """Whether the whole grid's fixpoint ``reach`` puts a robot at ``origin`` along x."""
    poses = canonical_poses(reach, variant)
    return bool(((poses[:, :3] == origin).all(axis=1) & (poses[:, 3] == 0)).any())


# a bridge over a wall 8 high at GS 30 (the benchmark's bridge-gs30-h8), the target on its far face
EIGHT_HIGH = {"grid": [30, 30, 30], "robots": 30, "apertures": [{"at": [0, 0, 1], "axis": "x"}],
              "obstacles": [{"box": {"min": [15, 0, 0], "max": [17, 29, 7]}}], "goal": {"reach": [18, 7, 3]}}


def _swapped(problem: dict) -> dict:
    """The same problem with x and y swapped."""
    swap = lambda c: [c[1], c[0], c[2]]  # noqa: E731
    box = problem["obstacles"][0]["box"]
    return dict(problem, apertures=[{"at": swap(a["at"]), "axis": "y"} for a in problem["apertures"]],
                obstacles=[{"box": {"min": swap(box["min"]), "max": swap(box["max"])}}],
                goal={"reach": swap(problem["goal"]["reach"])})


@pytest.mark.parametrize("swap", [False, True])
def test_the_first_reach_pose_is_the_post_hung_from_a_beam_over_the_wall(swap, tmp_path):
    """Over a wall 8 high the relaxation first puts a robot next to the far face's target by a post hung from a
    line at z = 8; every pose it names holds a point next to the target, clear of the wall; copies agree."""
    problem = _swapped(EIGHT_HIGH) if swap else EIGHT_HIGH
    path = tmp_path / "eight.yaml"
    path.write_text(yaml.safe_dump(problem))
    task = inchworm.load(path, ("paper", "bridge"))
    poses = first_reach_poses(task.problem, task.specs)
    assert poses[0] == Pose((7, 18, 4) if swap else (18, 7, 4), 2)
    near = set(task.problem.reach_cells())
    assert all(near & set(p.cells()) and not any(task.problem.forbidden(c) for c in p.cells()) for p in poses)


def test_no_reach_pose_without_a_reach_target():
    task = inchworm.load(EXAMPLES / "cube.yaml", ("paper", "bridge"))
    assert first_reach_poses(task.problem, task.specs) == []
