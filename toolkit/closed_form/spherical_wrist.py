"""6R arms with a spherical wrist (Pieper's case, e.g. the Puma 560): every solution of a tool
pose in closed form, found from the chain's geometry.

**Detection.** Six revolute joints whose last three axes meet in one point c, the wrist
centre (at q = 0, world: :mod:`toolkit.closed_form.screws`), the wrist's successive axes not
parallel; and a first three joints of a solved shape: axes 1 and 2 meeting in a point o (the
Puma's shoulder), or axes 2 and 3 parallel (a shoulder offset).

**Solution** (Pieper 1968, "The kinematics of manipulators under computer control", PhD
thesis, Stanford; written with the subproblems of Paden and Kahan as in Murray, Li and Sastry
1994, §3.3). With G = T · M⁻¹ = E_1 ⋯ E_6 and E_4, E_5, E_6 fixing c:

1. *The wrist centre*: w = G c = E_1 E_2 E_3 c, a position problem of the first three joints.
   - axes 1, 2 meeting in o: E_1, E_2 fix o, so |E_3 c − o| = |w − o| gives q3 (subproblem 3,
     two elbows); then E_1 E_2 (E_3 c) = w gives (q1, q2) (subproblem 2, two shoulders);
   - axes 2, 3 parallel (direction u): rotations about them keep u · x, so
     u · E_1⁻¹ w = u · c gives q1 (subproblem 4, two shoulders); then q3 by the distance of
     E_1⁻¹ w from axis 2 (subproblem 3) and q2 by subproblem 1.
2. *The wrist's rotation*: R_4 R_5 R_6 = (R_1 R_2 R_3)ᵀ R_G, an Euler-angle problem about the
   three axes at q = 0 (ZYZ for the Puma): subproblem 2 sends axis 6 where that rotation
   sends it (q4, q5: two wrists), subproblem 1 gives q6.

Up to 2 × 2 × 2 = 8 solutions. At a wrist singularity (axes 4 and 6 aligned) q4 is free and
takes the hint; so does q1 with the wrist centre on axis 1.

The factors of det J of the pose Jacobian follow from the same lines: at the wrist centre the
Jacobian is block-triangular, det J = det[ω_4 ω_5 ω_6] · det J_c, J_c the wrist centre's
position Jacobian of joints 1-3, whose determinant is a shoulder factor times an elbow factor.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from . import screws_sx as sx
from .screws import (
    ChainGeometry,
    ScrewFamily,
    angle_between,
    chain_geometry,
    distance_angles,
    foot,
    lines_at,
    meeting_point,
    motions,
    parallel,
    plane_angles,
    rotate,
    rotations,
    twice,
    two_axes_angles,
)

if TYPE_CHECKING:
    from ..description import RobotDescription

name = "spherical_wrist"


def detect(description: RobotDescription) -> SphericalWrist | None:
    """The family of a 6R chain with a spherical wrist and a solved shoulder, else None."""
    if description.dof != 6 or any(j.type != "revolute" for j in description.joints):
        return None
    g = chain_geometry(description)
    axes, points = g.axes, g.points
    if parallel(axes[3], axes[4]) or parallel(axes[4], axes[5]):
        return None
    centre = meeting_point(points[3:], axes[3:], g.scale)
    if centre is None:
        return None
    names = [j.name for j in description.joints]
    shoulder = None if parallel(axes[0], axes[1]) else meeting_point(points[:2], axes[:2], g.scale)
    if shoulder is not None:
        return SphericalWrist(g, centre, names, shoulder=shoulder)
    if parallel(axes[1], axes[2]) and not parallel(axes[0], axes[1]):
        return SphericalWrist(g, centre, names, shoulder=None)
    return None


class SphericalWrist(ScrewFamily):
    """The closed forms of one 6R arm with a spherical wrist (see the module docstring).

    Attributes:
        centre: The wrist centre at q = 0, world [m].
        shoulder: The point where axes 1 and 2 meet (world [m]), or None when the first three
            joints are solved through axes 2 and 3 being parallel.
    """

    name = name

    def __init__(
        self, geometry: ChainGeometry, centre: np.ndarray, names: list[str], shoulder: np.ndarray | None
    ) -> None:
        super().__init__(geometry)
        self.centre, self.shoulder = centre, shoulder
        j = names
        wrist = (
            f"z[{j[3]}] · (z[{j[4]}] × z[{j[5]}]) = 0",
            lambda P, q: self._factors(q)[2],
            f"wrist: the axes of {j[3]} and {j[5]} are aligned; they turn the tool alike and one "
            "rotation is lost",
        )
        elbow = (
            f"elbow({j[2]}) = 0",
            lambda P, q: self._factors(q)[1],
            f"elbow: the wrist centre at its farthest or nearest from the shoulder ({j[2]} stretches "
            "or folds the arm); the direction along the arm is lost",
        )
        side = "the axes of " + (
            f"{j[0]} and {j[1]}" if shoulder is not None else f"{j[0]} parallel to {j[1]}"
        )
        shoulder_factor = (
            f"shoulder({j[1]}, {j[2]}) = 0",
            lambda P, q: self._factors(q)[0],
            f"shoulder: the wrist centre in the plane through {side}; {j[0]} cannot move it "
            "across that plane",
        )
        self.singular_factors = (wrist, elbow, shoulder_factor)

    def candidates(self, G: np.ndarray, hint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n, axes = len(G), self.geometry.axes
        w = G[:, :3, :3] @ self.centre + G[:, :3, 3]
        arm, ok = self._arm(w, hint) if self.shoulder is not None else self._offset_arm(w, hint)
        rows = np.repeat(np.arange(n), 4)
        R123 = rotations(axes[0], arm[:, 0]) @ rotations(axes[1], arm[:, 1]) @ rotations(axes[2], arm[:, 2])
        wrist, wrist_ok = self.wrist_angles(np.swapaxes(R123, 1, 2) @ G[rows, :3, :3], hint[rows])
        Q = np.concatenate([twice(arm), wrist], axis=1)
        return Q.reshape(n, 8, 6), (twice(ok) & wrist_ok).reshape(n, 8)

    def _arm(self, w: np.ndarray, hint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q1, q2, q3) (4N, 3) putting the wrist centre at w (N, 3), axes 1 and 2 meeting in o."""
        g, o, n = self.geometry, self.shoulder, len(w)
        assert o is not None  # _offset_arm serves arms whose axes 1 and 2 do not meet
        c = np.broadcast_to(self.centre, (n, 3))
        q3, ok3 = distance_angles(
            g.axes[2], g.points[2], c, np.broadcast_to(o, (n, 3)), np.linalg.norm(w - o, axis=1), hint[:, 2]
        )
        w2, h2 = twice(w), twice(hint)
        elbow = rotate(g.axes[2], g.points[2], q3, np.broadcast_to(self.centre, (2 * n, 3)))
        q1, q2, ok12 = two_axes_angles(g.axes[0], g.axes[1], elbow - o, w2 - o, h2[:, 0], h2[:, 1])
        return np.stack([q1, q2, twice(q3)], axis=1), ok12 & twice(ok3)

    def _offset_arm(self, w: np.ndarray, hint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q1, q2, q3) (4N, 3) putting the wrist centre at w (N, 3), axes 2 and 3 parallel."""
        g, n = self.geometry, len(w)
        u, p1, p2 = g.axes[1], g.points[0], g.points[1]
        d = np.full(n, float(u @ (self.centre - p1)))
        back, ok1 = plane_angles(g.axes[0], u, w - p1, d, -hint[:, 0])  # u · R(z1, −q1)(w − p1) = d
        h2 = twice(hint)
        w1 = rotate(g.axes[0], p1, back, twice(w))  # E_1⁻¹ w
        y = foot(p2, u, w1)
        c2 = np.broadcast_to(self.centre, (2 * n, 3))
        q3, ok3 = distance_angles(g.axes[2], g.points[2], c2, y, np.linalg.norm(w1 - y, axis=1), h2[:, 2])
        elbow = rotate(g.axes[2], g.points[2], q3, np.broadcast_to(self.centre, (4 * n, 3)))
        q2 = angle_between(u, elbow - p2, twice(w1) - p2, twice(h2)[:, 1], g.scale)
        return np.stack([twice(-back), q2, q3], axis=1), twice(ok1) & ok3

    def symbolic_candidates(self, G: ca.SX, hint: ca.SX) -> list[tuple[list, ca.SX]]:
        """The 8 candidates of ``candidates`` for one motion G (4 × 4 SX), in its order, as SX:
        [(q (6 scalars), ok)] (:mod:`toolkit.closed_form.screws_sx`)."""
        axes = self.geometry.axes
        w = ca.mtimes(G[:3, :3], sx.vector(self.centre)) + G[:3, 3]
        arms = self._arm_sx(w, hint) if self.shoulder is not None else self._offset_arm_sx(w, hint)
        out = []
        for (q1, q2, q3), ok in arms:
            R123 = ca.mtimes(
                ca.mtimes(sx.rotation(axes[0], q1), sx.rotation(axes[1], q2)), sx.rotation(axes[2], q3)
            )
            for wrist, wrist_ok in sx.wrist_angles(self.geometry, ca.mtimes(R123.T, G[:3, :3]), hint):
                out.append(([q1, q2, q3, *wrist], ca.logic_and(ok, wrist_ok)))
        return out

    def _arm_sx(self, w: ca.SX, hint: ca.SX) -> list:
        """``_arm`` for one wrist centre w: [((q1, q2, q3), ok)] in its order."""
        g, o = self.geometry, self.shoulder
        assert o is not None  # _offset_arm_sx serves arms whose axes 1 and 2 do not meet
        out = []
        for q3, ok3 in sx.distance_angles(g.axes[2], g.points[2], self.centre, o, sx.norm(w - o), hint[2]):
            elbow = sx.rotate(g.axes[2], g.points[2], q3, self.centre)
            for q1, q2, ok12 in sx.two_axes_angles(g.axes[0], g.axes[1], elbow - o, w - o, hint[0], hint[1]):
                out.append(((q1, q2, q3), ca.logic_and(ok12, ok3)))
        return out

    def _offset_arm_sx(self, w: ca.SX, hint: ca.SX) -> list:
        """``_offset_arm`` for one wrist centre w: [((q1, q2, q3), ok)] in its order."""
        g = self.geometry
        u, p1, p2 = g.axes[1], g.points[0], g.points[1]
        d = float(u @ (self.centre - p1))
        out = []
        for back, ok1 in sx.plane_angles(g.axes[0], u, w - p1, d, -hint[0]):
            w1 = sx.rotate(g.axes[0], p1, back, w)  # E_1⁻¹ w
            y = sx.foot(p2, u, w1)
            for q3, ok3 in sx.distance_angles(
                g.axes[2], g.points[2], self.centre, y, sx.norm(w1 - y), hint[2]
            ):
                elbow = sx.rotate(g.axes[2], g.points[2], q3, self.centre)
                q2 = sx.angle_between(u, elbow - p2, w1 - p2, hint[1], g.scale)
                out.append(((-back, q2, q3), ca.logic_and(ok1, ok3)))
        return out

    def _factors(self, q: np.ndarray) -> tuple[float, float, float]:
        """(shoulder, elbow, wrist) factors of det J at q: −shoulder · elbow · wrist = det J
        (pose Jacobian about any point, world axes) [m², m², 1]."""
        axes, points = lines_at(self.geometry, np.asarray(q, float))
        T = np.eye(4)
        for k in range(3):
            T = T @ motions(self.geometry, k, np.array([float(q[k])]))[0]
        c = T[:3, :3] @ self.centre + T[:3, 3]
        wrist = float(axes[3] @ np.cross(axes[4], axes[5]))
        if self.shoulder is not None:
            r = c - self.shoulder
            return float(r @ np.cross(axes[0], axes[1])), float(r @ np.cross(axes[2], c - points[2])), wrist
        shoulder = float((c - points[0]) @ np.cross(axes[1], axes[0]))
        return shoulder, float(axes[1] @ np.cross(c - points[1], c - points[2])), wrist
