"""Force allocation, gravity compensation and the contact form of the statics.

Conventions (SPEC §2): F is the force the tool applies *on the environment*, in
world axes [N]; the joint efforts that produce it and hold the arm are
``τ = Jᵀ F + g(q)`` [N·m or N]. The sheet's contact form, with the force of the
environment on the robot, is the same law: ``τ = g(q) − Jᵀ F_env→robot``
(``force_on="robot"``).

When τ is within the effort limits it is returned as it is. Otherwise, by default, the
achievable force nearest to F is the solution of

    min_{F*}  (F* − F)ᵀ W (F* − F)   s.t.   −τ_max ≤ Jᵀ F* + g(q) ≤ τ_max

with W = diag(weights) (default identity, weights in 1/N²). ``solver="casadi"``
(default) solves it in one compiled call by trying every active set exactly
(:func:`toolkit.qp.boxqp.enumerated_projection_qp`); ``solver="proxqp"`` uses ProxSuite,
polished on its active set, restarted cold if a warm start misleads it. With
``keep_direction=True`` the force is instead scaled down, ``α F`` with the largest
α ∈ [0, 1] within the limits (exact, a ratio per joint): what a haptic device does when it
saturates, so the user feels the direction asked for.

When gravity alone exceeds the limits, no force is achievable within them: a ProxSuite
QP with a slack s per joint and the exact penalty ρ Σ s finds the nearest compromise,
and the result says ``within_limits=False``. At a singular configuration the part of F
along the lost directions costs no torque (the structure carries it): it is reported as
``free_force``, and the nearest force keeps it.

Round-off: a force far beyond the limits (up to 1e12 N) is projected from a distance of
the same order, so the projection is made again from its answer, nearer the feasible set,
until the efforts are within 1e-12 τ_max of the limits (a few times at most); they are
then compared with the limits at a tolerance that scales with the problem,
``1e-9 τ_max + 64 ε (‖J‖ ‖F*‖ + ‖g‖)``; within it, τ is put on the limit.
Thread-safe: each thread evaluates through its own buffers and QPs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import InputError, SolverError
from .fast import BufferedFunction, PerThread, compiled
from .robot import Robot
from .singularity import DEFAULT_TOL
from .symbolic import extreme_eigenvalues_sym3
from .validation import as_positive, as_vector

SLACK_PENALTY = 1e6
"""ρ [N per N·m]: above any multiplier of the effort limits, so the slack is exact."""
SOLVERS = ("casadi", "proxqp")
MAX_REFINEMENTS = 6
"""Projections again from the last answer, at most, when round-off left it beyond the limits
(forces far beyond the feasible set, near-singular configurations)."""
_EPS = np.finfo(float).eps


@dataclass
class ForceResult:
    """Result of :func:`allocate_force`.

    Attributes:
        tau: Joint efforts to apply, within the effort limits [N·m or N].
        force: Force the tool actually applies on the environment [N, world].
        requested: Force asked for [N, world] (on the environment).
        saturated: The request needed more than the effort limits; ``force`` is the
            nearest achievable one (or the request scaled by ``scale``).
        gravity: g(q), included in ``tau`` [N·m or N].
        free_force: Part of the request along directions the structure holds at no
            torque (nonzero at singular configurations only) [N].
        within_limits: False only when gravity alone exceeds the effort limits.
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
    """The compiled functions of one robot's statics, built once and shared by threads."""

    def __init__(self, robot: Robot) -> None:
        n = robot.dof
        q, F = ca.SX.sym("q", n), ca.SX.sym("F", 3)
        p, J = robot.casadi.kinematics(q)
        g = robot.casadi.gravity(q)
        lo, hi = extreme_eigenvalues_sym3(J @ J.T)
        ratio = ca.sqrt(ca.fmax(lo, 0)) / ca.fmax(ca.sqrt(ca.fmax(hi, 0)), 1e-300)
        tau = J.T @ F + g
        limit = ca.DM(robot.effort_limit)
        within = ca.mmax(ca.fabs(tau) - limit) <= 0
        gravity_ok = ca.mmax(ca.fabs(g) - limit) <= 0
        statics = ca.Function(
            "statics",
            [q, F],
            [
                ca.densify(tau),
                ca.densify(J),
                ca.densify(g),
                ca.vertcat(ratio, within, ca.sum1(tau), gravity_ok),
            ],
            ["q", "F"],
            ["tau", "J", "g", "flags"],
        )
        self.statics, _ = compiled(statics)
        self.robot = robot
        self.limit = robot.effort_limit
        self.limit_max = float(self.limit.max())
        self.workspaces = PerThread(lambda: _Workspace(self))

    def nearest_function(self) -> ca.Function:
        """The compiled exact enumeration of the nearest-force QP (built on first use)."""
        return self.robot.memo.get(("nearest_force",), self._build_nearest)

    def _build_nearest(self) -> ca.Function:
        from .qp.boxqp import enumerated_projection_qp

        robot = self.robot
        moving = list(robot.moving_joints)  # a joint that cannot move the tool adds no effort row
        J, g = ca.SX.sym("J", 3, robot.dof), ca.SX.sym("g", robot.dof)
        F, w = ca.SX.sym("F", 3), ca.SX.sym("w", 3)
        limit = ca.DM(robot.effort_limit)
        force = enumerated_projection_qp(w, F, J[:, moving], (-limit - g)[moving], (limit - g)[moving])
        f = ca.Function(
            "nearest_force",
            [J, g, F, w],
            [force, ca.densify(J.T @ force + g)],
            ["J", "g", "F", "w"],
            ["force", "tau"],
        )
        return compiled(f)[0]


class _Workspace:
    """One thread's buffers of an :class:`_Allocator`, and its ProxSuite QPs (made on first use)."""

    def __init__(self, allocator: _Allocator) -> None:
        self.allocator = allocator
        self.f = BufferedFunction(allocator.statics)
        self.q_in, self.F_in = self.f.flat_inputs
        self.tau, _, self.g, self.flags = self.f.flat_outputs
        self.J = self.f.outputs[1]
        self._nearest: BufferedFunction | None = None
        self._prox: _ProxForceQP | None = None

    def nearest_compiled(self, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The nearest-force QP (gravity within the limits) in one compiled call, exact by
        enumeration, from the J and g the statics call made."""
        if self._nearest is None:
            self._nearest = BufferedFunction(self.allocator.nearest_function())
        f = self._nearest
        f.inputs[0][:] = J
        f.flat_inputs[1][:], f.flat_inputs[2][:], f.flat_inputs[3][:] = g, F, w
        f.evaluate()
        return f.flat_outputs[0].copy()

    def prox(self) -> _ProxForceQP:
        if self._prox is None:
            self._prox = _ProxForceQP(self.allocator.limit)
        return self._prox

    def nearest_prox(self, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The nearest-force QP by ProxSuite; where ProxSuite fails (rare, at singular
        configurations, reported by its status), the exact enumeration answers instead."""
        force_scale = self.allocator.limit_max / max(float(np.linalg.norm(J, 2)), 1e-300)
        try:
            return self.prox().nearest(J, g, F, w, force_scale)
        except SolverError:
            return self.nearest_compiled(J, g, F, w)


class _ProxForceQP:
    """The nearest-force QPs solved by ProxSuite (one thread's), allocated once."""

    def __init__(self, limit: np.ndarray) -> None:
        n = limit.shape[0]
        self.limit, self.n = limit, n
        # nearest achievable force: 3 variables, n two-sided effort rows (F = 0 is feasible
        # whenever gravity alone is within the limits)
        self.qp = _dense_qp(3, n)
        self.C = np.zeros((n, 3))
        self.initialized = False
        self.H = np.zeros((3, 3))
        # with a slack per joint, for when gravity alone exceeds the limits
        m = 3 + n
        self.qp_slack = _dense_qp(m, 2 * n, box=True)
        self.H_s = np.zeros((m, m))
        self.H_s[3:, 3:] = 1e-9 * np.eye(n)  # strictly convex; the slack cost itself is linear
        self.g_s = np.full(m, SLACK_PENALTY)
        self.C_s = np.zeros((2 * n, m))
        self.C_s[:n, 3:] = -np.eye(n)
        self.C_s[n:, 3:] = np.eye(n)
        self.l_s = np.full(2 * n, -1e20)
        self.u_s = np.full(2 * n, 1e20)
        self.lbox = np.r_[np.full(3, -1e20), np.zeros(n)]
        self.ubox = np.full(m, 1e20)

    def nearest(
        self, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray, force_scale: float
    ) -> np.ndarray:
        """Nearest achievable force (weights ``w``, gravity within the limits).

        The cost is divided by ``max(1, ‖F‖/force_scale)`` so that the multipliers, and with
        them ProxSuite's stopping test, stay of the order of the feasible set's forces however
        far F is; the answer is then polished on ProxSuite's active set.
        """
        c = 1.0 / max(1.0, float(np.linalg.norm(F)) / force_scale)
        self.C[:] = J.T
        np.copyto(self.H, np.diag(c * w))
        grad = -c * w * F
        lower, upper = -self.limit - g, self.limit - g
        if not self.initialized:
            self.qp.init(self.H, grad, None, None, self.C, lower, upper)
            self.initialized = True
        else:
            self.qp.update(H=self.H, g=grad, C=self.C, l=lower, u=upper)
        self.qp.solve()
        if self.qp.results.info.status != _SOLVED:
            # a warm start near a singular configuration can mislead ProxSuite: start cold
            self.qp.init(self.H, grad, None, None, self.C, lower, upper)
            self.qp.solve()
            if self.qp.results.info.status != _SOLVED:
                raise SolverError(
                    f"ProxSuite did not solve the force QP ({self.qp.results.info.status})", field="F"
                )
        return _polish(J, g, F, w, self.limit, self.qp.results.x, self.qp.results.z)

    def nearest_with_slack(
        self, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray
    ) -> tuple[np.ndarray, float]:
        """When gravity alone exceeds the limits: the nearest compromise and its largest slack."""
        n = self.n
        self.H_s[:3, :3] = np.diag(w)
        self.g_s[:3] = -w * F
        self.C_s[:n, :3] = J.T
        self.C_s[n:, :3] = J.T
        self.u_s[:n] = self.limit - g
        self.l_s[n:] = -self.limit - g
        self.qp_slack.init(self.H_s, self.g_s, None, None, self.C_s, self.l_s, self.u_s, self.lbox, self.ubox)
        self.qp_slack.solve()
        if self.qp_slack.results.info.status != _SOLVED:
            raise SolverError(
                f"ProxSuite did not solve the force QP ({self.qp_slack.results.info.status})", field="F"
            )
        x = self.qp_slack.results.x
        return x[:3].copy(), float(np.max(x[3:]))


def _polish(J, g, F, w, limit, x, z) -> np.ndarray:
    """The exact optimum on ProxSuite's active set (ProxSuite's own is 1e-7-accurate):
    ``F* = F − W⁻¹A (Aᵀ W⁻¹ A)⁻¹ (Aᵀ F − b)``; ProxSuite's answer is kept if this one
    leaves the limits."""
    active = np.flatnonzero(np.abs(z) > 1e-12 * max(1.0, float(np.abs(z).max())))
    if active.size == 0 or active.size > 3:
        return x.copy()
    A = J[:, active]
    b = np.sign(z[active]) * limit[active] - g[active]
    WA = A / w[:, None]
    try:
        lam = np.linalg.solve(A.T @ WA, A.T @ F - b)
    except np.linalg.LinAlgError:
        return x.copy()
    if np.any(lam * np.sign(z[active]) < 0):  # not the active set of the optimum after all
        return x.copy()
    force = F - WA @ lam
    tau = J.T @ force + g
    return force if np.all(np.abs(tau) <= limit * (1 + 1e-12)) else x.copy()


def _solved_status():
    import proxsuite

    return proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


_SOLVED = _solved_status()


def _dense_qp(n: int, n_in: int, box: bool = False):
    import proxsuite

    qp = proxsuite.proxqp.dense.QP(n, 0, n_in, box_constraints=box)
    qp.settings.eps_abs = 1e-10
    qp.settings.eps_rel = 0.0
    qp.settings.max_iter = 2000
    qp.settings.verbose = False
    qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    return qp


def _allocator(robot: Robot) -> _Allocator:
    return robot.memo.get(("allocator",), lambda: _Allocator(robot))


def _largest_scale(tau_force: np.ndarray, g: np.ndarray, limit: np.ndarray) -> float:
    """The largest α ∈ [0, 1] with −τ_max ≤ α Jᵀ F + g ≤ τ_max (gravity within the limits)."""
    alpha = 1.0
    for a, gk, lim in zip(tau_force, g, limit):
        if a > 0:
            alpha = min(alpha, (lim - gk) / a)
        elif a < 0:
            alpha = min(alpha, (-lim - gk) / a)
    return max(alpha, 0.0)


def round_off_tolerance(J: np.ndarray, g: np.ndarray, force: np.ndarray, limit: np.ndarray) -> float:
    """How far beyond the limits round-off may put efforts computed from ``force`` [N·m or N]."""
    return 1e-9 * float(limit.max()) + 64 * _EPS * (
        float(np.linalg.norm(J, 2)) * float(np.linalg.norm(force)) + float(np.linalg.norm(g))
    )


def allocate_force(
    robot: Robot,
    q,
    F,
    weights=None,
    force_on: str = "environment",
    tol: float = DEFAULT_TOL,
    solver: str = "casadi",
    keep_direction: bool = False,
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
        solver: The QP of the saturated case: ``"casadi"`` (one compiled call that tries
            every active set exactly, :func:`toolkit.qp.boxqp.enumerated_projection_qp`) or
            ``"proxqp"`` (ProxSuite from Python, polished on its active set). When gravity
            alone exceeds the limits, both use ProxSuite's slack QP.
        keep_direction: Saturate by scaling: the largest α ∈ [0, 1] with α F achievable
            (``ForceResult.scale``), instead of the nearest achievable force.

    Returns:
        A :class:`ForceResult` (forces in it are on the environment). Thread-safe.

    Raises:
        InputError: for a q or F of the wrong length or not finite, or a bad option.
        SolverError: if a QP fails (never silently).
    """
    if force_on not in ("environment", "robot"):
        raise InputError(f"must be 'environment' or 'robot', got {force_on!r}", field="force_on")
    if solver not in SOLVERS:
        raise InputError(f"must be one of {', '.join(map(repr, SOLVERS))}, got {solver!r}", field="solver")
    tol = as_positive(tol, "tol")
    q = as_vector(q, robot.dof, "q", check_finite=False)
    F_env = as_vector(F, 3, "F", check_finite=False)
    if force_on == "robot":
        F_env = -F_env
    a = _allocator(robot)
    ws = a.workspaces.get()
    ws.q_in[:] = q
    ws.F_in[:] = F_env
    ws.f.evaluate()
    ratio, within, tau_sum, gravity_ok = ws.flags
    if not math.isfinite(tau_sum):  # NaN or inf in q or F: say which
        as_vector(q, robot.dof, "q")
        as_vector(F_env, 3, "F")
        raise InputError("the efforts are not finite (values too large?)", field="F")
    tau, g, J = ws.tau.copy(), ws.g.copy(), ws.J.copy()
    F_env = F_env.copy()
    free = np.zeros(3)
    if ratio <= tol:
        U, sigma, _ = np.linalg.svd(J)
        rank = int(np.sum(sigma > tol * sigma[0])) if sigma.size and sigma[0] > 0 else 0
        lost = U[:, rank:]
        free = lost @ (lost.T @ F_env)
    if within:
        return ForceResult(tau, F_env, F_env, False, g, free, True, tau, 1.0 if keep_direction else None)
    w = np.ones(3) if weights is None else _weights(weights)
    slack, scale = 0.0, None
    if not gravity_ok:
        force, slack = ws.prox().nearest_with_slack(J, g, F_env, w)
    elif keep_direction:
        scale = _largest_scale(tau - g, g, a.limit)
        force = scale * F_env
    else:
        project = ws.nearest_compiled if solver == "casadi" else ws.nearest_prox
        force = project(J, g, F_env, w)
        for _ in range(MAX_REFINEMENTS):  # from far away: project again, from the last answer
            if _excess(J, g, force, a.limit) <= 1e-12 * a.limit_max:
                break
            force = project(J, g, force, w)
    tau_new = J.T @ force + g
    round_off = round_off_tolerance(J, g, force, a.limit)
    within = slack <= round_off
    if within:
        excess = float((np.abs(tau_new) - a.limit).max())
        if excess > round_off:
            raise SolverError(f"the force QP returned efforts {excess:.3g} beyond the limits", field="F")
        np.clip(tau_new, -a.limit, a.limit, out=tau_new)  # round-off only (≤ the tolerance above)
    return ForceResult(tau_new, force, F_env, True, g, free, within, tau, scale)


def _excess(J: np.ndarray, g: np.ndarray, force: np.ndarray, limit: np.ndarray) -> float:
    return float((np.abs(J.T @ force + g) - limit).max())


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
