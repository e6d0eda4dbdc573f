"""One status line on stderr for long work, rewritten in place, only where a person watches.

``Progress(enabled)`` does nothing when disabled: the command line enables it when stderr
is a terminal and ``--quiet`` is not given, so piped output never changes.
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import dataclass, field
from typing import TextIO

TICK = 0.5  # seconds between redraws of the elapsed time


@dataclass
class Progress:
    """A status line on stderr for long work, redrawn in place; silent when not enabled."""

    enabled: bool
    stream: TextIO = field(default_factory=lambda: sys.stderr)
    started: float = field(default_factory=time.monotonic)
    stage: str = ""
    detail: str = ""
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _stop: threading.Event = field(default_factory=threading.Event, repr=False)
    _ticker: threading.Thread | None = field(default=None, repr=False)
    _shown: bool = field(default=False, repr=False)

    def show(self, stage: str, detail: str = "") -> None:
        """Report what runs now (``stage``) and how far it got (``detail``)."""
        if not self.enabled or self._stop.is_set():
            return
        self.stage, self.detail = stage, detail
        if self._ticker is None:
            self._ticker = threading.Thread(target=self._tick, name="inchworm-progress", daemon=True)
            self._ticker.start()
        self._draw()

    def done(self) -> None:
        """Stop redrawing and erase the status line."""
        if not self.enabled:
            return
        self._stop.set()
        if self._ticker is not None:
            self._ticker.join()
            self._ticker = None
        with self._lock:
            if self._shown:
                self.stream.write("\r\x1b[K")
                self.stream.flush()
                self._shown = False

    def _tick(self) -> None:
        while not self._stop.wait(TICK):
            self._draw()

    def _draw(self) -> None:
        elapsed = time.monotonic() - self.started
        line = f"inchworm: {self.stage}, {elapsed:.0f} s" + (f", {self.detail}" if self.detail else "")
        with self._lock:
            self.stream.write("\r\x1b[K" + line)
            self.stream.flush()
            self._shown = True
