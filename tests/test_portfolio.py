"""``auto``: the assembly planner and Fast Downward at once; it answers when either does, with the shorter plan,
and leaves no process behind (after a plan, at the time limit, on SIGTERM and Ctrl-C, interleaved on one core)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import inchworm
from conftest import EXAMPLES, ROOT, child_processes
from inchworm.compiler.reach import unreachable_reason
from inchworm.errors import ExitCode, LimitError, NoPlanError, PlannerError
from inchworm.planner import portfolio
from inchworm.planner.assembly import beam
from inchworm.planner.portfolio import Failure, failure
from inchworm.processes import alive, command_line, descendants
from relay_task import relay
from test_planning import up_validate
from test_robustness import _start, _wait_for
from unified_planning.engines.results import ValidationResultStatus

sys.path.insert(0, str(ROOT / "benchmarks"))
from assembly_tasks import bridge, cube, cubes, reach, write  # noqa: E402

FLOOR = reach(10, (7, 6, 0), "floor target", ("paper",))  # assembly 9 steps, Fast Downward (LAMA) 15
HIGH = reach(8, (6, 6, 3), "high 3D target", ("paper", "bridge"))  # Fast Downward 19 steps; assembly 16, 21 unbeamed
FAR_FLOOR = reach(50, (27, 38, 0), "floor target", ("paper", "bridge"))  # the full set's: assembly 1 s, LAMA none in 60


def _load(bench, tmp_path: Path) -> inchworm.Task:
    return inchworm.load(write(bench, tmp_path), bench.actions)


@pytest.fixture
def no_process_left():
    """After the test, no child of this process is left that was not there before it (fixtures may hold some)."""
    before = set(child_processes(os.getpid()))
    yield
    assert _wait_for(lambda: not set(child_processes(os.getpid())) - before, 5), child_processes(os.getpid())


@pytest.mark.fd
def test_only_fast_downward_solves_it(tmp_path, no_process_left):
    problem, pack = relay(tmp_path)  # only Fast Downward solves it: a placement grips a second robot in transit
    task = inchworm.load(problem, (str(pack),))
    with pytest.raises(NoPlanError) as alone:
        task.plan(planner="assembly")
    assert not alone.value.proof, "the assembly planner's search is incomplete: its 'no plan' proves nothing"
    result = task.plan(time_limit=60)
    assert result.planner == "fd" and "no plan that delivers one robot at a time" in result.detail
    assert task.validate(result).ok


@pytest.mark.fd
@pytest.mark.slow
def test_only_the_assembly_planner_solves_it_fast(tmp_path, cli):
    """The cube of examples/: the assembly planner in about a second, LAMA in 7-16 s, mostly past the wait (on a
    fast machine it may finish within it, with a longer plan: 75 steps against 71)."""
    result = cli("plan", EXAMPLES / "cube.yaml", "--actions", "paper", "bridge", "--time-limit", "120",
                 "-o", tmp_path / "out")
    assert result.returncode == ExitCode.OK, result.stderr
    assert "found by the assembly planner" in result.stdout
    assert "Fast Downward was stopped after" in result.stdout or "Fast Downward found" in result.stdout
    assert up_validate(tmp_path / "out") == ValidationResultStatus.VALID


@pytest.mark.fd
@pytest.mark.slow
@pytest.mark.parametrize("bench, taken", [(FLOOR, "assembly"), (HIGH, "fd")])
def test_when_both_answer_the_shorter_plan_is_taken(bench, taken, tmp_path, monkeypatch, no_process_left):
    """Fast Downward's plan is taken where it is the shorter: on the high target, once the assembly planner's
    beam search for a shorter plan is off (it finds 16 steps to LAMA's 19; the children are forked, so they
    plan without it too)."""
    if taken == "fd":
        monkeypatch.setattr(beam, "WIDTHS", ())
    task = _load(bench, tmp_path)
    alone = {p: task.plan(planner=p, time_limit=60).length for p in ("assembly", "fd")}
    assert alone[taken] < alone[({"assembly", "fd"} - {taken}).pop()], alone
    monkeypatch.setattr(portfolio, "WAIT_MIN_SECONDS", 60.0)  # on a loaded machine too, wait for both
    result = task.plan(time_limit=90)
    assert result.planner == taken and result.length == min(alone.values())
    other = max(alone.values())
    assert f"found {other} steps in" in result.detail
    assert task.validate(result).ok


@pytest.mark.fd
def test_without_improve_the_first_plan_is_taken_and_the_other_planner_stopped(tmp_path, monkeypatch,
                                                                                no_process_left):
    """As repair plans: no wait for a shorter plan, however long the wait after a first plan would be."""
    task = _load(FLOOR, tmp_path)
    monkeypatch.setattr(portfolio, "WAIT_MIN_SECONDS", 600.0)
    result = task.plan(time_limit=300, improve=False)
    assert " was stopped after " in result.detail, result.detail
    assert task.validate(result).ok


@pytest.mark.slow
@pytest.mark.fd
def test_with_a_plan_in_hand_the_answer_is_out_within_the_limit(monkeypatch, no_process_left, tmp_path):
    """A floor target at GS 50: the assembly planner in about a second, LAMA no plan in 60 s; the wait for LAMA's
    plan would run to the limit, so it ends ``ANSWER_SECONDS`` before it and the plan, named and replayed, is out
    within it. (The cube of examples/ was this task until LAMA came to plan it in 6.8 s on a faster machine.)"""
    task = _load(FAR_FLOOR, tmp_path)
    monkeypatch.setattr(portfolio, "WAIT_MIN_SECONDS", 600.0)
    start = time.monotonic()
    result = task.plan(time_limit=8)
    assert time.monotonic() - start < 8
    assert result.planner == "assembly" and "Fast Downward was stopped after" in result.detail, result.detail
    assert task.validate(result).ok


@pytest.mark.slow
@pytest.mark.fd
def test_the_time_limit_stops_both_and_leaves_no_process(tmp_path, no_process_left):
    """Fast Downward is still writing the FDR at the limit (GS 40); the assembly planner is still searching
    (the three cubes take it 7 s; the single cube at GS 40 plans in under 2 s)."""
    task = _load(cubes(40, 3, distance=5), tmp_path)
    start = time.monotonic()
    with pytest.raises(LimitError, match="the assembly planner: .*; Fast Downward: "):
        task.plan(time_limit=2)
    assert time.monotonic() - start < 2 + portfolio.COLLECT_SECONDS + 2


@pytest.mark.fd
def test_a_proof_of_no_plan_answers_no_plan(write_file, no_process_left):
    # One robot cannot reach a point three cells beside the aperture's rail, though the relaxation that
    # plan runs first (docs/assembly.md), robot count and open supports included, lets it through: the
    # planners must prove it (a random room of tests/test_reach.py's generator, seed 5; seed 99's room,
    # used until open supports came, is now proven by the relaxation).
    task = inchworm.load(write_file("corner.yaml", """
        grid: [5, 6, 5]
        robots: 1
        apertures: [{at: [0, 1, 1], axis: x}]
        goal: {reach: [3, 4, 1]}
    """), ["paper"])
    assert unreachable_reason(task.problem, task.specs, seconds=None) is None
    with pytest.raises(NoPlanError, match=r"exhausted .*\(Fast Downward, under auto\)") as raised:
        task.plan(time_limit=60)
    assert raised.value.proof


def test_the_rules_for_two_failures():
    unproven = Failure("no plan", "assembly: no plan that delivers one robot at a time")
    proof = Failure("no plan", "no plan: the search space was exhausted (0.1 s)", proof=True)
    limit = Failure("limit", "the memory limit of 100 MB was reached")
    assert isinstance(failure([("assembly", unproven), ("fd", proof)]), NoPlanError)
    assert failure([("assembly", limit), ("fd", proof)]).proof
    assert isinstance(failure([("assembly", unproven), ("fd", None)]), LimitError)
    assert isinstance(failure([("assembly", unproven), ("fd", limit)]), LimitError)
    refused = failure([("assembly", unproven), ("fd", Failure("error", "Fast Downward failed", exit_code=70))])
    assert isinstance(refused, PlannerError) and refused.exit_code == ExitCode.INTERNAL
    neither = failure([("assembly", unproven), ("fd", Failure("no plan", "no plan: bounded search"))])
    assert isinstance(neither, NoPlanError) and not neither.proof


# Fast Downward searches after a few seconds of FDR; neither planner finds a plan in 60 s (the three cubes at GS 40
# were this task until the assembly planner came to plan them in 7 s)
BUSY = bridge(30, 8)


def _planners(pid: int) -> tuple[set[int], bool]:
    """The CLI's descendants, and whether Fast Downward's search process is among them."""
    found = descendants(pid)
    return found, any(command_line(p).split(" ")[0].endswith("downward") for p in found)


@pytest.mark.fd
@pytest.mark.slow
@pytest.mark.parametrize("number, code", [(signal.SIGTERM, ExitCode.TERMINATED), (signal.SIGINT, ExitCode.INTERRUPTED)])
def test_a_signal_stops_both_planners(number, code, tmp_path):
    process, scratch = _start(["plan", write(BUSY, tmp_path), "--actions", *BUSY.actions,
                               "--time-limit", "600", "-o", tmp_path / "out"], tmp_path)
    assert _wait_for(lambda: _planners(process.pid)[1], 300), process.communicate()
    planners = descendants(process.pid)
    assert len(planners) >= 4, [command_line(p) for p in planners]  # two children, the driver, the search
    process.send_signal(number)
    _, err = process.communicate(timeout=60)
    assert process.returncode == code, err
    assert _wait_for(lambda: not any(alive(p) for p in planners), 10), [command_line(p) for p in planners]
    assert list(scratch.iterdir()) == []
    assert not (tmp_path / "out" / "plan.txt").exists()


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return "gone"


@pytest.mark.fd
@pytest.mark.slow
def test_on_one_core_they_take_turns(tmp_path):
    """Pinned to one core, each planner is stopped (state T) while the other has its turn."""
    command = ["taskset", "-c", "0", sys.executable, "-m", "inchworm.cli.main", "plan", write(BUSY, tmp_path),
               "--actions", *BUSY.actions, "--time-limit", "600", "-o", tmp_path / "out"]
    process = subprocess.Popen(list(map(str, command)), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert _wait_for(lambda: _planners(process.pid)[1], 300), process.communicate()
        kids = child_processes(process.pid)
        assert len(kids) == 2, kids
        seen = set()
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and len(seen) < 2:
            states = tuple(_state(k) for k in kids)
            if "T" in states:
                seen.add(states.index("T"))
            time.sleep(0.05)
        assert seen == {0, 1}, "each planner waits its turn in its turn"
        planners = descendants(process.pid)
    finally:
        process.send_signal(signal.SIGTERM)
        process.communicate(timeout=60)
    assert process.returncode == ExitCode.TERMINATED
    assert _wait_for(lambda: not any(alive(p) for p in planners), 10), [command_line(p) for p in planners]


@pytest.mark.fd
@pytest.mark.slow
def test_a_plan_found_interleaved_is_accepted(tmp_path):
    problem = write(FLOOR, tmp_path)
    result = subprocess.run(["taskset", "-c", "0", sys.executable, "-m", "inchworm.cli.main", "plan", str(problem),
                             "--actions", *FLOOR.actions, "--time-limit", "60", "-o", str(tmp_path / "out")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == ExitCode.OK, result.stderr
    assert "(auto, interleaved on one core; " in result.stdout
    assert up_validate(tmp_path / "out") == ValidationResultStatus.VALID


@pytest.mark.fd
def test_one_progress_line_for_both(tmp_path):
    from test_fd_configs import _on_a_terminal

    code, out, shown = _on_a_terminal(tmp_path, "--planner", "auto")
    assert code == ExitCode.OK, out + shown
    assert "inchworm: auto (side by side), " in shown and "the assembly planner: " in shown
    assert shown.endswith("\r\x1b[K") and "inchworm:" not in out


@pytest.mark.fd
@pytest.mark.slow
def test_the_memory_limit_bounds_the_assembly_planner_too(cli, tmp_path):
    """The command's interpreter, numpy loaded, holds more than 120 MB of address space: under that limit the
    assembly planner's child cannot grow, and says so. The cube at GS 40 (planned in under a second without the
    limit) needs megabytes of arrays; the cube of examples/ needed so little that, as the inherited heap's free
    space went, its child sometimes planned within what it already had."""
    problem = write(cube(40, 25), tmp_path / "cube")
    result = cli("plan", problem, "--actions", "paper", "bridge", "--memory-limit", "120",
                 "--time-limit", "4", "-o", tmp_path / "out")
    assert result.returncode == ExitCode.LIMIT, result.stdout + result.stderr
    assert "the assembly planner: the memory limit of 120 MB was reached; Fast Downward" in result.stderr


def test_a_sigterm_where_python_cannot_raise_ends_the_child_without_a_traceback():
    """A planner's child stopped while its fork handlers run (a portfolio inside a repair) must not print
    'Exception ignored' and run on until SIGKILL."""
    from inchworm.planner import children

    def finaliser_hit_by_sigterm() -> str:
        class Dying:
            def __del__(self) -> None:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(1)  # the handler runs here, inside __del__: its Terminated cannot propagate

        Dying()
        time.sleep(5)
        return "ran on"

    child = children.start(finaliser_hit_by_sigterm)
    try:
        with pytest.raises(EOFError):
            child.reader.recv()
        assert children.ending(child) == "exit status 1"
    finally:
        children.stop(child)
