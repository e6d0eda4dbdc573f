"""What a run killed by SIGKILL leaves behind is removed by the next run (issue 20): scratch directories
``$TMPDIR/inchworm-KIND-PID-*`` and output temporaries ``.NAME.PID.*.inchworm-tmp``, this user's only,
never those of a process still running.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from inchworm.errors import ExitCode
from inchworm.files import TEMPORARY_SUFFIX, remove_stale_scratch, remove_stale_temporaries, scratch_directory
from inchworm.processes import alive, command_line, descendants
from test_robustness import GOOD, HARD, _big_fdr, _start, _wait_for


def _dead_pid() -> int:
    """The id of a process that has just ended (ours, so nothing else holds it yet)."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _kill(process: subprocess.Popen) -> set[int]:
    """SIGKILL ``process`` alone, then its orphaned planners (Fast Downward runs in its own session)."""
    children = descendants(process.pid)
    process.send_signal(signal.SIGKILL)
    process.communicate(timeout=60)
    assert process.returncode == -signal.SIGKILL
    for pid in children:
        if alive(pid):
            os.kill(pid, signal.SIGKILL)
    assert _wait_for(lambda: not any(alive(p) for p in children), 30), [command_line(p) for p in children]
    return children


def _second_run(tmp_path: Path, out: Path) -> None:
    problem = tmp_path / "good.yaml"
    problem.write_text(GOOD)
    process, _ = _start(["plan", problem, "--planner", "assembly", "-o", out, "-q"], tmp_path)
    _, err = process.communicate(timeout=300)
    assert process.returncode == ExitCode.OK, err


def _ours(folder: Path, pid: int) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if f"-{pid}-" in p.name or f".{pid}." in p.name)


@pytest.mark.slow
@pytest.mark.fd
def test_sigkill_during_the_search_leaves_scratch_that_the_next_run_removes(tmp_path):
    problem = tmp_path / "hard.yaml"
    problem.write_text(HARD)
    out = tmp_path / "out"
    process, scratch = _start(["plan", problem, "--planner", "fd", "--via", "pddl", "--search", "astar-blind", "-o", out,
                               "--time-limit", "600", "-q"], tmp_path)
    searching = lambda: any("downward" in command_line(p) and "fast-downward.py" not in command_line(p)  # noqa: E731
                            for p in descendants(process.pid))
    assert _wait_for(searching, 300), process.communicate()
    killed = process.pid
    _kill(process)
    left = _ours(scratch, killed)
    assert [name.split("-")[1] for name in left] == ["fd", "plan"], left  # SIGKILL cannot clean up
    live = scratch / f"inchworm-plan-{os.getpid()}-abcdefgh"  # a run still going: left alone
    foreign = scratch / f"inchworm-fd-{killed}-zzzzzzzz"  # another user's: left alone
    unrelated = scratch / f"inchworm-notes-{killed}"  # not our name: left alone
    for folder in (live, foreign, unrelated):
        folder.mkdir()
    if os.getuid() == 0:  # root can give a directory to another user (CI and this machine run as root)
        os.chown(foreign, 54321, -1)
    else:
        foreign.rmdir()
        foreign = live
    _second_run(tmp_path, out)
    assert sorted(p.name for p in scratch.iterdir()) == sorted({live.name, foreign.name, unrelated.name})


@pytest.mark.slow
def test_sigkill_while_plan_writes_its_files_leaves_a_temporary_that_the_next_run_removes(tmp_path):
    out = tmp_path / "out"
    process, scratch = _start(["plan", _big_fdr(tmp_path), "--actions", "paper", "bridge", "--planner", "fd",
                               "--via", "fdr", "-o", out, "-q"], tmp_path)
    writing = lambda: out.exists() and any(p.name.endswith(TEMPORARY_SUFFIX) for p in out.iterdir())  # noqa: E731
    assert _wait_for(writing, 300), process.communicate()
    killed = process.pid
    _kill(process)
    stale = [p for p in out.iterdir() if p.name.endswith(TEMPORARY_SUFFIX)]
    assert stale and all(f".{killed}." in p.name for p in stale)
    assert [name.split("-")[1] for name in _ours(scratch, killed)] == ["plan"]
    _second_run(tmp_path, out)
    assert not [p for p in out.iterdir() if p.name.endswith(TEMPORARY_SUFFIX)]
    assert list(scratch.iterdir()) == []
    assert {"plan.txt", "domain.pddl", "problem.pddl"} <= {p.name for p in out.iterdir()}


def test_only_stale_temporaries_of_this_user_with_our_names_are_removed(tmp_path):
    dead = _dead_pid()
    names = {
        f".plan.txt.{dead}.abcd_123.inchworm-tmp": False, f".output.sas.{dead}.zzzzzzzz.inchworm-tmp": False,
        f".plan.txt.{os.getpid()}.abcdefgh.inchworm-tmp": True,  # this process is writing it
        f".plan.txt.{dead}.abcdefgh.tmp": True, f"plan.{dead}.txt": True, "plan.txt": True,
        f".plan.txt.{'9' * 30}.abcdefgh.inchworm-tmp": True, f".plan.txt.{'9' * 10}.abcdefgh.inchworm-tmp": True,
    }
    for name in names:
        (tmp_path / name).write_text("x")
    folder = tmp_path / f".dir.{dead}.abcdefgh.inchworm-tmp"  # a directory is never an output's temporary
    folder.mkdir()
    removed = remove_stale_temporaries(tmp_path / "anything")
    assert sorted(p.name for p in removed) == sorted(n for n, kept in names.items() if not kept)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([folder.name] + [n for n, kept in names.items() if kept])


def test_a_scratch_directory_names_its_process_and_outlives_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr("tempfile.tempdir", None)  # tempfile caches the directory it chose
    stale = tmp_path / f"inchworm-job-{_dead_pid()}-abcdefgh"
    (stale / "deep").mkdir(parents=True)
    (stale / "deep" / "output.sas").write_text("x")
    assert remove_stale_scratch() == [stale] and not stale.exists()
    with scratch_directory("plan") as made:
        assert Path(made).parent == tmp_path and Path(made).name.startswith(f"inchworm-plan-{os.getpid()}-")
        assert remove_stale_scratch() == []
    assert list(tmp_path.iterdir()) == []
