"""Screenshots of scene pages in headless Chromium (software WebGL): :func:`screenshot`."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from .scene import Scene


def chromium() -> str | None:
    """Path of a Chromium binary (Debian's ``chromium``), or None."""

    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(
    html: str | Path | Scene,
    png: str | Path,
    width: int = 1200,
    height: int = 900,
    timeout: float = 40.0,
    attempts: int = 3,
):
    """Render a static scene page in headless Chromium (software WebGL) and save a PNG.

    ``html`` is a page's path, a live page's URL (``scene.url()``), or a :class:`Scene` (its
    :meth:`Scene.page` for a screenshot: the motion at its end, the buttons hidden).
    A render takes a few seconds; headless Chromium now and then hangs on an animated page
    (seen here about once in twenty renders), so each attempt has ``timeout`` [s] and a new
    profile, and up to ``attempts`` are made.

    Raises:
        FileNotFoundError: when no Chromium is installed (``apt-get install -y chromium``).
        subprocess.SubprocessError: when every attempt failed or hung (the last error).
    """

    binary = chromium()
    if binary is None:
        raise FileNotFoundError("chromium is not installed (apt-get install -y chromium)")
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--use-gl=swiftshader",
        "--enable-unsafe-swiftshader",
        "--virtual-time-budget=5000",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--hide-scrollbars",
        f"--window-size={width},{height}",
        f"--screenshot={Path(png).resolve()}",
    ]

    def render(page: Path | str, profile: str) -> None:
        address = page if isinstance(page, str) else page.resolve().as_uri()
        command = [binary, *flags, f"--user-data-dir={profile}", address]
        subprocess.run(command, check=True, capture_output=True, timeout=timeout)

    with tempfile.TemporaryDirectory() as tmp:
        page: Path | str
        if isinstance(html, Scene):
            page = Path(tmp) / "scene.html"
            page.write_text(html.page(screenshot=True))
        elif isinstance(html, str) and html.startswith(("http://", "https://")):
            page = html
        else:
            page = Path(html)
        for attempt in range(max(attempts, 1)):
            # Chromium's helper processes may still write into the profile as the run ends:
            # its removal must not turn a finished screenshot into an error
            with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
                try:
                    render(page, profile)
                    return Path(png)
                except subprocess.SubprocessError:
                    if attempt >= attempts - 1:
                        raise
    return Path(png)
