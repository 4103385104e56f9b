"""Obstacles of the world: ``Sphere``, ``Box``, ``Capsule``, ``Plane`` and ``Mesh``, each placed by
a pose that is a parameter (:mod:`toolkit.ik.parameters`).

Set ``obstacle.pose`` (a 4 × 4 world ← obstacle transform, or a 3-vector: a translation) on an
obstacle a solver holds, and its next step keeps away from the moved obstacle with nothing built:
the pose is read in Python, where the distances are computed (:mod:`toolkit.geometry.scene`),
never compiled. A plane's ``normal`` and ``offset`` are parameters the same way.

Shapes are in the obstacle's own frame: a sphere about its origin, a box of ``half_sizes`` about
its origin along its axes, a capsule from −length/2 to +length/2 along its z (plus ``radius``
around), a mesh's vertices as given (or as read from its file). A plane is the solid half-space
``normal · p ≤ offset`` [m, world]. A mesh is its triangles' surface: a point inside a closed
mesh is at its distance to the surface, not inside (coal's meshes are not solids).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..chain import axis_alignment
from ..errors import InputError
from ..ik.parameters import Parameter, Parameterized
from ..validation import as_number_array, as_positive, as_vector

ROTATION_TOL = 1e-9
"""Largest entry of Rᵀ R − I of a pose's rotation."""


def as_pose(value: object, name: str = "pose") -> np.ndarray:
    """``value`` — a 4 × 4 rigid transform or a 3-vector (a translation) — as a 4 × 4 array.

    Raises:
        InputError: naming ``name`` for another shape, a non-number, NaN, or a rotation that is not one.
    """
    T = as_number_array(value, name, "a 4 × 4 transform or a 3-vector")
    if T.shape == (3,):
        translation = np.eye(4)
        translation[:3, 3] = as_vector(T, 3, name)
        return translation
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InputError(
            f"expected a 4 × 4 transform of finite numbers or a 3-vector, got shape {T.shape}", field=name
        )
    R = T[:3, :3]
    if (
        np.abs(R.T @ R - np.eye(3)).max() > ROTATION_TOL
        or np.linalg.det(R) <= 0
        or T[3].tolist() != [0, 0, 0, 1]
    ):
        raise InputError(
            "not a rigid transform (its rotation must be orthonormal, det +1; last row 0 0 0 1)", field=name
        )
    return T


class Obstacle(Parameterized):
    """Base of the obstacles: a shape in its own frame, placed in the world by :attr:`pose`."""

    kind = "obstacle"
    name: str
    pose = Parameter(lambda owner, v: as_pose(v), "World ← obstacle transform (4 × 4) [m].", compiled=False)

    def world_pose(self) -> np.ndarray:
        """World ← shape transform (4 × 4) [m] now."""
        return self.pose

    def coal_geometry(self):
        """A new coal geometry of the shape (in its own frame)."""
        raise NotImplementedError

    @property
    def bounding_radius(self) -> float:
        """A ball about the pose's origin that holds the shape [m] (inf: unbounded)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        at = np.array2string(self.world_pose()[:3, 3], precision=4)
        return f"{type(self).__name__}({self.name!r} at {at})"


def _positive(name: str):
    return lambda owner, value: as_positive(value, name)


class Sphere(Obstacle):
    """A ball of ``radius`` [m] about the pose's origin."""

    kind = "sphere"
    radius = Parameter(_positive("radius"), "Radius [m].", compiled=False)

    def __init__(self, radius: float, pose: ArrayLike = (0.0, 0.0, 0.0), name: str | None = None) -> None:
        self.radius, self.pose = radius, pose
        self.name = name or "sphere"
        self._seal()

    def coal_geometry(self):
        import coal  # noqa: PLC0415 - coal on use: `import toolkit` stays light

        return coal.Sphere(self.radius)

    @property
    def bounding_radius(self) -> float:
        return self.radius


class Box(Obstacle):
    """A box of ``half_sizes`` [m] along the pose's axes, about its origin."""

    kind = "box"
    half_sizes = Parameter(
        lambda owner, v: _positive_vector(v, "half_sizes"), "Half-sizes along x, y, z [m].", compiled=False
    )

    def __init__(
        self, half_sizes: ArrayLike, pose: ArrayLike = (0.0, 0.0, 0.0), name: str | None = None
    ) -> None:
        self.half_sizes, self.pose = half_sizes, pose
        self.name = name or "box"
        self._seal()

    def coal_geometry(self):
        import coal  # noqa: PLC0415 - coal on use: `import toolkit` stays light

        return coal.Box(*(2.0 * self.half_sizes))

    @property
    def bounding_radius(self) -> float:
        return float(np.linalg.norm(self.half_sizes))


class Capsule(Obstacle):
    """The points within ``radius`` [m] of the segment from −length/2 to +length/2 along the pose's z."""

    kind = "capsule"
    radius = Parameter(_positive("radius"), "Radius [m].", compiled=False)
    length = Parameter(
        lambda owner, v: as_positive(v, "length", allow_zero=True), "Segment length [m].", compiled=False
    )

    def __init__(
        self, radius: float, length: float, pose: ArrayLike = (0.0, 0.0, 0.0), name: str | None = None
    ) -> None:
        self.radius, self.length, self.pose = radius, length, pose
        self.name = name or "capsule"
        self._seal()

    def coal_geometry(self):
        import coal  # noqa: PLC0415 - coal on use: `import toolkit` stays light

        return coal.Capsule(self.radius, self.length)

    @property
    def bounding_radius(self) -> float:
        return self.radius + 0.5 * self.length


def _unit(owner: Plane, value: ArrayLike) -> np.ndarray:
    n = as_vector(value, 3, "normal")
    norm = float(np.linalg.norm(n))
    if norm == 0:
        raise InputError("must not be zero", field="normal")
    return n / norm


def _offset(owner: Plane, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"expected a finite number, got {value!r}", field="offset")
    return float(value)


class Plane(Obstacle):
    """The solid half-space ``normal · p ≤ offset`` [m, world] (a table, a wall).

    ``normal`` (stored unit) and ``offset`` (along the unit normal) are parameters; its pose is
    theirs (z along the normal, the origin at ``offset · normal``): set them, not ``pose``.
    """

    kind = "plane"
    normal = Parameter(_unit, "Outward unit normal of the free side, world axes.", compiled=False)
    offset = Parameter(_offset, "Offset of the surface along the unit normal [m].", compiled=False)

    def __init__(
        self, normal: ArrayLike = (0.0, 0.0, 1.0), offset: float = 0.0, name: str | None = None
    ) -> None:
        length = float(np.linalg.norm(as_vector(normal, 3, "normal")))
        self.normal = normal
        self.offset = _offset(self, offset) / (length or 1.0)
        self.name = name or "plane"
        self._seal()

    @property
    def pose(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = axis_alignment(self.normal)
        T[:3, 3] = self.offset * self.normal
        return T

    def coal_geometry(self):
        import coal  # noqa: PLC0415 - coal on use: `import toolkit` stays light

        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)

    @property
    def bounding_radius(self) -> float:
        return math.inf


def _positive_vector(value: ArrayLike, name: str) -> np.ndarray:
    v = as_vector(value, 3, name)
    if np.any(v <= 0):
        raise InputError(f"each entry must be > 0, got {v.tolist()}", field=name)
    return v


def mesh_arrays(vertices: ArrayLike, faces: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (m, 3) float, faces (k, 3) int) checked: finite vertices, faces indexing them.

    Raises:
        InputError: naming ``vertices`` or ``faces``.
    """
    V = as_number_array(vertices, "vertices", "an (m, 3) array of vertices [m]")
    if V.ndim != 2 or V.shape[1] != 3 or len(V) < 3:
        raise InputError(
            f"expected an (m, 3) array of vertices (m ≥ 3), got shape {V.shape}", field="vertices"
        )
    if not np.all(np.isfinite(V)):
        row = int(np.flatnonzero(~np.isfinite(V).all(axis=1))[0])
        raise InputError(f"vertex {row} is not finite: {V[row].tolist()}", field="vertices")
    F = as_number_array(faces, "faces", "a (k, 3) array of vertex indices")
    if F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
        raise InputError(f"expected a (k, 3) array of vertex indices, got shape {F.shape}", field="faces")
    whole = np.isfinite(F) & (F == np.round(F))
    if not whole.all():
        row = int(np.flatnonzero(~whole.all(axis=1))[0])
        raise InputError(
            f"face {row} has indices that are not whole numbers: {F[row].tolist()}", field="faces"
        )
    if F.min() < 0 or F.max() >= len(V):
        raise InputError(f"vertex indices must be in 0..{len(V) - 1}", field="faces")
    return V.astype(float), F.astype(np.int64)


def read_mesh(path: str | Path, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The vertices [m] and faces of an STL or OBJ file, through coal's loader (assimp).

    Raises:
        InputError: naming the file when it is missing or cannot be read.
    """
    import coal  # noqa: PLC0415 - coal on use: `import toolkit` stays light

    path = Path(path)
    if not path.is_file():
        raise InputError(f"no such mesh file {str(path)!r}", field="path")
    try:
        model = coal.MeshLoader().load(str(path), np.full(3, float(scale)))
    except Exception as exc:  # coal raises its own error types for unreadable files
        raise InputError(f"cannot read the mesh {str(path)!r}: {exc}", field="path") from None
    V = np.array([model.vertex(i) for i in range(model.num_vertices)])
    F = np.array([[t[0], t[1], t[2]] for t in (model.tri_indices(i) for i in range(model.num_tris))])
    return mesh_arrays(V, F)


class Mesh(Obstacle):
    """A triangle mesh placed by ``pose``: from an STL or OBJ file, or from arrays.

    Args:
        source: A file path, or ``(vertices (m, 3) [m], faces (k, 3) vertex indices)``.
        pose: World ← mesh transform (or a translation).
        scale: Factor on a file's coordinates (e.g. 1e-3 for a file in mm).
    """

    kind = "mesh"

    def __init__(
        self,
        source: str | Path | tuple[ArrayLike, ArrayLike],
        pose: ArrayLike = (0.0, 0.0, 0.0),
        scale: float = 1.0,
        name: str | None = None,
    ) -> None:
        scale = as_positive(scale, "scale")
        if isinstance(source, (str, Path)):
            self.vertices, self.faces = read_mesh(source, scale)
            self.name = name or Path(source).stem
        else:
            if not isinstance(source, (tuple, list)) or len(source) != 2:
                raise InputError("expected a file path or (vertices, faces)", field="source")
            V, F = mesh_arrays(*source)
            self.vertices, self.faces = V * scale, F
            self.name = name or "mesh"
        self.vertices.setflags(write=False)
        self.faces.setflags(write=False)
        self.pose = pose
        self._seal()

    def coal_geometry(self):
        import coal  # noqa: PLC0415 - coal on use: `import toolkit` stays light

        model = coal.BVHModelOBBRSS()
        model.beginModel(len(self.faces), len(self.vertices))
        model.addVertices(np.asarray(self.vertices))
        model.addTriangles(np.asarray(self.faces))
        model.endModel()
        return model

    @property
    def bounding_radius(self) -> float:
        return float(np.linalg.norm(self.vertices, axis=1).max())
