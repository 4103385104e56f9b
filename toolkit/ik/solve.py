"""Full IK: iterated QP steps to a tolerance, with stall detection and escapes.

Each iteration solves the Levenberg–Marquardt QP of :mod:`toolkit.ik.qp` in its
displacement form: for the tasks' errors e_t and Jacobians J_t,

    min_Δ Σ_t w_t ‖J_t Δ − e_t‖² + (μ ‖e‖² + μ0) ‖Δ‖²
    s.t.  q_lower ≤ q + Δ ≤ q_upper,  |Δ| ≤ trust,  the constraints' rows

(the μ‖e‖² damping of Yamashita–Fukushima keeps quadratic convergence and vanishes at the
solution, so singular solutions on the boundary are reached too). Several iterations run
inside one compiled CasADi call; the first call also projects the start onto the limits and
runs the loop's first LEADING_CALLS calls with its own tests (:func:`leading_function`). A
3-vector target is a position task of the tool, a 4 × 4 transform a pose task; ``tasks=``
gives any others, ``constraints=`` any constraints (by default the robot's limits and its
file's coupled limits).

For task sets with a rotation (pose and orientation tasks), an *unbounded first attempt*
comes before all of it: one leading call of the same iterations without the joint limits or
the constraints (the trust region only; its start is projected onto the limits, as in every
leading call). If it converges, its revolute angles are wrapped by
2π into the limits (:meth:`Robot.wrap_into_limits`), and if every tolerance and constraint
then holds there, that is the answer; otherwise the loop below starts from the start as if it
had not been tried (its iterations counted). A bounded iterate that runs into a joint limit
often stalls there when a solution lies past it; the unbounded one, wrapped, finds the
solutions the free iterations reach that lie within the limits (the Puma 560's pose IK: 71 %
of random poses at the first attempt instead of 47 %, median 104 → 57 µs). Position tasks go
without it: their bounded attempt converges as often, and the unbounded one wanders out of
range (with it, the median of the PHANTOM without its closed form, a 5R arm and the Puma's
tool point rose by 50–60 %).

When the error stops decreasing before the tolerance (a stall), in this order:

1. *null-motion escape* (a position task of the tool): at a singular configuration whose
   lost direction carries the error, move along the null motion to the side with room in
   the limits (:func:`toolkit.ik.escape.escape_motion`);
2. *closed-form restart* (arms with a closed form, position task of the tool): start again
   from the closed-form solution nearest to the start; if there is none within the limits,
   the target is unreachable;
3. *restarts* from spread configurations within the constraints (the best point of all
   runs is kept: for an unreachable target, the nearest point found).

The status is ``converged``; ``unreachable`` only with a proof (the closed form has no
solution within the limits, or the target lies outside the reach shell,
:func:`toolkit.reach.reach_shell`), the nearest point found reported; or ``not_found``
(the iterations and restarts ran out: a solution may exist; the best point is reported).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..cache import ENGINES, CompiledFunction, CompileInfo, compile_function
from ..errors import InputError, SolverError
from ..fast import BufferedFunction, PerThread
from ..qp.backends import FALLBACK
from ..reach import reach_shell
from ..robot import Robot
from ..validation import as_count, as_positive, as_vector
from .escape import escape_motion
from .formulation import Formulation, Problem, StepSettings
from .limits import Constraint, LinearJointLimit, default_constraints
from .qp import (
    CONSTRAINT_TOL,
    RESIDUAL_TOL,
    PythonQP,
    chunk_function,
    in_graph_solver,
    iterations_function,
    measure_function,
    merit_expression,
    qp_data,
)
from .tasks import PoseTask, PositionTask, PostureTask, Task

ITERATIONS_PER_CALL = 6
MAX_NULL_ESCAPES = 2
MAX_ITERATIONS = 100_000
MAX_RESTARTS = 1_000
"""Bounds on the work one call may ask for."""
DEFAULT_RESTARTS = 50
"""Restarts from spread configurations after a stall, by default (the Puma's pose IK needs up
to about 10 in 300 random targets; they cost nothing when not needed)."""
STALL_RATIO = 0.9
"""A call of ITERATIONS_PER_CALL iterations that does not cut the error by 10 % is a stall."""
_SHAPE3 = (3,)
LEADING_CALLS = 2
"""Calls of ITERATIONS_PER_CALL iterations that the first compiled call runs in one (the
PHANTOM converges in 12 iterations at the median): see :func:`leading_function`."""
FREE_CALLS = 4
"""Calls of the unbounded first attempt (one leading call, stopped early by a stall)."""
CONVERGED, STALLED, FAILED, RUNNING = 0.0, 1.0, 2.0, 3.0
"""The ``state`` codes of :func:`leading_function`."""
TRUST = 1.0
"""Bound on each |Δq| of an iteration [rad or m]."""
LEVENBERG_MARQUARDT = 0.1
"""μ of the damping μ ‖e‖² (Yamashita–Fukushima); 0.1 and a trust region of 1 rad beat 1 and 0.5
on the Puma's pose IK (more first-attempt successes, fewer iterations) and keep the PHANTOM's
and RRPR's 100 % (benchmarks/bench_ik.py)."""


@dataclass
class IKResult:
    """Result of :func:`solve_ik`.

    Attributes:
        q: Joint values found, within the limits and the constraints (when converged).
        converged: every task error within its tolerance, every constraint held.
        iterations: QP iterations done.
        error: The first task's position error [m] (‖p(q) − p_target‖ for a position task).
        status: ``converged``; ``unreachable``, only with a proof (the closed form has no
            solution within the limits, or the target is outside the reach shell of
            :func:`toolkit.reach.reach_shell`); else ``not_found`` (a solution may exist: the
            iterations and restarts ran out).
        position: p(q) of the tool [m, world].
        active_limits: Names of the joints at a limit at the end.
        escapes: What was done to leave stalls, in order.
        nearest_point: Unless converged: the tool point found nearest to the target [m].
        closed_form: On request, the closed-form solution nearest to q (or None).
        projected_start: q0 was outside the limits and was projected onto them.
        restarts: Restarts from spread configurations tried.
        orientation_error: The first task's rotation error [rad] (orientation and pose
            tasks), else None.
        violation: The largest violation of a row constraint at q [rad or m].
        path: Every iterate, (k, dof): the start, then q after each compiled call, escape
            and restart, in order (for drawing the solver's real path); an unbounded attempt's
            iterates (outside the limits, maybe) come before the bounded ones from the same
            start, and its answer wrapped into the limits after them when it is taken.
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
    orientation_error: float | None = None
    violation: float = 0.0
    path: np.ndarray | None = None

    def __str__(self) -> str:
        rot = "" if self.orientation_error is None else f", {self.orientation_error:.3e} rad"
        lines = [
            f"{self.status}: q = {np.array2string(self.q, precision=6)} after {self.iterations} "
            f"iterations, error {self.error:.3e} m{rot}"
        ]
        if self.active_limits:
            lines.append(f"  at limits: {', '.join(self.active_limits)}")
        lines += [f"  {e}" for e in self.escapes]
        if self.violation > CONSTRAINT_TOL:
            lines.append(f"  a constraint is violated by {self.violation:.3e}")
        if self.nearest_point is not None:
            lines.append(
                f"  nearest reachable point found: {np.array2string(self.nearest_point, precision=6)}"
            )
        if self.closed_form is not None:
            lines.append(f"  nearest closed-form solution: {np.array2string(self.closed_form, precision=6)}")
        return "\n".join(lines)


def ik_settings(robot: Robot) -> StepSettings:
    """The full IK's settings: the Levenberg–Marquardt μ, the trust region, μ0 = 1e-9 L²."""
    L = robot.characteristic_length
    return StepSettings(
        damping=0.0,
        sigma_threshold=1e-300,
        regularization=1e-9 * L * L,
        levenberg_marquardt=LEVENBERG_MARQUARDT,
        trust=TRUST,
        displacement=True,
    )


class _Engine:
    """Compiled LM-QP iterations for one shape of problem and solver, built once and shared
    (``toolkit.cache.ENGINES``); per-thread buffers. The numbers come in at each call."""

    def __init__(
        self, problem: Problem, solver: str, compile: bool, leading_calls: int = LEADING_CALLS
    ) -> None:
        robot = problem.robot
        self.leading_calls = leading_calls
        """Calls of ITERATIONS_PER_CALL iterations in the leading call."""
        form = Formulation(problem)
        self.robot, self.form, self.solver, self.compile = robot, form, solver, compile
        self.parts = form.error_parts
        firsts = {kind: i for i, (k, kind) in reversed(list(enumerate(self.parts))) if k == 0}
        self.first_position: int | None = firsts.get("position")
        """Index, in the errors, of the first task's position error (None if it has none)."""
        self.first_rotation: int | None = firsts.get("rotation")
        self.rotates = any(kind == "rotation" for _, kind in self.parts)
        """A task has a rotation: :func:`solve_ik` makes the unbounded first attempts."""
        free_owners = problem.owners[: 2 + len(problem.tasks)]
        self.free_param_size = sum(int(o.parameter_values().size) for o in free_owners)
        """The size of the parameters of the same tasks without constraints (a prefix)."""
        self.limits = [c for c in problem.constraints if isinstance(c, LinearJointLimit)]
        tool_positions = all(isinstance(t, PositionTask) and t.frame == "tool" for t in form.tasks)
        moving = list(robot.moving_joints)  # the RRPR's θ4 does not move the tool: not in the QP
        variables = moving if tool_positions and len(moving) < form.n else None
        self.variables = variables
        """The joints the QP solves for (None: all), as the compiled iterations have them."""
        self.kind: str | None = None
        """The in-graph solver of the compiled iterations, or None for a Python-side one."""
        mode = None if compile else "off"
        if solver in ("auto", "casadi", "enumerate", "active_set", "qrqp"):
            self.kind = in_graph_solver(form, variables) if solver in ("auto", "casadi") else solver
            f = compile_function(self.iterations_function(), mode)
            lead = compile_function(self.leading_function(), mode)
            self.iterations_per_call = ITERATIONS_PER_CALL
            python_qp = None
        else:
            PythonQP(form.n, form.k, solver)  # fail now if the backend is missing
            f, lead = None, None
            self.iterations_per_call = 1
            python_qp = solver
        self._main = f
        evaluate = compile_function(measure_function(form), mode)
        position = compile_function(robot.casadi.position, mode)
        self._problem = problem  # the first problem of this shape: the unbounded attempt's shape
        self._workspaces = PerThread(lambda: _EngineWorkspace(f, lead, evaluate, position, python_qp, form))
        self.lower, self.upper = robot.lower.tolist(), robot.upper.tolist()
        """The joint limits as plain floats (for the per-call checks)."""
        self._near_limits = [x + 1e-9 for x in self.lower], [x - 1e-9 for x in self.upper]
        self.joint_names = list(robot.joint_names)
        self.n = robot.dof
        self.q_shape = (robot.dof,)
        self.no_target = not any(t.needs_target or isinstance(t, PostureTask) for t in form.tasks)
        """No task has a target to reach (solve_ik refuses such a set)."""
        self.lead_layout = at = lead_layout(self.n, len(self.parts), leading_calls)
        best = (at["best_q"], at["best_errors"], at["best_position"])
        self._lead_slices = (at["q_now"], at["errors"], at["position"], best, at["path"])
        self._tolerances: dict[tuple[float, float], tuple[float, ...]] = {}
        self._free: _Engine | None = None

    @property
    def compile_info(self) -> CompileInfo:
        """How the iterations are evaluated now: compiled C code, or interpreted (and why)."""
        if isinstance(self._main, CompiledFunction):
            return self._main.info
        return CompileInfo(False, f"Python-side QP ({self.solver})")

    def free(self) -> _Engine | None:
        """The same tasks without any constraint (the trust region only), for the unbounded
        first attempts; None for a Python-side solver (it has no leading call)."""
        if self.kind is None:
            return None
        if self._free is None:  # the same engine for every thread: keeping it is safe
            p = self._problem
            self._free = _engine(
                Problem(self.robot, p.tasks, [], p.settings), self.solver, self.compile, FREE_CALLS
            )
        return self._free

    def free_attempt(
        self,
        start: np.ndarray,
        targets: np.ndarray,
        tolerances: tuple,
        params: np.ndarray,
        max_iterations: int,
    ) -> tuple[int, np.ndarray, tuple | None]:
        """The unbounded first attempt from ``start``: (iterations spent, its path, and if it
        succeeded (merit, q, errors, violation) at its answer, wrapped into the joint limits when
        they are among the constraints, else None). Its parameters are the first
        ``free_param_size`` of ``params`` (the constraints' come last)."""
        free = self.free()
        free_params = params[: self.free_param_size]
        lead = None if free is None else free.lead(start, targets, tolerances, free_params, max_iterations)
        if lead is None:
            return 0, np.zeros((0, self.n)), None
        state, done, _, (_, q, _, _, _), _, path = lead
        iterations = done * free.iterations_per_call
        if state != CONVERGED:
            return iterations, path, None
        wrapped = self.robot.wrap_into_limits(q) if self.form.joint_limits else q
        if wrapped is None:
            return iterations, path, None
        errors, violation, value = self.measure(wrapped, targets, tolerances, params)
        return iterations, path, ((value, wrapped, errors, violation) if value <= 1 else None)

    def tolerances(self, tol: float, tol_rotation: float) -> tuple[float, ...]:
        """The tolerance of each entry of the errors (inf for parts without one), cached."""
        key = (tol, tol_rotation)
        found = self._tolerances.get(key)
        if found is None:
            found = tuple(
                {"position": tol, "rotation": tol_rotation}.get(kind, math.inf) for _, kind in self.parts
            )
            if len(self._tolerances) < 64:  # a few (tol, tol_rotation) pairs in use
                self._tolerances[key] = found
        return found

    def into_limits(self, q0: np.ndarray) -> tuple[np.ndarray, bool]:
        """(q0 projected onto the joint limits, whether it moved)."""
        values = q0.tolist()
        clipped = [min(max(x, lo), hi) for x, lo, hi in zip(values, self.lower, self.upper)]
        if clipped == values:
            return q0.copy(), False
        return np.array(clipped), True

    def at_limits(self, q: np.ndarray) -> list[str]:
        """Names of the joints within 1e-9 of a limit at q."""
        lows, highs = self._near_limits
        return [
            name for name, x, lo, hi in zip(self.joint_names, q.tolist(), lows, highs) if x <= lo or x >= hi
        ]

    def iterations_function(self):
        """The (uncompiled) CasADi function of ITERATIONS_PER_CALL iterations that ``run`` calls:
        q, targets, tolerances → q_next, errors, violation, residual, merit."""
        return iterations_function(self.form, self.kind, ITERATIONS_PER_CALL, self.variables, "ik_iterations")

    def leading_function(self):
        """The (uncompiled) CasADi function of the first ``leading_calls`` calls, see
        :func:`leading_function` (for batch forms of the same solve)."""
        return leading_function(self.form, self.kind, self.variables, self.leading_calls)

    def position(self, q: np.ndarray) -> np.ndarray:
        """p(q) of the tool [m], a view of this thread's buffer (overwritten by its next call)."""
        w = self._workspaces.get()
        w.p_in[:] = q
        w.position.evaluate()
        return w.p_out

    def measure(
        self, q: np.ndarray, targets: np.ndarray, tolerances: tuple, params: np.ndarray
    ) -> tuple[np.ndarray, float, float]:
        """(the tasks' error norms, the largest constraint violation, the merit) at q."""
        w = self._workspaces.get()
        w.set_tolerances(tolerances)
        w.set_params(params)
        e = w.evaluate
        e.flat_inputs[0][:] = q
        e.flat_inputs[1][:] = targets
        e.evaluate()
        errors, violation, merit = e.flat_outputs
        return errors.copy(), float(violation[0]), float(merit[0])

    def lead(
        self, q0: np.ndarray, targets: np.ndarray, tolerances: tuple, params: np.ndarray, max_iterations: int
    ):
        """The start of the loop in one compiled call (:func:`leading_function`), or None
        without a compiled function (or if it failed: then start over). Returns (state, calls
        done, projected, (merit, q, errors, violation, position) after them, the same of the
        best iterate, the path: the start and q after each call, (calls + 1, n))."""
        w = self._workspaces.get()
        f = w.lead
        if f is None:
            return None
        w.set_tolerances(tolerances)
        w.set_params(params)
        inputs, out = f.flat_inputs, f.flat_outputs
        inputs[0][:] = q0
        inputs[1][:] = targets
        inputs[3][0] = max_iterations
        out = out[0]
        out[0] = np.nan  # not written if the compiled function fails
        f.evaluate()
        state, done, projected, violation, merit, best_violation, best_merit = out[:7].tolist()
        if not state == state:  # NaN
            return None
        out = out.copy()  # the parts below are views of this new array (none overlap)
        q_at, errors_at, position_at, best_at, path_at = self._lead_slices
        now = (merit, out[q_at], out[errors_at], violation, out[position_at])
        if state == CONVERGED:  # the loop stopped at its first merit ≤ 1: the best is the last
            best = now
        else:
            best_q, best_errors, best_position = (out[s] for s in best_at)
            best = (best_merit, best_q, best_errors, best_violation, best_position)
        done = int(done)
        path = out[path_at.start : path_at.start + (done + 1) * self.n].reshape(-1, self.n)
        return state, done, projected > 0, now, best, path

    def run(
        self, q: np.ndarray, targets: np.ndarray, tolerances: tuple, params: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        """One call from q: (q after it, the errors there, the violation there, the merit there)."""
        w = self._workspaces.get()
        w.set_params(params)
        if w.f is not None:
            w.set_tolerances(tolerances)
            f = w.f
            f.flat_inputs[0][:] = q
            f.flat_inputs[1][:] = targets
            f.flat_outputs[3][0] = np.nan  # not written if the compiled function fails
            f.evaluate()
            q_next, errors, violation, residual, merit = f.flat_outputs
            if residual[0] <= RESIDUAL_TOL:
                return q_next.copy(), errors.copy(), float(violation[0]), float(merit[0])
            # the compiled solve failed its check (the enumeration finds the QP infeasible from
            # outside a row; qrqp did not converge): as many iterations by DAQP instead
        for _ in range(self.iterations_per_call):
            data = w.data
            data.flat_inputs[0][:] = q
            data.flat_inputs[1][:] = targets
            data.flat_inputs[2][0] = 1.0
            data.flat_inputs[5][:] = params
            data.evaluate()
            H, g, A, lA, uA, lb, ub = data.outputs[:7]
            try:
                delta, _ = w.python_qp().solve(
                    H, g.ravel(), A, lA.ravel(), uA.ravel(), lb.ravel(), ub.ravel()
                )
            except SolverError:  # the backend's failure: no progress from it
                break
            q = np.clip(q + delta, self.robot.lower, self.robot.upper)
            for c in self.limits:  # exactly within the rows, as Formulation.finish
                q = np.clip(c.pull_inside_values(q), self.robot.lower, self.robot.upper)
        return (q, *self.measure(q, targets, tolerances, params))


def leading_function(
    form: Formulation, solver: str, variables: list[int] | None, calls: int, name: str = "ik_leading"
):
    """q0, targets, tolerances, max_iterations → the start of :func:`solve_ik`'s loop in one
    compiled call: q0 projected onto the joint limits, then up to ``calls`` calls of
    ITERATIONS_PER_CALL iterations, with the loop's own tests (merit, stall, budget, the
    solves' KKT check).

    ``info`` holds, in order:

    - ``state``: CONVERGED (at the start or after a call), STALLED (a call that did not cut the
      merit by STALL_RATIO), FAILED (a call whose solve failed its check: not taken, the loop
      redoes it with its fallback) or RUNNING (the calls ran out, or the budget);
    - ``done``: the calls taken; ``projected``: 1 if q0 was outside the limits;
    - the violation and the merit after the calls, then those of the iterate of least merit.

    Then, in the same output (:func:`lead_layout`): ``q_now``, ``errors`` and ``position`` (of
    the tool) after the calls taken; ``best_q``, ``best_errors`` and ``best_position`` of the
    iterate of least merit; ``path``: the start and q after each call.

    The calls after an event repeat the last q and are not taken (straight-line code has no
    early exit): the answers are those of the same calls made one by one.
    """
    chunk = chunk_function(form, solver, ITERATIONS_PER_CALL, variables, f"{name}_chunk")
    n, m = form.n, len(form.error_parts)
    # the loop's state as one SX vector: [state, done, active, merit, violation, best merit,
    # best violation, q (n), errors (m), best q (n), best errors (m)]; its updates are SX
    # functions (straight-line scalar code), the chunks of iterations calls between them
    raw, targets = ca.SX.sym("q", n), ca.SX.sym("targets", form.target_size)
    tolerances, params = ca.SX.sym("tolerances", m), ca.SX.sym("params", form.param_size)
    lower, upper = form.symbols(params)[0]["lower"], form.symbols(params)[0]["upper"]

    def measure(q):
        errors, violation = form.error_expressions(q, targets, params), form.violation_expression(q, params)
        return errors, violation, merit_expression(errors, violation, tolerances)

    q = ca.fmin(ca.fmax(raw, lower), upper)
    errors, violation, value = measure(q)
    active = value > 1
    state = ca.if_else(active, RUNNING, CONVERGED)
    s0 = ca.vertcat(state, 0, active, value, violation, value, violation, q, errors, q, errors)
    projected = ca.sum1(ca.fabs(q - raw)) > 0
    start = ca.Function(f"{name}_start", [raw, targets, tolerances, params], [s0, q, projected])

    s = ca.SX.sym("s", 7 + 2 * (n + m))
    qk, worst, allowed = ca.SX.sym("qk", n), ca.SX.sym("worst"), ca.SX.sym("allowed")
    state, done, active, value, violation, best_merit, best_violation = (s[i] for i in range(7))
    q, errors = s[7 : 7 + n], s[7 + n : 7 + n + m]
    best_q, best_errors = s[7 + n + m : 7 + 2 * n + m], s[7 + 2 * n + m :]
    e_k, v_k, m_k = measure(qk)
    run = ca.logic_and(active, allowed)
    solved = worst <= RESIDUAL_TOL  # false for NaN too
    taken = ca.logic_and(run, solved)
    better = ca.logic_and(taken, m_k < best_merit)
    progress = m_k < STALL_RATIO * value
    new_state = ca.if_else(ca.logic_and(run, ca.logic_not(solved)), FAILED, state)
    new_state = ca.if_else(ca.logic_and(taken, m_k <= 1), CONVERGED, new_state)
    stalled = ca.logic_and(taken, ca.logic_and(m_k > 1, ca.logic_not(progress)))
    new_state = ca.if_else(stalled, STALLED, new_state)
    q_new = ca.if_else(taken, qk, q)
    s_new = ca.vertcat(
        new_state,
        done + taken,
        ca.logic_and(taken, ca.logic_and(m_k > 1, progress)),
        ca.if_else(taken, m_k, value),
        ca.if_else(taken, v_k, violation),
        ca.if_else(better, m_k, best_merit),
        ca.if_else(better, v_k, best_violation),
        q_new,
        ca.if_else(taken, e_k, errors),
        ca.if_else(better, qk, best_q),
        ca.if_else(better, e_k, best_errors),
    )
    update = ca.Function(
        f"{name}_update", [s, qk, worst, allowed, targets, tolerances, params], [s_new, q_new]
    )
    position = form.robot.casadi.position
    projected = ca.SX.sym("projected")
    info = ca.vertcat(state, done, projected, violation, value, best_violation, best_merit)
    parts = [info, q, errors, position(q), best_q, best_errors, position(best_q)]
    finish = ca.Function(f"{name}_finish", [s, projected], [ca.vertcat(*parts)])

    raw, targets = ca.MX.sym("q", n), ca.MX.sym("targets", form.target_size)
    tolerances, budget = ca.MX.sym("tolerances", m), ca.MX.sym("max_iterations")
    params = ca.MX.sym("params", form.param_size)
    state, q, projected = start(raw, targets, tolerances, params)
    path = [q]
    for k in range(calls):
        qk, worst = chunk(q, targets, params)
        state, q = update(state, qk, worst, ITERATIONS_PER_CALL * k < budget, targets, tolerances, params)
        path.append(q)
    return ca.Function(
        name,
        [raw, targets, tolerances, budget, params],
        [ca.vertcat(finish(state, projected), *path)],
        ["q", "targets", "tolerances", "max_iterations", "params"],
        ["out"],
    )


def lead_layout(n: int, m: int, calls: int) -> dict[str, slice]:
    """Where each part of :func:`leading_function`'s one output lies (n joints, m errors)."""
    sizes = {
        "info": 7,
        "q_now": n,
        "errors": m,
        "position": 3,
        "best_q": n,
        "best_errors": m,
        "best_position": 3,
        "path": n * (calls + 1),
    }
    ends = np.cumsum(list(sizes.values()))
    return {k: slice(int(e - size), int(e)) for (k, size), e in zip(sizes.items(), ends)}


class _EngineWorkspace:
    """One thread's buffers of an :class:`_Engine`."""

    def __init__(self, f, lead, evaluate, position, solver: str | None, form: Formulation) -> None:
        self.f = None if f is None else BufferedFunction(f)
        self.lead = None if lead is None else BufferedFunction(lead)
        self.evaluate = BufferedFunction(evaluate)
        self.tolerances: tuple | None = None
        self.params: np.ndarray | None = None
        self.position = BufferedFunction(position)
        self.p_in, self.p_out = self.position.flat_inputs[0], self.position.flat_outputs[0]
        self.form, self.solver = form, solver or FALLBACK
        self.qp = None if solver is None else PythonQP(form.n, form.k, solver)
        self._data: BufferedFunction | None = None

    def set_params(self, params: np.ndarray) -> None:
        """Write the problem's numbers into the functions' inputs (when they are another array:
        :meth:`Problem.values` gives one array per change)."""
        if params is not self.params:
            for f, k in ((self.f, 3), (self.lead, 4), (self.evaluate, 3)):
                if f is not None:
                    f.flat_inputs[k][:] = params
            self.params = params

    def set_tolerances(self, tolerances: tuple) -> None:
        """Write the tolerances into the functions' inputs (when they changed)."""
        if tolerances is not self.tolerances:
            for f in (self.f, self.lead, self.evaluate):
                if f is not None:
                    f.flat_inputs[2][:] = tolerances
            self.tolerances = tolerances

    @property
    def data(self) -> BufferedFunction:
        """The QP-data function's buffers (made on first use)."""
        if self._data is None:
            self._data = BufferedFunction(qp_data(self.form))
        return self._data

    def python_qp(self) -> PythonQP:
        """The Python-side QP: the configured backend, or DAQP as the compiled one's fallback."""
        if self.qp is None:
            self.qp = PythonQP(self.form.n, self.form.k, self.solver)
        return self.qp


def _vec(v: np.ndarray) -> str:
    """A short print of a vector, round-off (|x| < 1e-12 of its largest entry) as 0."""
    big = float(np.abs(v).max()) if len(v) else 0.0
    return "[" + ", ".join(f"{0.0 if abs(x) < 1e-12 * big else x:.4g}" for x in v) + "]"


def _engine(problem: Problem, solver: str, compile: bool, leading_calls: int = LEADING_CALLS) -> _Engine:
    """The engine of ``problem``'s shape, built once (the engine cache is bounded)."""
    key = ("ik_engine", problem.shape_key(), solver, compile, leading_calls)
    return ENGINES.get(key, lambda: _Engine(problem, solver, compile, leading_calls))


def _spread_starts(robot: Robot, count: int, constraints) -> list[np.ndarray]:
    """Deterministic starts spread over the limits, inside the constraints where a few draws
    find such points (uniform draws of a fixed seed), cached."""

    def draw() -> tuple[np.ndarray, ...]:
        rng = np.random.default_rng(12345)
        starts = []
        for q in rng.uniform(robot.lower, robot.upper, size=(20 * count + 20, robot.dof)):
            if len(starts) == count:
                break
            if all(c.violation(robot, q) <= 0 for c in constraints):
                starts.append(q)
        fill = rng.uniform(robot.lower, robot.upper, size=(count - len(starts), robot.dof))
        return tuple(starts) + tuple(fill)

    key = ("ik_starts", count, tuple((c.shape_key(), c.parameter_values().tobytes()) for c in constraints))
    return list(robot.memo.get(key, draw))


def _default_kind(target) -> tuple[str, np.ndarray | None]:
    """("position", the point) for a 3-vector target, ("pose", None) for a 4 × 4 transform."""
    if type(target) is np.ndarray:
        shape = target.shape
    elif isinstance(target, str):
        raise InputError(f"expected a point or a 4 × 4 transform, got {target!r}", field="target")
    else:
        shape = np.shape(target)
    if shape == (4, 4):
        return "pose", None
    return "position", as_vector(target, 3, "target")


def _task_list(tasks) -> list[Task]:
    """``tasks`` as a list of Task objects, or an InputError."""
    if isinstance(tasks, (str, bytes)) or not isinstance(tasks, Sequence):
        raise InputError(
            f"expected a list of tasks (PositionTask, PoseTask, …), got {tasks!r}", field="tasks"
        )
    for task in tasks:
        if not isinstance(task, Task):
            raise InputError(f"not a task: {task!r} (use PositionTask, PoseTask, …)", field="tasks")
    return list(tasks)


def _default_problem(robot: Robot, kind: str) -> Problem:
    """The problem of a point or pose target without tasks or constraints given: the tool's
    position or pose task, the robot's default constraints and the full IK's settings (the same
    objects each call: their numbers are read once)."""
    task = PoseTask("tool") if kind == "pose" else PositionTask("tool")
    return robot.memo.get(
        ("ik_default_problem", kind),
        lambda: Problem(robot, [task], default_constraints(robot), ik_settings(robot)),
    )


def solve_ik(
    robot: Robot,
    target,
    q0=None,
    tol: float = 1e-9,
    max_iterations: int = 300,
    solver: str = "auto",
    use_closed_form: bool = True,
    restarts: int = DEFAULT_RESTARTS,
    nearest_closed_form: bool = False,
    compile: bool = True,
    tasks: Sequence[Task] | None = None,
    constraints: Sequence[Constraint] | None = None,
    tol_rotation: float = 1e-8,
) -> IKResult:
    """Joint values within the limits and constraints that reach ``p``.

    Args:
        robot: The arm.
        target: A tool point [m, world] (a position task), a 4 × 4 world ← tool
            transform (a pose task), or with ``tasks``: the first task's target, or one per
            task (None for tasks without one).
        q0: Start (default: the middle of the limits); projected onto the limits if outside.
        tol: Position tolerance [m].
        max_iterations: Budget of QP iterations, all restarts included.
        solver: ``"auto"`` (compiled; the exact enumeration for QPs of ≤ 4 joints, the
            active-set passes for larger box-only ones, else CasADi's qrqp), ``"enumerate"``,
            ``"active_set"``, ``"qrqp"``, ``"proxqp"`` or a qpsolvers name (one Python-side QP per
            iteration; ProxSuite's tolerance limits the final position error to about 1e-8 m,
            so use ``tol`` ≥ 1e-7 with it).
        use_closed_form: Allow the closed-form restart (arms with a closed form).
        restarts: Restarts from spread configurations after a stall.
        nearest_closed_form: Also report the closed-form solution nearest to the result.
        compile: Compile the iterations to C when a compiler exists.
        tasks: The tasks (default: from ``p``).
        constraints: The constraints (default: the joint limits and the robot file's
            ``joint_constraints``).
        tol_rotation: Rotation tolerance [rad] of orientation and pose tasks.

    Returns:
        An :class:`IKResult`.

    Thread-safe: calls from several threads on one robot share its compiled engine (built
    once per set of tasks and constraints) and each evaluate through their own buffers.

    Raises:
        InputError: for a bad target, start or option (``restarts`` and ``max_iterations``
            are bounded by ``MAX_RESTARTS`` and ``MAX_ITERATIONS``).
    """
    if (
        tasks is None
        and type(target) is np.ndarray
        and target.shape == _SHAPE3
        and target.dtype == np.float64
        and math.isfinite(sum(target.tolist()))
    ):
        kind, tool_target = "position", target  # the hot path: a finite point as it is
    else:
        kind, tool_target = _default_kind(target) if tasks is None else ("tasks", None)
    if not (type(tol) is float and 0 < tol < math.inf):
        tol = as_positive(tol, "tol")
    if not (type(tol_rotation) is float and 0 < tol_rotation < math.inf):
        tol_rotation = as_positive(tol_rotation, "tol_rotation")
    if not (type(max_iterations) is int and 1 <= max_iterations <= MAX_ITERATIONS):
        max_iterations = as_count(max_iterations, "max_iterations", minimum=1, maximum=MAX_ITERATIONS)
    if not (type(restarts) is int and 0 <= restarts <= MAX_RESTARTS):
        restarts = as_count(restarts, "restarts", maximum=MAX_RESTARTS)
    if tasks is None and constraints is None:  # the default tasks and constraints: made once
        problem = _default_problem(robot, kind)
        engine = robot.memo.get(
            ("ik_default_engine", kind, solver, compile), lambda: _engine(problem, solver, compile)
        )
    else:
        default = _default_problem(robot, "pose" if kind == "pose" else "position")
        task_list = default.tasks if tasks is None else _task_list(tasks)
        constraint_list = default_constraints(robot) if constraints is None else list(constraints)
        problem = Problem(robot, task_list, constraint_list, default.settings)
        engine = _engine(problem, solver, compile)
    constraint_list = problem.constraints
    params = problem.values()
    if tool_target is not None and tasks is None:
        targets = tool_target  # the position task's target is the point itself
    else:
        if engine.no_target:
            raise InputError("no task has a target", field="tasks")
        targets = np.empty(problem.target_size)
        problem.write_targets(target, targets)
    tolerance_list = engine.tolerances(tol, tol_rotation)

    if type(q0) is np.ndarray and q0.shape == engine.q_shape and q0.dtype == np.float64:
        start = q0 if math.isfinite(sum(q0.tolist())) else as_vector(q0, engine.n, "q0")
    else:
        start = (robot.lower + robot.upper) / 2 if q0 is None else as_vector(q0, engine.n, "q0")
    escapes: list[str] = []
    iterations, null_escapes, restarts_tried = 0, 0, 0
    position = None  # of the tool at q, when known
    path: list[np.ndarray] = []  # q after each step past the leading calls
    free_first = engine.rotates
    free_answer = None
    if free_first:  # the unbounded attempt (its iterations counted)
        iterations, free_path, free_answer = engine.free_attempt(
            start, targets, tolerance_list, params, max_iterations
        )
    if free_answer is not None:  # its answer, wrapped into the limits, holds everything: done
        value, q, errors, violation = free_answer
        best, stalled = (value, q, errors, violation, None), False
        projected = engine.into_limits(start)[1]
        leading_path = np.vstack([free_path, q])
    else:
        lead = engine.lead(start, targets, tolerance_list, params, max_iterations - iterations)
        if lead is None:
            q, projected = engine.into_limits(start)
            errors, violation, value = engine.measure(q, targets, tolerance_list, params)
            leading_path = q.reshape(1, -1).copy()
            best = (value, q, errors, violation, None)
            stalled = False
        else:  # the start and the first calls, compiled in one: go on from where they stopped
            state, done, projected, (value, q, errors, violation, position), best, leading_path = lead
            iterations += done * engine.iterations_per_call
            stalled = state == STALLED
        if free_first and len(free_path):
            leading_path = np.vstack([free_path, leading_path])
    pending: list[np.ndarray] | None = None
    tried_closed_form = unreachable_by_closed_form = False
    escape_ok = tool_target is not None
    while stalled or (value > 1 and iterations < max_iterations):
        if stalled:  # the leading calls ended on a stall
            stalled = False
        else:
            q_new, errors, violation, new_value = engine.run(
                q, targets, tolerance_list, params
            )  # fresh arrays
            iterations += engine.iterations_per_call
            if new_value < best[0]:
                best = (new_value, q_new, errors, violation, None)
            progress = new_value < STALL_RATIO * value
            q, value, position = q_new, new_value, None
            path.append(q)
            if value <= 1 or progress:
                continue
        # stalled: escape
        found = None
        if escape_ok and null_escapes < MAX_NULL_ESCAPES:
            found = escape_motion(robot, q, tool_target)
        if found is not None:
            null_escapes += 1
            direction, needed = found
            q = np.clip(q + needed * direction, robot.lower, robot.upper)
            escapes.append(
                f"singular stall at iteration {iterations}: moved {needed:.4g} along the null "
                f"motion {_vec(direction)}"
            )
            errors, violation, value = engine.measure(q, targets, tolerance_list, params)
            position = None
            path.append(q)
            continue
        if escape_ok and use_closed_form and robot.closed_form is not None and not tried_closed_form:
            tried_closed_form = True
            restart = closed_form_restart(robot, tool_target, start, constraint_list)
            if restart is None:  # unreachable: go on only to find the nearest point
                unreachable_by_closed_form = True
                escapes.append(
                    "closed form: no solution within the joint limits; looking for the "
                    "nearest reachable point"
                )
                continue
            q = restart
            escapes.append(
                f"stall at iteration {iterations}: restarted from the closed-form solution {_vec(q)}"
            )
            errors, violation, value = engine.measure(q, targets, tolerance_list, params)
            position = None
            path.append(q)
            continue
        if pending is None:
            pending = _spread_starts(robot, restarts, constraint_list)
        if not pending:
            break
        q = pending.pop(0).copy()
        restarts_tried += 1
        escapes.append(f"stall at iteration {iterations}: restart from {_vec(q)}")
        if free_first:  # the unbounded attempt from this start too
            spent, free_path, free_answer = engine.free_attempt(
                q, targets, tolerance_list, params, max_iterations - iterations
            )
            iterations += spent
            path.extend(free_path)
            if free_answer is not None:
                value, q, errors, violation = free_answer
                position = None
                path.append(q)
                continue
        errors, violation, value = engine.measure(q, targets, tolerance_list, params)
        position = None
        path.append(q)
    best_value, q, errors, violation, position = (
        best if best[0] < value else (value, q, errors, violation, position)
    )
    converged = best_value <= 1
    if converged:
        status = "converged"
    elif unreachable_by_closed_form:
        status = "unreachable"
    else:
        status = "not_found"
        first = problem.tasks[0]
        if isinstance(first, (PositionTask, PoseTask)) and first.frame == "tool":
            point = targets[9:12] if isinstance(first, PoseTask) else targets[:3]
            if reach_shell(robot).excludes(point, margin=tol):
                status = "unreachable"
    # q is the solver's own array (the path is copied into its own, below)
    if position is None:
        position = engine.position(q).copy()
    error_list = errors.tolist()
    first_position_error = error_list[engine.first_position] if engine.first_position is not None else None
    first_rotation_error = error_list[engine.first_rotation] if engine.first_rotation is not None else None
    error = first_position_error if first_position_error is not None else error_list[0]
    if not math.isfinite(error):
        raise InputError("IK produced a non-finite result", field="target")
    result = IKResult(
        q=q,
        converged=converged,
        iterations=iterations,
        error=error,
        status=status,
        position=position,
        active_limits=engine.at_limits(q),
        escapes=escapes,
        nearest_point=None if converged else position,
        projected_start=projected,
        restarts=restarts_tried,
        orientation_error=first_rotation_error,
        violation=float(violation),
        path=np.vstack([leading_path, *path]) if path else leading_path,
    )
    if nearest_closed_form and robot.closed_form is not None and tool_target is not None:
        solutions = robot.ik(tool_target, q_hint=q)
        if solutions:
            result.closed_form = min(solutions, key=lambda s: float(np.linalg.norm(s - q)))
    return result


def closed_form_restart(
    robot: Robot, target: np.ndarray, start: np.ndarray, constraints
) -> np.ndarray | None:
    """The closed-form solution for the tool point ``target`` that holds every constraint and
    lies nearest to ``start`` (where :func:`solve_ik` restarts after a stall), or None."""
    solutions = [s for s in robot.ik(target, q_hint=start) if _holds(robot, s, constraints)]
    if not solutions:
        return None
    reference = start.tolist()
    return min(solutions, key=lambda s: math.dist(s.tolist(), reference))


def _holds(robot: Robot, q: np.ndarray, constraints) -> bool:
    return all(c.violation(robot, q) <= CONSTRAINT_TOL for c in constraints)


__all__ = ["IKResult", "solve_ik"]
