"""Force allocation, gravity compensation and the contact form of the statics.

Conventions (SPEC §2): F is the force the tool applies *on the environment*, in
world axes [N]; the joint efforts that produce it and hold the arm are
``τ = Jᵀ F + g(q)`` [N·m or N]. The sheet's contact form, with the force of the
environment on the robot, is the same law: ``τ = g(q) − Jᵀ F_env→robot``
(``force_on="robot"``).

When τ is within the effort limits it is returned as it is. Otherwise the
achievable force nearest to F is the solution of

    min_{F*}  (F* − F)ᵀ W (F* − F)   s.t.   −τ_max ≤ Jᵀ F* + g(q) ≤ τ_max

with W = diag(weights) (default identity, weights in 1/N²). ``solver="casadi"``
(default) solves it in one compiled call by trying every active set exactly
(:func:`toolkit.qp.boxqp.enumerated_projection_qp`); ``solver="proxqp"`` uses a
ProxSuite QP built once per robot, polished on its active set, restarted cold (and
then solved by the enumeration) if a warm start misleads it. When gravity alone exceeds the
limits, no force is achievable within them: a ProxSuite QP with a slack s per
joint and the exact penalty ρ Σ s finds the nearest compromise, and the result
says ``within_limits=False``. At a singular configuration the part of F along the
lost directions costs no torque (the structure carries it): it is reported as
``free_force``, and the nearest force keeps it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import InputError, SolverError
from .fast import BufferedFunction, compiled
from .robot import Robot
from .singularity import DEFAULT_TOL
from .symbolic import extreme_eigenvalues_sym3
from .validation import as_vector

_ONES = np.ones(3)
SLACK_PENALTY = 1e6
"""ρ [N per N·m]: above any multiplier of the effort limits, so the slack is exact."""


@dataclass
class ForceResult:
    """Result of :func:`allocate_force`.

    Attributes:
        tau: Joint efforts to apply, within the effort limits [N·m or N].
        force: Force the tool actually applies on the environment [N, world].
        requested: Force asked for [N, world] (on the environment).
        saturated: The request needed more than the effort limits; ``force`` is the
            nearest achievable one.
        gravity: g(q), included in ``tau`` [N·m or N].
        free_force: Part of the request along directions the structure holds at no
            torque (nonzero at singular configurations only) [N].
        within_limits: False only when gravity alone exceeds the effort limits.
        tau_requested: Jᵀ F + g(q) for the request itself [N·m or N].
    """

    tau: np.ndarray
    force: np.ndarray
    requested: np.ndarray
    saturated: bool
    gravity: np.ndarray
    free_force: np.ndarray
    within_limits: bool
    tau_requested: np.ndarray

    def __str__(self) -> str:
        f = lambda v: np.array2string(v, precision=5)  # noqa: E731
        s = f"τ = {f(self.tau)}, force {f(self.force)} N"
        if self.saturated:
            s += f" (SATURATED: asked {f(self.requested)} N, which needs τ = {f(self.tau_requested)})"
        if np.any(self.free_force):
            s += f", carried by the structure at no torque: {f(self.free_force)} N"
        if not self.within_limits:
            s += ", gravity alone exceeds the effort limits"
        return s


class _Allocator:
    """Compiled statics of one robot and its ProxSuite QP, built once and cached on the robot."""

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
        f = ca.Function(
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
        f, _ = compiled(f)
        self.f = BufferedFunction(f)
        self.q_in, self.F_in = (a.reshape(-1) for a in self.f.inputs)
        self.tau, _, self.g, self.flags = (a.reshape(-1) for a in self.f.outputs)
        self.limit = robot.effort_limit
        self.limit_max = float(self.limit.max())
        self.neg_limit = -self.limit
        self.n = n
        # nearest achievable force: 3 variables, n two-sided effort rows (F = 0 is feasible
        # whenever gravity alone is within the limits)
        self.qp = _dense_qp(3, n)
        self.C = np.zeros((n, 3))
        self.initialized = False
        self._robot, self._compiled = robot, None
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
        self, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray, gravity_ok: bool
    ) -> tuple[np.ndarray, float]:
        """Nearest achievable force (weights ``w``) by ProxSuite, and the largest slack needed
        (0 unless gravity alone exceeds the limits, ``gravity_ok`` False)."""
        if gravity_ok:
            self.C[:] = J.T
            grad = -w * F
            if not self.initialized:
                self.qp.init(np.diag(w), grad, None, None, self.C, -self.limit - g, self.limit - g)
                self.initialized, self.w = True, w.copy()
            elif np.array_equal(w, self.w):
                self.qp.update(g=grad, C=self.C, l=-self.limit - g, u=self.limit - g)
            else:
                self.w = w.copy()
                self.qp.update(H=np.diag(w), g=grad, C=self.C, l=-self.limit - g, u=self.limit - g)
            self.qp.solve()
            if self.qp.results.info.status != _SOLVED:
                # a warm start near a singular configuration can mislead ProxSuite: start cold
                self.qp.init(np.diag(w), grad, None, None, self.C, -self.limit - g, self.limit - g)
                self.qp.solve()
                if self.qp.results.info.status != _SOLVED:  # rare, at singular configurations
                    return self.nearest_compiled(J, g, F, w)[0], 0.0
            return self._polish(J, g, F, w, self.qp.results.x, self.qp.results.z), 0.0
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

    def nearest_compiled(
        self, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The same QP (gravity within the limits) in one compiled call, exact by enumeration,
        from the J and g the statics call already made: the force and its efforts Jᵀ F* + g."""
        if self._compiled is None:
            self._compiled = self._build_compiled()
        f = self._compiled
        f.inputs[0][:] = J
        f.inputs[1][:, 0], f.inputs[2][:, 0], f.inputs[3][:, 0] = g, F, w
        f._trigger()
        return f.outputs[0][:, 0].copy(), f.outputs[1][:, 0].copy()

    def _build_compiled(self) -> BufferedFunction:
        from .qp.boxqp import enumerated_projection_qp

        robot = self._robot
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
        return BufferedFunction(compiled(f)[0])

    def _polish(self, J, g, F, w, x, z) -> np.ndarray:
        """The exact optimum on ProxSuite's active set (ProxSuite's own is 1e-7-accurate):
        ``F* = F − W⁻¹A (Aᵀ W⁻¹ A)⁻¹ (Aᵀ F − b)``; ProxSuite's answer is kept if this one
        leaves the limits."""
        active = np.flatnonzero(np.abs(z) > 1e-12)
        if active.size == 0 or active.size > 3:
            return x.copy()
        A = J[:, active]
        b = np.sign(z[active]) * self.limit[active] - g[active]
        WA = A / w[:, None]
        try:
            lam = np.linalg.solve(A.T @ WA, A.T @ F - b)
        except np.linalg.LinAlgError:
            return x.copy()
        if np.any(lam * np.sign(z[active]) < 0):  # not the active set of the optimum after all
            return x.copy()
        force = F - WA @ lam
        tau = J.T @ force + g
        return force if np.all(np.abs(tau) <= self.limit * (1 + 1e-12)) else x.copy()


def _solved_status():
    import proxsuite

    return proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


_SOLVED = _solved_status()


def _dense_qp(n: int, n_in: int, box: bool = False):
    import proxsuite

    qp = proxsuite.proxqp.dense.QP(n, 0, n_in, box_constraints=box)
    qp.settings.eps_abs = 1e-10
    qp.settings.eps_rel = 0.0
    qp.settings.verbose = False
    qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    return qp


def _allocator(robot: Robot) -> _Allocator:
    cached = robot.__dict__.get("_allocator")
    if cached is None:
        cached = robot.__dict__["_allocator"] = _Allocator(robot)
    return cached


def allocate_force(
    robot: Robot,
    q,
    F,
    weights=None,
    force_on: str = "environment",
    tol: float = DEFAULT_TOL,
    solver: str = "casadi",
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

    Returns:
        A :class:`ForceResult` (forces in it are on the environment).
    """
    if force_on not in ("environment", "robot"):
        raise InputError(f"must be 'environment' or 'robot', got {force_on!r}", field="force_on")
    if solver not in ("casadi", "proxqp"):
        raise InputError(f"must be 'casadi' or 'proxqp', got {solver!r}", field="solver")
    q = as_vector(q, robot.dof, "q", check_finite=False)
    F_env = as_vector(F, 3, "F", check_finite=False)
    if force_on == "robot":
        F_env = -F_env
    a = _allocator(robot)
    a.q_in[:] = q
    a.F_in[:] = F_env
    a.f._trigger()
    ratio, within, tau_sum, gravity_ok = a.flags
    if not math.isfinite(tau_sum):  # NaN or inf in q or F: say which
        as_vector(q, robot.dof, "q")
        as_vector(F_env, 3, "F")
        raise InputError("the efforts are not finite (values too large?)", field="F")
    tau = a.tau.copy()
    g = a.g.copy()
    F_env = F_env.copy()
    free = np.zeros(3)
    if ratio <= tol:
        U, sigma, _ = np.linalg.svd(a.f.outputs[1])
        lost = U[:, sigma <= tol * sigma[0]]
        free = lost @ (lost.T @ F_env)
    if within:
        return ForceResult(tau, F_env, F_env, False, g, free, True, tau)
    w = _ONES if weights is None else _weights(weights)
    J = a.f.outputs[1]
    if solver == "casadi" and gravity_ok:
        force, tau_new = a.nearest_compiled(J, g, F_env, w)
        slack = 0.0
    else:
        force, slack = a.nearest(J, g, F_env, w, bool(gravity_ok))
        tau_new = J.T @ force + g
    round_off = 1e-9 * a.limit_max
    within = slack <= round_off
    excess = float((np.abs(tau_new) - a.limit).max())
    if within and excess > round_off:
        raise SolverError(f"the force QP returned efforts {excess:.3g} beyond the limits", field="F")
    if within and excess > 0:  # the QP's round-off (≤ 1e-9 of the limit) only
        np.minimum(tau_new, a.limit, out=tau_new)
        np.maximum(tau_new, a.neg_limit, out=tau_new)
    return ForceResult(tau_new, force, F_env, True, g, free, within, tau)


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
