"""The mesh proxy's per-face geometry as one compiled call: the hot-path trick of
:mod:`toolkit.haptics.mesh`, kept here.

For the proxy at x, each face near it gives its supporting plane at its point c nearest x
(:meth:`Mesh.planes`) and, for the round-off check, the sign of x against the pseudo-normal of
c's feature (:meth:`Mesh.behind`). In Python that is one :func:`~toolkit.haptics.mesh.closest_point`
per face, tens of faces a tick. Here one CasADi function does ``FACES`` faces at once (every
branch of Ericson's closest-point test evaluated, the right one selected), compiled to C like
the toolkit's other functions: one call where there were tens (``benchmarks/bench_geometry.py``
measures the tick).

A face is one column of ``COLUMNS`` numbers (:func:`face_columns`): its corners a, b, c, its
unit normal, the flat flags of its 7 features (face, vertices a b c, edges ab bc ca) and their
7 pseudo-normals. The function's outputs per face are the plane's normal (3), its offset n · c,
the distance |x − c| and the sign value ``pseudo · (x − c)``. The mesh gathers the columns of
the faces a BVH query found once per query (they serve every tick until the proxy leaves the
query's ball) and reads the rows its Python version would have made; until the C code is built
(or where no compiler is), the Python version runs, with the same answers to round-off.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..cache import CompiledFunction, compile_function
from ..fast import BufferedFunction

FACES = 16
"""Faces per call (more are done in chunks of this many)."""
COLUMNS = 40
"""Numbers per face: corners (9), normal (3), flat flags (7), pseudo-normals (21)."""
OUTPUTS = 6
"""Numbers out per face: plane normal (3), offset [m], distance [m], pseudo-normal sign value."""
_HANDLE: CompiledFunction | None = None
_LOCK = threading.Lock()


def face_columns(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, normals: np.ndarray, flat: np.ndarray, pseudo: np.ndarray
) -> np.ndarray:
    """The (k, COLUMNS) table of k faces: corners (k, 3) each, unit normals (k, 3), flat flags
    (k, 7) and pseudo-normals (k, 7, 3), features in the order face, a, b, c, ab, bc, ca."""
    k = len(a)
    return np.hstack([a, b, c, normals, np.asarray(flat, dtype=float), np.reshape(pseudo, (k, 21))])


def _select(conditions: list, choices: list, default: ca.SX) -> ca.SX:
    """The first choice whose condition holds (in order), else ``default`` (CasADi if_else)."""
    value = default
    for condition, choice in reversed(list(zip(conditions, choices))):
        value = ca.if_else(condition, choice, value)
    return value


def _one_face() -> ca.Function:
    """x (3), one face's column → (plane normal, offset, distance, sign value), as in
    :func:`toolkit.haptics.mesh.closest_point` and :meth:`Mesh.planes`."""
    x, col = ca.SX.sym("x", 3), ca.SX.sym("face", COLUMNS)
    a, b, c, normal = col[0:3], col[3:6], col[6:9], col[9:12]
    flat = [col[12 + i] for i in range(7)]
    pseudo = [col[19 + 3 * i : 22 + 3 * i] for i in range(7)]
    ab, ac = b - a, c - a
    d1, d2 = ca.dot(ab, x - a), ca.dot(ac, x - a)
    d3, d4 = ca.dot(ab, x - b), ca.dot(ac, x - b)
    d5, d6 = ca.dot(ab, x - c), ca.dot(ac, x - c)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    total = va + vb + vc
    conditions = [  # Ericson's order: vertex a, vertex b, edge ab, vertex c, edge ca, edge bc
        ca.logic_and(d1 <= 0, d2 <= 0),
        ca.logic_and(d3 >= 0, d4 <= d3),
        ca.logic_and(ca.logic_and(vc <= 0, d1 >= 0), d3 <= 0),
        ca.logic_and(d6 >= 0, d5 <= d6),
        ca.logic_and(ca.logic_and(vb <= 0, d2 >= 0), d6 <= 0),
        ca.logic_and(ca.logic_and(va <= 0, d4 - d3 >= 0), d5 - d6 >= 0),
    ]
    t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    points = [a, b, a + d1 / (d1 - d3) * ab, c, a + d2 / (d2 - d6) * ac, b + t_bc * (c - b)]
    features = [1, 2, 4, 3, 6, 5]  # the column order of flat and pseudo: face, a, b, c, ab, bc, ca
    point = _select(conditions, points, a + vb / total * ab + vc / total * ac)
    is_flat = _select(conditions, [flat[f] for f in features], flat[0])
    feature_normal = _select(conditions, [pseudo[f] for f in features], pseudo[0])
    g = x - point
    d = ca.sqrt(ca.dot(g, g))
    facing = ca.if_else(ca.dot(normal, g) < 0, -normal, normal)
    n = ca.if_else(is_flat, facing, g / ca.fmax(d, 1e-300))
    return ca.Function("mesh_face", [x, col], [ca.vertcat(n, ca.dot(n, point), d, ca.dot(feature_normal, g))])


def kernel() -> CompiledFunction:
    """The process's handle of the ``FACES``-face function (its build starts on first use)."""
    global _HANDLE  # noqa: PLW0603 - one handle per process, made once under the lock
    with _LOCK:
        if _HANDLE is None:
            batch = _one_face().map(FACES)
            x, table = ca.SX.sym("x", 3), ca.SX.sym("faces", COLUMNS, FACES)
            f = ca.Function("mesh_faces", [x, table], [batch(x, table)])
            _HANDLE = compile_function(f)
        return _HANDLE


class FaceTable:
    """One thread's compiled evaluation of some faces of a mesh at any x (see the module
    docstring): :meth:`load` the faces' columns (once per BVH query), then :meth:`rows`."""

    def __init__(self, handle: CompiledFunction) -> None:
        self.function = BufferedFunction(handle)
        self.x = self.function.flat_inputs[0]
        self.table = self.function.inputs[1].T  # (FACES, COLUMNS) view of the F-ordered input
        self.out = self.function.outputs[0].T  # (FACES, OUTPUTS)
        self.columns = np.zeros((0, COLUMNS))
        self.owner: object = None

    def load(self, columns: np.ndarray, owner: object) -> None:
        """Evaluate these faces' columns (k, COLUMNS) from now on; ``owner`` marks them."""
        self.columns, self.owner = columns, owner
        if len(columns) <= FACES:
            self.table[: len(columns)] = columns

    def rows(self, x: Sequence[float] | np.ndarray) -> list[list[float]]:
        """The outputs (OUTPUTS numbers per face, in the loaded order) at x [m]."""
        self.x[:] = x
        n = len(self.columns)
        if n <= FACES:
            self.function.evaluate()
            return self.out[:n].tolist()
        rows: list[list[float]] = []
        for start in range(0, n, FACES):
            chunk = self.columns[start : start + FACES]
            self.table[: len(chunk)] = chunk
            self.function.evaluate()
            rows += self.out[: len(chunk)].tolist()
        self.table[:FACES] = self.columns[:FACES]
        return rows
