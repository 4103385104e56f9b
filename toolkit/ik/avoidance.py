"""``CollisionAvoidance``: keep geometry pairs apart, one velocity-damper row per pair.

For a pair at distance d (coal's, signed), witness points p_a, p_b and unit normal n from a to b
(``p_b − p_a = d n``), the distance changes at ``ḋ = nᵀ (J_b − J_a) v`` with J the position
Jacobians of the witness points (the link's frame Jacobian moved to the point: column j is
``z_j × (p − o_j)`` for a revolute joint j before the link, ``z_j`` for a prismatic one, 0
after it; an obstacle's is 0). The row of the step's QP is the velocity damper of Faverjon and
Tournassoud (as in mink's ``CollisionAvoidanceLimit``):

    dt · ḋ ≥ −ξ (d − d_min) + margin          while d < d_detection,

ξ the ``gain`` (the fraction of the gap a step may close), d_min the ``min_distance``; from
inside (d < d_min) the row asks to be back out within the step, ``dt · ḋ ≥ d_min − d`` (the
slack QP relaxes what cannot hold and reports it). The margin ``½ (dt Σ v_max)² L`` of
:class:`~toolkit.ik.limits.HalfSpace` covers the linearisation of the witness points' motion in
the differential IK; it is 0 in the full IK, whose iterations meet the rows at convergence.

**Per-step inputs.** The distances, normals and witness points come from coal each step, in
Python, before the compiled step (:mod:`toolkit.geometry.scene`): they enter it as the last
part of this constraint's parameters (``live``, 13 numbers per row: p_a, p_b, n, d, the chain
links of a and b, and a used flag), written by the solver into its own buffers, never set on
the object. The number of rows is the shape (``max_pairs``: the closest pairs at each step get
the rows; the others wait beyond), so the step stays one compiled function for any pairs,
obstacles and numbers: moving an obstacle, or changing ``min_distance``, ``detection_distance``
or ``gain``, builds nothing.

The damper bounds the witness points' motion to first order: where a pair's witness jumps (a
capsule lying parallel to a face, the two ends of a segment equally near), the far end can close
faster than the row says within one step. Spheres and capsules against spheres and capsules at
an angle are smooth; keep ``gain`` below 1 and the detection distance a few steps' travel.
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, cast

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..aliases import Expr
from ..errors import InputError
from ..validation import as_count
from .limits import Constraint, HalfSpace
from .pair_rows import LIVE, unused_rows
from .parameters import Parameter
from .tasks import Arm, NumericArm

if TYPE_CHECKING:
    from ..geometry.scene import SceneRobot
    from ..robot import Robot

MAX_PAIRS = 64
MOVES_TOL = 1e-12
"""Below this norm of its coefficients [m/rad], a pair's distance does not move with the joints:
it gets no row (a base link against an obstacle)."""


def _length(name: str, positive: bool):
    def check(owner: CollisionAvoidance, value: float) -> float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
            raise InputError(f"expected a finite distance [m], got {value!r}", field=name)
        value = float(value)
        if value < 0 or (positive and value == 0):
            raise InputError(f"must be {'>' if positive else '>='} 0, got {value}", field=name)
        low = value if name == "min_distance" else owner.__dict__.get("min_distance")
        high = value if name == "detection_distance" else owner.__dict__.get("detection_distance")
        if low is not None and high is not None and high <= low:
            raise InputError(f"detection_distance {high} must exceed min_distance {low}", field=name)
        return value

    return check


def _gain(owner: CollisionAvoidance, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 < float(value) <= 1:
        raise InputError(f"must be in (0, 1], got {value!r}", field="gain")
    return float(value)


class CollisionAvoidance(Constraint):
    """Keep geometry pairs at least ``min_distance`` apart (see the module docstring).

    Args:
        pairs: ``"self"`` (the robot's links that are not adjacent), and pairs ``(a, b)`` of link
            names, obstacles (``toolkit.geometry.Sphere``, ``Box``, ``Capsule``, ``Plane``,
            ``Mesh``), ``"robot"`` (every link with a shape) or lists of those.
        min_distance: d_min [m], ≥ 0.
        detection_distance: Pairs farther than this get no row [m], > d_min.
        gain: ξ in (0, 1], the fraction of the gap to d_min one step may close.
        max_pairs: Rows in the QP (the shape): the closest pairs each step.
        name: A label for reports.

    ``min_distance``, ``detection_distance`` and ``gain`` are parameters; an obstacle's pose is
    its own parameter. The robot's shapes come from its file (``collision:``, or a URDF's
    ``<collision>`` elements).
    """

    min_distance = Parameter(_length("min_distance", False), "d_min [m].")
    detection_distance = Parameter(_length("detection_distance", True), "Pairs farther get no row [m].")
    gain = Parameter(_gain, "ξ: the fraction of the gap to d_min a step may close.")

    def __init__(
        self,
        pairs: object,
        min_distance: float = 0.005,
        detection_distance: float = 0.05,
        gain: float = 0.85,
        max_pairs: int = 8,
        name: str | None = None,
    ) -> None:
        self.detection_distance = detection_distance
        self.min_distance = min_distance
        self.gain = gain
        self.max_pairs = as_count(max_pairs, "max_pairs", minimum=1, maximum=MAX_PAIRS)
        self.row_count = self.max_pairs
        self.live_size = LIVE * self.max_pairs
        self.name = name or "collision avoidance"
        self._pairs = pairs
        self._scenes: dict[int, object] = {}
        self._seal()

    # -- parameters: the numbers, then the per-step block ----------------------------------
    def parameter_layout(self) -> list[tuple[str, tuple[int, ...]]]:
        return [*super().parameter_layout(), ("live", (self.live_size,))]

    def parameter_values(self) -> np.ndarray:
        return np.concatenate((super().parameter_values(), unused_rows(self.max_pairs).ravel()))

    def parameter_symbols(self, p: dict | None) -> dict:
        if p is not None:
            return p
        symbols = super().parameter_symbols(None)
        symbols["live"] = ca.DM(unused_rows(self.max_pairs).ravel())
        return symbols

    # -- geometry (Python side) ---------------------------------------------------------------
    def bind(self, robot: NumericArm) -> None:
        self.scene(robot)  # the pairs checked against the robot's shapes now

    def scene(self, robot: NumericArm):
        """The :class:`~toolkit.geometry.scene.CollisionScene` of the pairs on ``robot`` (built once)."""
        scene = self._scenes.get(robot.identity)
        if scene is None:
            from ..geometry.scene import scene_for  # noqa: PLC0415 - coal on use: `import toolkit` stays light

            arm = cast("SceneRobot", robot)  # a constraint is bound to a Robot (NumericArm is its protocol)
            scene = self._scenes[robot.identity] = scene_for(arm, self._pairs, moving_only=True)
        return scene

    def fill(self, robot: NumericArm, q: np.ndarray, out: np.ndarray) -> int:
        """Write the per-step rows at q into ``out`` (max_pairs, LIVE): the closest pairs first
        (:func:`toolkit.geometry.rows.fill`); the rows filled."""
        return _rows_module().fill(self.scene(robot), q, out, self.detection_distance)

    def violation(self, robot: NumericArm, q: ArrayLike) -> float:
        """How far the closest pair is inside ``min_distance`` at q [m] (0 when every pair holds)."""
        return max(0.0, self.min_distance - self.scene(robot).closest(q))

    # -- the compiled rows --------------------------------------------------------------------
    def rows(self, robot: Arm, q: Expr, dt: Expr | ca.DM, displacement: bool, p: dict | None = None):
        robot_numbers = {} if p is None else p["robot"]
        p = self.parameter_symbols(p)
        live = ca.reshape(p["live"], LIVE, self.max_pairs)
        frames = robot.casadi.frames(q)
        joints = [(frames[:3, 4 * j + 2], frames[:3, 4 * j + 3]) for j in range(robot.dof)]
        revolute = getattr(robot, "revolute", None) or tuple(  # without ``revolute``: a Robot
            t == "revolute" for t in cast("Robot", robot).joint_types
        )
        margin: object = 0.0
        if not displacement and "velocity" in robot_numbers:
            margin = HalfSpace.margin(None, dt, robot_numbers["velocity"], robot_numbers["length"])
        A, lower = [], []
        for i in range(self.max_pairs):
            c = live[:, i]
            d, used = c[9], c[12] > 0
            row = ca.horzcat(
                *[_column(c, z, o, j, rev) for j, ((z, o), rev) in enumerate(zip(joints, revolute))]
            )
            gap = d - p["min_distance"]
            bound = ca.fmax(-p["gain"] * gap, -gap) + margin
            moves = ca.sumsqr(row) > MOVES_TOL**2  # a pair no joint moves gets no row (it could never hold)
            active = ca.logic_and(used, moves)
            if not displacement:
                active = ca.logic_and(active, d < p["detection_distance"])
            A.append(row * active)
            lower.append(ca.if_else(active, bound / dt, -ca.inf))
        k = self.max_pairs
        return ca.vertcat(*A), ca.vertcat(*lower), ca.inf * ca.DM.ones(k)

    def __repr__(self) -> str:
        return (
            f"CollisionAvoidance({self.name!r}, min_distance={self.min_distance}, "
            f"detection_distance={self.detection_distance}, gain={self.gain}, max_pairs={self.max_pairs})"
        )


def _rows_module():
    """:mod:`toolkit.geometry.rows`, imported on first use (coal with it)."""
    import toolkit.geometry.rows as rows  # noqa: PLC0415 - coal on use: `import toolkit` stays light

    return rows


def _column(c: Expr, z: Expr, o: Expr, j: int, revolute: bool):
    """ḋ's coefficient of joint j (0-based) for the row ``c`` (its witness points, normal, links)."""
    p_a, p_b, n = c[0:3], c[3:6], c[6:9]
    moves_a, moves_b = c[10] >= j + 1, c[11] >= j + 1
    if revolute:
        on_a, on_b = ca.dot(ca.cross(z, p_a - o), n), ca.dot(ca.cross(z, p_b - o), n)
    else:
        on_a = on_b = ca.dot(z, n)
    return moves_b * on_b - moves_a * on_a
