"""The robot and problem files shipped inside the package (``toolkit/data/``).

They are package data, read through :mod:`importlib.resources`, so a wheel install has
them too. In a checkout, ``robots/`` and ``problems/`` at the repository's root are links
to the same folders.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import ToolkitError
from .suggest import did_you_mean


def data_dir() -> Path:
    """The package's data folder (holds ``robots/`` and ``problems/``)."""
    return Path(str(resources.files("toolkit").joinpath("data")))


def robots_dir() -> Path:
    """The folder of the bundled robot files."""
    return data_dir() / "robots"


def problems_dir() -> Path:
    """The folder of the bundled problem files."""
    return data_dir() / "problems"


def bundled_robots() -> list[str]:
    """Names of the bundled robots, sorted (``load_robot(name)`` loads each)."""
    return sorted(p.stem for p in robots_dir().glob("*.yaml"))


def bundled_problems() -> list[str]:
    """Names of the bundled problem files, without ``.yaml``, sorted."""
    return sorted(p.stem for p in problems_dir().glob("*.yaml"))


def path(name: str) -> Path:
    """The path of a bundled file by its name, wherever the package is installed: a robot
    (``"phantom"``, ``"omni.urdf"``), a problem (``"phantom_4_statics"``) or a sweep file.

    Raises:
        ToolkitError: when no bundled file has that name (the message names the close ones).
    """

    folders = [robots_dir(), problems_dir(), data_dir() / "sweeps"]
    for folder in folders:
        for candidate in (folder / name, folder / f"{name}.yaml"):
            if candidate.is_file():
                return candidate
    names = [p.name for folder in folders for p in folder.glob("*.*")] + bundled_robots() + bundled_problems()
    hint = did_you_mean(name, names)
    raise ToolkitError(f"no bundled file named {name!r}" + (f" ({hint})" if hint else ""))
