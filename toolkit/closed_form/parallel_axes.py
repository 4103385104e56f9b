"""6R arms with three consecutive parallel axes (the Universal Robots family): every solution
of a tool pose in closed form, found from the chain's geometry.

**Detection.** Six revolute joints whose axes 2, 3 and 4 are parallel (direction u, at q = 0,
world: :mod:`toolkit.closed_form.screws`), axis 1 not parallel to them, axes 5 and 6 meeting
in a point a₀ (the wrist point), axis 5 parallel neither to u nor to axis 6, and an arm that
does not fold onto a line (axes 2, 3, 4 not in one plane at q = 0 is not required; their
distances are).

**Solution.** The steps of K. P. Hawkins, "Analytic Inverse Kinematics for the Universal
Robots UR-5/UR-10 Arms" (Georgia Tech, 2013), written with the joint lines instead of the DH
table, so that any arm of the class is solved (the subproblems are those of Paden and Kahan,
Murray, Li and Sastry 1994, §3.3, and Elias and Wen's fourth). With G = T · M⁻¹ = E_1 ⋯ E_6,
and rotations about axes parallel to u keeping u · x:

1. *Shoulder* (Hawkins' θ1): E_5, E_6 fix a₀, so G a₀ = E_1 ⋯ E_4 a₀ and
   u · E_1⁻¹ G a₀ = u · a₀ (subproblem 4: two solutions).
2. *Wrist* (θ5): R_G ω_6 = R_1 R_{234} R_5 ω_6, so u · R_5 ω_6 = u · R_1ᵀ R_G ω_6
   (subproblem 4: two solutions).
3. *θ6*: uᵀ R_5 R_6 = uᵀ R_1ᵀ R_G (R_{234} keeps u): R_6 turns (R_1ᵀ R_G)ᵀ u onto R_5ᵀ u
   (subproblem 1; free at a wrist singularity, where it takes the hint).
4. *Planar arm* (θ2, θ3, θ4): H = E_1⁻¹ G E_6⁻¹ E_5⁻¹ = E_2 E_3 E_4 moves a point p_4 of axis
   4 as E_2 E_3 does: q3 by its distance from axis 2 (subproblem 3: two elbows), q2 by
   subproblem 1, and q4 from the total turn φ = ±q2 ± q3 ± q4 about u that H makes.

Up to 2 × 2 × 2 = 8 solutions.

The factors of det J of the pose Jacobian follow from the same lines: about the wrist point
a, columns 5 and 6 are pure rotations and columns 3 − 2 and 4 − 2 pure translations across
u, so det J = ±[u · (p_3 − p_2) × (p_4 − p_2)] · [(a − p_1) · (u × ω_1)] · [u · (ω_5 × ω_6)]:
the elbow (axes 2, 3, 4 in one plane: the arm stretched or folded), the shoulder (the wrist
point in the plane through axis 1 parallel to u) and the wrist (axis 6 parallel to u).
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
    rigid_inverse,
    rotate,
    rotations,
    twice,
)

if TYPE_CHECKING:
    from ..description import RobotDescription

name = "parallel_axes"


def detect(description: RobotDescription) -> ParallelAxes | None:
    """The family of a 6R chain with axes 2, 3, 4 parallel and axes 5, 6 meeting, else None."""
    if description.dof != 6 or any(j.type != "revolute" for j in description.joints):
        return None
    g = chain_geometry(description)
    axes, points = g.axes, g.points
    u = axes[1]
    if not (parallel(u, axes[2]) and parallel(u, axes[3])) or parallel(u, axes[0]):
        return None
    if parallel(u, axes[4]) or parallel(axes[4], axes[5]):
        return None
    wrist = meeting_point(points[4:], axes[4:], g.scale)
    if wrist is None:
        return None
    links = [np.linalg.norm(np.cross(points[k + 1] - points[k], u)) for k in (1, 2)]
    if min(links) <= 1e-9 * g.scale:  # two of the parallel axes coincide: no planar arm
        return None
    return ParallelAxes(g, wrist, [j.name for j in description.joints])


class ParallelAxes(ScrewFamily):
    """The closed forms of one 6R arm with three consecutive parallel axes (see the module
    docstring).

    Attributes:
        wrist: The point a₀ where axes 5 and 6 meet at q = 0, world [m].
        signs: ω_k · u of joints 2, 3, 4 (±1: the parallel axes may point either way).
    """

    name = name

    def __init__(self, geometry: ChainGeometry, wrist: np.ndarray, names: list[str]) -> None:
        super().__init__(geometry)
        self.wrist = wrist
        u = geometry.axes[1]
        self.signs = tuple(float(np.sign(geometry.axes[k] @ u)) for k in (1, 2, 3))
        e = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
        self._across_u = e / np.linalg.norm(e)
        j = names
        self.singular_factors = (
            (
                f"z[{j[1]}] · (z[{j[4]}] × z[{j[5]}]) = 0",
                lambda P, q: self._factors(q)[2],
                f"wrist: the axis of {j[5]} is parallel to those of {j[1]}, {j[2]}, {j[3]}; one rotation "
                "of the tool is lost",
            ),
            (
                f"elbow({j[2]}) = 0",
                lambda P, q: self._factors(q)[1],
                f"elbow: the axes of {j[1]}, {j[2]}, {j[3]} in one plane ({j[2]} stretches or folds the "
                "arm); the direction along the arm is lost",
            ),
            (
                f"shoulder({', '.join(j[1:5])}) = 0",
                lambda P, q: self._factors(q)[0],
                f"shoulder: the wrist point (where the axes of {j[4]} and {j[5]} meet) in the plane "
                f"through the axis of {j[0]} parallel to those of {j[1]}..{j[3]}; {j[0]} cannot move it "
                "across that plane",
            ),
        )

    def candidates(self, G: np.ndarray, hint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g, n = self.geometry, len(G)
        u, z1, p1 = g.axes[1], g.axes[0], g.points[0]
        a = G[:, :3, :3] @ self.wrist + G[:, :3, 3]
        d = np.full(n, float(u @ (self.wrist - p1)))
        back, ok1 = plane_angles(z1, u, a - p1, d, -hint[:, 0])  # u · R(z1, −q1)(a − p1) = u · a₀
        G2, h2 = twice(G), twice(hint)
        R1t_G = np.swapaxes(rotations(z1, -back), 1, 2) @ G2[:, :3, :3]
        z6 = np.broadcast_to(g.axes[5], (2 * n, 3))
        q5, ok5 = plane_angles(g.axes[4], u, z6, (R1t_G @ g.axes[5]) @ u, h2[:, 4])
        G4, h4, R1t_G4, q1 = twice(G2), twice(h2), twice(R1t_G), twice(-back)
        seen = np.swapaxes(R1t_G4, 1, 2) @ u  # (R_1ᵀ R_G)ᵀ u
        q6 = angle_between(g.axes[5], seen, np.swapaxes(rotations(g.axes[4], q5), 1, 2) @ u, h4[:, 5])
        arm, arm_ok = self._arm(G4, q1, q5, q6, h4)
        Q = np.concatenate([twice(q1)[:, None], arm, twice(np.stack([q5, q6], axis=1))], axis=1)
        return Q.reshape(n, 8, 6), (twice(twice(ok1) & ok5) & arm_ok).reshape(n, 8)

    def _arm(
        self, G: np.ndarray, q1: np.ndarray, q5: np.ndarray, q6: np.ndarray, hint: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(q2, q3, q4) (2N, 3) of the planar arm, with q1, q5, q6 (N,) known."""
        g = self.geometry
        u, p2, p4 = g.axes[1], g.points[1], g.points[3]
        H = rigid_inverse(motions(g, 0, q1)) @ G @ rigid_inverse(motions(g, 4, q5) @ motions(g, 5, q6))
        b = H[:, :3, :3] @ p4 + H[:, :3, 3]
        y = foot(p2, u, b)
        x = np.broadcast_to(p4, b.shape)
        q3, ok = distance_angles(g.axes[2], g.points[2], x, y, np.linalg.norm(b - y, axis=1), hint[:, 2])
        phi = angle_between(
            u, np.broadcast_to(self._across_u, b.shape), H[:, :3, :3] @ self._across_u, hint[:, 3]
        )
        elbow = rotate(g.axes[2], g.points[2], q3, np.broadcast_to(p4, (len(q3), 3)))
        q2 = angle_between(u, elbow - p2, twice(b) - p2, twice(hint)[:, 1], g.scale)
        s2, s3, s4 = self.signs
        q4 = (twice(phi) - s2 * q2 - s3 * q3) * s4  # H turns by φ = Σ ±q_k about u
        return np.stack([q2, q3, q4], axis=1), ok

    def symbolic_candidates(self, G: ca.SX, hint: ca.SX) -> list[tuple[list, ca.SX]]:
        """The 8 candidates of ``candidates`` for one motion G (4 × 4 SX), in its order, as SX:
        [(q (6 scalars), ok)] (:mod:`toolkit.closed_form.screws_sx`)."""
        g = self.geometry
        u, z1, p1, z5, z6 = g.axes[1], g.axes[0], g.points[0], g.axes[4], g.axes[5]
        a = ca.mtimes(G[:3, :3], sx.vector(self.wrist)) + G[:3, 3]
        d = float(u @ (self.wrist - p1))
        out = []
        for back, ok1 in sx.plane_angles(z1, u, a - sx.vector(p1), d, -hint[0]):
            R1t_G = ca.mtimes(sx.rotation(z1, -back).T, G[:3, :3])
            for q5, ok5 in sx.plane_angles(z5, u, z6, sx.dot(ca.mtimes(R1t_G, sx.vector(z6)), u), hint[4]):
                seen = ca.mtimes(R1t_G.T, sx.vector(u))
                q6 = sx.angle_between(z6, seen, ca.mtimes(sx.rotation(z5, q5).T, sx.vector(u)), hint[5])
                for (q2, q3, q4), arm_ok in self._arm_sx(G, -back, q5, q6, hint):
                    out.append(([-back, q2, q3, q4, q5, q6], ca.logic_and(ca.logic_and(ok1, ok5), arm_ok)))
        return out

    def _arm_sx(self, G: ca.SX, q1: ca.SX, q5: ca.SX, q6: ca.SX, hint: ca.SX) -> list:
        """``_arm`` for one motion and (q1, q5, q6): [((q2, q3, q4), ok)] in its order."""
        g = self.geometry
        u, p2, p4 = g.axes[1], g.points[1], g.points[3]
        H = ca.mtimes(
            ca.mtimes(sx.rigid_inverse(sx.motion(g, 0, q1)), G),
            sx.rigid_inverse(ca.mtimes(sx.motion(g, 4, q5), sx.motion(g, 5, q6))),
        )
        b = ca.mtimes(H[:3, :3], sx.vector(p4)) + H[:3, 3]
        y = sx.foot(p2, u, b)
        phi = sx.angle_between(u, self._across_u, ca.mtimes(H[:3, :3], sx.vector(self._across_u)), hint[3])
        s2, s3, s4 = self.signs
        out = []
        for q3, ok in sx.distance_angles(g.axes[2], g.points[2], p4, y, sx.norm(b - y), hint[2]):
            elbow = sx.rotate(g.axes[2], g.points[2], q3, p4)
            q2 = sx.angle_between(u, elbow - sx.vector(p2), b - sx.vector(p2), hint[1], g.scale)
            out.append(((q2, q3, (phi - s2 * q2 - s3 * q3) * s4), ok))
        return out

    def _factors(self, q: np.ndarray) -> tuple[float, float, float]:
        """(shoulder, elbow, wrist) factors of det J at q [m, m², 1]."""
        axes, points = lines_at(self.geometry, np.asarray(q, float))
        T = np.eye(4)
        for k in range(4):
            T = T @ motions(self.geometry, k, np.array([float(q[k])]))[0]
        a = T[:3, :3] @ self.wrist + T[:3, 3]
        u = axes[1]
        shoulder = float((a - points[0]) @ np.cross(u, axes[0]))
        elbow = float(u @ np.cross(points[2] - points[1], points[3] - points[1]))
        return shoulder, elbow, float(u @ np.cross(axes[4], axes[5]))
