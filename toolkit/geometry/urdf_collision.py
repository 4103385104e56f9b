"""A URDF's ``<collision>`` elements as :class:`~toolkit.geometry.spec.LinkShape` objects.

Boxes, spheres and cylinders become the same primitives (a URDF cylinder lies along its frame's
z, centred on it); a ``<capsule radius length>`` (an extension some files use) a capsule; a
``<mesh filename scale>`` a mesh read by coal when its file is found (``package://NAME/…``:
looked for in the folders above the URDF; ``file://`` and relative paths: from the URDF's
folder). A mesh whose file is not found is listed in ``missing`` and left out.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RobotFileError
from .spec import CollisionGeometry, LinkShape, rpy_matrix, transform


def _floats(element: ET.Element, key: str, count: int, default: str, where: str, file: str) -> np.ndarray:
    text = element.get(key, default)
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        raise RobotFileError(
            f"{key}: expected {count} numbers, got {text!r}", file=file, field=where
        ) from None
    if values.shape != (count,) or not np.all(np.isfinite(values)):
        raise RobotFileError(f"{key}: expected {count} finite numbers, got {text!r}", file=file, field=where)
    return values


def _origin(collision: ET.Element, where: str, file: str) -> np.ndarray:
    origin = collision.find("origin")
    if origin is None:
        return np.eye(4)
    xyz = _floats(origin, "xyz", 3, "0 0 0", where, file)
    return transform(rpy_matrix(*_floats(origin, "rpy", 3, "0 0 0", where, file)), xyz)


def _mesh_path(name: str, urdf_dir: Path) -> Path | None:
    """The file a URDF mesh name points at, or None when it is not here."""
    if name.startswith("package://"):
        package, _, rest = name.removeprefix("package://").partition("/")
        for folder in (urdf_dir, *urdf_dir.parents):
            candidate = folder / package / rest
            if candidate.is_file():
                return candidate
            if folder.name == package and (folder / rest).is_file():
                return folder / rest
        return None
    path = Path(name.removeprefix("file://"))
    path = path if path.is_absolute() else urdf_dir / path
    return path if path.is_file() else None


def _shape(link: str, geometry: ET.Element, placement: np.ndarray, where: str, file: str, urdf_dir: Path):
    """(LinkShape or None, a line saying what was left out or None)."""
    kind = geometry[0] if len(geometry) else None
    if kind is None:
        raise RobotFileError("empty <geometry>", file=file, field=where)
    common: dict[str, Any] = {
        "link": link,
        "placement": placement,
        "where": f"{file}: {where}",
        "source": "URDF <collision>",
    }
    positive = {"radius", "length", "size"}

    def value(key: str, count: int = 1) -> Any:
        values = _floats(kind, key, count, "", f"{where}.{kind.tag}", file)
        if key in positive and np.any(values <= 0):
            raise RobotFileError(f"{key} must be > 0", file=file, field=f"{where}.{kind.tag}")
        return values if count > 1 else float(values[0])

    if kind.tag == "box":
        return LinkShape(kind="box", half_sizes=0.5 * value("size", 3), **common), None
    if kind.tag == "sphere":
        return LinkShape(kind="sphere", radius=value("radius"), **common), None
    if kind.tag in ("cylinder", "capsule"):
        return LinkShape(kind=kind.tag, radius=value("radius"), length=value("length"), **common), None
    if kind.tag == "mesh":
        name = kind.get("filename", "")
        path = _mesh_path(name, urdf_dir)
        if path is None:
            return None, f"{link}: mesh {name!r} not found (left out)"
        scale = _floats(kind, "scale", 3, "1 1 1", f"{where}.mesh", file)
        return LinkShape(kind="mesh", half_sizes=scale, file=str(path), **common), None
    raise RobotFileError(f"unknown collision geometry <{kind.tag}>", file=file, field=where)


def urdf_collision(text: str, file: str, links: Sequence[str]) -> CollisionGeometry:
    """The ``<collision>`` elements of the URDF ``text`` on the links named in ``links``.

    Raises:
        RobotFileError: for a malformed element (naming the link and the element).
    """
    root = ET.fromstring(text)
    urdf_dir = Path(file).parent
    shapes, missing = [], []
    for link in root.findall("link"):
        name = link.get("name", "")
        if name not in links:
            continue
        for k, collision in enumerate(link.findall("collision")):
            where = f"link[{name}].collision[{k}]"
            geometry = collision.find("geometry")
            if geometry is None:
                raise RobotFileError("a <collision> without <geometry>", file=file, field=where)
            shape, note = _shape(name, geometry, _origin(collision, where, file), where, file, urdf_dir)
            if shape is not None:
                shapes.append(shape)
            if note is not None:
                missing.append(note)
    return CollisionGeometry(tuple(shapes), (), "URDF <collision> elements", tuple(missing))
