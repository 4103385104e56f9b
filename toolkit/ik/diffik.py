"""QP differential IK: one QP per step for the joint velocity.

At joint values q, with tool point p(q) and Jacobian J(q), a step solves

    min_v  ‖J v − v_des‖² + (λ² + μ0) ‖v‖² + w_post ‖N (v − k_post (q_post − q)/dt)‖² + w_b ‖v − v_b‖²
    s.t.   max(−v_max, (q_lower − q)/dt) ≤ v ≤ min(v_max, (q_upper − q)/dt)

with ``v_des = gain · (p_target − p)/dt`` and the singularity-robust damping of
Nakamura–Hanafusa / Chiaverini, ``λ² = λ_max² (1 − (σ_min/ε)²)`` when σ_min < ε
(σ_min from the 3 × 3 matrix J Jᵀ in closed form), 0 otherwise; N is the projector
on the null space of J, so the optional posture never fights the tracking. When q starts
outside its limits, those bounds are relaxed towards the limit (both sides
clipped to ±v_max), so the QP is always feasible; the returned q is projected
onto the limits and the step says so. Then ``q_next = q + v dt``.

At an exact singularity the error along the lost direction has no gradient and a
damped step stalls there. When σ_min ≤ 10⁻³ σ_max, the error is mostly along the lost
direction and moving along the null motion would reduce it (second-order, from
the curvature of p along that motion), the step adds a bias ``v_b`` along the null
motion, on the side with room enough in the joint limits (see :func:`escape_motion`)
and reports it.

The whole step — kinematics, damping, bounds and the QP — is one CasADi function
with the QP inside (solved exactly by enumerating its active sets for up to four
joints, :mod:`toolkit.qp.boxqp`; CasADi's ``qrqp`` beyond), compiled to C where a
compiler exists and called through preallocated buffers: one call per step, no
allocation (see :mod:`toolkit.fast`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..fast import BufferedFunction, CompileInfo, PerThread, compiled
from ..qp.backends import python_backend
from ..qp.boxqp import MAX_ENUMERATED, box_qp
from ..robot import Robot
from ..symbolic import extreme_eigenvalues_sym3
from ..validation import as_positive, as_vector

MIN_DT = 1e-9
"""The shortest step accepted by :meth:`DifferentialIK.step` [s] (shorter ones overflow the QP)."""

ESCAPE_SIGMA_RATIO = 1e-3
"""σ_min/σ_max at or below which a step looks for a null-motion escape (an exact stall)."""


@dataclass(frozen=True)
class StepOptions:
    """Options of a step; lengths in m, angles in rad."""

    gain: float
    damping: float
    sigma_threshold: float
    regularization: float
    posture_weight: float
    posture_gain: float
    levenberg_marquardt: float = 0.0


def qp_data_graph(
    robot: Robot,
    opts: StepOptions,
    q: ca.MX,
    target: ca.MX,
    dt: ca.MX,
    q_posture: ca.MX,
    v_bias: ca.MX,
    w_bias: ca.MX,
    *,
    newton: bool,
    trust: float = np.inf,
):
    """Symbolic QP data of one step: H, g, lb, ub, plus p, σ_min, λ², σ_max.

    ``newton=True`` is the full-IK form: dt = 1, no velocity limits, a trust region
    ``|Δq| ≤ trust`` and a Levenberg–Marquardt term ``levenberg_marquardt · ‖e‖²`` added to λ².
    """
    n = robot.dof
    p, J = robot.casadi.kinematics(q)
    smallest, largest = extreme_eigenvalues_sym3(J @ J.T)
    sigma_min = ca.sqrt(ca.fmax(smallest, 0.0))
    sigma_max = ca.sqrt(ca.fmax(largest, 0.0))
    eps, lam = opts.sigma_threshold, opts.damping
    lam2 = ca.if_else(sigma_min < eps, lam**2 * (1 - (sigma_min / eps) ** 2), 0.0)
    error = target - p
    if newton:
        lam2 = lam2 + opts.levenberg_marquardt * ca.sumsqr(error)
    v_des = opts.gain * error / dt
    eye = ca.DM.eye(n)
    H = J.T @ J + (lam2 + opts.regularization) * eye + w_bias * eye
    g = -J.T @ v_des - w_bias * v_bias
    if opts.posture_weight > 0:
        # posture in the null space of J only: N = I − Jᵀ (J Jᵀ + μ I)⁻¹ J, so it never fights tracking
        mu = (1e-6 * robot.characteristic_length) ** 2
        N = eye - J.T @ ca.solve(J @ J.T + mu * ca.DM.eye(3), J)
        v_posture = opts.posture_gain * (q_posture - q) / dt
        H = H + opts.posture_weight * N
        g = g - opts.posture_weight * (N @ v_posture)
    lo = (ca.DM(robot.lower) - q) / dt
    hi = (ca.DM(robot.upper) - q) / dt
    vmax = ca.DM(robot.velocity_limit if not newton else np.full(n, trust))
    lb = ca.fmin(ca.fmax(lo, -vmax), vmax)
    ub = ca.fmin(ca.fmax(hi, -vmax), vmax)
    return H, g, lb, ub, p, sigma_min, lam2, sigma_max


@dataclass
class StepResult:
    """One differential-IK step.

    Attributes:
        q: Next joint values, within the limits [rad or m].
        v: Joint velocity of the step [rad/s or m/s].
        error: ‖p_target − p(q)‖ before the step [m].
        sigma_min: Smallest singular value of J at the start [m/rad].
        damping: λ² used [m²/rad²].
        escape: Null-motion bias added to leave a singularity, or None.
        projected: The start was outside the limits and q was projected onto them.
    """

    q: np.ndarray
    v: np.ndarray
    error: float
    sigma_min: float
    damping: float
    escape: np.ndarray | None = None
    projected: bool = False

    def __str__(self) -> str:
        s = (
            f"q = {np.array2string(self.q, precision=5)}, error {self.error:.3e} m, "
            f"σ_min {self.sigma_min:.3e}, λ² {self.damping:.2e}"
        )
        if self.escape is not None:
            s += f", escape along {np.array2string(self.escape, precision=3)}"
        return s + (", start projected onto the limits" if self.projected else "")


def escape_motion(
    robot: Robot, q: np.ndarray, target: np.ndarray, sigma_ratio: float = 1e-3, lost_share: float = 0.5
) -> tuple[np.ndarray, float] | None:
    """The null motion that leaves a singularity towards ``target``, or None.

    At q with σ_min ≤ ``sigma_ratio`` · σ_max, let u be the lost direction and n the
    null motion. Along n the tool moves to second order only: p(q + s n) ≈ p + ½ s² c,
    c = ∂²p/∂s². If the error e = target − p is mostly along u (|uᵀe| ≥ lost_share ‖e‖)
    and uᵀe · uᵀc > 0, moving by |s| = √(2 uᵀe / uᵀc) along ±n removes it. The sign
    is the one with room enough in the joint limits (the larger room if neither).

    Returns:
        (unit null motion n with its sign, the needed |s|) or None when no escape applies.
    """
    p, J = robot.position(q), robot.jacobian(q)
    U, sigma, Vt = np.linalg.svd(J)
    if sigma[-1] > sigma_ratio * sigma[0]:
        return None
    u = U[:, 2]
    error = target - p
    along = float(u @ error)
    if abs(along) < lost_share * np.linalg.norm(error) or abs(along) < 1e-15:
        return None
    candidates = Vt[2:] if robot.dof > 3 else Vt[2:3]
    best = None
    for n in candidates:
        h = 1e-4
        curvature = (robot.position(q + h * n) - 2 * p + robot.position(q - h * n)) / h**2
        uc = float(u @ curvature)
        if along * uc <= 0:
            continue
        needed = np.sqrt(2 * along / uc)
        for sign in (1.0, -1.0):
            d = sign * n
            with np.errstate(divide="ignore", invalid="ignore"):
                room_up = np.where(d > 1e-12, (robot.upper - q) / d, np.inf)
                room_down = np.where(d < -1e-12, (robot.lower - q) / d, np.inf)
            room = float(min(room_up.min(), room_down.min()))
            score = (room >= needed, room)
            if best is None or score > best[0]:
                best = (score, d, needed)
    if best is None or best[0][1] <= 1e-12:
        return None
    return best[1], best[2]


class DifferentialIK:
    """QP differential IK of the tool point, built once per robot.

    Args:
        robot: The arm.
        solver: ``"casadi"`` (the QP inside one compiled CasADi function; fastest),
            ``"proxqp"`` (ProxSuite, warm-started) or any qpsolvers name.
        gain: Fraction of the position error to remove per step (0 < gain ≤ 1).
        damping: λ_max of the singularity-robust damping [m/rad]; default 5 % of the
            arm's characteristic length.
        sigma_threshold: ε, the σ_min below which damping starts [m/rad]; default 5 %
            of the characteristic length.
        posture: Joint values to drift towards, in the null space of J only (the RRPR's θ4,
            or the lost motions at a singularity): it never fights the tracking.
        posture_weight: Weight of that posture term (relative to the tracking cost; 0 = off,
            the default unless ``posture`` is given, then 1e-2).
        escape: Leave exact singularities along the null motion (see the module docstring).
        compile: Compile the step to C when a compiler exists (``solver="casadi"``).

    Thread-safe: one ``DifferentialIK`` may serve several threads; each thread steps through
    its own buffers (and its own QP for Python-side solvers), so results are those of a
    single thread, bit for bit.
    """

    def __init__(
        self,
        robot: Robot,
        solver: str = "casadi",
        gain: float = 1.0,
        damping: float | None = None,
        sigma_threshold: float | None = None,
        posture=None,
        posture_weight: float | None = None,
        escape: bool = True,
        compile: bool = True,
    ) -> None:
        self.robot = robot
        n = robot.dof
        L = robot.characteristic_length
        gain = as_positive(gain, "gain")
        if gain > 1:
            raise InputError(f"must be in (0, 1], got {gain}", field="gain")
        self.options = StepOptions(
            gain=gain,
            damping=0.05 * L if damping is None else as_positive(damping, "damping", allow_zero=True),
            sigma_threshold=0.05 * L
            if sigma_threshold is None
            else as_positive(sigma_threshold, "sigma_threshold"),
            regularization=1e-9 * L * L,
            posture_weight=(0.0 if posture is None else 1e-2)
            if posture_weight is None
            else as_positive(posture_weight, "posture_weight", allow_zero=True),
            posture_gain=1.0,
        )
        self.posture = np.zeros(n) if posture is None else as_vector(posture, n, "posture")
        self.escape = bool(escape)
        self.solver = solver
        sym = ca.SX.sym if n <= MAX_ENUMERATED else ca.MX.sym
        q, target, dt = sym("q", n), sym("p_target", 3), sym("dt")
        q_post, v_bias, w_bias = sym("q_posture", n), sym("v_bias", n), sym("w_bias")
        H, g, lb, ub, p, sigma_min, lam2, sigma_max = qp_data_graph(
            robot, self.options, q, target, dt, q_post, v_bias, w_bias, newton=False
        )
        inputs = [q, target, dt, q_post, v_bias, w_bias]
        lower, upper = ca.DM(robot.lower), ca.DM(robot.upper)
        names = ["q", "p_target", "dt", "q_posture", "v_bias", "w_bias"]
        outside = ca.sum1(ca.fmax(lower - q, 0) + ca.fmax(q - upper, 0))
        stats = ca.vertcat(ca.norm_2(target - p), sigma_min, lam2, outside, sigma_max)
        if solver == "casadi":
            v = box_qp(H, g, lb, ub)
            # NaN or inf anywhere in the inputs stays NaN in q_next (fmin/fmax would hide it)
            finite = ca.fabs(ca.sum1(q) + ca.sum1(target) + dt + ca.sum1(v)) < ca.inf
            q_next = ca.if_else(finite, ca.fmin(ca.fmax(q + v * dt, lower), upper), np.nan)
            f = ca.Function("diffik_step", inputs, [q_next, v, stats], names, ["q_next", "v", "stats"])
            f, self.compile_info = compiled(f, compile)
        else:
            f = ca.Function(
                "diffik_qp_data",
                inputs,
                [ca.densify(H), g, lb, ub, stats],
                names,
                ["H", "g", "lb", "ub", "stats"],
            )
            self.compile_info = CompileInfo(False, f"Python-side QP ({solver})")
            python_backend(n, solver)  # fail now, not in a thread, if the backend is missing
        self._function = f
        self._workspaces = PerThread(self._new_workspace)

    def _new_workspace(self) -> _Workspace:
        return _Workspace(self._function, self.posture, None if self.solver == "casadi" else self.solver)

    def _evaluate(self, w: _Workspace, q: np.ndarray, target: np.ndarray, dt: float):
        w.q_in[:] = q
        w.target_in[:] = target
        w.dt_in[0] = dt
        w.f.evaluate()
        if w.qp is None:
            return w.views
        H, g, lb, ub, stats = w.views
        v = w.qp.solve(w.f.outputs[0], g, lb, ub)
        np.clip(q + v * dt, self.robot.lower, self.robot.upper, out=w.q_next)
        if not np.all(np.isfinite(v)):
            w.q_next[:] = np.nan
        return w.q_next, v, stats

    def step(self, q, p_target, dt: float) -> StepResult:
        """One step from ``q`` towards ``p_target`` [m, world] over ``dt`` [s].

        Returns:
            A :class:`StepResult`; its ``q`` is within the joint limits and finite.

        Raises:
            InputError: for a q or target of the wrong length or not finite, or dt ≤ 0.
        """
        q = as_vector(q, self.robot.dof, "q", check_finite=False)
        target = as_vector(p_target, 3, "p_target", check_finite=False)
        dt = as_positive(dt, "dt")
        if dt < MIN_DT:
            raise InputError(f"must be at least {MIN_DT:g} s, got {dt!r}", field="dt")
        w = self._workspaces.get()
        q_next, v, stats = self._evaluate(w, q, target, dt)
        if not (math.isfinite(stats[0]) and math.isfinite(q_next.sum())):  # NaN or inf: say which
            as_vector(q, self.robot.dof, "q")
            as_vector(target, 3, "p_target")
            raise InputError("the step's result is not finite (values too large?)", field="q")
        escape = None
        if self.escape and stats[1] <= ESCAPE_SIGMA_RATIO * stats[4]:
            found = escape_motion(self.robot, q, target, sigma_ratio=ESCAPE_SIGMA_RATIO)
            if found is not None:
                direction, needed = found
                speed = min(
                    self.options.gain * needed / dt,
                    float(np.min(self.robot.velocity_limit / np.maximum(np.abs(direction), 1e-12))),
                )
                escape = direction * speed
                bias, weight = w.f.flat_inputs[4], w.f.flat_inputs[5]
                bias[:], weight[0] = escape, 1.0
                q_next, v, stats = self._evaluate(w, q, target, dt)
                bias[:], weight[0] = 0.0, 0.0
        return StepResult(
            q_next.copy(),
            v.copy(),
            float(stats[0]),
            float(stats[1]),
            float(stats[2]),
            escape,
            bool(stats[3] > 0),
        )

    def step_fast(self, q: np.ndarray, p_target: np.ndarray, dt: float) -> np.ndarray:
        """The hot-path step: no argument checks, no escape, no report.

        ``q`` and ``p_target`` must be float arrays of the right lengths and ``dt`` ≥ 1e-9 s:
        nothing is checked. A NaN or an infinity in them gives a q of NaN (never a valid-looking
        q). The returned array is this thread's buffer, overwritten by its next call: copy it to
        keep it.
        """
        return self._evaluate(self._workspaces.get(), q, p_target, dt)[0]


class _Workspace:
    """One thread's buffers of a :class:`DifferentialIK`: the step function's inputs and
    outputs, and its Python-side QP (for ``solver`` other than ``"casadi"``)."""

    def __init__(self, function: ca.Function, posture: np.ndarray, solver: str | None) -> None:
        n = posture.shape[0]
        self.f = BufferedFunction(function)
        self.f.flat_inputs[3][:] = posture
        self.q_in, self.target_in, self.dt_in = self.f.flat_inputs[:3]
        self.views = tuple(self.f.flat_outputs)
        self.q_next = np.zeros(n)
        self.qp = None if solver is None else python_backend(n, solver)
