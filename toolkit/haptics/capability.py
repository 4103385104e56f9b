"""Force capability: every force the tool can apply at a configuration, as an exact polytope.

At joint values q the tool applies F [N, world, on the environment] with the efforts
``τ = Jᵀ F + g(q)`` (docs/explanation/conventions.md, Statics); within the effort limits
``|τ_j| ≤ τ_max,j`` the forces it can apply are the polytope

    P(q) = { F : −τ_max − g ≤ Jᵀ F ≤ τ_max − g }

— one slab per joint that moves the tool point, ``|c_jᵀ F + g_j| ≤ τ_max,j`` with ``c_j`` the
j-th column of J. Everything below is exact (closed forms, no optimisation):

- half-spaces ``A F ≤ b``: ``A = [Jᵀ; −Jᵀ]``, ``b = [τ_max − g; τ_max + g]`` (moving joints);
- vertices: where three slab faces of independent columns meet, ``F = M⁻¹ (s ∘ τ_max − g)``
  for each sign pattern s, kept when every other slab holds (for 3 joints: the 8 corners of
  a parallelepiped);
- the largest force along a unit direction u: ``min_i b_i / (a_i · u)`` over the rows with
  ``a_i · u > 0``;
- the isotropic force, the largest ball about 0 inside P: ``min_j (τ_max,j − |g_j|) / ‖c_j‖``
  (a ball of radius r is inside slab j exactly when ``r ‖c_j‖ + |g_j| ≤ τ_max,j``);
- the force ellipsoid, the classical contrast: ``‖W⁻¹ (Jᵀ F + g)‖ ≤ 1``, ``W = diag(τ_max)``,
  centred on the force that balances gravity (the ellipsoid is inside P; P's corners reach
  √n times farther along some directions).

At a singular configuration P is unbounded along the lost directions (forces the structure
carries at no torque, docs/tutorials/sheet.md, Q4): ``bounded`` is False, ``vertices`` is empty and
``max_force`` along a lost direction is ``inf``.

Compared with ``pycapacity.robot.force_polytope`` (vertex enumeration by a general
algorithm) this is the same set: the test suite checks it vertex by vertex when pycapacity
is installed, and ``benchmarks/bench_capability.py`` times both in one run.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..cache import compile_function
from ..errors import InputError
from ..fast import PerThreadFunction
from ..robot import Robot
from ..validation import as_count, as_number_array, as_positive, as_vector, unit_vector

SINGULAR_TOL = 1e-9
"""|det M| / (‖m1‖ ‖m2‖ ‖m3‖) below which three columns count as dependent (Hadamard's
bound makes this a scale-free measure in [0, 1])."""
PARALLEL_TOL = 1e-12
"""|a · u| / ‖a‖ below which a direction u is taken as parallel to a slab's faces."""
MAX_MAP_POINTS = 250_000
"""Most grid points a capability map may ask for (500 × 500)."""


@dataclass(frozen=True)
class ForceEllipsoid:
    """``{F : ‖W⁻¹ (Jᵀ F + g)‖ ≤ 1}``: centre [N, world], semi-axes ``radii`` [N] along the
    unit columns of ``axes`` (largest first). A radius is ``inf`` along a lost direction."""

    centre: np.ndarray
    axes: np.ndarray
    radii: np.ndarray


@dataclass
class ForceCapability:
    """The forces the tool can apply at q (see the module docstring).

    Attributes:
        q: Joint values [rad or m].
        J: Position Jacobian of the tool point, world axes (3, dof).
        gravity: g(q) [N·m or N].
        tau_max: Effort limits [N·m or N].
        halfspaces: ``(A, b)`` with ``A F ≤ b`` exactly the set (rows of the moving joints,
            ``+c_j`` then ``−c_j``) [A: m/rad, b: N·m].
        vertices: (k, 3) corners of the set [N, world]; empty when it is unbounded.
        bounded: False at a singular configuration (the set is a prism along
            ``lost_directions``).
        lost_directions: (r, 3) unit forces the structure carries at no torque.
        isotropic: Radius of the largest ball of forces about 0 inside the set [N]
            (0 when gravity alone exceeds a limit).
        holds_itself: Gravity alone is within the effort limits (0 is inside the set).
    """

    q: np.ndarray
    J: np.ndarray
    gravity: np.ndarray
    tau_max: np.ndarray
    halfspaces: tuple[np.ndarray, np.ndarray]
    vertices: np.ndarray
    bounded: bool
    lost_directions: np.ndarray
    isotropic: float
    holds_itself: bool

    def max_force(self, direction) -> float | np.ndarray:
        """The largest ‖F‖ with F along the unit ``direction`` inside the set [N].

        Args:
            direction: A 3-vector (normalised here; must not be zero), or (k, 3) of them.

        Returns:
            ``max {t ≥ 0 : t u ∈ P}``: a float (an array for several directions); ``inf``
            along a lost direction; 0 when the ray from 0 meets no force of the set.
        """
        u = as_number_array(direction, "direction", "a 3-vector or (k, 3) directions")
        if u.ndim == 1:
            return float(self._max_force(_unit(u, "direction")[None, :])[0])
        if u.ndim != 2 or u.shape[1] != 3 or not np.all(np.isfinite(u)):
            raise InputError(
                f"expected a 3-vector or (k, 3) directions, got shape {u.shape}", field="direction"
            )
        norms = np.linalg.norm(u, axis=1)
        if np.any(norms == 0):
            raise InputError("a direction is zero", field="direction")
        return self._max_force(u / norms[:, None])

    def _max_force(self, U: np.ndarray) -> np.ndarray:
        A, b = self.halfspaces
        if A.shape[0] == 0:
            return np.full(len(U), np.inf if self.holds_itself else 0.0)
        rate = U @ A.T  # (k, rows): a_i · u
        scale = np.linalg.norm(A, axis=1)
        up = rate > PARALLEL_TOL * scale
        down = rate < -PARALLEL_TOL * scale
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = b / rate
        upper = np.min(np.where(up, ratio, np.inf), axis=1)
        lower = np.max(np.where(down, ratio, 0.0), axis=1)
        flat_ok = np.all(np.where(~(up | down), b >= 0, True), axis=1)
        ok = flat_ok & (lower <= upper)
        return np.where(ok, upper, 0.0)

    @property
    def peak(self) -> float:
        """The largest force of the set in any direction [N]: its farthest vertex (``inf`` when
        unbounded)."""
        if not self.bounded:
            return float("inf")
        return float(np.max(np.linalg.norm(self.vertices, axis=1))) if len(self.vertices) else 0.0

    def contains(self, F, tol: float = 1e-12) -> bool:
        """Whether F [N] is in the set (efforts within the limits, up to ``tol`` × τ_max)."""
        F = as_vector(F, 3, "F")
        tol = as_positive(tol, "tol", allow_zero=True)
        tau = self.J.T @ F + self.gravity
        return bool(np.all(np.abs(tau) <= self.tau_max * (1 + tol)))

    @cached_property
    def ellipsoid(self) -> ForceEllipsoid:
        """The force ellipsoid ``‖W⁻¹ (Jᵀ F + g)‖ ≤ 1``, ``W = diag(τ_max)``: the classical
        contrast to the polytope (inside it, touching its faces' inscribed directions)."""
        M = self.J.T / self.tau_max[:, None]  # (dof, 3)
        _, s, Vt = np.linalg.svd(M)
        s = np.concatenate([s, np.zeros(3 - len(s))])
        with np.errstate(divide="ignore"):
            radii = np.where(s > SINGULAR_TOL * max(s[0], 1e-300), 1.0 / np.where(s > 0, s, 1.0), np.inf)
        centre = -np.linalg.lstsq(self.J.T, self.gravity, rcond=None)[0]
        order = np.argsort(-radii)
        return ForceEllipsoid(centre, Vt.T[:, order].copy(), radii[order])

    def __str__(self) -> str:
        f = lambda v: np.array2string(np.asarray(v), precision=4, suppress_small=True)  # noqa: E731
        shape = (
            f"{len(self.vertices)} vertices" if self.bounded else "unbounded along " + f(self.lost_directions)
        )
        return (
            f"force capability at q = {f(self.q)}: isotropic {self.isotropic:.4g} N, "
            f"peak {self.peak:.4g} N, {shape}"
        )


def _unit(u: np.ndarray, name: str) -> np.ndarray:
    unit = unit_vector(as_vector(u, 3, name))
    if unit is None:
        raise InputError("must not be zero", field=name)
    return unit


class _Capability:
    """The compiled statics of one robot, built once and shared by threads (per-thread buffers).

    ``statics(q) → J, g``; for an arm with exactly three joints that move the tool point, also
    ``corners(q) → J, g, vertices, A, b, isotropic, independence`` in the same compiled call: the
    closed forms of the module docstring, with ``M⁻¹`` by cross products
    (``F = Σ r_j (c_k × c_l) / det``).
    """

    def __init__(self, robot: Robot) -> None:
        q = ca.SX.sym("q", robot.dof)
        _, J = robot.casadi.kinematics(q)
        g = robot.casadi.gravity(q)
        f = ca.Function("capability_statics", [q], [ca.densify(J), ca.densify(g)], ["q"], ["J", "g"])
        self.function = PerThreadFunction(compile_function(f))
        self.tau_max = np.array(robot.effort_limit, dtype=float)
        self.moving = np.array(robot.moving_joints, dtype=int)
        self.triples = np.array(list(itertools.combinations(range(len(self.moving)), 3)), dtype=int)
        self.signs = np.array(list(itertools.product((1.0, -1.0), repeat=3)))  # (8, 3)
        self.dof = robot.dof
        self.corners = None
        if len(self.moving) == 3:
            self.corners = PerThreadFunction(compile_function(self._corners(q, J, g)))

    def _corners(self, q, J, g) -> ca.Function:
        m = [int(j) for j in self.moving]
        c = [J[:, j] for j in m]
        tm = ca.DM(self.tau_max[m])
        gm = ca.vertcat(*[g[j] for j in m])
        cross = ca.horzcat(ca.cross(c[1], c[2]), ca.cross(c[2], c[0]), ca.cross(c[0], c[1])).T
        det = ca.dot(c[0], cross[0, :].T)
        norms = [ca.norm_2(cj) for cj in c]
        hadamard = norms[0] * norms[1] * norms[2]
        independence = ca.fabs(det) / ca.fmax(hadamard, 1e-300)
        safe_det = ca.if_else(ca.fabs(det) > 1e-300, det, 1.0)
        R = ca.DM(self.signs) * ca.repmat(tm.T, 8, 1) - ca.repmat(gm.T, 8, 1)  # (8, 3)
        vertices = R @ cross / safe_det
        Cm = ca.horzcat(*c)
        A = ca.vertcat(Cm.T, -Cm.T)
        b = ca.vertcat(tm - gm, tm + gm)
        headroom = ca.DM(self.tau_max) - ca.fabs(g)
        radius = ca.mmin(
            ca.vertcat(*[(tm[k] - ca.fabs(gm[k])) / ca.fmax(norms[k], 1e-300) for k in range(3)])
        )
        flags = ca.vertcat(independence, ca.mmin(headroom), ca.fmin(norms[0], ca.fmin(norms[1], norms[2])))
        outputs = [ca.densify(x) for x in (J, g, vertices, A, b, radius, flags)]
        names = ["J", "g", "vertices", "A", "b", "isotropic", "flags"]
        return ca.Function("force_capability", [q], outputs, ["q"], names)


def _engine(robot: Robot) -> _Capability:
    return robot.memo.get(("force_capability",), lambda: _Capability(robot))


def force_capability(robot: Robot, q) -> ForceCapability:
    """The set of forces the tool can apply at ``q`` within the effort limits (exact).

    Args:
        robot: The arm (its effort limits from the robot file).
        q: Joint values [rad or m].

    Returns:
        A :class:`ForceCapability`. Thread-safe (per-thread buffers). For an arm with three
        joints that move the tool point, one compiled call gives everything but the lost
        directions of a singular configuration; otherwise J and g come from one compiled call
        and the vertices from numpy.

    Raises:
        InputError: for a q of the wrong length or not finite.
    """
    q = as_vector(q, robot.dof, "q")
    e = _engine(robot)
    if e.corners is not None:
        f = e.corners.get()
        f.flat_inputs[0][:] = q
        f.evaluate()
        independence, headroom, smallest = f.flat_outputs[6]
        if independence > SINGULAR_TOL and smallest > 0:
            out = f.outputs
            A, b, vertices = out[3].copy(), f.flat_outputs[4].copy(), out[2].copy()
            for array in (A, b, vertices):
                array.setflags(write=False)
            holds = bool(headroom >= 0)
            iso = max(0.0, float(f.flat_outputs[5][0])) if holds else 0.0
            return ForceCapability(
                q.copy(),
                out[0].copy(),
                f.flat_outputs[1].copy(),
                e.tau_max,
                (A, b),
                vertices,
                True,
                np.zeros((0, 3)),
                iso,
                holds,
            )
    buffers = e.function.get()
    buffers.flat_inputs[0][:] = q
    buffers.evaluate()
    J = buffers.outputs[0].copy()
    g = buffers.flat_outputs[1].copy()
    return _from_statics(e, q.copy(), J, g)


def _from_statics(e: _Capability, q: np.ndarray, J: np.ndarray, g: np.ndarray) -> ForceCapability:
    tau_max = e.tau_max
    C = J[:, e.moving]  # columns of the joints that move the tool point
    norms = np.sqrt(np.einsum("ij,ij->j", C, C))
    live = norms > 0
    headroom = tau_max - np.abs(g)
    holds = bool(np.all(headroom >= 0))
    cols = C[:, live]
    gm, tm = g[e.moving][live], tau_max[e.moving][live]
    A = np.vstack([cols.T, -cols.T])
    b = np.concatenate([tm - gm, tm + gm])
    isotropic = max(0.0, float(np.min(headroom[e.moving][live] / norms[live]))) if live.any() else 0.0
    if not holds:
        isotropic = 0.0
    vertices, bounded = _vertices(e, cols, tm, gm, A, b, live)
    lost = np.zeros((0, 3))
    if not bounded:
        U, s, _ = np.linalg.svd(J)
        rank = int(np.sum(s > SINGULAR_TOL * max(s[0], 1e-300))) if s.size and s[0] > 0 else 0
        lost = U[:, rank:].T.copy()
    for array in (A, b, vertices):
        array.setflags(write=False)
    return ForceCapability(q, J, g, tau_max, (A, b), vertices, bounded, lost, isotropic, holds)


def _vertices(e: _Capability, cols, tm, gm, A, b, live) -> tuple[np.ndarray, bool]:
    """Corners where three independent slabs meet and every slab holds; (k, 3) and bounded."""
    n = cols.shape[1]
    if n < 3:
        return np.zeros((0, 3)), False
    if n == 3:
        triples = np.array([[0, 1, 2]])
    else:
        keep = np.flatnonzero(live)
        index = {j: k for k, j in enumerate(keep)}
        triples = np.array([[index[t] for t in tri] for tri in e.triples if all(t in index for t in tri)])
    M = cols.T[triples]  # (T, 3, 3): rows c_jᵀ of each triple
    det = np.linalg.det(M)
    hadamard = np.prod(np.linalg.norm(M, axis=2), axis=1)
    independent = np.abs(det) > SINGULAR_TOL * hadamard
    if not independent.any():
        return np.zeros((0, 3)), False
    M, triples = M[independent], triples[independent]
    rhs = e.signs[None, :, :] * tm[triples][:, None, :] - gm[triples][:, None, :]  # (T, 8, 3)
    F = np.linalg.solve(M[:, None, :, :], rhs[..., None])[..., 0].reshape(-1, 3)  # M F = rhs
    if n > 3:  # only the corners inside every other slab; corners of several triples once
        slack = 1e-9 * (np.abs(b) + 1.0)
        F = F[np.all(F @ A.T <= b + slack, axis=1)]
        if len(F):
            scale = max(1.0, float(np.max(np.abs(F))))
            _, first = np.unique(np.round(F / (1e-9 * scale)), axis=0, return_index=True)
            F = F[np.sort(first)]
    return F, True


@dataclass
class CapabilitySlice:
    """The isotropic force over a grid of a plane slice of the workspace.

    Attributes:
        u, v: Grid coordinates along the slice's two axes [m] (from its origin).
        points: (rows, cols, 3) grid points [m, world].
        isotropic: (rows, cols) isotropic force [N]; 0 where not reachable.
        peak: (rows, cols) the set's largest force [N]; 0 where not reachable, inf where singular.
        reachable: (rows, cols) a closed-form solution within the limits exists.
        q: (rows, cols, dof) the configuration used (the solution nearest ``q_ref``; 0 where
            not reachable).
        origin, axis_u, axis_v: The slice [m, world].
    """

    u: np.ndarray
    v: np.ndarray
    points: np.ndarray
    isotropic: np.ndarray
    peak: np.ndarray
    reachable: np.ndarray
    q: np.ndarray
    origin: np.ndarray
    axis_u: np.ndarray
    axis_v: np.ndarray


def capability_slice(
    robot: Robot,
    origin,
    axis_u=(0.0, 1.0, 0.0),
    axis_v=(0.0, 0.0, 1.0),
    extent: float = 0.1,
    resolution: int = 41,
    q_ref=None,
) -> CapabilitySlice:
    """The isotropic force on a square slice of the workspace (closed-form IK at each point).

    Over arrays of configurations instead: :func:`toolkit.batch.capability_map`.

    Args:
        robot: An arm with closed-form IK (``Robot.ik``).
        origin: Centre of the slice [m, world].
        axis_u, axis_v: Its two directions (orthonormalised here).
        extent: Half side of the square [m].
        resolution: Points per side (2..500).
        q_ref: Of several IK solutions, the one nearest this configuration is used (default:
            the middle of the limits): the branch the device is on.

    Raises:
        InputError: for bad arguments, or a robot without closed-form IK.
    """
    origin = as_vector(origin, 3, "origin")
    eu = _unit(axis_u, "axis_u")
    ev = as_vector(axis_v, 3, "axis_v")
    ev = ev - (ev @ eu) * eu
    if np.linalg.norm(ev) < 1e-9:
        raise InputError("must not be parallel to axis_u", field="axis_v")
    ev = ev / np.linalg.norm(ev)
    extent = float(as_vector([extent], 1, "extent")[0])
    if extent <= 0:
        raise InputError(f"must be > 0, got {extent}", field="extent")
    n = as_count(resolution, "resolution", minimum=2, maximum=int(np.sqrt(MAX_MAP_POINTS)))
    if robot.closed_form_target != "position":
        raise InputError(
            f"robot {robot.name!r} has no closed-form IK of the tool point for the map", field="robot"
        )
    ref = (robot.lower + robot.upper) / 2 if q_ref is None else as_vector(q_ref, robot.dof, "q_ref")
    grid = np.linspace(-extent, extent, n)
    points = origin + grid[None, :, None] * eu + grid[:, None, None] * ev  # rows: v, cols: u
    iso, peak = np.zeros((n, n)), np.zeros((n, n))
    reach = np.zeros((n, n), dtype=bool)
    qs = np.zeros((n, n, robot.dof))
    for r in range(n):
        for c in range(n):
            solutions = robot.ik(points[r, c], q_hint=ref)
            if not solutions:
                continue
            q = min(solutions, key=lambda s: float(np.linalg.norm(s - ref)))
            cap = force_capability(robot, q)
            iso[r, c], peak[r, c], reach[r, c], qs[r, c] = cap.isotropic, cap.peak, True, q
    return CapabilitySlice(grid, grid, points, iso, peak, reach, qs, origin, eu, ev)
