"""inchworm sweep: a real Dask scheduler and worker, resumption after Ctrl-C, limits, figures, bad sweep files."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import inchworm
from conftest import assert_refused, run_cli
from inchworm.cli.main import main
from inchworm.planner import PLANNERS
from inchworm.sweep.instances import instances
from inchworm.sweep.jobs import jobs
from inchworm.sweep.results import COLUMNS, OUTCOMES, plan_path
from inchworm.sweep.spec import load_sweep
from inchworm.sweep.worker import run_job

DASK = Path(sys.executable).with_name("dask")
FIGURES = ("figure5a_coverage.png", "figure5b_translation_failures.png", "figure5c_search_failures.png",
           "figure6_coverage.png")

# With 300 named robots NCaNCo takes over 40 s of CPU to translate, far past 15 s; the others take 1-2 s.
SWEEP = """\
name: tiny
seed: 5
grid: [6]
robots: [6, 300]
variants: [caco, ncanco]
searches: [lama]
via: [pddl]
instances: 1
limits: {time: 15, memory: 3000}
"""


def write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def read_rows(path: Path) -> list[dict]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A ``dask scheduler`` and a ``dask worker`` as separate processes on 127.0.0.1; stopped at the end."""
    folder = tmp_path_factory.mktemp("dask")
    address_file = folder / "scheduler.json"
    common = {"cwd": folder, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True}
    scheduler = subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                  "--scheduler-file", str(address_file)], **common)
    worker = subprocess.Popen([str(DASK), "worker", "--scheduler-file", str(address_file), "--host", "127.0.0.1",
                               "--nthreads", "1", "--nworkers", "2", "--memory-limit", "0", "--no-dashboard"],
                              **common)
    try:
        import json

        def written() -> dict | None:  # the scheduler creates the file before it writes it
            try:
                return json.loads(address_file.read_text())
            except (FileNotFoundError, json.JSONDecodeError):
                return None

        deadline = time.monotonic() + 60
        while written() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        address = (written() or {}).get("address", "")
        assert address.startswith("tcp://127.0.0.1:")
        yield address
    finally:
        for process in (worker, scheduler):
            os.killpg(process.pid, signal.SIGTERM)
        for process in (worker, scheduler):
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


@pytest.mark.slow
@pytest.mark.dask
def test_sweep_on_a_dask_scheduler_and_worker(tmp_path, capsys, dask_cluster):
    sweep = write(tmp_path / "tiny.yaml", SWEEP)
    out = tmp_path / "out"
    result = run_cli("sweep", sweep, "-o", out, "--scheduler", dask_cluster, "--no-progress", timeout=300)
    assert result.returncode == 0, result.stderr
    rows = read_rows(out / "results.csv")
    assert list(rows[0]) == list(COLUMNS)
    by_id = {(r["robots"], r["variant"]): r for r in rows}
    assert len(rows) == len(by_id) == 4
    assert all(r["outcome"] in OUTCOMES for r in rows)

    late = by_id["300", "ncanco"]  # exceeded its wall-clock limit in translation, the others finished
    assert late["outcome"] == "translate_failed" and "limit" in late["reason"], late
    assert float(late["total_seconds"]) < 15 + 5
    for key in (("6", "caco"), ("6", "ncanco"), ("300", "caco")):
        row = by_id[key]
        assert row["outcome"] == "solved", row
        assert int(row["plan_length"]) > 0 and int(row["operators"]) > 0 and int(row["variables"]) > 0
        assert float(row["ground_seconds"]) > 0 and float(row["search_seconds"]) > 0
        assert float(row["peak_mb"]) > 10
        task = inchworm.load(out / "instances" / f"{row['instance']}.yaml", variant=row["variant"])
        assert task.validate(plan_path(out, row["id"])).ok  # the saved plan, replayed independently
    assert int(by_id["6", "ncanco"]["operators"]) > int(by_id["6", "caco"]["operators"])

    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (out / name).stat().st_size > 10_000
    assert "| 6 | 300 | reach-floor | ncanco | fd | lama | pddl | paper | 1 | 0 | 0 | 1 |" in \
        (out / "summary.md").read_text()

    assert main(["sweep", str(sweep), "-o", str(out), "--scheduler", dask_cluster]) == 0
    assert "0 jobs run, 4 skipped" in capsys.readouterr().out
    assert read_rows(out / "results.csv") == rows


def _marked(marker: str) -> list[int]:
    """Processes that carry our marker in their environment (the sweep's workers and planners)."""
    import psutil

    found = []
    for process in psutil.process_iter():
        try:
            if process.environ().get("INCHWORM_TEST_MARK") == marker:
                found.append(process.pid)
        except (psutil.AccessDenied, psutil.NoSuchProcess, psutil.ZombieProcess):
            pass
    return found


@pytest.mark.slow
@pytest.mark.dask
def test_ctrl_c_leaves_whole_rows_and_a_rerun_resumes(tmp_path, dask_cluster):
    sweep = write(tmp_path / "resume.yaml", SWEEP.replace("[6, 300]", "[grid]")
                  .replace("[caco, ncanco]", "[caco, ncaco]").replace("time: 15", "time: 60"))
    out = tmp_path / "out"
    marker = f"resume-{os.getpid()}"
    env = {**os.environ, "INCHWORM_TEST_MARK": marker}
    command = [sys.executable, "-m", "inchworm.cli.main", "sweep", str(sweep), "-o", str(out), "--workers", "1"]
    sweeping = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)
    results = out / "results.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not results.exists() or len(results.read_text().splitlines()) < 2):
        time.sleep(0.1)
    os.killpg(sweeping.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
    _, stderr = sweeping.communicate(timeout=60)
    assert sweeping.returncode == 130, stderr
    assert "run the same command again to resume" in stderr
    first = read_rows(results)
    assert len(first) == 1
    assert all(r["outcome"] in OUTCOMES and r["total_seconds"] for r in first)
    deadline = time.monotonic() + 10
    while _marked(marker) and time.monotonic() < deadline:  # no planner outlives the sweep
        time.sleep(0.2)
    assert not _marked(marker)

    with open(results, "a") as handle:  # a row torn by a crash mid-write is cut and its job rerun
        handle.write("gs6-a6-reach-floor-s5-0/ncaco/fd/lama/pddl/paper/t60-m3000,gs6-a6")
    resumed = run_cli("sweep", sweep, "-o", out, "--scheduler", dask_cluster, "--no-progress", timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert "1 job run, 1 skipped" in resumed.stdout
    rows = read_rows(results)
    assert rows[:len(first)] == first
    assert sorted(r["id"] for r in rows) == sorted(j.id for j in jobs(load_sweep(sweep), instances(load_sweep(sweep))))
    assert all(r["outcome"] == "solved" for r in rows)


@pytest.mark.slow
def test_the_wall_limit_kills_the_job_process_group(tmp_path):
    sweep = write(tmp_path / "big.yaml", """\
        grid: [40]
        robots: [100]
        via: [fdr]
        packs: [[paper, bridge]]
        instances: 1
        limits: {time: 1, memory: 3000}
        """)
    job = jobs(load_sweep(sweep), instances(load_sweep(sweep)))[0]
    started = time.monotonic()
    row = run_job(job)  # generating GS=40 with the whole room reachable takes about 7 s: killed at 1 s + grace
    assert time.monotonic() - started < 15  # the interpreter's start is not counted in the limit
    assert row["outcome"] == "translate_failed", row
    assert "wall-clock limit of 1 s reached" in row["reason"] and "killed" in row["reason"]


@pytest.mark.fd
def test_a_planner_other_than_fd_runs_through_task_plan(tmp_path):
    sweep = write(tmp_path / "other.yaml", f"""\
        grid: [6]
        planners: [{sorted(set(PLANNERS) - {"fd"})[0]}]
        instances: 1
        limits: {{time: 60, memory: 1000}}
        """)
    job = jobs(load_sweep(sweep), instances(load_sweep(sweep)))[0]
    row = run_job(job)
    assert row["outcome"] == "solved" and row["phase"] == "plan", row
    problem = tmp_path / f"{job.instance}.yaml"
    problem.write_text(job.problem_text)
    assert inchworm.load(problem).validate(row["plan"].splitlines()).ok


def test_instances_are_deterministic_problem_files(tmp_path):
    sweep = load_sweep(write(tmp_path / "s.yaml", """\
        seed: 7
        grid: [6, 8]
        robots: [grid, 3]
        goal: [reach-floor, reach-3d, {kind: structure, cells: 3}]
        instances: 2
        limits: {time: 5, memory: 1000}
        """))
    first, second = instances(sweep), instances(sweep)
    assert first == second and len(first) == 2 * 2 * 3 * 2
    for item in first:
        path = tmp_path / f"{item.name}.yaml"
        path.write_text(item.text)
        problem = inchworm.load(path).problem
        assert problem.size == (item.gs,) * 3 and problem.robots == item.robots
        if item.goal == "structure3":
            assert len(problem.goal.occupied) == 3
        elif item.goal == "reach-floor":
            assert problem.goal.reach[2] == 0
    other = load_sweep(write(tmp_path / "t.yaml", (tmp_path / "s.yaml").read_text().replace("seed: 7", "seed: 8")))
    assert [i.text for i in instances(other)] != [i.text for i in first]
    listed = load_sweep(write(tmp_path / "c.yaml", """\
        seed: 7
        cells: [[6, grid], [8, 3], [6, 6]]
        instances: 1
        limits: {time: 5, memory: 1000}
        """))
    assert listed.cells == ((6, 6), (8, 3))  # [6, grid] is [6, 6]: one cell
    same = [i for i in first if i.goal == "reach-floor" and i.index == 0 and (i.gs, i.robots) in listed.cells]
    assert [i.text.split("\n", 1)[1] for i in instances(listed)] == [i.text.split("\n", 1)[1] for i in same]


BAD_SWEEPS = [
    ("grid: [6, 3]\ninstances: 1\nlimits: {time: 5, memory: 600}\n", "1:11", "a grid size must be at least 5"),
    ("grid: [6]\nvariants: [caco, cacao]\ninstances: 1\nlimits: {time: 5, memory: 600}\n", "2:18",
     "unknown variant 'cacao'"),
    ("grid: [6]\nplanners: [fd, magic]\ninstances: 1\nlimits: {time: 5, memory: 600}\n", "2:16",
     "unknown planner 'magic'"),
    ("grid: [6]\nrobots: [grid, many]\ninstances: 1\nlimits: {time: 5, memory: 600}\n", "2:16",
     "robots must be a whole number or 'grid'"),
    ("grid: [6]\ninstances: 1\nlimits: {time: -5, memory: 600}\n", "3:16", "time limit must be a positive"),
    ("grid: [6]\ninstances: 1\nlimits: {time: 5, memory: 300}\n", "3:27", "must be at least 512"),
    ("grid: [6]\ninstances: 1\nlimits: {time: 5, memory: 600}\ngoal: {kind: reach-4d}\n", "4:14",
     "unknown goal generator 'reach-4d'"),
    ("grid: [6]\ninstances: 1\nlimits: {time: 5, memory: 600}\npacks: [paper, nopack]\n", "4:16",
     "no such action pack"),
    ("grid: [6]\ninstances: 1\nlimits: {time: 5, memory: 600}\nsearch: [lama]\n", "4:1", "unknown field 'search'"),
    ("grid: [6]\nlimits: {time: 5, memory: 600}\n", "1:1", "needs the field 'instances'"),
    ("grid: [6\ninstances: 1\n", "2:10", "malformed YAML"),
    ("instances: 1\nlimits: {time: 5, memory: 600}\n", "1:1", "needs the field 'grid' (or 'cells')"),
    ("grid: [6]\ncells: [[6, 6]]\ninstances: 1\nlimits: {time: 5, memory: 600}\n", "2:1", "not both"),
    ("cells: [[6, 6], [8]]\ninstances: 1\nlimits: {time: 5, memory: 600}\n", "1:17", "a cell is [GS, robots]"),
]


@pytest.mark.parametrize("text, where, fragment", BAD_SWEEPS)
def test_bad_sweep_files_get_one_located_line(tmp_path, capsys, text, where, fragment):
    sweep = tmp_path / "bad.yaml"
    sweep.write_text(text)
    code = main(["sweep", str(sweep), "-o", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert_refused(subprocess.CompletedProcess([], code, captured.out, captured.err), f"{sweep}:{where}", fragment)
    assert not (tmp_path / "out").exists()


def test_sweep_help_and_a_bad_file_from_the_command_line(tmp_path):
    assert "--scheduler" in run_cli("sweep", "--help").stdout
    sweep = write(tmp_path / "bad.yaml", "grid: [6]\nvariants: caco\ninstances: 0\nlimits: {time: 5, memory: 600}\n")
    assert_refused(run_cli("sweep", sweep, "-o", tmp_path / "out"), f"{sweep}:3:12", "instances must be at least 1")
