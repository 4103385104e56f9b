"""The loopback meshcat server lives as long as the process that made it, not its thread."""

from __future__ import annotations

import threading
import time
import urllib.request

import pytest

import toolkit

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs


def test_a_scene_made_in_a_thread_keeps_its_server_after_the_thread_ends(phantom):
    """toolkit.show() from a worker thread: the page still answers once that thread has ended
    (Linux's parent-death signal, tied to the thread, used to end the server with it)."""
    scenes = []
    worker = threading.Thread(target=lambda: scenes.append(toolkit.show(phantom, [0.0, 0.5, 0.5])))
    worker.start()
    worker.join()
    scene = scenes[0]
    try:
        time.sleep(1.0)  # the old server died within a moment of its thread
        assert scene.server.process.poll() is None
        with urllib.request.urlopen(scene.url(), timeout=10) as page:
            assert page.status == 200 and b"meshcat" in page.read().lower()
    finally:
        scene.close()
    assert scene.server.process.poll() is not None
