"""Constraints of the IK QPs, as objects.

A step moves q to ``q + v dt`` (differential IK) or ``q + Δ`` (each iteration of the full
IK, ``dt = 1``). Each constraint gives either bounds on v (a box) or rows ``lower_A ≤ A v ≤
upper_A``, as CasADi expressions of q, dt and its parameters:

=========================  ===========================================================
constraint                 what it keeps
=========================  ===========================================================
``JointLimits()``          ``lower ≤ q ≤ upper`` (the robot file's limits): a box
``VelocityLimits(scale)``  ``|v| ≤ scale · v_max``: a box (differential IK only)
``LinearJointLimit``       ``lower ≤ G q ≤ upper``: rows (coupled joints, parallelograms)
``HalfSpace``              ``normal · p_frame(q) ≤ offset``: a row, linearised per step
=========================  ===========================================================

Their numbers (``scale``; ``G``, ``lower``, ``upper``; ``normal``, ``offset``) are parameters
(:mod:`toolkit.ik.parameters`): set them on a constraint a solver holds (a moving keep-out
plane, a limit tuned live) and its next step keeps the new ones, with nothing built again. Their
frame and row count are their shape, fixed when they are made.

From outside a constraint the rows ask to come back within one step; what cannot hold
(with the box) is relaxed by the QP and reported (:mod:`toolkit.ik.qp`), so a step moves
back and never further out. A robot file's ``joint_constraints`` rows are
``LinearJointLimit`` objects (``Robot.joint_constraints``), honoured by every solver by
default (:func:`default_constraints`).
"""

from __future__ import annotations

import math
import numbers
from typing import cast

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..aliases import Expr
from ..errors import InputError
from ..validation import as_number_array, as_positive, as_vector, unit_vector
from .parameters import Parameter, Parameterized
from .tasks import Arm, NumericArm, check_frame, frame_function, frame_transform

_EPS = float(np.finfo(float).eps)
PULL_LIMIT = 1e-9
"""Largest crossing of a linear joint limit, relative to its terms, that a step's end is
pulled back from (:meth:`LinearJointLimit.pull_inside`): round-off, not a real violation."""


class Constraint(Parameterized):
    """Base of the constraints: a box on v, or rows of ``lower_A ≤ A v ≤ upper_A``."""

    name: str = "constraint"
    row_count: int = 0

    def bind(self, robot: NumericArm) -> None:
        """Check the constraint against ``robot``; raise InputError if it does not fit."""

    def rows(self, robot: Arm, q: Expr, dt: Expr | ca.DM, displacement: bool, p: dict | None = None):
        """(A, lower_A, upper_A) as CasADi expressions (``p``: this constraint's parameters as
        symbols, and the robot's numbers as ``p["robot"]``), or None for a box constraint."""
        return None

    def violation(self, robot: NumericArm, q: ArrayLike) -> float:
        """How far q is outside the constraint (0 inside) [rad, m]."""
        return 0.0

    def violations(self, robot: NumericArm, q: np.ndarray) -> np.ndarray:
        """:meth:`violation` of each row of q (m, dof) [rad, m] (finite rows: a NaN gives NaN)."""
        if type(self).violation is Constraint.violation:  # nothing on q (a box on v only)
            return np.zeros(len(q))
        return np.array([self.violation(robot, row) for row in q], dtype=float).reshape(len(q))


class JointLimits(Constraint):
    """``lower ≤ q ≤ upper``: the robot file's joint position limits (a box on v)."""

    name = "joint limits"

    def __init__(self) -> None:
        self._seal()

    def violation(self, robot: NumericArm, q: ArrayLike) -> float:
        worst = 0.0
        for x, lo, hi in zip(np.asarray(q, dtype=float).tolist(), robot.lower.tolist(), robot.upper.tolist()):
            worst = max(worst, lo - x, x - hi)
        return worst

    def violations(self, robot: NumericArm, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return np.maximum(robot.lower - q, q - robot.upper).max(axis=1, initial=0.0)

    def __repr__(self) -> str:
        return "JointLimits()"


def _scale(limits: VelocityLimits, value: float) -> float:
    return as_positive(value, "scale")


class VelocityLimits(Constraint):
    """``|v| ≤ scale · v_max``: the robot file's joint speed limits, scaled (a box on v)."""

    name = "velocity limits"
    scale = Parameter(_scale, "Fraction of the robot file's speed limits allowed (> 0).")

    def __init__(self, scale: float = 1.0) -> None:
        self.scale = scale
        self._seal()

    def __repr__(self) -> str:
        return f"VelocityLimits(scale={self.scale})"


def _float_array(value: ArrayLike, field: str, what: str) -> np.ndarray:
    """``value`` as a float array, or an InputError naming ``field`` (no raw numpy errors)."""
    return as_number_array(value, field, f"{what}, got {value!r}")


def _matrix(limit: LinearJointLimit, value: ArrayLike) -> np.ndarray:
    G = np.atleast_2d(_float_array(value, "G", "a (rows, dof) matrix of finite coefficients"))
    if G.ndim != 2 or G.size == 0 or not np.all(np.isfinite(G)):
        raise InputError("expected a (rows, dof) matrix of finite coefficients", field="G")
    if np.any(np.all(G == 0, axis=1)):
        raise InputError("a row of G is zero: it constrains nothing", field="G")
    return G


def _bounds(side: str):
    def check(limit: LinearJointLimit, value: ArrayLike) -> np.ndarray:
        k = limit.__dict__["G"].shape[0]
        bound = _float_array(value, side, f"{k} bounds")
        bound = np.array(as_vector(np.atleast_1d(bound), k, side, check_finite=False))
        if np.any(np.isnan(bound)):
            raise InputError("bounds must not be NaN (use ±inf for none)", field=side)
        if np.any(bound == (np.inf if side == "lower" else -np.inf)):
            raise InputError("a lower bound of +inf or an upper bound of -inf can never hold", field=side)
        other = limit.__dict__.get("upper" if side == "lower" else "lower")
        if other is not None:
            lower, upper = (bound, other) if side == "lower" else (other, bound)
            if np.any(lower > upper):
                bad = int(np.flatnonzero(lower > upper)[0])
                raise InputError(f"row {bad}: lower {lower[bad]} is above upper {upper[bad]}", field=side)
        return bound

    return check


class LinearJointLimit(Constraint):
    """``lower ≤ G q ≤ upper`` on the joint values q [rad or m].

    Args:
        G: (k, dof) joint coefficients, one row per limit (a single row may be given flat).
        lower: (k,) lower bounds; ``-inf`` where there is none.
        upper: (k,) upper bounds; ``+inf`` where there is none.
        name: A label for reports and errors.
        source: Where the limit comes from (a citation), for robot files.

    ``G``, ``lower`` and ``upper`` are parameters (their shapes fixed); set ``lower`` and
    ``upper`` together with :meth:`set_bounds` when the new range does not overlap the old.
    """

    G = Parameter(_matrix, "(k, dof) joint coefficients.")
    lower = Parameter(_bounds("lower"), "(k,) lower bounds [rad or m], -inf for none.")
    upper = Parameter(_bounds("upper"), "(k,) upper bounds [rad or m], +inf for none.")

    def __init__(
        self, G: ArrayLike, lower: ArrayLike, upper: ArrayLike, name: str | None = None, source: str = ""
    ) -> None:
        self.G = G
        self.upper = upper  # checked against no lower yet
        self.lower = lower
        self.name = name or "linear joint limit"
        self.source = source
        self.row_count = self.G.shape[0]
        self._seal()

    def set_bounds(self, lower: ArrayLike, upper: ArrayLike) -> None:
        """Both bounds at once (each checked against the other, not against the old ones)."""
        old = self.__dict__.pop("upper")
        try:
            self.lower = lower
            self.upper = upper
        except InputError:
            self.__dict__["upper"] = old
            raise

    @property
    def dof(self) -> int:
        return self.G.shape[1]

    def bind(self, robot: NumericArm) -> None:
        if self.dof != robot.dof:
            raise InputError(
                f"{self.name}: G has {self.dof} columns, the robot {robot.dof} joints", field="G"
            )

    def values(self, q: ArrayLike) -> np.ndarray:
        """``G q`` at joint values q."""
        return self.G @ np.asarray(q, dtype=float)

    def violation(self, robot: NumericArm, q: ArrayLike) -> float:
        v = self.values(q)
        return float(max(0.0, np.max(self.lower - v), np.max(v - self.upper)))

    def violations(self, robot: NumericArm, q: np.ndarray) -> np.ndarray:
        v = np.asarray(q, dtype=float) @ self.G.T
        return np.maximum(0.0, np.maximum((self.lower - v).max(axis=1), (v - self.upper).max(axis=1)))

    def rows(self, robot: Arm, q: Expr, dt: Expr | ca.DM, displacement: bool, p: dict | None = None):
        p = self.parameter_symbols(p)
        G = ca.reshape(p["G"], self.row_count, self.dof)
        Gq = G @ q
        return G, (p["lower"] - Gq) / dt, (p["upper"] - Gq) / dt

    def pull_inside(self, q: Expr, p: dict | None = None):
        """q (a CasADi expression) moved, along each row's normal, just inside a bound that it
        crosses by round-off (at most ``PULL_LIMIT`` of the row's terms): afterwards ``G q`` is
        within the bounds by a margin of 8 ε of those terms, so that the check's own
        floating-point sum (:meth:`violation`) finds nothing. A step ends on a bound where the
        row is active, its round-off (≈1e-11) on either side. A larger crossing (a start
        outside the row, moving back as far as the speeds allow) is left as it is."""
        p = self.parameter_symbols(p)
        G = ca.reshape(p["G"], self.row_count, self.dof)
        for i in range(self.row_count):
            g = G[i, :]
            value, size = g @ q, ca.fabs(g) @ ca.fabs(q)
            margin, cap = 8 * _EPS * size, PULL_LIMIT * (1 + size)
            over = value - (p["upper"][i] - margin)  # -inf for no bound: never pulled
            under = (p["lower"][i] + margin) - value
            shift = ca.if_else(ca.logic_and(under > 0, under <= cap), under, 0) - ca.if_else(
                ca.logic_and(over > 0, over <= cap), over, 0
            )
            q = q + g.T * (shift / ca.dot(g, g))
        return q

    def pull_inside_values(self, q: np.ndarray) -> np.ndarray:
        """:meth:`pull_inside` in numpy (a new array)."""
        q = np.array(q, dtype=float)
        for i in range(self.row_count):
            g = self.G[i]
            value, size = float(g @ q), float(np.abs(g) @ np.abs(q))
            margin, cap = 8 * _EPS * size, PULL_LIMIT * (1 + size)
            over = value - (self.upper[i] - margin)
            under = (self.lower[i] + margin) - value
            shift = (-over if 0 < over <= cap else 0.0) + (under if 0 < under <= cap else 0.0)
            q += g * (shift / float(g @ g))
        return q

    def __repr__(self) -> str:
        return f"LinearJointLimit({self.name!r}, G={self.G.tolist()}, lower={self.lower}, upper={self.upper})"


def _normal(plane: HalfSpace, value: ArrayLike) -> np.ndarray:
    n = unit_vector(as_vector(value, 3, "normal"))
    if n is None:
        raise InputError("must not be zero", field="normal")
    return n


def _offset(plane: HalfSpace, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise InputError(f"expected a finite number, got {value!r}", field="offset")
    return float(value)


class HalfSpace(Constraint):
    """``normal · p_frame(q) ≤ offset`` [m, world]: a keep-out plane or a virtual fixture.

    Linearised per step, ``normal · (p + J v dt) ≤ offset − margin``. In the differential
    IK, the margin ``½ (dt Σ v_max)² L`` (L the arm's characteristic length, a bound on the
    curvature of p) covers the linearisation error, so the true p never crosses the plane;
    in the full IK the margin is 0 and the constraint is met at convergence.

    Args:
        frame: A frame name (``tool`` by default).
        normal: Outward normal of the forbidden side (need not be unit; it is normalised).
        offset: The plane's offset along the given normal (divided by its length) [m].
        name: A label for reports.

    ``normal`` (stored unit) and ``offset`` (along the unit normal) are parameters.
    """

    row_count = 1
    normal = Parameter(_normal, "Outward unit normal of the forbidden side, world axes.")
    offset = Parameter(_offset, "Offset of the plane along the unit normal [m].")

    def __init__(
        self,
        frame: str = "tool",
        normal: ArrayLike = (0.0, 0.0, 1.0),
        offset: float = 0.0,
        name: str | None = None,
    ) -> None:
        if not isinstance(frame, str):
            raise InputError(f"expected a frame name, got {frame!r}", field="frame")
        raw = as_vector(normal, 3, "normal")
        self.normal = raw  # the unit normal (a zero one is refused)
        self.offset = _offset(self, offset) / float(raw @ self.normal)  # ‖raw‖, without overflow
        self.frame = frame
        self.name = name or f"half-space of {frame}"
        self._seal()

    def bind(self, robot: NumericArm) -> None:
        check_frame(robot, self.frame)

    def _point(self, robot: Arm, q: Expr):
        return frame_transform(robot, self.frame, q)[:3, 3]

    @staticmethod
    def margin(
        robot: Arm | None,
        dt: float | ca.DM | Expr,
        velocity: Expr | None = None,
        length: Expr | None = None,
    ) -> object:
        """The distance kept from the plane in the differential IK, ``½ (dt Σ v_max)² L`` [m]: a
        float from the robot's numbers (``robot`` is then a :class:`~toolkit.robot.Robot`), or
        an expression of the symbols ``velocity`` and ``length`` when they are given."""
        if velocity is None or length is None:
            arm = cast(NumericArm, robot)  # its numbers are read: a Robot
            return 0.5 * (dt * float(np.sum(arm.velocity_limit))) ** 2 * arm.characteristic_length
        return 0.5 * (dt * ca.sum1(velocity)) ** 2 * length

    def rows(self, robot: Arm, q: Expr, dt: Expr | ca.DM, displacement: bool, p: dict | None = None):
        position = self._point(robot, q)
        numbers = {} if p is None else p["robot"]
        p = self.parameter_symbols(p)
        a = p["normal"].T @ ca.jacobian(position, q)
        margin = (
            0.0 if displacement else self.margin(robot, dt, numbers.get("velocity"), numbers.get("length"))
        )
        return a, -ca.inf * ca.DM.ones(1), (p["offset"] - p["normal"].T @ position - margin) / dt

    def value(self, robot: NumericArm, q: ArrayLike) -> float:
        """``normal · p_frame(q) − offset`` [m]: ≤ 0 inside."""
        T = frame_function(robot, self.frame)(np.asarray(q, dtype=float))
        return float(self.normal @ np.asarray(T)[:3, 3] - self.offset)

    def violation(self, robot: NumericArm, q: ArrayLike) -> float:
        return max(0.0, self.value(robot, q))

    def __repr__(self) -> str:
        return f"HalfSpace({self.frame!r}, normal={self.normal.tolist()}, offset={self.offset})"


def default_constraints(robot: NumericArm) -> list[Constraint]:
    """What every solver honours unless told otherwise: the joint limits, the velocity limits,
    and the robot file's ``joint_constraints`` (new objects for the first two each call; the
    robot's own objects for the last)."""
    return [JointLimits(), VelocityLimits(), *getattr(robot, "joint_constraints", [])]
