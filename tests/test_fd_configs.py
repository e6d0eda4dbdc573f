"""Fast Downward configurations, the wall-clock limit that stops the planner's process group, and progress."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import inchworm
from conftest import EXAMPLES, ROOT, assert_refused, child_processes
from inchworm.errors import ExitCode, InputError, LimitError
from inchworm.planner import fast_downward
from inchworm.planner.fast_downward import SEARCHES, SearchStatus, read_status, run_planner
from inchworm.processes import group_running

pytestmark = pytest.mark.fd  # every test here runs Fast Downward

REACH6 = EXAMPLES / "reach6.yaml"
BRIDGE = (EXAMPLES / "bridge.yaml", ("paper", "bridge"))  # blind A* needs over 40 s: every limit strikes
OCCUPY = """\
grid: 6
robots: 3
apertures: [{at: [0, 1, 1], axis: x}]
goal: {occupied: [[4, 2, 0]]}
"""
ANYTIME = "iterated([eager_greedy([ff()]), astar(blind())], pass_bound=false, repeat_last=true)"  # never ends


@pytest.fixture(scope="module")
def reach6():
    return inchworm.load(REACH6)


@pytest.fixture(scope="module")
def plans(reach6):
    return {s: reach6.plan(planner="fd", search=s, time_limit=120) for s in SEARCHES if s != "astar-lmcut"}


@pytest.mark.slow
@pytest.mark.parametrize("search", [s for s in SEARCHES if s != "astar-lmcut"])
def test_every_search_finds_a_plan_the_simulator_accepts(search, plans, reach6):
    result = plans[search]
    assert result.length >= 1
    assert reach6.validate(result).ok
    assert result.detail.startswith(f"{search} via fdr")  # the default: our direct FDR


@pytest.mark.slow
def test_optimal_searches_agree_and_anytime_is_no_longer_than_lama(plans):
    lengths = {s: r.length for s, r in plans.items()}
    assert lengths["astar-hmax"] == lengths["astar-blind"] <= lengths["lama-anytime"] <= lengths["lama"]


@pytest.mark.slow
def test_lmcut_on_the_reach_goal_is_explained_in_one_line(cli, tmp_path):
    result = cli("plan", REACH6, "--planner", "fd", "--search", "astar-lmcut", "-o", tmp_path / "out")
    line = assert_refused(result, "<search>:1:1", "astar-lmcut cannot handle this task")
    assert "axiom" in line and "astar-hmax" in line
    assert not (tmp_path / "out" / "plan.txt").exists()


@pytest.mark.slow
def test_lmcut_plans_a_conjunctive_goal(write_file):
    task = inchworm.load(write_file("occupy.yaml", OCCUPY))
    optimal = task.plan(planner="fd", search="astar-lmcut", time_limit=120)
    assert optimal.length == task.plan(planner="fd", search="astar-blind", time_limit=120).length


@pytest.mark.parametrize("flag, value, label", [
    ("--fd-alias", "lama-first", "--fd-alias lama-first"),
    ("--fd-search", "eager_greedy([ff()])", "--fd-search 'eager_greedy([ff()])'"),
])
def test_fd_alias_and_search_are_passed_as_they_are(flag, value, label, cli, tmp_path):
    result = cli("plan", REACH6, "--planner", "fd", flag, value, "-o", tmp_path / "out")
    assert result.returncode == ExitCode.OK, result.stderr
    assert f"found by {label} via fdr" in result.stdout
    assert (tmp_path / "out" / "plan.txt").read_text().count("\n") >= 1


def test_a_portfolio_gets_the_time_limit_to_share_out(reach6):
    result = reach6.plan(planner="fd", fd_alias="seq-sat-fdss-2023", time_limit=60)
    assert result.detail.startswith("--fd-alias seq-sat-fdss-2023 via fdr") and reach6.validate(result).ok


@pytest.mark.parametrize("flag, value, where, fragment", [
    ("--fd-alias", "no-such-alias", "<fd-alias>:1:1", "unknown alias: 'no-such-alias'"),
    ("--fd-search", "astar(nonsense())", "<fd-search>:1:1", "nonsense"),
    ("--fd-alias", "seq-sat-fdss-2023", "<fd-alias>:1:1", "a portfolio, which shares out a time limit"),
])
def test_configurations_fast_downward_refuses(flag, value, where, fragment, cli, tmp_path):
    assert_refused(cli("plan", REACH6, "--planner", "fd", flag, value, "-o", tmp_path / "out"), where, fragment)


def test_alias_and_search_string_exclude_each_other(reach6, cli, tmp_path):
    with pytest.raises(InputError, match="not both"):
        reach6.plan(planner="fd", fd_alias="lama-first", fd_search="astar(blind())")
    result = cli("plan", REACH6, "--planner", "fd", "--fd-alias", "lama-first", "--fd-search", "astar(blind())")
    assert result.returncode == ExitCode.BAD_INPUT and "not allowed with argument" in result.stderr


@pytest.mark.slow
def test_anytime_search_returns_its_best_plan_when_the_limit_strikes(reach6, plans):
    """Greedy finds a plan, then blind A* finds the optimal one again and again until the limit."""
    start = time.monotonic()
    result = reach6.plan(planner="fd", fd_search=ANYTIME, time_limit=5)
    assert time.monotonic() - start < 5 + fast_downward.GRACE + 3
    assert "stopped at the time limit" in result.detail
    assert result.length == plans["astar-blind"].length
    assert reach6.validate(result).ok


def test_the_best_of_numbered_plans_is_read_and_a_cut_plan_ignored(tmp_path):
    (tmp_path / "sas_plan.1").write_text("(a)\n(b)\n(c)\n; cost = 3 (unit cost)\n")
    (tmp_path / "sas_plan.2").write_text("(d)\n(e)\n; cost = 2 (unit cost)\n")
    (tmp_path / "sas_plan.10").write_text("(f)\n")  # the planner was stopped while writing it
    assert fast_downward.best_plan(tmp_path) == (["(d)", "(e)"], 2)


@pytest.fixture
def started_groups(monkeypatch):
    """The real Popen, recording the planner processes it starts."""
    started: list[subprocess.Popen] = []
    real = subprocess.Popen

    def record(*args, **kwargs):
        process = real(*args, **kwargs)
        started.append(process)
        return process

    monkeypatch.setattr(fast_downward.subprocess, "Popen", record)
    return started


def test_wall_clock_limit_stops_the_whole_group(started_groups, tmp_path):
    task = inchworm.load(*BRIDGE)
    domain, problem = task.write_pddl(tmp_path)
    start = time.monotonic()
    with pytest.raises(LimitError, match="wall clock"):
        run_planner([domain, problem], "astar-blind", time_limit=2)
    assert time.monotonic() - start < 2 + fast_downward.GRACE + 2
    assert started_groups and not group_running(started_groups[0].pid)


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, ExitCode.INTERRUPTED), (signal.SIGTERM, ExitCode.TERMINATED)])
def test_interrupt_stops_the_planner_and_removes_its_files(signum, code, tmp_path):
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    command = [sys.executable, "-m", "inchworm.cli.main", "plan", str(BRIDGE[0]), "--planner", "fd", "--actions", *BRIDGE[1],
               "--via", "pddl", "--search", "astar-blind", "-o", str(tmp_path / "out")]  # the translator takes long
    cli = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           env=os.environ | {"TMPDIR": str(scratch)})
    deadline = time.monotonic() + 60
    planner = []
    while not planner and time.monotonic() < deadline:
        planner = child_processes(cli.pid)
        time.sleep(0.1)
    assert planner, "Fast Downward never started"
    time.sleep(1.0)
    cli.send_signal(signum)
    out, err = cli.communicate(timeout=30)
    assert cli.returncode == code, err
    assert "Traceback" not in err
    assert not group_running(planner[0])
    assert list(scratch.iterdir()) == []
    assert not (tmp_path / "out" / "plan.txt").exists()


def test_fast_downward_log_gives_the_progress_line():
    status = SearchStatus()
    for line in ["INFO     Running search (release).",
                 "[t=0.004553s, 10820 KB] New best heuristic value for landmark_sum_heuristic: 3",
                 "[t=0.004560s, 10820 KB] New best heuristic value for ff: 2",
                 "[t=0.004567s, 10820 KB] g=0, 1 evaluated, 0 expanded",
                 "[t=0.004647s, 10820 KB] New best heuristic value for ff: 1",
                 "[t=0.1s, 10820 KB] f = 7, 1234 evaluated, 567 expanded"]:
        status = read_status(status, line)
    assert status.stage == "Fast Downward: searching"
    assert status.detail() == "567 expanded, f = 7, best landmark_sum 3, best ff 1"


def _on_a_terminal(tmp_path: Path, *extra: str, command: str = "plan") -> tuple[int, str, str]:
    """Run a command with stderr on a pseudo-terminal; returns the exit code, stdout and what the terminal showed."""
    leader, follower = os.openpty()
    planner = ["--planner", "fd"] if command == "plan" else []
    command = [sys.executable, "-m", "inchworm.cli.main", command, str(REACH6), "-o", str(tmp_path / "out"), *planner,
               *extra]
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=follower, text=True)
    os.close(follower)
    shown = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # EIO: the terminal's last writer closed it
            break
        if not chunk:
            break
        shown += chunk
    os.close(leader)
    out = process.stdout.read()
    process.wait(timeout=60)
    return process.returncode, out, shown.decode(errors="replace")


@pytest.mark.slow
def test_progress_on_a_terminal_only(tmp_path, cli):
    code, out, shown = _on_a_terminal(tmp_path)
    assert code == ExitCode.OK
    assert "inchworm: writing FDR" in shown and "Fast Downward: searching" in shown and "expanded" in shown
    assert shown.endswith("\r\x1b[K"), "the status line is erased at the end"
    assert "inchworm:" not in out
    code, _, shown = _on_a_terminal(tmp_path, "--quiet")
    assert code == ExitCode.OK and shown == ""
    code, _, shown = _on_a_terminal(tmp_path, "--format", "fdr", command="compile")
    assert code == ExitCode.OK and "inchworm: writing FDR" in shown
    piped = cli("plan", REACH6, "--planner", "fd", "-o", tmp_path / "piped")
    assert piped.returncode == ExitCode.OK and piped.stderr == ""
