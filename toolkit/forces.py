"""Force allocation, gravity compensation and the contact form of the statics.

Conventions (SPEC §2): F is the force the tool applies *on the environment*, in
world axes [N]; the joint efforts that produce it and hold the arm are
``τ = Jᵀ F + g(q)`` [N·m or N]. The sheet's contact form, with the force of the
environment on the robot, is the same law: ``τ = g(q) − Jᵀ F_env→robot``
(``force_on="robot"``).

The efforts must keep the effort limits ``|τ| ≤ τ_max`` and any linear limits on them
(``effort_constraints``: ``LinearJointLimit`` rows on τ, such as a total-current budget
``Σ |τ_k| / (N_k k_t,k) ≤ I``, written as rows). When τ keeps them it is returned as it is.
Otherwise, by default, the achievable force nearest to F is the solution of

    min_{F*}  (F* − F)ᵀ W (F* − F)   s.t.   every row holds at τ = Jᵀ F* + g(q)

with W = diag(weights) (default identity, weights in 1/N²). ``solver="auto"`` (or
``"casadi"``) solves it in one compiled call by trying every active set exactly
(:func:`toolkit.qp.enumeration.enumerated_projection_qp`); ``"proxqp"`` or any qpsolvers name
solves it from Python (ProxSuite's answer polished on its active set). With
``keep_direction=True`` the force is instead scaled down, ``α F`` with the largest
α ∈ [0, 1] within the rows (exact, a ratio per row): what a haptic device does when it
saturates, so the user feels the direction asked for.

When gravity alone breaks a row, no force is achievable within them: a DAQP QP with
a slack s per row and the exact penalty ρ Σ s finds the nearest compromise, and the result
says ``within_limits=False``. At a singular configuration the part of F along the lost
directions costs no torque (the structure carries it): it is reported as ``free_force``,
and the nearest force keeps it.

Round-off: a force far beyond the limits (up to ``MAX_FORCE`` = 1e9 N per component; a larger
one is refused) is projected from a distance of
the same order, so the projection is made again from its answer, nearer the feasible set,
until the efforts are within 1e-10 τ_max of the limits (a few times at most); they are
then compared with the limits at a tolerance that scales with the problem,
``1e-9 τ_max + 64 ε (‖J‖ ‖F*‖ + ‖g‖)``; within it, τ is put on the limit.
Thread-safe: each thread evaluates through its own buffers and QPs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .cache import CompiledFunction, compile_function
from .errors import InputError, SolverError
from .fast import BufferedFunction, PerThread
from .ik.limits import LinearJointLimit
from .linalg import singular_value_range
from .qp.backends import FALLBACK, DenseQP, check_solver
from .robot import Robot
from .singularity import DEFAULT_TOL
from .validation import as_positive, as_vector

SLACK_PENALTY = 1e6
"""ρ [N per N·m]: above any multiplier of the effort limits, so the slack is exact."""
IN_GRAPH = ("auto", "casadi")
MAX_FORCE = 1e9
"""Largest force component accepted [N]. The nearest force is found to the round-off of a
projection from that far, about 1e-13 ‖F‖ (measured against an exact rational projection:
1e-10 N for a 1 kN request, 2e-4 N for 1e9 N): beyond, the answer would be neither exact nor
meaningful (a billion times what the motors can hold)."""
MAX_REFINEMENTS = 6
"""Projections again from the last answer, at most, when round-off left it beyond the limits
(forces far beyond the feasible set, near-singular configurations)."""
_EPS = np.finfo(float).eps
_ONES3 = np.ones(3)
_ONES3.setflags(write=False)


@dataclass(slots=True)
class ForceResult:
    """Result of :func:`allocate_force`.

    Attributes:
        tau: Joint efforts to apply, within the effort limits [N·m or N].
        force: Force the tool actually applies on the environment [N, world].
        requested: Force asked for [N, world] (on the environment).
        saturated: The request needed more than the limits; ``force`` is the nearest
            achievable one (or the request scaled by ``scale``).
        gravity: g(q), included in ``tau`` [N·m or N].
        free_force: Part of the request along directions the structure holds at no
            torque (nonzero at singular configurations only) [N].
        within_limits: False only when gravity alone breaks a limit.
        tau_requested: Jᵀ F + g(q) for the request itself [N·m or N].
        scale: With ``keep_direction=True``: α, the force is α × the request (1 if not
            saturated); None otherwise.
    """

    tau: np.ndarray
    force: np.ndarray
    requested: np.ndarray
    saturated: bool
    gravity: np.ndarray
    free_force: np.ndarray
    within_limits: bool
    tau_requested: np.ndarray
    scale: float | None = None

    def __str__(self) -> str:
        f = lambda v: np.array2string(v, precision=5)  # noqa: E731
        s = f"τ = {f(self.tau)}, force {f(self.force)} N"
        if self.saturated:
            how = f"scaled by {self.scale:.4g}, " if self.scale is not None else ""
            s += f" (SATURATED: {how}asked {f(self.requested)} N, which needs τ = {f(self.tau_requested)})"
        if np.any(self.free_force):
            s += f", carried by the structure at no torque: {f(self.free_force)} N"
        if not self.within_limits:
            s += ", gravity alone exceeds the effort limits"
        return s


class _Allocator:
    """The compiled statics of one robot and set of effort rows, built once and shared by threads.

    The rows are ``lower_R ≤ R τ ≤ upper_R``: first the effort limits (R = I, ±τ_max), then
    each effort constraint's rows.
    """

    def __init__(self, robot: Robot, constraints: Sequence[LinearJointLimit]) -> None:
        n = robot.dof
        limit = np.asarray(robot.effort_limit, dtype=float)
        self.R = np.vstack([np.eye(n)] + [c.G for c in constraints])
        self.lower_R = np.concatenate([-limit] + [c.lower for c in constraints])
        self.upper_R = np.concatenate([limit] + [c.upper for c in constraints])
        self.k = self.R.shape[0]
        self.identity = not constraints
        self.robot, self.limit, self.negative_limit = robot, limit, -limit
        self.limit_max = float(limit.max())
        self.row_scale = np.maximum(
            np.abs(np.where(np.isfinite(self.lower_R), self.lower_R, 0)),
            np.abs(np.where(np.isfinite(self.upper_R), self.upper_R, 0)),
        )
        self.row_scale[self.row_scale == 0] = self.limit_max
        self.row_scale_max = float(self.row_scale.max())
        q, F = ca.SX.sym("q", n), ca.SX.sym("F", 3)
        _, J = robot.casadi.kinematics(q)
        g = robot.casadi.gravity(q)
        sigma_min, sigma_max = singular_value_range(J)
        # fewer than 3 joints: a direction is always lost
        ratio = ca.DM(0.0) if n < 3 else sigma_min / ca.fmax(sigma_max, 1e-300)
        tau = J.T @ F + g
        R, lo, hi = ca.DM(self.R), ca.DM(self.lower_R), ca.DM(self.upper_R)
        within = ca.mmax(ca.vertcat(lo - R @ tau, R @ tau - hi)) <= 0
        gravity_ok = ca.mmax(ca.vertcat(lo - R @ g, R @ g - hi)) <= 0
        statics = ca.Function(
            "statics",
            [q, F],
            [
                ca.densify(tau),
                ca.densify(J),
                ca.densify(g),
                ca.vertcat(ratio, within, ca.sum1(tau), gravity_ok, ca.mmax(ca.fabs(F))),
            ],
            ["q", "F"],
            ["tau", "J", "g", "flags"],
        )
        self.statics = compile_function(statics)
        self._key = tuple(c.key() for c in constraints)
        self.workspaces = PerThread(lambda: _Workspace(self))

    def nearest_function(self) -> CompiledFunction:
        """The compiled exact enumeration of the nearest-force QP (built on first use)."""
        return self.robot.memo.get(("nearest_force", self._key), self._build_nearest)

    def _build_nearest(self) -> CompiledFunction:
        from .qp.enumeration import enumerated_projection_qp

        robot = self.robot
        moving = list(robot.moving_joints)  # a joint that cannot move the tool adds no effort row
        keep = [i for i in range(self.k) if i >= robot.dof or i in moving]
        J, g = ca.SX.sym("J", 3, robot.dof), ca.SX.sym("g", robot.dof)
        F, w = ca.SX.sym("F", 3), ca.SX.sym("w", 3)
        R = ca.DM(self.R[keep])
        Rg = R @ g
        A = J @ R.T  # one column per row: lower ≤ Aᵀ F ≤ upper
        lower = ca.DM(np.clip(self.lower_R[keep], -1e20, 1e20)) - Rg
        upper = ca.DM(np.clip(self.upper_R[keep], -1e20, 1e20)) - Rg
        force = enumerated_projection_qp(w, F, A, lower, upper)
        f = ca.Function("nearest_force", [J, g, F, w], [force], ["J", "g", "F", "w"], ["force"])
        return compile_function(f)

    def excess_of(self, tau: np.ndarray) -> float:
        """The largest excess of a row at τ [N·m or N], relative to its scale (≤ 0 inside)."""
        r = self.rows(tau)
        return float((np.maximum(self.lower_R - r, r - self.upper_R) / self.row_scale).max())

    def rows(self, tau: np.ndarray) -> np.ndarray:
        """R τ: τ itself when the rows are the effort limits alone (R = I, the same values)."""
        return tau if self.identity else self.R @ tau


class _Workspace:
    """One thread's buffers of an :class:`_Allocator`, and its Python-side QPs (made on first use)."""

    def __init__(self, allocator: _Allocator) -> None:
        self.a = allocator
        self.f = BufferedFunction(allocator.statics)
        self.q_in, self.F_in = self.f.flat_inputs
        self.tau, _, self.g, self.flags = self.f.flat_outputs
        self.J = self.f.outputs[1]
        self._nearest: BufferedFunction | None = None
        self._qps: dict[str, DenseQP] = {}

    def nearest_compiled(self, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The nearest-force QP (gravity within the rows) in one compiled call, exact by
        enumeration, from the J and g the statics call made."""
        if self._nearest is None:
            self._nearest = BufferedFunction(self.a.nearest_function())
        f = self._nearest
        f.inputs[0][:] = J
        f.flat_inputs[1][:], f.flat_inputs[2][:], f.flat_inputs[3][:] = g, F, w
        f.evaluate()
        return f.flat_outputs[0].copy()

    def qp(self, name: str, n: int, m: int, solver: str) -> DenseQP:
        if name not in self._qps:
            self._qps[name] = DenseQP(n, m, solver)
        return self._qps[name]

    def nearest_python(self, J, g, F, w, solver: str) -> np.ndarray:
        """The nearest-force QP by a Python-side solver. Its cost is divided by
        ``max(1, ‖F‖/force_scale)`` so that the multipliers, and with them the stopping test,
        stay of the order of the feasible set's forces however far F is; ProxSuite's answer is
        polished on its active set. Where ProxSuite fails (rare, at singular configurations,
        reported by its status), the exact enumeration answers instead."""
        a = self.a
        force_scale = a.limit_max / max(float(np.linalg.norm(J)), 1e-300)  # Frobenius ≥ ‖J‖₂: cheap
        c = 1.0 / max(1.0, float(np.linalg.norm(F)) / force_scale)
        C = a.R @ J.T
        Rg = a.R @ g
        qp = self.qp("nearest", 3, a.k, solver)
        inf = np.full(3, np.inf)
        try:
            x = qp.solve(np.diag(c * w), -c * w * F, C, a.lower_R - Rg, a.upper_R - Rg, -inf, inf)
        except SolverError:
            if solver != "proxqp":
                raise
            return self.nearest_compiled(J, g, F, w)
        if solver != "proxqp":
            return x
        return _polish(C, a.lower_R - Rg, a.upper_R - Rg, F, w, x, qp.multipliers)

    def nearest_with_slack(self, J, g, F, w) -> tuple[np.ndarray, float]:
        """When gravity alone breaks a row: the nearest compromise (DAQP, a slack per row
        at the exact penalty) and its largest slack."""
        a = self.a
        k, m = a.k, 3 + a.k
        C = a.R @ J.T
        Rg = a.R @ g
        H = np.zeros((m, m))
        H[:3, :3] = np.diag(w)
        H[3:, 3:] = 1e-6 * np.eye(k)  # strictly convex (DAQP needs it well scaled); the cost is ρ s
        grad = np.r_[-w * F, np.full(k, SLACK_PENALTY)]
        A = np.block([[C, np.eye(k)], [C, -np.eye(k)]])
        lower_A = np.r_[a.lower_R - Rg, np.full(k, -np.inf)]
        upper_A = np.r_[np.full(k, np.inf), a.upper_R - Rg]
        lower = np.r_[np.full(3, -np.inf), np.zeros(k)]
        x = self.qp("slack", m, 2 * k, FALLBACK).solve(
            H, grad, A, lower_A, upper_A, lower, np.full(m, np.inf)
        )
        return x[:3].copy(), float(np.max(x[3:]))


def _polish(C, lower, upper, F, w, x, z) -> np.ndarray:
    """The exact optimum on ProxSuite's active set (ProxSuite's own is 1e-7-accurate):
    ``F* = F − W⁻¹A (Aᵀ W⁻¹ A)⁻¹ (Aᵀ F − b)`` with A the active rows of C (as columns).

    Of F* and ProxSuite's answer, the one within the rows (to the round-off of ``C F`` from a
    far F) and nearer F is kept, as in
    :func:`toolkit.qp.enumeration.enumerated_projection_qp` (no test of the multipliers'
    signs, whose round-off grows with ‖F‖); when ProxSuite's is a little outside them (its
    tolerance), F* is kept if it is as near to within 1e-6 (1 + ‖x‖∞) — a wrong active set
    (a multiplier of round-off size taken as active) puts F* far off, and is refused."""
    active = np.flatnonzero(np.abs(z) > 1e-12 * max(1.0, float(np.abs(z).max())))
    if active.size == 0 or active.size > 3:
        return x
    A = C[active].T
    b = np.where(z[active] > 0, upper[active], lower[active])
    WA = A / w[:, None]
    try:
        lam = np.linalg.solve(A.T @ WA, A.T @ F - b)
    except np.linalg.LinAlgError:
        return x
    force = F - WA @ lam
    bound = np.maximum(
        np.abs(np.where(np.isfinite(lower), lower, 0)), np.abs(np.where(np.isfinite(upper), upper, 0))
    )
    reach = float(np.abs(F).max() + np.abs(force).max() + np.abs(x).max())
    slack = 1e-12 * bound + 64 * _EPS * np.linalg.norm(C, axis=1) * reach  # C F* from a far F

    def within(y: np.ndarray) -> bool:
        r = C @ y
        return bool(np.all((r >= lower - slack) & (r <= upper + slack)))

    if not within(force):
        return x
    distance = lambda y: math.sqrt(float((w * (y - F)) @ (y - F)))  # noqa: E731
    if within(x):
        return force if distance(force) <= distance(x) else x
    # ProxSuite's answer is a little outside (its tolerance): F* must be as near, to that tolerance
    return force if distance(force) <= distance(x) + 1e-6 * (1.0 + float(np.abs(x).max())) else x


_DEFAULT_KEY = ("allocator", ())
_SHAPE3 = (3,)


def _allocator(robot: Robot, constraints: Sequence[LinearJointLimit]) -> _Allocator:
    key = ("allocator", tuple(c.key() for c in constraints))
    return robot.memo.get(key, lambda: _Allocator(robot, constraints))


def _largest_scale(C_F: np.ndarray, Rg: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """The largest α ∈ [0, 1] with lower ≤ α C F + R g ≤ upper (gravity within the rows)."""
    alpha = 1.0
    for a, rg, lo, hi in zip(C_F.tolist(), Rg.tolist(), lower.tolist(), upper.tolist()):  # plain floats
        if a > 0 and math.isfinite(hi):
            alpha = min(alpha, (hi - rg) / a)
        elif a < 0 and math.isfinite(lo):
            alpha = min(alpha, (lo - rg) / a)
    return max(alpha, 0.0)


def round_off_tolerance(J: np.ndarray, g: np.ndarray, force: np.ndarray, limit: np.ndarray) -> float:
    """How far beyond the limits round-off may put efforts computed from ``force`` [N·m or N]."""
    return 1e-9 * float(limit.max()) + 64 * _EPS * (
        float(np.linalg.norm(J)) * float(np.linalg.norm(force)) + float(np.linalg.norm(g))  # ‖J‖_F ≥ ‖J‖₂
    )


def _effort_constraints(robot: Robot, constraints) -> list[LinearJointLimit]:
    if constraints is None:
        return []
    out = list(constraints)
    for k, c in enumerate(out):
        if not isinstance(c, LinearJointLimit):
            raise InputError(
                f"expected LinearJointLimit rows on τ, got {c!r}", field=f"effort_constraints[{k}]"
            )
        c.bind(robot)
    return out


def allocate_force(
    robot: Robot,
    q,
    F,
    weights=None,
    force_on: str = "environment",
    tol: float = DEFAULT_TOL,
    solver: str = "auto",
    keep_direction: bool = False,
    effort_constraints: Sequence[LinearJointLimit] | None = None,
) -> ForceResult:
    """Joint efforts that make the tool apply ``F`` at ``q``, within the effort limits.

    Args:
        robot: The arm.
        q: Joint values.
        F: Force [N, world]: applied by the tool on the environment (``force_on=
            "environment"``, τ = Jᵀ F + g) or by the environment on the robot
            (``force_on="robot"``, the sheet's contact form τ = g − Jᵀ F).
        weights: Per-axis weights of the nearest-force cost [1/N²] (default 1, 1, 1).
        tol: Relative σ_min below which the configuration counts as singular.
        solver: The QP of the saturated case: ``"auto"``/``"casadi"`` (one compiled call that
            tries every active set exactly), ``"proxqp"`` or any qpsolvers name (from Python).
            When gravity alone breaks a limit, ProxSuite's slack QP answers.
        keep_direction: Saturate by scaling: the largest α ∈ [0, 1] with α F achievable
            (``ForceResult.scale``), instead of the nearest achievable force.
        effort_constraints: Linear limits on τ (``LinearJointLimit`` rows, G applied to τ),
            kept besides the effort limits.

    Returns:
        A :class:`ForceResult` (forces in it are on the environment). Thread-safe.

    Raises:
        InputError: for a q or F of the wrong length or not finite, a component of F above
            ``MAX_FORCE`` (1e9 N), or a bad option.
        SolverError: if a QP fails (never silently).
    """
    if force_on not in ("environment", "robot"):
        raise InputError(f"must be 'environment' or 'robot', got {force_on!r}", field="force_on")
    if not isinstance(solver, str):
        raise InputError(f"expected a solver name, got {solver!r}", field="solver")
    if solver not in IN_GRAPH:
        check_solver(solver)
    if tol is not DEFAULT_TOL:
        tol = as_positive(tol, "tol")
    if not (type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (robot.dof,)):
        q = as_vector(q, robot.dof, "q", check_finite=False)
    if not (type(F) is np.ndarray and F.dtype == np.float64 and F.shape == _SHAPE3):
        F = as_vector(F, 3, "F", check_finite=False)
    F_env = -F if force_on == "robot" else F
    if effort_constraints is None:
        a = robot.memo.get(_DEFAULT_KEY, lambda: _Allocator(robot, []))
    else:
        a = _allocator(robot, _effort_constraints(robot, effort_constraints))
    ws = a.workspaces.get()
    ws.q_in[:] = q
    ws.F_in[:] = F_env
    ws.f.evaluate()
    ratio, within, tau_sum, gravity_ok, force_max = ws.flags.tolist()
    if not math.isfinite(tau_sum):  # NaN or inf in q or F: say which
        as_vector(q, robot.dof, "q")
        as_vector(F_env, 3, "F")
        raise InputError("the efforts are not finite (values too large?)", field="F")
    if force_max > MAX_FORCE:
        raise InputError(
            f"a component of {force_max:.3g} N is beyond the {MAX_FORCE:g} N this allocation answers "
            "to round-off (scale the request down)",
            field="F",
        )
    tau, g = ws.tau.copy(), ws.g.copy()
    F_env = F_env.copy()
    free = np.zeros(3)
    if ratio <= tol:
        U, sigma, _ = np.linalg.svd(ws.J)
        rank = int(np.sum(sigma > tol * sigma[0])) if sigma.size and sigma[0] > 0 else 0
        lost = U[:, rank:]
        free = lost @ (lost.T @ F_env)
    if within:
        return ForceResult(tau, F_env, F_env, False, g, free, True, tau, 1.0 if keep_direction else None)
    J = ws.J.copy()  # the saturated path only
    w = _ONES3 if weights is None else _weights(weights)
    slack, scale, excess = 0.0, None, None
    if not gravity_ok:
        force, slack = ws.nearest_with_slack(J, g, F_env, w)
        tau_new = J.T @ force + g
    elif keep_direction:
        scale = _largest_scale(a.rows(tau - g), a.rows(g), a.lower_R, a.upper_R)
        force = scale * F_env
        tau_new = J.T @ force + g
    else:

        def project(start: np.ndarray) -> np.ndarray:
            if solver in IN_GRAPH:
                return ws.nearest_compiled(J, g, start, w)
            return ws.nearest_python(J, g, start, w, solver)

        force = project(F_env)
        for k in range(MAX_REFINEMENTS + 1):  # from far away: project again, from the last answer
            tau_new = J.T @ force + g
            excess = a.excess_of(tau_new)
            if excess <= 1e-10 or k == MAX_REFINEMENTS:
                break
            force = project(force)
    round_off = None  # the problem's own round-off, computed once and only when needed
    if slack > 0.0:
        round_off = round_off_tolerance(J, g, force, a.limit)
    within = slack <= 0.0 or slack <= round_off
    if within:
        if excess is None:
            excess = a.excess_of(tau_new)
        if excess > 1e-10:  # beyond round-off of the QP: is it beyond the problem's own?
            if round_off is None:
                round_off = round_off_tolerance(J, g, force, a.limit)
            beyond = excess * a.row_scale_max
            if beyond > round_off:
                raise SolverError(f"the force QP returned efforts {beyond:.3g} beyond the limits", field="F")
        # round-off only (≤ the tolerance above); np.clip's own overhead is some microseconds
        np.minimum(np.maximum(tau_new, a.negative_limit, out=tau_new), a.limit, out=tau_new)
    return ForceResult(tau_new, force, F_env, True, g, free, within, tau, scale)


def _weights(weights) -> np.ndarray:
    w = as_vector(weights, 3, "weights")
    if np.any(w <= 0):
        raise InputError(f"weights must be > 0, got {w}", field="weights")
    return w


def gravity_compensation(robot: Robot, q) -> ForceResult:
    """Efforts that hold the arm still against gravity, τ = g(q) (sheet PHANTOM Q5, RRPR Q9–Q10)."""
    return allocate_force(robot, q, np.zeros(3))


def contact_torques(robot: Robot, q, F_env_on_robot) -> np.ndarray:
    """The sheet's contact form, τ = g(q) − Jᵀ F_env→robot, without limits [N·m or N]."""
    q = as_vector(q, robot.dof, "q")
    F = as_vector(F_env_on_robot, 3, "F_env_on_robot")
    return robot.gravity(q) - robot.jacobian(q).T @ F
