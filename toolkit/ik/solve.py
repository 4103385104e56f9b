"""Full IK: iterated QP steps to a tolerance, with stall detection and escapes.

Each iteration solves the box-constrained Levenberg–Marquardt QP

    min_Δ ‖J Δ − e‖² + (μ ‖e‖² + μ0) ‖Δ‖²   s.t.  q_lower ≤ q + Δ ≤ q_upper,  |Δ| ≤ trust

(e = p_target − p(q); the μ‖e‖² damping of Yamashita–Fukushima keeps quadratic
convergence and vanishes at the solution, so singular solutions on the boundary
are reached too). Several iterations run inside one compiled CasADi call.

When the error stops decreasing before the tolerance (a stall), in this order:

1. *null-motion escape*: at a singular configuration whose lost direction carries
   the error, move along the null motion to the side with room in the limits
   (:func:`toolkit.diffik.escape_motion`);
2. *closed-form restart* (arms with a closed form): start again from the
   closed-form solution nearest to the start; if there is none within the limits,
   the target is unreachable;
3. *restarts* from spread configurations within the limits (the best point of all
   runs is kept: for an unreachable target, the nearest point found).

The status is ``converged``; ``unreachable`` only with a proof (the closed form has no
solution within the limits, or the target lies outside the reach shell,
:func:`toolkit.reach.reach_shell`), the nearest point found reported; or ``not_found``
(the iterations and restarts ran out: a solution may exist; the best point is reported).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import InputError
from ..fast import BufferedFunction, PerThread, compiled
from ..qp.backends import python_backend
from ..qp.boxqp import MAX_ENUMERATED, box_qp
from ..reach import reach_shell
from ..robot import Robot
from ..validation import as_count, as_positive, as_vector
from .diffik import StepOptions, escape_motion, qp_data_graph

ITERATIONS_PER_CALL = 6
MAX_NULL_ESCAPES = 2
MAX_ITERATIONS = 100_000
MAX_RESTARTS = 1_000
"""Bounds on the work one call may ask for."""
STALL_RATIO = 0.9
"""A call of ITERATIONS_PER_CALL iterations that does not cut the error by 10 % is a stall."""


@dataclass
class IKResult:
    """Result of :func:`solve_ik`.

    Attributes:
        q: Joint values found, within the limits.
        converged: ``error <= tol``.
        iterations: QP iterations done.
        error: ‖p(q) − p_target‖ [m].
        status: ``converged``; ``unreachable``, only with a proof (the closed form has no
            solution within the limits, or the target is outside the reach shell of
            :func:`toolkit.reach.reach_shell`); else ``not_found`` (a solution may exist: the
            iterations and restarts ran out).
        position: p(q) [m, world].
        active_limits: Names of the joints at a limit at the end.
        escapes: What was done to leave stalls, in order.
        nearest_point: Unless converged: the point nearest to the target found [m].
        closed_form: On request, the closed-form solution nearest to q (or None).
        projected_start: q0 was outside the limits and was projected onto them.
        restarts: Restarts from spread configurations tried.
    """

    q: np.ndarray
    converged: bool
    iterations: int
    error: float
    status: str
    position: np.ndarray
    active_limits: list[str] = field(default_factory=list)
    escapes: list[str] = field(default_factory=list)
    nearest_point: np.ndarray | None = None
    closed_form: np.ndarray | None = None
    projected_start: bool = False
    restarts: int = 0

    def __str__(self) -> str:
        lines = [
            f"{self.status}: q = {np.array2string(self.q, precision=6)} after {self.iterations} "
            f"iterations, error {self.error:.3e} m"
        ]
        if self.active_limits:
            lines.append(f"  at limits: {', '.join(self.active_limits)}")
        lines += [f"  {e}" for e in self.escapes]
        if self.nearest_point is not None:
            lines.append(
                f"  nearest reachable point found: {np.array2string(self.nearest_point, precision=6)}"
            )
        if self.closed_form is not None:
            lines.append(f"  nearest closed-form solution: {np.array2string(self.closed_form, precision=6)}")
        return "\n".join(lines)


class _Engine:
    """Compiled LM-QP iterations for one robot and solver, built once and cached on the robot."""

    def __init__(self, robot: Robot, solver: str, compile: bool) -> None:
        n = robot.dof
        L = robot.characteristic_length
        opts = StepOptions(
            gain=1.0,
            damping=0.0,
            sigma_threshold=1e-300,
            regularization=1e-9 * L * L,
            posture_weight=0.0,
            posture_gain=0.0,
            levenberg_marquardt=1.0,
        )
        self.robot, self.solver = robot, solver
        moving = list(robot.moving_joints)  # the RRPR's θ4 does not move the tool: not in the QP
        sx = solver == "casadi" and len(moving) <= MAX_ENUMERATED
        sym = ca.SX.sym if sx else ca.MX.sym
        q, target = sym("q", n), sym("p_target", 3)
        one, zeros = ca.DM(1.0), ca.DM.zeros(n)
        trust = 0.5

        def data(qk):
            return qp_data_graph(
                robot, opts, qk, target, one, zeros, zeros, ca.DM(0.0), newton=True, trust=trust
            )

        if solver == "casadi":
            qk = q
            for _ in range(ITERATIONS_PER_CALL):
                H, g, lb, ub, *_ = data(qk)
                step = box_qp(H[moving, moving], g[moving], lb[moving], ub[moving])
                full = ca.vertcat(*[step[moving.index(k)] if k in moving else 0 for k in range(n)])
                qk = ca.fmin(ca.fmax(qk + full, robot.lower), robot.upper)
            p_end = robot.casadi.position(qk)
            f = ca.Function(
                "ik_iterations",
                [q, target],
                [qk, ca.norm_2(target - p_end)],
                ["q", "p_target"],
                ["q_next", "error"],
            )
            self.iterations_per_call = ITERATIONS_PER_CALL
            qp_in_graph = True
        else:
            H, g, lb, ub, p, *_ = data(q)
            f = ca.Function(
                "ik_qp_data",
                [q, target],
                [ca.densify(H), g, lb, ub, ca.norm_2(target - p)],
                ["q", "p_target"],
                ["H", "g", "lb", "ub", "error"],
            )
            self.iterations_per_call = 1
            qp_in_graph = False
            python_backend(n, solver)  # fail now if the backend is missing
        f, self.compile_info = compiled(f, compile and solver == "casadi")
        position, _ = compiled(robot.casadi.position, compile)
        python_qp = None if qp_in_graph else solver
        self._workspaces = PerThread(lambda: _EngineWorkspace(f, position, python_qp, n))

    def position(self, q: np.ndarray) -> np.ndarray:
        """p(q) [m], a view of this thread's buffer (overwritten by its next call)."""
        w = self._workspaces.get()
        w.p_in[:] = q
        w.position.evaluate()
        return w.p_out

    def error(self, q: np.ndarray, target: np.ndarray) -> float:
        """‖p_target − p(q)‖ [m]."""
        d = target - self.position(q)
        return math.sqrt(d @ d)

    def run(self, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
        """One call: ``iterations_per_call`` iterations from q; returns (q, error after)."""
        w = self._workspaces.get()
        w.q_in[:] = q
        w.t_in[:] = target
        w.f.evaluate()
        if w.qp is None:
            return w.views[0].copy(), float(w.views[1][0])
        H, g, lb, ub, _ = w.views
        q_next = np.clip(q + w.qp.solve(w.f.outputs[0], g, lb, ub), self.robot.lower, self.robot.upper)
        return q_next, self.error(q_next, target)


class _EngineWorkspace:
    """One thread's buffers of an :class:`_Engine`."""

    def __init__(self, f: ca.Function, position: ca.Function, solver: str | None, n: int) -> None:
        self.f = BufferedFunction(f)
        self.position = BufferedFunction(position)
        self.p_in, self.p_out = self.position.flat_inputs[0], self.position.flat_outputs[0]
        self.q_in, self.t_in = self.f.flat_inputs
        self.views = tuple(self.f.flat_outputs)
        self.qp = None if solver is None else python_backend(n, solver)


def _vec(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"


def _engine(robot: Robot, solver: str, compile: bool) -> _Engine:
    return robot.memo.get(("ik_engine", solver, compile), lambda: _Engine(robot, solver, compile))


def _spread_starts(robot: Robot, count: int) -> list[np.ndarray]:
    """Deterministic starts spread over the limits (uniform draws of a fixed seed), cached."""

    def draw() -> tuple[np.ndarray, ...]:
        rng = np.random.default_rng(12345)
        return tuple(rng.uniform(robot.lower, robot.upper, size=(count, robot.dof)))

    return list(robot.memo.get(("ik_starts", count), draw))


def solve_ik(
    robot: Robot,
    p,
    q0=None,
    tol: float = 1e-9,
    max_iterations: int = 300,
    solver: str = "casadi",
    use_closed_form: bool = True,
    restarts: int = 8,
    nearest_closed_form: bool = False,
    compile: bool = True,
) -> IKResult:
    """Joint values within the limits that put the tool point at ``p``.

    Args:
        robot: The arm.
        p: Target tool point [m, world].
        q0: Start (default: the middle of the limits); projected onto the limits if outside.
        tol: Position tolerance [m].
        max_iterations: Budget of QP iterations, all restarts included.
        solver: ``"casadi"`` (compiled, fastest, exact QPs), ``"proxqp"`` or a qpsolvers name
            (one Python-side QP per iteration; ProxSuite's 1e-9 tolerance limits the final
            position error to about 1e-8 m, so use ``tol`` ≥ 1e-7 with it).
        use_closed_form: Allow the closed-form restart (arms with a closed form).
        restarts: Restarts from spread configurations after a stall.
        nearest_closed_form: Also report the closed-form solution nearest to the result.
        compile: Compile the iterations to C when a compiler exists.

    Returns:
        An :class:`IKResult`.

    Thread-safe: calls from several threads on one robot share its compiled engine (built
    once) and each evaluate through their own buffers.

    Raises:
        InputError: for a bad target, start or option (``restarts`` and ``max_iterations``
            are bounded by ``MAX_RESTARTS`` and ``MAX_ITERATIONS``).
    """
    target = as_vector(p, 3, "p")
    tol = as_positive(tol, "tol")
    max_iterations = as_count(max_iterations, "max_iterations", minimum=1, maximum=MAX_ITERATIONS)
    restarts = as_count(restarts, "restarts", maximum=MAX_RESTARTS)
    outside_shell = reach_shell(robot).excludes(target, margin=tol)
    start = (robot.lower + robot.upper) / 2 if q0 is None else as_vector(q0, robot.dof, "q0")
    q = np.clip(start, robot.lower, robot.upper)
    projected = bool(np.any(q != start))
    engine = _engine(robot, solver, compile)
    escapes: list[str] = []
    error = engine.error(q, target)
    null_escapes = 0
    best_q, best_error = q.copy(), error
    iterations = 0
    pending: list[np.ndarray] | None = None
    tried_closed_form = False
    unreachable_by_closed_form = False
    restarts_tried = 0
    while error > tol and iterations < max_iterations:
        q_new, new_error = engine.run(q, target)
        iterations += engine.iterations_per_call
        if new_error < best_error:
            best_q, best_error = q_new.copy(), new_error
        progress = new_error < STALL_RATIO * error
        q, error = q_new, new_error
        if error <= tol or progress:
            continue
        # stalled: escape
        found = escape_motion(robot, q, target) if null_escapes < MAX_NULL_ESCAPES else None
        if found is not None:
            null_escapes += 1
            direction, needed = found
            q = np.clip(q + needed * direction, robot.lower, robot.upper)
            escapes.append(
                f"singular stall at iteration {iterations}: moved {needed:.4g} along the null "
                f"motion {_vec(direction)}"
            )
            error = engine.error(q, target)
            continue
        if use_closed_form and robot.closed_form is not None and not tried_closed_form:
            tried_closed_form = True
            solutions = robot.ik(target, q_hint=start)
            if not solutions:  # unreachable: go on only to find the nearest point
                unreachable_by_closed_form = True
                escapes.append(
                    "closed form: no solution within the joint limits; looking for the "
                    "nearest reachable point"
                )
                continue
            q = min(solutions, key=lambda s: float(np.linalg.norm(s - start)))
            escapes.append(
                f"stall at iteration {iterations}: restarted from the closed-form solution {_vec(q)}"
            )
            error = engine.error(q, target)
            continue
        if pending is None:
            pending = _spread_starts(robot, restarts)
        if not pending:
            break
        q = pending.pop(0)
        restarts_tried += 1
        escapes.append(f"stall at iteration {iterations}: restart from {_vec(q)}")
        error = engine.error(q, target)
    if error > best_error:
        q, error = best_q, best_error
    converged = error <= tol
    if converged:
        status = "converged"
    elif unreachable_by_closed_form or outside_shell:
        status = "unreachable"
    else:
        status = "not_found"
    at_limit = [
        robot.joint_names[i]
        for i in range(robot.dof)
        if q[i] <= robot.lower[i] + 1e-9 or q[i] >= robot.upper[i] - 1e-9
    ]
    position = engine.position(q).copy()
    result = IKResult(
        q=q,
        converged=converged,
        iterations=iterations,
        error=error,
        status=status,
        position=position,
        active_limits=at_limit,
        escapes=escapes,
        nearest_point=None if converged else position,
        projected_start=projected,
        restarts=restarts_tried,
    )
    if nearest_closed_form and robot.closed_form is not None:
        solutions = robot.ik(target, q_hint=q)
        if solutions:
            result.closed_form = min(solutions, key=lambda s: float(np.linalg.norm(s - q)))
    if not math.isfinite(result.error):
        raise InputError("IK produced a non-finite result", field="p")
    return result
