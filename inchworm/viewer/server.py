"""meshcat's own ZMQ/websocket server, listening on 127.0.0.1 only.

meshcat's ``zmqserver`` binds its web port on every interface; this module runs the same
bridge with the web port bound to the loopback address: ``python -m inchworm.viewer.server``.
"""

from __future__ import annotations

import contextlib
import io
import os
import queue
import subprocess
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import IO

import meshcat
import tornado.ioloop
from meshcat.servers.zmqserver import ZMQWebSocketBridge

from inchworm.errors import InchwormError

HOST = "127.0.0.1"
START_TIMEOUT = 30.0


class LoopbackBridge(ZMQWebSocketBridge):
    """meshcat's bridge, its web application listening on HOST alone."""

    def make_app(self):  # type: ignore[no-untyped-def]
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kwargs: listen(port, address=HOST, **kwargs)
        return app


@dataclass
class Server:
    """A running server process and a visualizer connected to it."""

    process: subprocess.Popen
    output: deque[str]  # the last lines the server printed
    zmq_url: str
    web_url: str
    vis: meshcat.Visualizer

    def alive(self) -> bool:
        return self.process.poll() is None

    def _repr_html_(self) -> str:
        """Jupyter shows the live viewer inline."""
        return (f'<div style="height: 400px; width: 100%; overflow-x: auto; overflow-y: hidden; resize: both">'
                f'<iframe src="{self.web_url}" style="width: 100%; height: 100%; border: none"></iframe></div>')

    def stop(self) -> None:
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


def _drain(stream: IO[bytes], lines: queue.Queue[str], tail: deque[str]) -> None:
    for raw in iter(stream.readline, b""):
        line = raw.decode("utf-8", "replace").rstrip()
        tail.append(line)
        lines.put(line)


def start() -> Server:
    """Start the server in a child process and connect a meshcat visualizer to it."""
    process = subprocess.Popen([sys.executable, "-u", "-m", "inchworm.viewer.server"], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    lines: queue.Queue[str] = queue.Queue()
    tail: deque[str] = deque(maxlen=20)
    threading.Thread(target=_drain, args=(process.stdout, lines, tail), daemon=True).start()
    urls: dict[str, str] = {}
    deadline = time.monotonic() + START_TIMEOUT
    while len(urls) < 2:
        try:
            line = lines.get(timeout=max(0.0, min(0.2, deadline - time.monotonic())))
        except queue.Empty:
            if process.poll() is None and time.monotonic() < deadline:
                continue
            process.kill()
            process.wait()
            raise InchwormError(f"the meshcat server did not start: {tail[-1] if tail else 'no output'}") from None
        key, _, value = line.partition("=")
        if key in ("zmq_url", "web_url") and value:
            urls[key] = value
    with contextlib.redirect_stdout(io.StringIO()):
        vis = meshcat.Visualizer(zmq_url=urls["zmq_url"])
    return Server(process, tail, urls["zmq_url"], urls["web_url"], vis)


def main() -> None:
    """Serve until interrupted, or until the process that started this one is gone."""
    parent = os.getppid()
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}")
    print(f"web_url={bridge.web_url}")

    def orphaned() -> None:
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(orphaned, 1000).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
