"""Writing outputs atomically (a temporary file beside the target, then a rename), and scratch directories.

Everything temporary is named for the process that made it, so that what a run killed by SIGKILL
leaves behind is recognised and removed by the next run, once process PID is gone:

- an output's temporary is ``.NAME.PID.XXXXXXXX.inchworm-tmp`` beside it, hidden and never taken
  for the output; the next atomic write into that directory removes the stale ones;
- a scratch directory (the planners' work, a sweep job's, the viewer's) is
  ``$TMPDIR/inchworm-KIND-PID-XXXXXXXX``; the command line removes the stale ones when it starts,
  and so does the first scratch directory a process makes.

Only this user's entries with these names are touched, never those of a process still running.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from inchworm.errors import InputError, Position
from inchworm.processes import alive, max_pid

TEMPORARY_SUFFIX = ".inchworm-tmp"
_PID = r"([1-9][0-9]{0,9})"  # a process id (Linux's are under 2**22)
_TEMPORARY = re.compile(r"\..+\." + _PID + r"\.[a-z0-9_]{8}" + re.escape(TEMPORARY_SUFFIX))
_SCRATCH = re.compile(r"inchworm-[a-z]+-" + _PID + r"-[a-z0-9_]{8}")
_swept = False


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def _stale(entry: os.DirEntry, pattern: re.Pattern[str], directory: bool) -> bool:
    """Whether ``entry`` is named by ``pattern`` for a process that no longer runs, and is this user's."""
    found = pattern.fullmatch(entry.name)
    pid = None if found is None else int(found.group(1))
    if pid is None or pid == os.getpid() or pid > max_pid() or alive(pid):  # no pid of this machine: leave it be
        return False
    try:
        ours = entry.stat(follow_symlinks=False).st_uid == os.getuid()
        return ours and entry.is_dir(follow_symlinks=False) == directory
    except OSError:
        return False


def _remove_stale(folder: Path, pattern: re.Pattern[str], directory: bool) -> list[Path]:
    try:
        entries = [e for e in os.scandir(folder) if _stale(e, pattern, directory)]
    except OSError:
        return []
    for entry in entries:
        if directory:
            shutil.rmtree(entry.path, ignore_errors=True)
        else:
            Path(entry.path).unlink(missing_ok=True)
    return [Path(e.path) for e in entries]


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Delete the outputs' temporaries beside ``path`` left by processes that no longer run; returns them."""
    return _remove_stale(Path(path).parent, _TEMPORARY, directory=False)


def remove_stale_scratch(folder: Path | str | None = None) -> list[Path]:
    """Delete the scratch directories in ``folder`` (default: the temporary directory) of processes gone."""
    global _swept
    _swept = True
    return _remove_stale(Path(folder or tempfile.gettempdir()), _SCRATCH, directory=True)


def scratch_directory(kind: str) -> tempfile.TemporaryDirectory:
    """A new ``$TMPDIR/inchworm-KIND-PID-XXXXXXXX`` (a context manager that removes it); ``kind`` is a-z."""
    if not _swept:
        remove_stale_scratch()
    return tempfile.TemporaryDirectory(prefix=f"inchworm-{kind}-{os.getpid()}-")


def exists(path: Path) -> bool:
    """Whether ``path`` exists; a name the system cannot look up (one too long) names nothing."""
    try:
        return path.exists()
    except OSError:
        return False


def output_problem(path: str | Path) -> str:
    """Why files cannot be written into the directory ``path`` (made when missing), or '' when they can."""
    path = Path(path)
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        return "not a directory" if probe == path else f"{probe} is not a directory"
    if not os.access(probe, os.W_OK | os.X_OK):
        return "permission denied" if probe == path else f"permission denied in {probe}"
    return ""


def _cannot_write(path: Path, error: OSError) -> InputError:
    return InputError(Position(str(path), 1, 1), f"cannot write: {error.strerror or error}")


@contextmanager
def open_atomic(path: Path, mode: str = "w") -> Iterator[IO]:
    """A handle on a temporary file that replaces ``path`` only when the block succeeds."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(path)
        descriptor, temporary = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=TEMPORARY_SUFFIX,
                                                 dir=path.parent)
    except OSError as error:
        raise _cannot_write(path, error) from None
    try:
        with os.fdopen(descriptor, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as handle:
            yield handle
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; outputs are ordinary files
        os.replace(temporary, path)
    except OSError as error:
        Path(temporary).unlink(missing_ok=True)
        raise _cannot_write(path, error) from None
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_atomic(path: Path, content: str | bytes) -> Path:
    """Write ``content`` to ``path`` so that readers see the old file or the whole new one."""
    with open_atomic(path, "wb" if isinstance(content, bytes) else "w") as handle:
        handle.write(content)
    return path
