"""Tasks of the IK QPs, as objects: a residual and its Jacobian as CasADi expressions.

A task at joint values q has an error e(q, target) of ``rows`` entries (what is left to do,
in world axes) and a Jacobian J(q) (rows × dof) with ``ė = −J q̇`` to first order. The
differential-IK step asks ``J v ≈ gain · e / dt``; the cost of a task is
``weight · ‖J v − gain · e / dt‖²`` (see :mod:`toolkit.ik.qp`).

=====================  ====  ==========================================  =================
task                   rows  error                                       target
=====================  ====  ==========================================  =================
``PositionTask``       1–3   p* − p_frame(q) (the chosen axes)           3-vector [m]
``OrientationTask``    3     log(R* R(q)ᵀ), world axes                   3 × 3 rotation
``PoseTask``           6     both, the rotation rows × √orientation_w    4 × 4 transform
``PostureTask``        dof   q_ref − q                                   q_ref (optional)
=====================  ====  ==========================================  =================

A task's numbers (``weight``, ``gain``, ``orientation_weight``, ``q_ref``) are parameters
(:mod:`toolkit.ik.parameters`): set them on a task a solver holds and its next step uses them,
with nothing built again. Its frame, axes and ``null_space`` are its shape: fixed when it is
made.

Frames by name: ``tool`` and every DH frame ``frame0`` … ``frameN`` (``Robot.frame_names``
where the robot defines it); an unknown name is an error that lists them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..aliases import Expr
from ..errors import InputError
from ..fast import Memo
from ..linalg import angular_jacobian, rotation_log
from ..validation import as_positive, as_vector
from .parameters import Parameter, Parameterized

if TYPE_CHECKING:
    from ..robot import Robot


class Arm(Protocol):
    """What a task or a constraint reads of an arm to build its expressions: a
    :class:`~toolkit.robot.Robot`, or its model at the symbols of its numbers inside a solver
    (:class:`~toolkit.ik.formulation.SymbolicArm`)."""

    @property
    def casadi(self) -> Any:
        """The arm's CasADi functions of q (``fk``, ``frames``, ``frame(name)``, …)."""

    @property
    def dof(self) -> int:
        """The number of joints."""

    @property
    def frame_names(self) -> Sequence[str]:
        """The frames a task may name."""


class NumericArm(Arm, Protocol):
    """An :class:`Arm` with its numbers (a :class:`~toolkit.robot.Robot`): what a constraint
    reads to check a configuration."""

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits [rad or m]."""

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits [rad or m]."""

    @property
    def velocity_limit(self) -> np.ndarray:
        """Joint speed limits [rad/s or m/s]."""

    @property
    def characteristic_length(self) -> float:
        """A length scale of the arm [m]."""

    @property
    def joint_constraints(self) -> Sequence[Any]:
        """The robot file's coupled joint limits (``LinearJointLimit`` objects)."""

    @property
    def memo(self) -> Memo:
        """Objects built once per robot, by key."""

    @property
    def identity(self) -> int:
        """A number of this robot object, unique in the process."""


AXES = "xyz"


def frame_names(robot: Arm) -> list[str]:
    """The frames a task or a constraint may name on ``robot``."""
    names = getattr(robot, "frame_names", None)
    if names is not None:
        return list(names)
    return [f"frame{i}" for i in range(robot.dof + 1)] + ["tool"]


def check_frame(robot: Arm, frame: str) -> str:
    """``frame`` if ``robot`` has it, else an :class:`InputError` listing the valid names."""
    names = frame_names(robot)
    if not isinstance(frame, str) or frame not in names:
        raise InputError(f"unknown frame {frame!r} (frames: {', '.join(names)})", field="frame")
    return frame


def frame_transform(robot: Arm, frame: str, q: Expr):
    """``T_world_frame(q)`` (4 × 4) as a CasADi expression of q (SX or MX)."""
    check_frame(robot, frame)
    if hasattr(robot.casadi, "frame"):
        return robot.casadi.frame(frame)(q)
    if frame == "tool":
        return robot.casadi.fk(q)
    i = int(frame.removeprefix("frame"))
    return robot.casadi.frames(q)[:, 4 * i : 4 * i + 4]


def frame_angular_jacobian(robot: Arm, frame: str, q: Expr, R: Expr):
    """World-axes angular-velocity Jacobian (3 × dof) of ``frame`` at q: the joint axes for the
    tool (from the model's pose Jacobian: cheap), else by differentiating R(q)."""
    jacobian_pose = getattr(robot.casadi, "jacobian_pose", None)
    if frame == "tool" and jacobian_pose is not None:
        return jacobian_pose(q)[3:, :]
    return angular_jacobian(R, q)


def frame_function(robot: NumericArm, frame: str) -> ca.Function:
    """``T_world_frame`` as a CasADi ``Function`` of q (built once per robot and frame)."""

    def build() -> ca.Function:
        q = ca.SX.sym("q", robot.dof)
        return ca.Function(f"T_{frame}", [q], [frame_transform(robot, frame, q)], ["q"], ["T"])

    check_frame(robot, frame)
    return robot.memo.get(("frame_function", frame), build)


def _weight(task: Task, value: float) -> float:
    return as_positive(value, "weight", allow_zero=True)


def _gain(task: Task, value: float) -> float:
    gain = as_positive(value, "gain")
    if gain > 1:
        raise InputError(f"must be in (0, 1], got {gain}", field="gain")
    return gain


def _orientation_weight(task: Task, value: float) -> float:
    return as_positive(value, "orientation_weight")


def _rotation(value: ArrayLike, name: str) -> list[float]:
    """The entries of a 3 × 3 rotation, column by column (CasADi's order), checked in plain
    floats: Rᵀ R = I to 1e-9 and det R > 0.

    Raises:
        InputError: naming ``name`` for another shape, a non-number, NaN or not a rotation.
    """
    R = np.asarray(value, dtype=float) if not isinstance(value, str) else None
    if R is None or R.shape != (3, 3):
        raise InputError("expected a 3 × 3 rotation matrix of finite numbers", field=name)
    return _rotation_columns(R.tolist(), name)


ROTATION_TOL = 1e-9
"""Largest entry of Rᵀ R − I of a target rotation (and det R > 0)."""


def rotation_valid(R: Expr):
    """1 where the 3 × 3 CasADi expression R is a rotation to ROTATION_TOL, else 0 (the test of
    :func:`_rotation_columns`, in the compiled step)."""
    gap = ca.mmax(ca.fabs(R.T @ R - ca.DM.eye(3)))
    return ca.if_else(ca.logic_and(gap <= ROTATION_TOL, ca.det(R) > 0), 1.0, 0.0)


def _rotation_columns(rows: list[list[float]], name: str) -> list[float]:
    (a, b, c), (d, e, f), (g, h, i) = rows
    gap = max(  # of Rᵀ R − I (symmetric: six entries); NaN for a NaN entry (refused below too)
        abs(a * a + d * d + g * g - 1.0),
        abs(b * b + e * e + h * h - 1.0),
        abs(c * c + f * f + i * i - 1.0),
        abs(a * b + d * e + g * h),
        abs(a * c + d * f + g * i),
        abs(b * c + e * f + h * i),
    )
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if not (gap <= ROTATION_TOL and det > 0):
        raise InputError(
            "not a rotation of finite numbers: Rᵀ R must be I and det R = +1 (to 1e-9)", field=name
        )
    return [a, d, g, b, e, h, c, f, i]


class Task(Parameterized):
    """Base of the tasks: ``rows``, ``target_size``, the CasADi residual and the target parser.

    ``weight`` [its error's unit⁻² s²] and ``gain`` (in (0, 1]) are parameters of every task.
    """

    rows: int
    target_size: int
    needs_target: bool = True
    null_space: bool = False
    label: str = "task"
    parts: tuple[str, ...] = ("position",)
    """What each of :meth:`error_norms` measures: ``position`` [m], ``rotation`` [rad] or
    ``posture`` (the tolerances of the full IK apply to the first two)."""

    weight = Parameter(_weight, "Weight of the task's cost.")
    gain = Parameter(_gain, "Fraction of the error to remove per step, in (0, 1].")

    def error_norms(self, e: Expr, p: dict | None = None) -> list:
        """The norms of the error's parts (see ``parts``), CasADi expressions (``p``: the task's
        parameters as symbols, by name)."""
        return [ca.norm_2(e)]

    def residual(self, robot: Arm, q: Expr, target: Expr, p: dict | None = None):
        """(e, J): the error (rows,) and its Jacobian (rows × dof) at q, CasADi expressions."""
        raise NotImplementedError

    def parse_target(self, robot: Robot, value: ArrayLike, name: str) -> np.ndarray:
        """The target as the flat parameter vector the compiled step takes."""
        raise NotImplementedError

    def default_target(self, robot: Robot) -> np.ndarray | None:
        """The target used when none is given (None: one must be given)."""
        return None

    def example_target(self) -> object:
        """A target :meth:`parse_target` accepts (None for a task with a default): what a compiled
        function is checked at."""
        return None

    def target_valid(self, target: Expr):
        """1 where the flat target (a CasADi expression) is one :meth:`parse_target` accepts in
        what finiteness does not cover (a rotation is one), else 0: the compiled step's check
        of targets it is given without :meth:`parse_target` (the hot paths)."""
        return ca.DM(1.0)

    def bind(self, robot: Robot) -> None:
        """Check the task against ``robot`` (frame names, sizes); raise InputError if it does not fit."""

    def position_of(self):
        """(frame, axes) when the task is a position task (the singular escape applies), else None."""
        return None

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={getattr(self, k)!r}" for k in self._repr_fields)
        return f"{type(self).__name__}({shown})"

    _repr_fields: tuple[str, ...] = ("weight", "gain")


class PositionTask(Task):
    """The origin of ``frame`` towards a point [m, world]: ``weight · ‖J v − gain (p* − p)/dt‖²``.

    Args:
        frame: A frame name (``tool`` by default).
        weight: Weight of the cost [1/m²·s²].
        gain: Fraction of the error to remove per step, in (0, 1].
        axes: The world axes to track, a subset of ``"xyz"`` (``"xy"``: a planar task of 2 rows).
    """

    _repr_fields = ("frame", "weight", "gain", "axes")

    def __init__(
        self, frame: str = "tool", weight: float = 1.0, gain: float = 1.0, axes: str = "xyz"
    ) -> None:
        if (
            not isinstance(axes, str)
            or not axes
            or any(a not in AXES for a in axes)
            or len(set(axes)) != len(axes)
        ):
            raise InputError(f"expected distinct letters of 'xyz', got {axes!r}", field="axes")
        self.frame, self.axes = frame, axes
        self.weight, self.gain = weight, gain
        self._rows = [AXES.index(a) for a in axes]
        self.rows, self.target_size = len(self._rows), 3
        self.label = f"position of {frame}" + ("" if axes == AXES else f" ({axes})")
        self._seal()

    def bind(self, robot: Robot) -> None:
        check_frame(robot, self.frame)

    def residual(self, robot: Arm, q: Expr, target: Expr, p: dict | None = None):
        position = frame_transform(robot, self.frame, q)[:3, 3]
        J = ca.jacobian(position, q)
        return (target - position)[self._rows], J[self._rows, :]

    def parse_target(self, robot: Robot, value: ArrayLike, name: str) -> np.ndarray:
        return as_vector(value, 3, name)

    def example_target(self) -> np.ndarray:
        return np.zeros(3)

    def position_of(self):
        return self.frame, self.axes


class OrientationTask(Task):
    """The rotation of ``frame`` towards R* (3 × 3): error ``log(R* Rᵀ)`` in world axes [rad].

    Args:
        frame: A frame name (``tool`` by default).
        weight: Weight of the cost [1/rad²·s²].
        gain: Fraction of the error to remove per step, in (0, 1].
    """

    _repr_fields = ("frame", "weight", "gain")
    parts = ("rotation",)

    def __init__(self, frame: str = "tool", weight: float = 1.0, gain: float = 1.0) -> None:
        self.frame = frame
        self.weight, self.gain = weight, gain
        self.rows, self.target_size = 3, 9
        self.label = f"orientation of {frame}"
        self._seal()

    def bind(self, robot: Robot) -> None:
        check_frame(robot, self.frame)

    def residual(self, robot: Arm, q: Expr, target: Expr, p: dict | None = None):
        R = frame_transform(robot, self.frame, q)[:3, :3]
        R_target = ca.reshape(target, 3, 3)
        return rotation_log(R_target @ R.T), frame_angular_jacobian(robot, self.frame, q, R)

    def target_valid(self, target: Expr):
        return rotation_valid(ca.reshape(target[:9], 3, 3))

    def parse_target(self, robot: Robot, value: ArrayLike, name: str) -> np.ndarray:
        return np.array(_rotation(value, name))

    def example_target(self) -> np.ndarray:
        return np.eye(3)


class PoseTask(Task):
    """Position and rotation of ``frame`` towards a 4 × 4 transform: 6 rows, the rotation rows
    weighted by ``orientation_weight`` [m²/rad²] relative to the position rows.

    Args:
        frame: A frame name (``tool`` by default).
        weight: Weight of the cost.
        gain: Fraction of the error to remove per step, in (0, 1].
        orientation_weight: Relative weight of the rotation error.
    """

    _repr_fields = ("frame", "weight", "gain", "orientation_weight")
    parts = ("position", "rotation")
    orientation_weight = Parameter(
        _orientation_weight, "Weight of the rotation rows relative to the position rows."
    )

    def __init__(
        self, frame: str = "tool", weight: float = 1.0, gain: float = 1.0, orientation_weight: float = 1.0
    ) -> None:
        self.frame = frame
        self.weight, self.gain, self.orientation_weight = weight, gain, orientation_weight
        self.rows, self.target_size = 6, 12
        self.label = f"pose of {frame}"
        self._seal()

    def error_norms(self, e: Expr, p: dict | None = None) -> list:
        p = self.parameter_symbols(p)
        return [ca.norm_2(e[:3]), ca.norm_2(e[3:]) / ca.sqrt(p["orientation_weight"])]

    def bind(self, robot: Robot) -> None:
        check_frame(robot, self.frame)

    def residual(self, robot: Arm, q: Expr, target: Expr, p: dict | None = None):
        T = frame_transform(robot, self.frame, q)
        R, position = T[:3, :3], T[:3, 3]
        R_target, p_target = ca.reshape(target[:9], 3, 3), target[9:12]
        s = ca.sqrt(self.parameter_symbols(p)["orientation_weight"])
        e = ca.vertcat(p_target - position, s * rotation_log(R_target @ R.T))
        J = ca.vertcat(ca.jacobian(position, q), s * frame_angular_jacobian(robot, self.frame, q, R))
        return e, J

    def target_valid(self, target: Expr):
        return rotation_valid(ca.reshape(target[:9], 3, 3))

    def example_target(self) -> np.ndarray:
        return np.eye(4)

    def parse_target(self, robot: Robot, value: ArrayLike, name: str) -> np.ndarray:
        T = np.asarray(value, dtype=float) if not isinstance(value, str) else None
        if T is None or T.shape != (4, 4):
            raise InputError("expected a 4 × 4 homogeneous transform of finite numbers", field=name)
        *rows, last = T.tolist()
        position = [r[3] for r in rows]
        if not (last == [0.0, 0.0, 0.0, 1.0] and math.isfinite(sum(position))):
            raise InputError(
                "expected a 4 × 4 homogeneous transform (last row [0, 0, 0, 1]) of finite numbers", field=name
            )
        return np.array(_rotation_columns([r[:3] for r in rows], name) + position)


def _q_ref(task: PostureTask, value: ArrayLike | None):
    if value is None:
        return None
    dof = task.__dict__.get("_dof")
    return as_vector(value, dof, "q_ref").copy()


class PostureTask(Task):
    """A pull of the joints towards ``q_ref`` (default: the middle of the limits).

    By default a *weighted* term, ``weight · ‖v − gain (q_ref − q)/dt‖²``, that trades off
    against the other tasks by its weight (keep it small, 1e-3 … 1e-2). With
    ``null_space=True`` it acts in the null space of the other tasks' Jacobians only, so it
    never changes what they get (the RRPR's θ4, the motions a singularity leaves free).

    Args:
        q_ref: Joint values to pull towards [rad or m] (a parameter: the step's default target
            for this task; a step's target for it, when given, replaces it).
        weight: Weight of the term.
        gain: Fraction of the gap to close per step, in (0, 1].
        null_space: Act in the null space of the other tasks only.
    """

    _repr_fields = ("q_ref", "weight", "gain", "null_space")
    parts = ("posture",)
    needs_target = False
    q_ref = Parameter(
        _q_ref, "Joint values to pull towards [rad or m] (None: the middle of the limits).", compiled=False
    )

    def __init__(
        self,
        q_ref: ArrayLike | None = None,
        weight: float = 1e-2,
        gain: float = 1.0,
        null_space: bool = False,
    ) -> None:
        self.null_space = bool(null_space)
        self.q_ref, self.weight, self.gain = q_ref, weight, gain
        self.label = "posture" + (" (null space)" if self.null_space else "")
        self.rows = self.target_size = -1  # known once bound to a robot
        self._seal()

    def bind(self, robot: Robot) -> None:
        dof = self.__dict__.get("_dof")
        if dof is not None and dof != robot.dof:
            raise InputError(f"this task is bound to an arm of {dof} joints, not {robot.dof}", field="tasks")
        self.__dict__["_dof"] = robot.dof
        self.__dict__["rows"] = self.__dict__["target_size"] = robot.dof
        if self.q_ref is not None:
            self.q_ref = self.q_ref  # checked against the arm now

    def residual(self, robot: Arm, q: Expr, target: Expr, p: dict | None = None):
        return target - q, ca.DM.eye(robot.dof)

    def parse_target(self, robot: Robot, value: ArrayLike, name: str) -> np.ndarray:
        return as_vector(value, robot.dof, name)

    def default_target(self, robot: Robot) -> np.ndarray:
        return (robot.lower + robot.upper) / 2 if self.q_ref is None else np.asarray(self.q_ref)
