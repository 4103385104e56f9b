"""The general serial chain: placements, joint axes and types, evaluated in any algebra.

Every robot, whatever its file says (standard DH rows, modified DH rows, a URDF), becomes
one chain of joints. Joint k (1..n) sits in the frame of link k−1 at a constant
``placement``; it turns about (revolute) or slides along (prismatic) its unit ``axis``,
given in that placed frame; what follows is link k::

    T_world_link0 = base
    T_world_linkk = T_world_link(k−1) · placement_k · motion_k(q_k)
    T_world_tool  = T_world_linkn · tool

Standard DH is the chain whose joints turn about z with ``placement_1 = I``,
``placement_(k+1) = Rz(θk) Tz(dk) Tx(ak) Rx(αk)`` (the constant part of row k) and
``tool = Rz(θn) Tz(dn) Tx(an) Rx(αn) · T_tool``: link k is DH frame k−1 turned by q_k.
Modified DH (Craig) has ``placement_k = Rx(α_(k−1)) Tx(a_(k−1)) Rz(θk) Tz(dk)`` and
link k *is* frame k. A URDF gives each joint's origin (fixed joints folded in) and axis.

A placement is kept as its sequence of elementary steps, each angle or length a number or an
expression over the file's parameters, so that one definition serves floats (with exact
zeros at quarter turns), CasADi ``SX`` and SymPy (parameters kept as symbols) alike.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .expressions import evaluate

Matrix = list[list[Any]]
Step = tuple[str, Any]
"""``("Rx" | "Ry" | "Rz", angle)``, ``("Tx" | "Ty" | "Tz", length)``, ``("T", (x, y, z))`` or
``("M", rows)`` (a whole 4 × 4 transform); each entry a number or an expression string."""


@dataclass(frozen=True)
class Algebra:
    """How to turn a file's numbers and expressions into scalars of one algebra.

    Attributes:
        value: A number or expression string → a scalar (float, SymPy expression, …).
        cos_sin: A constant angle of the algebra [rad] → its (cosine, sine).
        angle: How an angle's number or expression becomes a scalar, if not by ``value``
            (SymPy: a float near a multiple of π/2 becomes that multiple of ``pi``).
    """

    value: Callable[[Any], Any]
    cos_sin: Callable[[Any], tuple[Any, Any]]
    angle: Callable[[Any], Any] | None = None


QUARTER_TURN_TOL = 1e-14
"""Angles within this many quarter turns of a multiple of π/2 are that multiple, exactly."""


def quarter_turns(angle: float) -> int | None:
    """k when ``angle`` [rad] is k·π/2 up to round-off (``pi/2`` in a file is a rounded double)."""
    quarter = float(angle) / (np.pi / 2)
    k = round(quarter)
    return int(k) if abs(quarter - k) < QUARTER_TURN_TOL * max(1.0, abs(quarter)) else None


def cos_sin(angle: float) -> tuple[float, float]:
    """Cosine and sine of a constant angle [rad], exact at multiples of π/2.

    The cosine of the double nearest π/2 is 6e-17, not 0; a DH twist of a quarter turn
    must give exact zeros (the sheet's matrices have them).
    """
    k = quarter_turns(angle)
    if k is not None:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[k % 4]
    return float(np.cos(angle)), float(np.sin(angle))


def float_algebra(params: dict[str, float]) -> Algebra:
    """Floats at the parameter values ``params``."""

    return Algebra(value=lambda v: float(evaluate(v, params)), cos_sin=cos_sin)


# -- elementary transforms (4 × 4 nested lists; entries of any algebra, 0 and 1 as ints) --


def rot_x(c: Any, s: Any) -> Matrix:
    return [[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]]


def rot_y(c: Any, s: Any) -> Matrix:
    return [[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]]


def rot_z(c: Any, s: Any) -> Matrix:
    return [[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]


def translation(x: Any, y: Any, z: Any) -> Matrix:
    return [[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]]


IDENTITY: Matrix = translation(0, 0, 0)


def _is(value: Any, number: int) -> bool:
    return isinstance(value, (int, float)) and value == number


def _mul(a: Any, b: Any) -> Any:
    if _is(a, 0) or _is(b, 0):
        return 0
    if _is(a, 1):
        return b
    if _is(b, 1):
        return a
    return a * b


def _add(a: Any, b: Any) -> Any:
    if _is(a, 0):
        return b
    if _is(b, 0):
        return a
    return a + b


def matmul(left: Matrix, right: Matrix) -> Matrix:
    """Product of two 4 × 4 nested lists (exact zeros and ones skipped, whatever the algebra)."""
    out = []
    for i in range(4):
        row = []
        for j in range(4):
            total: Any = 0
            for k in range(4):
                total = _add(total, _mul(left[i][k], right[k][j]))
            row.append(total)
        out.append(row)
    return out


def transform_point(T: Matrix, point: Sequence[Any]) -> list[Any]:
    """``T · (point, 1)``, the first three coordinates."""
    return [
        _add(_add(_add(_mul(T[i][0], point[0]), _mul(T[i][1], point[1])), _mul(T[i][2], point[2])), T[i][3])
        for i in range(3)
    ]


def step_matrix(step: Step, algebra: Algebra) -> Matrix:
    """The 4 × 4 transform of one elementary step."""
    kind, arg = step
    if kind in ("Rx", "Ry", "Rz"):
        c, s = algebra.cos_sin((algebra.angle or algebra.value)(arg))
        return {"Rx": rot_x, "Ry": rot_y, "Rz": rot_z}[kind](c, s)
    if kind in ("Tx", "Ty", "Tz"):
        v = algebra.value(arg)
        return translation(*[v if kind[1] == axis else 0 for axis in "xyz"])
    if kind == "T":
        return translation(*[algebra.value(v) for v in arg])
    if kind == "M":
        return [[algebra.value(v) for v in row] for row in arg]
    raise ValueError(f"unknown placement step {kind!r}")


def compose(steps: Sequence[Step], algebra: Algebra) -> Matrix:
    """The product of a sequence of steps, left to right."""
    out = IDENTITY
    for step in steps:
        out = matmul(out, step_matrix(step, algebra))
    return out


@dataclass(frozen=True, eq=False)
class Placement:
    """A constant rigid transform: its steps (for any algebra) and its value as floats.

    Attributes:
        steps: The elementary transforms, multiplied left to right.
        matrix: Their product at the file's parameter values (4 × 4, exact zeros at quarter
            turns) [m].
    """

    steps: tuple[Step, ...]
    matrix: np.ndarray

    @staticmethod
    def of(steps: Sequence[Step], algebra: Algebra) -> Placement:
        matrix = np.array(compose(steps, algebra), dtype=float)
        matrix.setflags(write=False)
        return Placement(tuple(steps), matrix)

    @property
    def is_identity(self) -> bool:
        return bool(np.array_equal(self.matrix, np.eye(4)))

    def then(self, other: Placement) -> Placement:
        """This placement followed by ``other``."""
        matrix = self.matrix @ other.matrix
        matrix.setflags(write=False)
        return Placement(self.steps + other.steps, matrix)


IDENTITY_PLACEMENT = Placement((), np.eye(4))
IDENTITY_PLACEMENT.matrix.setflags(write=False)


def motion(joint_type: str, axis: Sequence[Any], value: Any) -> Matrix:
    """The transform a joint makes: a rotation about ``axis`` given as ``(cos q, sin q)``
    (revolute), or a translation ``q · axis`` (prismatic).

    ``axis`` is a unit 3-vector of the algebra; along ±x, ±y or ±z the matrix is the plain
    elementary one (no round-off, no spurious terms).
    """
    ax = list(axis)
    if joint_type == "prismatic":
        return translation(*[_mul(a, value) for a in ax])
    c, s = value
    basis = [k for k in range(3) if not _is(ax[k], 0)]
    if len(basis) == 1 and (_is(ax[basis[0]], 1) or _is(ax[basis[0]], -1)):
        k = basis[0]
        s_signed = s if _is(ax[k], 1) else -s
        return (rot_x, rot_y, rot_z)[k](c, s_signed)
    # Rodrigues: R = c I + s [u]x + (1 − c) u uᵀ
    x, y, z = ax
    one_c = 1 - c
    R = [
        [c + one_c * x * x, one_c * x * y - s * z, one_c * x * z + s * y],
        [one_c * y * x + s * z, c + one_c * y * y, one_c * y * z - s * x],
        [one_c * z * x - s * y, one_c * z * y + s * x, c + one_c * z * z],
    ]
    return [[*R[0], 0], [*R[1], 0], [*R[2], 0], [0, 0, 0, 1]]


def axis_alignment(axis: Sequence[float] | np.ndarray) -> np.ndarray:
    """A rotation (3 × 3) taking z to the unit ``axis``: the identity for z, a half turn about x
    for −z, else the shortest rotation."""
    u = np.asarray(axis, dtype=float)
    z = np.array([0.0, 0.0, 1.0])
    if np.allclose(u, z, atol=0):
        return np.eye(3)
    if np.allclose(u, -z, atol=0):
        return np.diag([1.0, -1.0, -1.0])
    v = np.cross(z, u)
    c = float(z @ u)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def is_basis_axis(axis: Sequence[float] | np.ndarray) -> int | None:
    """0, 1 or 2 when ``axis`` is +x, +y or +z exactly, else None."""
    for k in range(3):
        if list(axis) == [1.0 if i == k else 0.0 for i in range(3)]:
            return k
    return None
