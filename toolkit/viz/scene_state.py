"""What a meshcat page draws, read back from its commands: every node's object, transform,
properties and animation tracks (to check a scene against the model, or two scenes against
each other, without a browser).

A static page (``Scene.static_html()``) holds the server's scene tree as msgpack commands; this
module decodes them. Transforms and animation keys are the float64 values sent.
"""

from __future__ import annotations

import base64
import re
from dataclasses import dataclass, field
from typing import cast

import numpy as np

_BLOB = re.compile(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)")


def _quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """The rotation of a unit quaternion (three.js order x, y, z, w)."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _without_uuids(obj: dict) -> dict:
    """The object's JSON with its uuids replaced by their order of appearance (they are random)."""
    uuids: dict[str, int] = {}
    _collect_uuids(obj, uuids)
    return cast(dict, _replace_uuids(obj, uuids))


def _collect_uuids(x: object, uuids: dict[str, int]) -> None:
    """Number each ``uuid`` of the JSON tree x in the order of appearance, into ``uuids``."""
    if isinstance(x, dict):
        if isinstance(x.get("uuid"), str):
            uuids.setdefault(x["uuid"], len(uuids))
        for v in x.values():
            _collect_uuids(v, uuids)
    elif isinstance(x, list):
        for v in x:
            _collect_uuids(v, uuids)


def _replace_uuids(x: object, uuids: dict[str, int]) -> object:
    """The JSON tree x with each string that is a numbered uuid replaced by ``#number``."""
    if isinstance(x, dict):
        return {k: _replace_uuids(v, uuids) for k, v in x.items()}
    if isinstance(x, list):
        return [_replace_uuids(v, uuids) for v in x]
    if isinstance(x, str) and x in uuids:
        return f"#{uuids[x]}"
    return x


@dataclass
class SceneState:
    """A scene tree, node by node (paths as meshcat writes them, ``/meshcat/world/robot/tool``).

    Attributes:
        objects: path → the object set there (its JSON, uuids numbered).
        transforms: path → its own 4 × 4 transform (in its parent's frame).
        properties: (path, key) → the value last set.
        tracks: (path, property) → (times [frames], values): the animation's keyframes.
    """

    objects: dict[str, dict] = field(default_factory=dict)
    transforms: dict[str, np.ndarray] = field(default_factory=dict)
    properties: dict[tuple[str, str], object] = field(default_factory=dict)
    tracks: dict[tuple[str, str], tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def pose(self, path: str, below: str = "/meshcat/world", end: bool = False) -> np.ndarray:
        """The node's 4 × 4 pose in the frame of node ``below`` (the product of the transforms
        of the nodes after it down to ``path``). ``end``: with each animated node at the
        animation's last keyframe (what the page shows once the motion has played)."""
        if not path.startswith(below + "/"):
            raise ValueError(f"{path} is not below {below}")
        T = np.eye(4)
        parts = path[len(below) + 1 :].split("/")
        for k in range(len(parts)):
            node = "/".join([below, *parts[: k + 1]])
            T = T @ (self.final_transform(node) if end else self.transforms.get(node, np.eye(4)))
        return T

    def final_transform(self, path: str) -> np.ndarray:
        """The node's own transform once the animation has played (its last keyframes)."""
        T = self.transforms.get(path, np.eye(4)).copy()
        if (path, "position") in self.tracks:
            T[:3, 3] = self.tracks[path, "position"][1][-1]
        if (path, "quaternion") in self.tracks:
            T[:3, :3] = _quaternion_matrix(*self.tracks[path, "quaternion"][1][-1])
        return T

    @property
    def animated_paths(self) -> set[str]:
        return {path for path, _ in self.tracks}


def _apply(state: SceneState, command: dict) -> None:
    kind, path = command["type"], command.get("path", "")
    if kind == "set_object":
        state.objects[path] = _without_uuids(command["object"])
    elif kind == "set_transform":
        state.transforms[path] = np.array(command["matrix"], dtype=float).reshape(4, 4).T
    elif kind == "set_property":
        state.properties[path, command["property"]] = command["value"]
    elif kind == "set_animation":
        state.tracks = {}
        for animation in command["animations"]:
            for track in animation["clip"]["tracks"]:
                times = np.array([k["time"] for k in track["keys"]], dtype=float)
                values = np.array([k["value"] for k in track["keys"]], dtype=float)
                state.tracks[animation["path"], track["name"].lstrip(".")] = (times, values)
    elif kind == "delete":
        for store in (state.objects, state.transforms):
            for p in [p for p in store if p == path or p.startswith(path.rstrip("/") + "/")]:
                del store[p]


def command_bytes(page: str) -> list[bytes]:
    """The msgpack commands of a meshcat static page, in order."""
    return [base64.b64decode(blob) for blob in _BLOB.findall(page)]


def read_page(page: str) -> SceneState:
    """The scene a meshcat static page draws (its commands applied in order)."""
    import umsgpack  # noqa: PLC0415 - meshcat's own dependency; loaded on use to keep ``import toolkit`` light

    state = SceneState()
    for blob in command_bytes(page):
        _apply(state, umsgpack.unpackb(blob))
    return state
