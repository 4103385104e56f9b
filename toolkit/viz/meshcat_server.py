"""A meshcat server that listens on the loopback interface only and dies with its parent.

meshcat's own server (``meshcat.servers.zmqserver``) serves its page on every interface
(``0.0.0.0`` and ``[::]``) and outlives a parent killed by a signal. This one binds
127.0.0.1 for both the web page and the ZeroMQ socket, and ends when its parent *process*
does, however it ends: its standard input is a pipe from the parent, read until end of file
(the kernel closes the parent's end when the parent exits), and a watchdog polls the
parent's pid. (Linux's parent-death signal is not used: it fires when the *thread* that
started the server ends, so a scene made in a worker thread would lose its server.)

Run by :func:`start` as ``python -m toolkit.viz.meshcat_server --parent PID``; it prints
``zmq_url=…`` and ``web_url=…`` lines, as meshcat's server does.
"""

from __future__ import annotations

import atexit
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import meshcat

LOOPBACK = "127.0.0.1"
OVERLAY_COMMAND = b"toolkit_overlay"
"""The ZeroMQ command that sets the HTML shown over the live scene (the legend)."""
PAGE_PATH = "/toolkit/"
"""The live page: meshcat's viewer, and the overlay, which the server sends it over the scene's
websocket (a ``toolkit_overlay`` message) on connecting and whenever it changes."""
_LIVE_PAGE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>toolkit scene</title>
<style>body {margin: 0;} #meshcat-pane {width: 100vw; height: 100vh; overflow: hidden;}</style>
</head><body><div id="meshcat-pane"></div><div id="toolkit-live"></div>
<script src="/static/main.min.js"></script>
<script>
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  var toolkitHandle = viewer.handle_command.bind(viewer);
  viewer.handle_command = function (command) {
    if (command.type !== "toolkit_overlay") { return toolkitHandle(command); }
    var box = document.getElementById("toolkit-live");  // the legend over the scene
    box.innerHTML = command.html;
    box.querySelectorAll("script").forEach(function (old) {
      var s = document.createElement("script"); s.text = old.text; old.replaceWith(s);
    });
  };
  viewer.connect();
</script></body></html>
"""


@dataclass
class Server:
    """A running loopback meshcat server: its process and URLs."""

    process: subprocess.Popen
    zmq_url: str
    web_url: str

    def stop(self) -> None:
        """End the server and wait for it (idempotent)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        _RUNNING.discard(self)

    def __hash__(self) -> int:
        return id(self)

    @staticmethod
    def set_overlay(vis: meshcat.Visualizer, html: str) -> None:
        """Show ``html`` over the scene on the live page (``vis``: a meshcat ``Visualizer``
        connected to this server)."""
        vis.window.zmq_socket.send_multipart([OVERLAY_COMMAND, b"", html.encode("utf-8")])
        vis.window.zmq_socket.recv()


_RUNNING: set[Server] = set()


@atexit.register
def _stop_all() -> None:
    for server in list(_RUNNING):
        server.stop()


def start(timeout: float = 20.0) -> Server:
    """Start a server as a child process; returns once it listens.

    Raises:
        RuntimeError: if it does not start within ``timeout`` seconds.
    """
    process = subprocess.Popen(
        [sys.executable, "-u", "-m", "toolkit.viz.meshcat_server", "--parent", str(os.getpid())],
        stdin=subprocess.PIPE,  # never written: its end of file tells the server the parent died
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    assert process.stdout is not None and process.stderr is not None  # both piped above
    while len(urls) < 2:
        line = process.stdout.readline()
        if not line:
            if process.poll() is not None or time.monotonic() > deadline:
                process.kill()
                raise RuntimeError(f"the meshcat server did not start: {process.stderr.read().strip()}")
            continue
        key, _, value = line.strip().partition("=")
        if key in ("zmq_url", "web_url"):
            urls[key] = value
    server = Server(process, urls["zmq_url"], urls["web_url"])
    _RUNNING.add(server)
    return server


def _die_with_parent(parent: int) -> None:
    """End this process when the parent process ends: at the end of file of standard input (a
    pipe whose other end only the parent holds), or when the parent's pid is no longer ours."""
    if os.getppid() != parent:  # the parent died before we got here
        os._exit(0)

    def read_to_end() -> None:
        try:
            while sys.stdin.buffer.read(4096):
                pass
        except (OSError, ValueError):
            pass
        os._exit(0)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)

    if sys.stdin is not None and not sys.stdin.isatty():
        threading.Thread(target=read_to_end, daemon=True).start()
    threading.Thread(target=watch, daemon=True).start()


def main(argv: list[str] | None = None) -> None:
    import argparse

    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--parent", type=int, required=True, help="pid whose exit ends the server")
    args = parser.parse_args(argv)
    _die_with_parent(args.parent)
    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))

    import tornado.web
    import umsgpack

    class LoopbackBridge(ZMQWebSocketBridge):
        overlay = b""  # the msgpack message that shows it

        def make_app(self):
            app = super().make_app()

            class Page(tornado.web.RequestHandler):
                def get(self):
                    self.set_header("Cache-Control", "no-store")
                    self.write(_LIVE_PAGE)

            app.add_handlers(r".*", [(PAGE_PATH, Page)])
            listen = app.listen
            app.listen = lambda port, **kwargs: listen(port, address=LOOPBACK, **kwargs)
            return app

        def handle_zmq(self, frames):
            if frames[0] == OVERLAY_COMMAND and len(frames) == 3:
                html = frames[2].decode("utf-8")
                self.overlay = umsgpack.packb({"type": "toolkit_overlay", "html": html})
                for websocket in self.websocket_pool:
                    websocket.write_message(self.overlay, binary=True)
                self.zmq_socket.send(b"ok")
                return
            super().handle_zmq(frames)

        def send_scene(self, websocket):
            super().send_scene(websocket)
            if self.overlay:
                websocket.write_message(self.overlay, binary=True)

    bridge = LoopbackBridge(host=LOOPBACK)
    bridge.web_url = bridge.web_url.replace("/static/", PAGE_PATH)
    print(f"zmq_url={bridge.zmq_url}")
    print(f"web_url={bridge.web_url}")
    bridge.run()


if __name__ == "__main__":
    main()
