"""What a worker receives to rebuild a robot: its description, never compiled objects.

A :class:`RobotPayload` holds the text of the robot file (and of the URDF it points at), the
parameter values, the tool link and any joint-range overrides: a few kilobytes that pickle
anywhere. A worker rebuilds the :class:`~toolkit.robot.Robot` from it with
:func:`robot_from` (its CasADi functions, compiled into the worker's own cache) and checks
that the rebuilt arm is the one that was sent: the tool transform at a few fixed
configurations must be equal, bit for bit, to the sender's.
"""

from __future__ import annotations

import hashlib
import tempfile
import threading
from collections import OrderedDict
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..description import RobotDescription, load_description
from ..errors import ToolkitError
from ..robot import Robot
from ..yamlio import load_yaml

ROBOT_CACHE_SIZE = 16
"""Robots kept per process by :func:`robot_from` (a sweep rebuilds one per design)."""


@dataclass(frozen=True)
class RobotPayload:
    """A robot as text and numbers, to ship to another process.

    Attributes:
        entry: The name of the robot file among ``files``.
        files: (name, text) of each file: the robot YAML (or URDF), and the URDF it points at.
        params: Every parameter's value [SI].
        tool: The URDF tool link, or None.
        limits: (joint index, lower, upper) overrides of joint ranges [rad or m].
        fingerprint: ``T_world_tool`` at fixed configurations, flattened: the rebuilt robot
            must give the same numbers (empty: not checked, for a design of a sweep).
    """

    entry: str
    files: tuple[tuple[str, str], ...]
    params: tuple[tuple[str, float], ...]
    tool: str | None
    limits: tuple[tuple[int, float, float], ...]
    fingerprint: tuple[float, ...]

    @property
    def digest(self) -> str:
        """SHA-256 of everything in the payload: equal payloads, equal robots."""
        return hashlib.sha256(repr(self).encode()).hexdigest()

    @property
    def size(self) -> int:
        """Bytes of text the payload carries (what crosses the network once per worker)."""
        return sum(len(text.encode()) for _, text in self.files)


def _fingerprint(robot: Robot) -> tuple[float, ...]:
    rng = np.random.default_rng(7)
    qs = [robot.lower, robot.upper, *rng.uniform(robot.lower, robot.upper, (2, robot.dof))]
    return tuple(float(x) for q in qs for x in robot.fk(q).ravel())


def payload_of(robot: Robot) -> RobotPayload:
    """The payload that rebuilds ``robot`` elsewhere.

    Raises:
        ToolkitError: when the robot's file cannot be read any more.
    """
    desc = robot.description
    source = Path(desc.source)
    params = tuple(sorted(desc.params.items()))
    if desc.urdf_text is not None and desc.urdf_file == desc.source:  # a URDF on its own
        files: tuple[tuple[str, str], ...] = (("robot.urdf", desc.urdf_text),)
        entry = "robot.urdf"
    else:
        raw: Any = load_yaml(source, ToolkitError)  # a mapping: the description was read from it
        if desc.urdf_text is not None:  # a YAML that points at a URDF: ship both, side by side
            raw = dict(raw)
            raw["urdf"] = "robot.urdf"
            files = (("robot.yaml", yaml.safe_dump(raw, sort_keys=False)), ("robot.urdf", desc.urdf_text))
        else:
            files = (("robot.yaml", source.read_text(encoding="utf-8")),)
        entry = "robot.yaml"
    tool = desc.tool_link if desc.convention == "urdf" else None
    as_filed = _description(RobotPayload(entry, files, params, tool, (), ()))
    limits = tuple(
        (k, j.lower, j.upper)
        for k, (j, f) in enumerate(zip(desc.joints, as_filed.joints))
        if (j.lower, j.upper) != (f.lower, f.upper)
    )
    return RobotPayload(entry, files, params, tool, limits, _fingerprint(robot))


def _limited(desc: RobotDescription, limits: dict[int, tuple[float, float]]):
    joints = list(desc.joints)
    for k, (lower, upper) in limits.items():
        joints[k] = replace(joints[k], lower=float(lower), upper=float(upper))
    return replace(desc, joints=tuple(joints))


def with_limits(robot: Robot, limits: dict[int, tuple[float, float]]) -> Robot:
    """A new robot equal to ``robot`` but for the ranges of some joints.

    Args:
        robot: The arm.
        limits: joint index → (lower, upper) [rad or m].
    """
    return Robot(_limited(robot.description, limits)) if limits else robot


def _description(payload: RobotPayload):
    """The description the payload's files give (read from a private temporary folder)."""
    with tempfile.TemporaryDirectory(prefix="toolkit-robot-") as tmp:
        for name, text in payload.files:
            (Path(tmp) / name).write_text(text, encoding="utf-8")
        return load_description(Path(tmp) / payload.entry, dict(payload.params), payload.tool)


def _build(payload: RobotPayload) -> Robot:
    robot = Robot(_limited(_description(payload), {k: (lo, up) for k, lo, up in payload.limits}))
    if payload.fingerprint and _fingerprint(robot) != payload.fingerprint:
        raise ToolkitError(
            "the rebuilt robot differs from the one sent (was its file changed after loading?)",
            file=payload.entry,
        )
    return robot


class _Cache:
    """A small thread-safe LRU of robots by payload digest (one build per key at a time)."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[str, Robot] = OrderedDict()
        self._lock = threading.Lock()
        self._building: dict[str, threading.Lock] = {}

    def get(self, payload: RobotPayload) -> Robot:
        key = payload.digest
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
            lock = self._building.setdefault(key, threading.Lock())
        with lock:
            with self._lock:
                if key in self._items:
                    return self._items[key]
            robot = _build(payload)
            with self._lock:
                self._items[key] = robot
                while len(self._items) > self.size:
                    self._items.popitem(last=False)
                self._building.pop(key, None)
            return robot


_ROBOTS = _Cache(ROBOT_CACHE_SIZE)


def robot_from(payload: RobotPayload) -> Robot:
    """The robot a payload describes, built once per process (a small LRU cache).

    Raises:
        ToolkitError: when the rebuilt robot's tool transforms differ from the payload's.
    """
    return _ROBOTS.get(payload)
