"""The ``collision:`` section of a robot YAML: capsules, spheres, boxes, cylinders and meshes on
the links, checked and resolved to :class:`LinkShape` objects (no coal needed here).

.. code-block:: yaml

    collision:
      source: "where the sizes come from"
      shapes:
        - {link: upper_arm_link, capsule: {from: [0, 0, 0], to: [0, 0, 0.425], radius: 0.05}}
        - {link: frame1, sphere: {centre: [0, 0, 0], radius: 0.03}}
        - {link: wrist_1_link, box: {centre: [0, 0, 0], half_sizes: [0.04, 0.04, 0.06]}}
        - {link: tool0, cylinder: {from: [0, 0, 0], to: [0, 0, 0.02], radius: 0.04}}
        - {link: base_link, mesh: {file: meshes/base.stl, scale: [1, 1, 1]}}
      ignore: [[link_a, link_b]]   # pairs never checked for self-collision (beside adjacent links)

Points are in the named link's frame [m] (a DH robot's links are its frames ``frame0`` …
``frameN``; a URDF's are its links); numbers may be expressions over the file's ``params``. A
YAML that points at a URDF and gives ``collision:`` replaces the URDF's ``<collision>`` elements.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from numpy.typing import ArrayLike
from pydantic import BaseModel, ConfigDict, Field, PlainValidator, StrictStr, model_validator

from ..chain import axis_alignment
from ..errors import RobotFileError
from ..expressions import ExpressionError, evaluate

KINDS = ("capsule", "sphere", "box", "cylinder", "mesh")


def _scalar(value: object) -> object:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"expected a number or an expression string, got {value!r}")
    return value


Scalar = Annotated[Any, PlainValidator(_scalar)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class CollisionSegmentSpec(_Strict):
    start: list[Scalar] = Field(alias="from")
    end: list[Scalar] = Field(alias="to")
    radius: Scalar


class CollisionSphereSpec(_Strict):
    centre: list[Scalar] = [0.0, 0.0, 0.0]
    radius: Scalar


class CollisionBoxSpec(_Strict):
    centre: list[Scalar] = [0.0, 0.0, 0.0]
    half_sizes: list[Scalar]
    rpy: list[Scalar] = [0.0, 0.0, 0.0]


class CollisionMeshSpec(_Strict):
    file: StrictStr
    scale: list[Scalar] = [1.0, 1.0, 1.0]
    xyz: list[Scalar] = [0.0, 0.0, 0.0]
    rpy: list[Scalar] = [0.0, 0.0, 0.0]


class CollisionShapeSpec(_Strict):
    link: StrictStr
    capsule: CollisionSegmentSpec | None = None
    sphere: CollisionSphereSpec | None = None
    box: CollisionBoxSpec | None = None
    cylinder: CollisionSegmentSpec | None = None
    mesh: CollisionMeshSpec | None = None
    source: StrictStr = ""

    @model_validator(mode="after")
    def _one_kind(self) -> CollisionShapeSpec:
        given = [k for k in KINDS if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of {', '.join(KINDS)} (got {', '.join(given) or 'none'})")
        return self


class CollisionSpec(_Strict):
    source: StrictStr = ""
    shapes: list[CollisionShapeSpec] = []
    ignore: list[list[StrictStr]] = []


@dataclass(frozen=True, eq=False)
class LinkShape:
    """One collision shape rigid on a named link.

    Attributes:
        link: The frame it is fixed to (a URDF link, a DH frame ``frameK``, or ``tool``).
        kind: ``capsule``, ``sphere``, ``box``, ``cylinder`` or ``mesh``.
        placement: The shape's frame in the link's frame (4 × 4) [m]: for a capsule or a
            cylinder, z along its segment and the origin at its middle.
        radius: Capsule, sphere or cylinder radius [m] (0 otherwise).
        length: Capsule or cylinder segment length [m] (0 otherwise).
        half_sizes: Box half-sizes [m], or a mesh's scale.
        file: A mesh's file (resolved path), or "".
        source: Where the sizes come from.
        where: The file and field (or URDF element) it was read from, for messages.
    """

    link: str
    kind: str
    placement: np.ndarray
    radius: float = 0.0
    length: float = 0.0
    half_sizes: np.ndarray = field(default_factory=lambda: np.zeros(3))
    file: str = ""
    source: str = ""
    where: str = ""

    @property
    def bounding_radius(self) -> float:
        """The radius of a ball about the shape's origin that holds it [m] (inf for a mesh whose
        size is not known without reading it)."""
        if self.kind == "sphere":
            return self.radius
        if self.kind == "capsule":
            return self.radius + 0.5 * self.length
        if self.kind == "cylinder":
            return math.hypot(self.radius, 0.5 * self.length)
        if self.kind == "box":
            return float(np.linalg.norm(self.half_sizes))
        return math.inf


@dataclass(frozen=True)
class CollisionGeometry:
    """A robot's collision shapes, the link pairs its self-collision check leaves out, where the
    sizes come from, and the shapes that could not be read (a URDF's mesh whose file is not here),
    each said in one line."""

    shapes: tuple[LinkShape, ...] = ()
    ignore: tuple[tuple[str, str], ...] = ()
    source: str = ""
    missing: tuple[str, ...] = ()


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The rotation (3 × 3) of URDF's fixed-axis roll, pitch, yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def transform(rotation: np.ndarray, translation: ArrayLike) -> np.ndarray:
    """The 4 × 4 transform of a rotation and a translation."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation, np.asarray(translation, dtype=float)
    return T


def segment_placement(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The frame of a capsule or cylinder from ``a`` to ``b``: origin at the middle, z along b − a
    (the shortest rotation from z; any z-axis frame for a zero-length segment)."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    R = np.eye(3) if length == 0 else axis_alignment(axis / length)
    return transform(R, 0.5 * (a + b))


class _Reader:
    """Numbers of the ``collision:`` section → floats, naming the file and the field on error."""

    def __init__(self, file: str, params: Mapping[str, float]) -> None:
        self.file, self.params = file, params

    def error(self, message: str, where: str) -> RobotFileError:
        return RobotFileError(message, file=self.file, field=where)

    def number(self, expr: Any, where: str, positive: bool = False) -> float:
        try:
            value = float(evaluate(expr, self.params))
        except (ExpressionError, ZeroDivisionError, OverflowError) as exc:
            raise RobotFileError(str(exc), file=self.file, field=where, value=expr) from None
        if not math.isfinite(value) or abs(value) > 1e6:
            raise RobotFileError(
                f"must be a finite number within ±1e6, got {value}", file=self.file, field=where
            )
        if positive and value <= 0:
            raise RobotFileError(f"must be > 0, got {value}", file=self.file, field=where, value=expr)
        return value

    def vector(self, values: Sequence[Any], where: str, positive: bool = False) -> np.ndarray:
        if len(values) != 3:
            raise self.error(f"expected 3 numbers, got {len(values)}", where)
        return np.array([self.number(v, f"{where}[{k}]", positive) for k, v in enumerate(values)])


def _shape(spec: CollisionShapeSpec, read: _Reader, where: str, base_dir: Path | None) -> LinkShape:
    """One :class:`LinkShape` from its spec (``where``: its field path)."""
    kind = next(k for k in KINDS if getattr(spec, k) is not None)
    s = getattr(spec, kind)
    w = f"{where}.{kind}"
    common: dict[str, Any] = {
        "link": spec.link,
        "kind": kind,
        "source": spec.source,
        "where": f"{read.file}: {where}",
    }
    if kind in ("capsule", "cylinder"):
        a, b = read.vector(s.start, f"{w}.from"), read.vector(s.end, f"{w}.to")
        length = float(np.linalg.norm(b - a))
        if kind == "cylinder" and length == 0:
            raise read.error("a cylinder's from and to must differ", f"{w}.to")
        radius = read.number(s.radius, f"{w}.radius", positive=True)
        return LinkShape(placement=segment_placement(a, b), radius=radius, length=length, **common)
    if kind == "sphere":
        radius = read.number(s.radius, f"{w}.radius", positive=True)
        return LinkShape(
            placement=transform(np.eye(3), read.vector(s.centre, f"{w}.centre")), radius=radius, **common
        )
    if kind == "box":
        R = rpy_matrix(*read.vector(s.rpy, f"{w}.rpy"))
        placement = transform(R, read.vector(s.centre, f"{w}.centre"))
        return LinkShape(
            placement=placement, half_sizes=read.vector(s.half_sizes, f"{w}.half_sizes", True), **common
        )
    path = (base_dir / s.file) if base_dir is not None else s.file
    placement = transform(rpy_matrix(*read.vector(s.rpy, f"{w}.rpy")), read.vector(s.xyz, f"{w}.xyz"))
    scale = read.vector(s.scale, f"{w}.scale", positive=True)
    return LinkShape(placement=placement, half_sizes=scale, file=str(path), **common)


def resolve_collision(
    spec: CollisionSpec | None,
    links: Sequence[str],
    params: Mapping[str, float],
    file: str,
    base_dir: Path | None = None,
) -> CollisionGeometry | None:
    """The robot file's ``collision:`` section resolved (None when the file has none).

    Args:
        spec: The validated section.
        links: The names a shape may be fixed to (the robot's frames).
        params: The file's parameters (for expressions).
        file: The file, for messages.
        base_dir: The folder relative mesh paths start from (the file's folder).

    Raises:
        RobotFileError: naming the field, for an unknown link or a bad number.
    """
    if spec is None:
        return None
    read = _Reader(file, params)
    shapes = []
    for i, s in enumerate(spec.shapes):
        where = f"collision.shapes[{i}]"
        if s.link not in links:
            raise read.error(
                f"no link or frame named {s.link!r} (known: {', '.join(links)})", f"{where}.link"
            )
        shapes.append(_shape(s, read, where, base_dir))
    ignore = []
    for i, pair in enumerate(spec.ignore):
        where = f"collision.ignore[{i}]"
        if len(pair) != 2:
            raise read.error(f"expected two link names, got {len(pair)}", where)
        for name in pair:
            if name not in links:
                raise read.error(f"no link or frame named {name!r} (known: {', '.join(links)})", where)
        ignore.append((pair[0], pair[1]))
    return CollisionGeometry(tuple(shapes), tuple(ignore), spec.source)
