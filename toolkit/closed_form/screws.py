"""The screw geometry of a chain at q = 0, and the subproblems its closed forms are made of.

Every joint of the general chain (:mod:`toolkit.chain`) is, at q = 0, a line of the world: its
unit ``axis`` ω_k through a ``point`` p_k (the joint frame's origin). The tool frame at q = 0
is ``home`` (M). The forward model is then the product of exponentials (Brockett 1984)::

    T_world_tool(q) = E_1(q_1) · … · E_n(q_n) · M,

E_k(θ) the rotation by θ about the line (ω_k, p_k), fixed in the world. So a closed form needs
only these lines: it is written once for a class of arms and takes its numbers from any
robot file of the class (DH, modified DH or URDF).

The subproblems are those of Paden and Kahan, as collected by Murray, Li and Sastry, *A
Mathematical Introduction to Robotic Manipulation* (CRC, 1994), §3.3, with the fourth of
Elias and Wen, "IK-Geo: unified robot inverse kinematics using subproblem decomposition"
(arXiv:2211.05737, 2022), who also class 6R arms by intersecting and parallel axes, as
Ostermeier, Külz and Althoff do automatically ("Automatic geometric decomposition for
analytical inverse kinematics", IEEE RA-L 2025). Each works on arrays of N rows and
gives both of its solutions, with a mask of those that exist; where the angle is not
determined (a point on the axis: a singular target), it takes the caller's ``hint``. An
equation within ``tol`` (relative) of solvable is solved on its boundary.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..description import RobotDescription

_EYE3 = np.eye(3)
PARALLEL_TOL = 1e-9
"""|ω_i × ω_j| below this: the axes are parallel [sine of the angle]."""
MEET_TOL = 1e-9
"""Lines closer than this × the arm's size meet [relative]."""
BOUNDARY_TOL = 1e-9
"""An equation this close to solvable (relative) is solved on its boundary: the round-off of a
reachable target (the sheet's families' tolerance, :data:`toolkit.closed_form.BOUNDARY_TOL`)."""
SNAP_TOL = 1e-13
"""A cosine within this of ±1 (or a squared sine within this of 0) is ±1 (0): the round-off of a
boundary configuration (the stretched elbow, the wrist's alignment), where √ of it would make
a 1e-8 rad angle of a 1e-16 difference; ``polish`` corrects a true near-boundary solution."""
FREE_TOL = 1e-12
"""A vector shorter than this × its scale has no direction: the angle is free [relative]."""


@dataclass(frozen=True)
class ChainGeometry:
    """The joints of a chain as lines of the world at q = 0.

    Attributes:
        axes: (n, 3) unit joint axes, world axes.
        points: (n, 3) a point of each axis, world [m].
        home: T_world_tool at q = 0 (4 × 4) [m].
        revolute: Whether each joint turns (else it slides along its axis).
        scale: A length of the arm [m] (the sum of the distances between successive points and
            the tool), for tolerances.
    """

    axes: np.ndarray
    points: np.ndarray
    home: np.ndarray
    revolute: tuple[bool, ...]
    scale: float

    @property
    def dof(self) -> int:
        return len(self.revolute)


def chain_geometry(description: RobotDescription) -> ChainGeometry:
    """The lines of a :class:`~toolkit.description.RobotDescription`'s joints at q = 0."""
    T = np.array(description.base, dtype=float)
    axes, points = [], []
    for joint in description.joints:
        T = T @ joint.placement.matrix  # the joint's frame; its motion is the identity at q = 0
        axis = T[:3, :3] @ np.asarray(joint.axis, dtype=float)
        axes.append(axis / np.linalg.norm(axis))
        points.append(T[:3, 3].copy())
    home = T @ description.tool_placement.matrix
    chain = np.vstack([np.asarray(description.base, float)[:3, 3], *points, home[:3, 3]])
    scale = float(np.linalg.norm(np.diff(chain, axis=0), axis=1).sum()) or 1.0
    revolute = tuple(j.type == "revolute" for j in description.joints)
    return ChainGeometry(np.array(axes), np.array(points), home, revolute, scale)


# -- lines ---------------------------------------------------------------------------------


def parallel(u: np.ndarray, v: np.ndarray) -> bool:
    """Whether two unit directions are parallel (or opposite)."""
    return float(np.linalg.norm(cross(u, v))) <= PARALLEL_TOL


def meeting_point(points: np.ndarray, axes: np.ndarray, scale: float) -> np.ndarray | None:
    """The point where the lines (points[i], axes[i]) all meet (within MEET_TOL × scale), or
    None; lines that are pairwise parallel do not meet in one point."""
    A, b = np.zeros((3, 3)), np.zeros(3)
    for p, u in zip(points, axes):
        P = np.eye(3) - np.outer(u, u)  # the projection across the line
        A += P
        b += P @ p
    if np.linalg.cond(A) > 1e9:
        return None
    x = np.linalg.solve(A, b)
    gaps = [np.linalg.norm(cross(x - p, u)) for p, u in zip(points, axes)]
    return x if max(gaps) <= MEET_TOL * scale else None


def foot(point: np.ndarray, axis: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The foot on the line (point, axis) of each row of x (N, 3)."""
    return point + ((x - point) @ axis)[:, None] * axis


# -- rotations -----------------------------------------------------------------------------


_SKEWS: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}


def skew(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[axis]× and its square (3 × 3 each), made once per axis (a chain has a few)."""
    key = axis.tobytes()
    found = _SKEWS.get(key)
    if found is None:
        if len(_SKEWS) > 4096:  # many arms in one process: start again
            _SKEWS.clear()
        K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
        found = _SKEWS[key] = (K, K @ K)
    return found


def rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotations by ``angle`` (N,) [rad] about the unit ``axis`` (3,): (N, 3, 3) (Rodrigues)."""
    K, K2 = skew(axis)
    return _EYE3 + np.sin(angle)[:, None, None] * K + (1 - np.cos(angle))[:, None, None] * K2


def rotate(axis: np.ndarray, point: np.ndarray, angle: np.ndarray, x: np.ndarray) -> np.ndarray:
    """E(θ) x: the rows of x (N, 3) turned by ``angle`` (N,) about the line (point, axis)."""
    return point + np.einsum("nij,nj->ni", rotations(axis, angle), x - point)


def motions(geometry: ChainGeometry, k: int, angle: np.ndarray) -> np.ndarray:
    """E_k(θ) (N, 4, 4): joint k's motion by ``angle`` (N,), as a world transform."""
    E = np.zeros((len(angle), 4, 4))
    E[:, 3, 3] = 1.0
    axis, point = geometry.axes[k], geometry.points[k]
    if geometry.revolute[k]:
        R = rotations(axis, angle)
        E[:, :3, :3] = R
        E[:, :3, 3] = point - R @ point
    else:
        E[:, :3, :3] = np.eye(3)
        E[:, :3, 3] = angle[:, None] * axis
    return E


def rigid_inverse(E: np.ndarray) -> np.ndarray:
    """The inverses of rigid transforms E (N, 4, 4)."""
    out = np.zeros_like(E)
    Rt = np.swapaxes(E[:, :3, :3], 1, 2)
    out[:, :3, :3] = Rt
    out[:, :3, 3] = -np.einsum("nij,nj->ni", Rt, E[:, :3, 3])
    out[:, 3, 3] = 1.0
    return out


def forward(geometry: ChainGeometry, Q: np.ndarray) -> np.ndarray:
    """T_world_tool (N, 4, 4) at the rows of Q (N, n): the product of exponentials."""
    T = np.broadcast_to(np.eye(4), (len(Q), 4, 4))
    for k in range(geometry.dof):
        T = T @ motions(geometry, k, Q[:, k])
    return T @ geometry.home


def motion_product(geometry: ChainGeometry, Q: np.ndarray) -> np.ndarray:
    """E_1(q_1) ⋯ E_n(q_n) (N, 4, 4) at the rows of Q (N, n)."""
    T = np.broadcast_to(np.eye(4), (len(Q), 4, 4))
    for k in range(geometry.dof):
        T = T @ motions(geometry, k, Q[:, k])
    return T


def space_jacobian(geometry: ChainGeometry, Q: np.ndarray) -> np.ndarray:
    """The space Jacobian (N, 6, n) at the rows of Q (N, n): column k the twist of joint k at q,
    (ω_k, p_k × ω_k) [rad, m] (its angular then linear part, about the world origin)."""
    T = np.broadcast_to(np.eye(4), (len(Q), 4, 4))
    J = np.empty((len(Q), 6, geometry.dof))
    for k in range(geometry.dof):
        axis = T[:, :3, :3] @ geometry.axes[k]
        point = T[:, :3, :3] @ geometry.points[k] + T[:, :3, 3]
        J[:, :3, k] = axis if geometry.revolute[k] else 0.0
        J[:, 3:, k] = cross(point, axis) if geometry.revolute[k] else axis
        T = T @ motions(geometry, k, Q[:, k])
    return J


POLISH_REACH = 1e-6
"""A candidate farther than this from its pose (twist norm [m or rad]), or whose step would be
longer than this [rad or m], is not polished."""
POLISHED = 1e-14
"""A candidate this close to its pose already (twist norm / the arm's size) is left as it is."""
PINV_RCOND = 1e-10
"""Singular values below this × the largest are left out of the polishing step."""


def polish(geometry: ChainGeometry, G: np.ndarray, Q: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Q (N, K, n) after one Gauss–Newton step of each candidate marked ``ok`` towards the motion
    G (N, 4, 4) that is not there already: a closed form's round-off near a singularity (√ of a
    small difference) is 1e-12, the step leaves the round-off of the forward model (1e-16)."""
    rows, cols = np.nonzero(ok)
    if not len(rows):
        return Q
    q = Q[rows, cols]
    D = G[rows] @ rigid_inverse(
        motion_product(geometry, q)
    )  # I + [ξ] to first order: the twist still to make
    R = D[:, :3, :3]
    xi = np.concatenate(
        [
            0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], 1),
            D[:, :3, 3],
        ],
        1,
    )
    size = np.linalg.norm(xi, axis=1)
    todo = (size > POLISHED * max(1.0, geometry.scale)) & (size <= POLISH_REACH * max(1.0, geometry.scale))
    if not todo.any():
        return Q
    # the pseudo-inverse without the (near-)zero singular values: at a singular pose, no drift
    # along the null motion away from the hint's value of a free joint
    J = space_jacobian(geometry, q[todo])
    step = (np.linalg.pinv(J, rcond=PINV_RCOND) @ xi[todo][:, :, None])[:, :, 0]
    short = np.abs(step).max(axis=1) <= POLISH_REACH
    out = Q.copy()
    where = np.flatnonzero(todo)[short]
    out[rows[where], cols[where]] = q[where] + step[short]
    return out


def lines_at(geometry: ChainGeometry, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint lines at configuration q (n,): axes (n, 3) and points (n, 3), world."""
    T = np.eye(4)
    axes, points = [], []
    for k in range(geometry.dof):
        axes.append(T[:3, :3] @ geometry.axes[k])
        points.append(T[:3, :3] @ geometry.points[k] + T[:3, 3])
        T = T @ motions(geometry, k, np.array([q[k]]))[0]
    return np.array(axes), np.array(points)


# -- the subproblems -----------------------------------------------------------------------
#
# Each works on N rows at once; one with two solutions gives them as 2N rows (row i's at 2i and
# 2i + 1, its ± branches), and the caller's other rows follow by ``twice``: a chain of them
# expands to every branch in one pass, without a Python loop over branches.


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of rows (N, 3) or single vectors (3,), broadcast (faster than ``np.cross`` here)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a · b of rows (N, 3) (N,)."""
    return np.einsum("ni,ni->n", a, b)


def twice(x: np.ndarray) -> np.ndarray:
    """Each row of x twice (2N, ...): the caller's rows following a subproblem's two branches."""
    return np.repeat(x, 2, axis=0)


def _across(axis: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The rows of x (N, 3) without their component along ``axis``."""
    return x - (x @ axis)[:, None] * axis


def angle_between(axis: np.ndarray, x: np.ndarray, y: np.ndarray, hint: np.ndarray, scale: float = 1.0):
    """Subproblem 1: the angle (N,) about ``axis`` (through the origin) that turns x towards y
    (their parts across the axis; x and y (N, 3) relative to a point of the axis); ``hint``
    where x or y lies on the axis (shorter than FREE_TOL × ``scale``)."""
    xp, yp = _across(axis, x), _across(axis, y)
    theta = np.arctan2(dot(xp, yp @ skew(axis)[0]), dot(xp, yp))  # axis · (x × y) = x · (y × axis)
    free = np.minimum(dot(xp, xp), dot(yp, yp)) <= (FREE_TOL * scale) ** 2
    return np.where(free, hint, theta)


def _pair(base: np.ndarray, cosine: np.ndarray, tol: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``base ± acos(cosine)`` (2N,) and where |cosine| ≤ 1 + tol (2N,)."""
    snapped = np.where(np.abs(cosine) >= 1.0 - SNAP_TOL, np.sign(cosine), cosine)
    off = np.arccos(np.clip(snapped, -1.0, 1.0))
    ok = np.abs(cosine) <= 1.0 + tol
    return np.stack([base + off, base - off], axis=1).reshape(-1), twice(ok)


def plane_angles(
    axis: np.ndarray, h: np.ndarray, x: np.ndarray, d: np.ndarray, hint: np.ndarray, tol: float = BOUNDARY_TOL
):
    """Subproblem 4: the angles θ (2N,) with ``h · R(axis, θ) x = d`` (x (N, 3), d (N,); h a
    unit vector) and where they exist (2N,).

    With x_⊥ the part of x across the axis: ``A cos θ + B sin θ = C``, A = h · x_⊥,
    B = h · (axis × x_⊥), C = d − (axis · x)(h · axis); θ free (the hint) where x_⊥ = 0.
    """
    along = x @ axis
    xp = x - along[:, None] * axis
    A, B = xp @ h, xp @ cross(h, axis)  # h · (axis × x) = x · (h × axis)
    C = d - along * float(h @ axis)
    rho = np.hypot(A, B)
    size = np.maximum(np.sqrt(dot(x, x)) + np.abs(d), 1e-300)
    free = rho <= FREE_TOL * size
    with np.errstate(divide="ignore", invalid="ignore"):
        theta, ok = _pair(np.arctan2(B, A), np.where(free, 0.0, C / rho), tol)
    free2 = twice(free)
    theta[free2] = twice(hint)[free2]
    ok[free2] = twice(np.abs(C) <= tol * size)[free2]
    return theta, ok


def distance_angles(
    axis: np.ndarray,
    point: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    delta: np.ndarray,
    hint: np.ndarray,
    tol: float = BOUNDARY_TOL,
):
    """Subproblem 3: the angles θ (2N,) with ``|E(θ) x − y| = δ``, E the rotation about the
    line (point, axis); x, y (N, 3), δ (N,); and where they exist (2N,)."""
    xr, yr = x - point, y - point
    xp, yp = _across(axis, xr), _across(axis, yr)
    height = (xr - yr) @ axis
    planar = delta**2 - height**2  # the squared distance left across the axis
    nx, ny = np.sqrt(dot(xp, xp)), np.sqrt(dot(yp, yp))
    size = np.maximum((nx + ny) ** 2 + delta**2, 1e-300)
    free = nx * ny <= FREE_TOL * size
    with np.errstate(divide="ignore", invalid="ignore"):
        cosine = np.where(free, 0.0, (nx**2 + ny**2 - planar) / (2 * nx * ny))
        slack = tol * np.where(free, 1.0, size / (2 * nx * ny))
    theta, ok = _pair(angle_between(axis, xp, yp, hint), cosine, slack)
    free2 = twice(free)
    theta[free2] = twice(hint)[free2]
    ok[free2] = twice(np.abs(nx**2 + ny**2 - planar) <= tol * size)[free2]
    return theta, ok


def two_axes_angles(
    a: np.ndarray,
    b: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    hint_a: np.ndarray,
    hint_b: np.ndarray,
    tol: float = BOUNDARY_TOL,
):
    """Subproblem 2: θa, θb (2N,) with ``R(a, θa) R(b, θb) x = y``, for unit axes a, b through
    the origin (not parallel) and x, y (N, 3) of one length; and where they exist (2N,).

    The middle point z = R(b, θb) x = R(a, −θa) y has b · z = b · x and a · z = a · y; with
    z = α a + β b + γ a × b those give α, β, and |z| = |x| gives ±γ.
    """
    ab = float(a @ b)
    den = 1.0 - ab * ab
    ay, bx = y @ a, x @ b
    alpha, beta = (ay - ab * bx) / den, (bx - ab * ay) / den
    xx = dot(x, x)
    gamma2 = (xx - alpha**2 - beta**2 - 2 * alpha * beta * ab) / den
    ok = twice(gamma2 >= -tol * np.maximum(xx, 1e-300))
    gamma = np.sqrt(np.where(gamma2 <= SNAP_TOL * xx, 0.0, gamma2))
    gamma = np.stack([gamma, -gamma], axis=1).reshape(-1)
    z = twice(alpha)[:, None] * a + twice(beta)[:, None] * b + gamma[:, None] * cross(a, b)
    scale = float(np.sqrt(xx.max())) if len(xx) else 1.0
    theta_b = angle_between(b, twice(x), z, twice(hint_b), scale)
    theta_a = angle_between(a, z, twice(y), twice(hint_a), scale)
    return theta_a, theta_b, ok


# -- the families made of them -------------------------------------------------------------


class ScrewFamily:
    """What the families of the tool pose share: the chain's lines, and ``solve`` as one row
    of ``solve_rows`` (see :class:`~toolkit.closed_form.base.PoseClosedForm`).

    A subclass sets ``name`` and ``singular_factors`` and defines ``candidates(G, hint)``: the
    candidates (N, K, n) and their mask (N, K) for the rigid motions G = T · M⁻¹ (N, 4, 4)
    that the joints must make, ``E_1(q_1) ⋯ E_n(q_n) = G``.
    """

    name = ""
    target = "pose"
    parameters: tuple[str, ...] = ()
    singular_factors: tuple = ()

    def __init__(self, geometry: ChainGeometry) -> None:
        self.geometry = geometry
        self._home_inverse = np.linalg.inv(geometry.home)

    def solve_rows(self, params: Mapping[str, float], T: np.ndarray, q_hint: np.ndarray | None = None):
        """Every solution of each pose T (N, 4, 4), limits not applied: candidates (N, K, n)
        [rad] and where each is one (N, K); ``q_hint`` (N, n) fills free joints (default 0)."""
        T = np.asarray(T, dtype=float).reshape(-1, 4, 4)
        hint = np.zeros((len(T), self.geometry.dof)) if q_hint is None else np.asarray(q_hint, float)
        G = T @ self._home_inverse
        with np.errstate(invalid="ignore"):
            Q, ok = self.candidates(G, hint.reshape(len(T), -1))
        ok &= np.all(np.isfinite(Q), axis=2)
        return polish(self.geometry, G, Q, ok), ok

    def solve(
        self, params: Mapping[str, float], T: np.ndarray, q_hint: np.ndarray | None = None
    ) -> list[np.ndarray]:
        """Every q with ``T_world_tool(q) = T`` (4 × 4), limits not applied."""
        hint = None if q_hint is None else np.asarray(q_hint, float)[None]
        Q, ok = self.solve_rows(params, np.asarray(T, float)[None], hint)
        return [q for q in Q[0, ok[0]]]

    def candidates(self, G: np.ndarray, hint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def wrist_angles(self, R_wrist: np.ndarray, hint: np.ndarray, first: int = 3):
        """Joints first..first+2 (axes meeting in a point) making the rotation R_wrist (N, 3, 3):
        q (2N, 3) and ok (2N,) — subproblem 2 sends the last axis where R_wrist sends it, then
        subproblem 1 turns the last joint."""
        a, b, c = self.geometry.axes[first : first + 3]
        n = len(R_wrist)
        ta, tb, ok = two_axes_angles(
            a, b, np.broadcast_to(c, (n, 3)), R_wrist @ c, hint[:, first], hint[:, first + 1]
        )
        e = cross(c, np.array([1.0, 0.0, 0.0] if abs(c[0]) < 0.9 else [0.0, 1.0, 0.0]))
        e /= np.linalg.norm(e)
        Rab = rotations(a, ta) @ rotations(b, tb)
        seen = np.einsum("nji,nj->ni", Rab, twice(R_wrist @ e))  # (R_a R_b)ᵀ R_wrist e
        tc = angle_between(c, np.broadcast_to(e, seen.shape), seen, twice(hint[:, first + 2]))
        return np.stack([ta, tb, tc], axis=1), ok
