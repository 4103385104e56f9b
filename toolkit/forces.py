"""Force allocation, gravity compensation and the contact form of the statics.

Conventions (docs/explanation/conventions.md, Statics): F is the force the tool applies *on
the environment*, in world axes [N]; the joint efforts that produce it and hold the arm are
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

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputError, SolverError
from .ik.limits import LinearJointLimit
from .qp.backends import check_solver
from .qp.solvers import is_auto
from .robot import Robot
from .singularity import DEFAULT_TOL
from .statics.compiled import Workspace, allocator
from .statics.python_side import nearest_python, nearest_with_slack
from .statics.rows import EffortRows, effort_constraints
from .validation import as_positive, as_vector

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


_SHAPE3 = (3,)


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


def _check_options(force_on: str, solver: object, tol: object) -> float:
    """The options, checked; returns ``tol``."""
    if force_on not in ("environment", "robot"):
        raise InputError(f"must be 'environment' or 'robot', got {force_on!r}", field="force_on")
    if not isinstance(solver, str):
        raise InputError(f"expected a solver name, got {solver!r}", field="solver")
    if not is_auto(solver):
        check_solver(solver)
    if type(tol) is float and 0 < tol < math.inf:  # the usual case, checked in plain floats
        return tol
    return as_positive(tol, "tol")


def _request(robot: Robot, q: ArrayLike, F: ArrayLike, force_on: str) -> tuple[np.ndarray, np.ndarray]:
    """(q, the force on the environment) as float vectors of the right lengths (finiteness is
    checked on the efforts, :func:`_check_request`)."""
    if not (type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (robot.dof,)):
        q = as_vector(q, robot.dof, "q", check_finite=False)
    if not (type(F) is np.ndarray and F.dtype == np.float64 and F.shape == _SHAPE3):
        F = as_vector(F, 3, "F", check_finite=False)
    return q, (-F if force_on == "robot" else F)


def _check_request(robot: Robot, q: np.ndarray, F: np.ndarray, tau_sum: float, force_max: float) -> None:
    if not math.isfinite(tau_sum):  # NaN or inf in q or F: say which
        as_vector(q, robot.dof, "q")
        as_vector(F, 3, "F")
        raise InputError("the efforts are not finite (values too large?)", field="F")
    if force_max > MAX_FORCE:
        raise InputError(
            f"a component of {force_max:.3g} N is beyond the {MAX_FORCE:g} N this allocation answers "
            "to round-off (scale the request down)",
            field="F",
        )


def _rows(robot: Robot, constraints: Sequence[LinearJointLimit] | None) -> EffortRows:
    """The rows to keep: the effort limits (made once per robot), then the constraints'."""
    if constraints is None:
        return robot.memo.get(("effort_rows",), lambda: EffortRows.of(robot, []))
    return EffortRows.of(robot, effort_constraints(robot, constraints))


def _free_force(J: np.ndarray, F: np.ndarray, ratio: float, tol: float) -> np.ndarray:
    """The part of F along the directions the structure holds at no torque (at a singular
    configuration: σ_min/σ_max ≤ tol), else zero."""
    if ratio > tol:
        return np.zeros(3)
    U, sigma, _ = np.linalg.svd(J)
    rank = int(np.sum(sigma > tol * sigma[0])) if sigma.size and sigma[0] > 0 else 0
    lost = U[:, rank:]
    return lost @ (lost.T @ F)


def _nearest(
    ws: Workspace, rows: EffortRows, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray, solver: str
) -> np.ndarray:
    """The nearest achievable force; from far away, projected again from its last answer until
    the efforts are within 1e-10 of the rows (round-off of the projection)."""
    project = (
        (lambda start: ws.nearest(J, g, start, w, rows))
        if is_auto(solver)
        else (lambda start: nearest_python(ws, rows, J, g, start, w, solver))
    )
    force = project(F)
    for _ in range(MAX_REFINEMENTS):
        if rows.excess(J.T @ force + g) <= 1e-10:
            break
        force = project(force)
    return force


def _settle(
    rows: EffortRows, J: np.ndarray, g: np.ndarray, force: np.ndarray, tau: np.ndarray, slack: float
) -> bool:
    """Whether the efforts τ of ``force`` are within the rows (False only for a slack beyond
    round-off: gravity alone breaks them); if so τ is put on the limits it crosses by
    round-off (in place).

    Raises:
        SolverError: if the QP's efforts lie beyond the limits by more than the problem's own
            round-off (never silently).
    """
    tolerance = None  # the problem's own round-off, computed only when needed
    if slack > 0.0:
        tolerance = round_off_tolerance(J, g, force, rows.limit)
        if slack > tolerance:
            return False
    excess = rows.excess(tau)
    if excess > 1e-10:  # beyond round-off of the QP: is it beyond the problem's own?
        tolerance = round_off_tolerance(J, g, force, rows.limit) if tolerance is None else tolerance
        beyond = excess * rows.scale_max
        if beyond > tolerance:
            raise SolverError(f"the force QP returned efforts {beyond:.3g} beyond the limits", field="F")
    np.minimum(np.maximum(tau, -rows.limit, out=tau), rows.limit, out=tau)  # round-off only
    return True


@dataclass(slots=True)
class _Statics:
    """What the statics call found: the request F [N], its efforts τ and g(q) [N·m or N], the
    force held for free, and whether gravity alone keeps the rows."""

    F: np.ndarray
    tau: np.ndarray
    g: np.ndarray
    free: np.ndarray
    gravity_ok: bool


def _saturated(
    ws: Workspace, rows: EffortRows, s: _Statics, keep_direction: bool, weights: ArrayLike | None, solver: str
):
    """The allocation when the request needs more than the rows allow (see the module docstring)."""
    J = ws.J.copy()
    w = _ONES3 if weights is None else _weights(weights)
    slack, scale = 0.0, None
    if not s.gravity_ok:
        force, slack = nearest_with_slack(ws, rows, J, s.g, s.F, w)
    elif keep_direction:
        scale = _largest_scale(rows.rows(s.tau - s.g), rows.rows(s.g), rows.lower, rows.upper)
        force = scale * s.F
    else:
        force = _nearest(ws, rows, J, s.g, s.F, w, solver)
    tau = J.T @ force + s.g
    within = _settle(rows, J, s.g, force, tau, slack)
    return ForceResult(
        tau=tau,
        force=force,
        requested=s.F,
        saturated=True,
        gravity=s.g,
        free_force=s.free,
        within_limits=within,
        tau_requested=s.tau,
        scale=scale,
    )


def allocate_force(
    robot: Robot,
    q: ArrayLike,
    F: ArrayLike,
    weights: ArrayLike | None = None,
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
            When gravity alone breaks a limit, DAQP's slack QP answers.
        keep_direction: Saturate by scaling: the largest α ∈ [0, 1] with α F achievable
            (``ForceResult.scale``), instead of the nearest achievable force.
        effort_constraints: Linear limits on τ (``LinearJointLimit`` rows, G applied to τ),
            kept besides the effort limits (their numbers are inputs: changing them builds
            nothing).

    Returns:
        A :class:`ForceResult` (forces in it are on the environment). Thread-safe.

    Raises:
        InputError: for a q or F of the wrong length or not finite, a component of F above
            ``MAX_FORCE`` (1e9 N), or a bad option.
        SolverError: if a QP fails (never silently).
    """
    tol = _check_options(force_on, solver, tol)
    q, F_env = _request(robot, q, F, force_on)
    rows = _rows(robot, effort_constraints)
    ws = allocator(robot, rows).workspaces.get()
    ratio, within, tau_sum, gravity_ok, force_max = ws.evaluate(q, F_env, rows, robot.parametric.values)
    _check_request(robot, q, F_env, tau_sum, force_max)
    tau, g, F_env = ws.tau.copy(), ws.g.copy(), F_env.copy()
    free = _free_force(ws.J, F_env, ratio, tol)
    if not within:
        statics = _Statics(F_env, tau, g, free, bool(gravity_ok))
        return _saturated(ws, rows, statics, keep_direction, weights, solver)
    return ForceResult(
        tau=tau,
        force=F_env,
        requested=F_env,
        saturated=False,
        gravity=g,
        free_force=free,
        within_limits=True,
        tau_requested=tau,
        scale=1.0 if keep_direction else None,
    )


def _weights(weights: ArrayLike | None) -> np.ndarray:
    w = as_vector(weights, 3, "weights")
    if np.any(w <= 0):
        raise InputError(f"weights must be > 0, got {w}", field="weights")
    return w


def gravity_compensation(robot: Robot, q: ArrayLike) -> ForceResult:
    """Efforts that hold the arm still against gravity, τ = g(q) (sheet PHANTOM Q5, RRPR Q9–Q10)."""
    return allocate_force(robot, q, np.zeros(3))


def contact_torques(robot: Robot, q: ArrayLike, F_env_on_robot: ArrayLike) -> np.ndarray:
    """The sheet's contact form, τ = g(q) − Jᵀ F_env→robot, without limits [N·m or N]."""
    q = as_vector(q, robot.dof, "q")
    F = as_vector(F_env_on_robot, 3, "F_env_on_robot")
    return robot.gravity(q) - robot.jacobian(q).T @ F
