"""The compiled iterations of the full IK for one shape of problem, and their calls.

Each iteration solves the Levenberg–Marquardt QP of :mod:`toolkit.ik.formulation` in its
displacement form: for the tasks' errors e_t and Jacobians J_t,

    min_Δ Σ_t w_t ‖J_t Δ − e_t‖² + (μ ‖e‖² + μ0) ‖Δ‖²
    s.t.  q_lower ≤ q + Δ ≤ q_upper,  |Δ| ≤ trust,  the constraints' rows

(the μ‖e‖² damping of Yamashita–Fukushima keeps quadratic convergence and vanishes at the
solution, so singular solutions on the boundary are reached too). ITERATIONS_PER_CALL
iterations run inside one compiled CasADi call (:meth:`IKEngine.run`); the first call also
projects the start onto the limits and runs the loop's first ``leading_calls`` calls with its
own tests (:meth:`IKEngine.lead`, :func:`leading_function`). An :class:`IKEngine` is built once
per shape of :class:`toolkit.ik.formulation.Problem` (``toolkit.cache.ENGINES``); every call
takes the problem's numbers (``params``), the targets and the tolerances.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import casadi as ca
import numpy as np

from ...cache import ENGINES, CompiledFunction, CompileInfo, compile_function
from ...errors import SolverError
from ...fast import BufferedFunction, PerThread
from ...qp.solvers import FALLBACK, IN_GRAPH, is_auto
from ...robot import Robot
from ..formulation import Formulation, Problem, StepSettings
from ..limits import LinearJointLimit, default_constraints
from ..qp import (
    RESIDUAL_TOL,
    PythonQP,
    chunk_function,
    in_graph_solver,
    iterations_function,
    merit_expression,
    qp_data,
)
from ..qp import measure_function as _measure_function
from ..tasks import PoseTask, PositionTask, PostureTask

ITERATIONS_PER_CALL = 6
"""Iterations in one compiled call."""
STALL_RATIO = 0.9
"""A call of ITERATIONS_PER_CALL iterations that does not cut the merit by 10 % is a stall."""
LEADING_CALLS = 2
"""Calls of ITERATIONS_PER_CALL iterations that the first compiled call runs in one (the
PHANTOM converges in 12 iterations at the median): see :func:`leading_function`."""
FREE_CALLS = 4
"""Calls of the unbounded first attempt (one leading call, stopped early by a stall)."""
TRUST = 1.0
"""Bound on each |Δq| of an iteration [rad or m]."""
LEVENBERG_MARQUARDT = 0.1
"""μ of the damping μ ‖e‖² (Yamashita–Fukushima); 0.1 and a trust region of 1 rad beat 1 and 0.5
on the Puma's pose IK (more first-attempt successes, fewer iterations) and keep the PHANTOM's
and RRPR's 100 % (benchmarks/bench_ik.py)."""


class CallState(IntEnum):
    """How a leading call ended (its ``info[0]``, compared with floats)."""

    CONVERGED = 0
    """Every tolerance held, at the start or after a call."""
    STALLED = 1
    """A call did not cut the merit by STALL_RATIO."""
    FAILED = 2
    """A call's solve failed its check: not taken (the loop redoes it with its fallback)."""
    RUNNING = 3
    """The calls, or the budget, ran out."""


@dataclass
class Iterate:
    """A point of the search: its merit (≤ 1: every tolerance and constraint holds), q, the
    tasks' error norms, the largest constraint violation and the tool point (None until known)."""

    merit: float
    q: np.ndarray
    errors: np.ndarray
    violation: float
    position: np.ndarray | None = None


@dataclass
class Lead:
    """What a leading call did: how it ended, the calls taken, whether the start was projected
    onto the limits, the last and the best iterate, and the path (the start, then q after each
    call taken)."""

    state: CallState
    calls: int
    projected: bool
    now: Iterate
    best: Iterate
    path: np.ndarray


@dataclass
class FreeAttempt:
    """The unbounded first attempt: the iterations it spent, its path, and its answer wrapped into
    the limits when every tolerance and constraint holds there (else None)."""

    iterations: int
    path: np.ndarray
    answer: Iterate | None


LEAD_INFO = ("state", "calls", "projected", "violation", "merit", "best_violation", "best_merit")
"""The entries of a leading call's ``info`` part (:class:`LeadLayout`), in order."""
INFO = {name: k for k, name in enumerate(LEAD_INFO)}
"""Column of each :data:`LEAD_INFO` entry."""


@dataclass(frozen=True)
class LeadLayout:
    """Where each part of :func:`leading_function`'s one output lies (n joints, m errors)."""

    info: slice
    q_now: slice
    errors: slice
    position: slice
    best_q: slice
    best_errors: slice
    best_position: slice
    path: slice

    @classmethod
    def of(cls, n: int, m: int, calls: int) -> LeadLayout:
        sizes = [7, n, m, 3, n, m, 3, n * (calls + 1)]
        ends = np.cumsum(sizes)
        return cls(*(slice(int(e - size), int(e)) for size, e in zip(sizes, ends)))


def ik_settings(robot: Robot, trust: float = TRUST) -> StepSettings:
    """The full IK's settings: the Levenberg–Marquardt μ, the trust region ``trust``, μ0 = 1e-9 L²."""
    L = robot.characteristic_length
    return StepSettings(
        damping=0.0,
        sigma_threshold=1e-300,
        regularization=1e-9 * L * L,
        levenberg_marquardt=LEVENBERG_MARQUARDT,
        trust=trust,
        displacement=True,
    )


def default_problem(robot: Robot, kind: str) -> Problem:
    """The problem of a point (``kind="position"``) or pose target given without tasks or
    constraints: the tool's task, the robot's default constraints and the full IK's settings (the
    same objects each call: their numbers are read once)."""

    def make() -> Problem:
        task = PoseTask("tool") if kind == "pose" else PositionTask("tool")
        return Problem(robot, [task], default_constraints(robot), ik_settings(robot))

    return robot.memo.get(("ik_default_problem", kind), make)


def engine_for(problem: Problem, solver: str, compiled: bool, leading_calls: int = LEADING_CALLS) -> IKEngine:
    """The :class:`IKEngine` of ``problem``'s robot and shape (the engine cache is bounded); its
    compiled functions are those of every robot of the same structure (:func:`compiled_for`)."""
    key = ("ik_engine", problem.robot.identity, problem.shape_key(), solver, compiled, leading_calls)
    return ENGINES.get(key, lambda: IKEngine(problem, solver, compiled, leading_calls))


def _variables(problem: Problem, form: Formulation) -> list[int] | None:
    """The joints the QP solves for: all but those that cannot move the tool (the RRPR's θ4)
    when every task is the tool's position; None for all."""
    tool_positions = all(isinstance(t, PositionTask) and t.frame == "tool" for t in problem.tasks)
    moving = list(problem.robot.moving_joints)
    return moving if tool_positions and len(moving) < form.n else None


@dataclass(frozen=True)
class Compiled:
    """The compiled functions of one shape of problem and solver, shared by every robot of the
    same structure (their numbers are inputs): the formulation, the in-graph solver's name (None
    for a Python-side one), the joints solved for, and the functions (``main``: the iterations,
    ``lead``: the leading calls, ``measure``: errors, violation and merit; ``position``: the tool
    point of (q, r))."""

    form: Formulation
    kind: str | None
    variables: list[int] | None
    main: CompiledFunction | None
    lead: CompiledFunction | None
    measure: CompiledFunction
    position: CompiledFunction

    @classmethod
    def build(cls, problem: Problem, solver: str, mode: str | None, leading_calls: int) -> Compiled:
        form = Formulation(problem)
        variables = _variables(problem, form)
        kind, main, lead = None, None, None
        if solver in IN_GRAPH:
            kind = in_graph_solver(form, variables) if is_auto(solver) else solver
            iterations = iterations_function(form, kind, ITERATIONS_PER_CALL, variables, "ik_iterations")
            main = compile_function(iterations, mode)
            lead = compile_function(leading_function(form, kind, variables, leading_calls), mode)
        else:
            PythonQP(form.n, form.k, solver)  # fail now if the backend is missing
        measure = compile_function(_measure_function(form), mode)
        position = compile_function(problem.robot.parametric.model.position, mode)
        return cls(form, kind, variables, main, lead, measure, position)


def compiled_for(
    problem: Problem, solver: str, compiled: bool, leading_calls: int = LEADING_CALLS
) -> Compiled:
    """The :class:`Compiled` functions of ``problem``'s shape, built once (bounded cache)."""
    key = ("ik_compiled", problem.shape_key(), solver, compiled, leading_calls)
    mode = None if compiled else "off"
    return ENGINES.get(key, lambda: Compiled.build(problem, solver, mode, leading_calls))


class IKEngine:
    """The full IK's compiled iterations for one robot and shape of problem and solver, shared by
    threads (each calls through its own buffers). The numbers, targets and tolerances come in
    at each call; the compiled functions are shared with the robots of the same structure."""

    def __init__(
        self, problem: Problem, solver: str, compiled: bool, leading_calls: int = LEADING_CALLS
    ) -> None:
        robot = self.robot = problem.robot
        self.compiled = c = compiled_for(problem, solver, compiled, leading_calls)
        self.form, self.kind, self.variables = c.form, c.kind, c.variables
        self.solver, self.compile_to_c, self.leading_calls = solver, compiled, leading_calls
        self.parts = self.form.error_parts
        firsts = {kind: i for i, (k, kind) in reversed(list(enumerate(self.parts))) if k == 0}
        self.first_position: int | None = firsts.get("position")
        """Index, in the errors, of the first task's position error (None if it has none)."""
        self.first_rotation: int | None = firsts.get("rotation")
        self.rotates = any(kind == "rotation" for _, kind in self.parts)
        """A task has a rotation: :func:`toolkit.solve_ik` makes the unbounded first attempts."""
        self.free_param_size = sum(
            int(o.parameter_values().size) for o in problem.owners[: 2 + len(problem.tasks)]
        )
        """The size of the same tasks' parameters without the constraints' (a prefix)."""
        self.limits = [c for c in problem.constraints if isinstance(c, LinearJointLimit)]
        self.iterations_per_call = ITERATIONS_PER_CALL if self.kind is not None else 1
        self._main = c.main
        geometry = robot.parametric.values
        self._workspaces = PerThread(lambda: _EngineWorkspace(c, geometry, solver))
        self.n, self.q_shape = robot.dof, (robot.dof,)
        self.joint_names = list(robot.joint_names)
        self.lower, self.upper = robot.lower.tolist(), robot.upper.tolist()
        self._near_limits = [x + 1e-9 for x in self.lower], [x - 1e-9 for x in self.upper]
        self.no_target = not any(t.needs_target or isinstance(t, PostureTask) for t in problem.tasks)
        """No task has a target to reach (solve_ik refuses such a set)."""
        self.layout = LeadLayout.of(self.n, len(self.parts), leading_calls)
        self._tolerances: dict[tuple[float, float], tuple[float, ...]] = {}
        self._free: IKEngine | None = None
        self._problem = problem  # the first problem of this shape: the unbounded attempt's shape

    @property
    def compile_info(self) -> CompileInfo:
        """How the iterations are evaluated now: compiled C code, or interpreted (and why)."""
        if isinstance(self._main, CompiledFunction):
            return self._main.info
        return CompileInfo(False, f"Python-side QP ({self.solver})")

    def iterations_function(self) -> ca.Function:
        """The (uncompiled) CasADi function of ITERATIONS_PER_CALL iterations that :meth:`run`
        calls: q, targets, tolerances, params → q_next, errors, violation, residual, merit."""
        assert self.kind is not None, "a Python-side solver has no iterations function"
        return iterations_function(self.form, self.kind, ITERATIONS_PER_CALL, self.variables, "ik_iterations")

    def leading_function(self) -> ca.Function:
        """The (uncompiled) CasADi function of the first ``leading_calls`` calls, see
        :func:`leading_function` (for batch forms of the same solve)."""
        assert self.kind is not None, "a Python-side solver has no leading function"
        return leading_function(self.form, self.kind, self.variables, self.leading_calls)

    def measure_function(self) -> ca.Function:
        """q, targets, tolerances, params → errors, violation, merit (for batch forms)."""
        return _measure_function(self.form)

    def free(self) -> IKEngine | None:
        """The same tasks without any constraint (the trust region only), for the unbounded
        first attempts; None for a Python-side solver (it has no leading call)."""
        if self.kind is None:
            return None
        if self._free is None:  # the same engine for every thread: keeping it is safe
            p = self._problem
            self._free = engine_for(
                Problem(self.robot, p.tasks, [], p.settings), self.solver, self.compile_to_c, FREE_CALLS
            )
        return self._free

    def free_attempt(
        self, start: np.ndarray, targets: np.ndarray, tolerances: tuple, params: np.ndarray, budget: int
    ) -> FreeAttempt:
        """The unbounded first attempt from ``start`` (its parameters: the first
        ``free_param_size`` of ``params``), its answer wrapped into the joint limits when they are
        among the constraints."""
        free = self.free()
        lead = (
            None
            if free is None
            else free.lead(start, targets, tolerances, params[: self.free_param_size], budget)
        )
        if lead is None or free is None:
            return FreeAttempt(0, np.zeros((0, self.n)), None)
        iterations = lead.calls * free.iterations_per_call
        if lead.state != CallState.CONVERGED:
            return FreeAttempt(iterations, lead.path, None)
        q = lead.now.q
        wrapped = self.robot.wrap_into_limits(q) if self.form.joint_limits else q
        if wrapped is None:
            return FreeAttempt(iterations, lead.path, None)
        errors, violation, merit = self.measure(wrapped, targets, tolerances, params)
        answer = Iterate(merit, wrapped, errors, violation) if merit <= 1 else None
        return FreeAttempt(iterations, lead.path, answer)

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
        w.set_inputs(tolerances, params)
        e = w.evaluate
        e.flat_inputs[0][:] = q
        e.flat_inputs[1][:] = targets
        e.evaluate()
        errors, violation, merit = e.flat_outputs
        return errors.copy(), float(violation[0]), float(merit[0])

    def measured(self, q: np.ndarray, targets: np.ndarray, tolerances: tuple, params: np.ndarray) -> Iterate:
        """q as an :class:`Iterate` (its tool point not yet known)."""
        errors, violation, merit = self.measure(q, targets, tolerances, params)
        return Iterate(merit, q, errors, violation)

    def lead(
        self, q0: np.ndarray, targets: np.ndarray, tolerances: tuple, params: np.ndarray, budget: int
    ) -> Lead | None:
        """The start of the loop in one compiled call (:func:`leading_function`), or None
        without a compiled function (or if it failed: then start over)."""
        w = self._workspaces.get()
        f = w.lead
        if f is None:
            return None
        w.set_inputs(tolerances, params)
        f.flat_inputs[0][:] = q0
        f.flat_inputs[1][:] = targets
        f.flat_inputs[3][0] = budget
        out = f.flat_outputs[0]
        out[0] = np.nan  # not written if the compiled function fails
        f.evaluate()
        state, calls, projected, violation, merit, best_violation, best_merit = out[:7].tolist()
        if not state == state:  # NaN
            return None
        return self._lead(
            out.copy(),
            CallState(int(state)),
            int(calls),
            projected > 0,
            violation,
            merit,
            best_violation,
            best_merit,
        )

    def _lead(
        self,
        out: np.ndarray,
        state: CallState,
        calls: int,
        projected: bool,
        violation: float,
        merit: float,
        best_violation: float,
        best_merit: float,
    ) -> Lead:
        """The :class:`Lead` read from the leading call's output (parts are views of ``out``)."""
        at = self.layout
        now = Iterate(merit, out[at.q_now], out[at.errors], violation, out[at.position])
        if state == CallState.CONVERGED:  # the loop stopped at its first merit ≤ 1: the best is the last
            best = now
        else:
            best = Iterate(
                best_merit, out[at.best_q], out[at.best_errors], best_violation, out[at.best_position]
            )
        path = out[at.path.start : at.path.start + (calls + 1) * self.n].reshape(-1, self.n)
        return Lead(state, calls, projected, now, best, path)

    def run(self, q: np.ndarray, targets: np.ndarray, tolerances: tuple, params: np.ndarray) -> Iterate:
        """One call from q: the iterate after it (fresh arrays)."""
        w = self._workspaces.get()
        w.set_inputs(tolerances, params)
        f = w.f
        if f is not None:
            f.flat_inputs[0][:] = q
            f.flat_inputs[1][:] = targets
            f.flat_outputs[3][0] = np.nan  # not written if the compiled function fails
            f.evaluate()
            q_next, errors, violation, residual, merit = f.flat_outputs
            if residual[0] <= RESIDUAL_TOL:
                return Iterate(float(merit[0]), q_next.copy(), errors.copy(), float(violation[0]))
            # the compiled solve failed its check (the enumeration finds the QP infeasible from
            # outside a row; qrqp did not converge): as many iterations by DAQP instead
        q = self._python_iterations(w, q, targets, params)
        return self.measured(q, targets, tolerances, params)

    def _python_iterations(
        self, w: _EngineWorkspace, q: np.ndarray, targets: np.ndarray, params: np.ndarray
    ) -> np.ndarray:
        """``iterations_per_call`` iterations with the QP solved from Python."""
        data = w.data
        for _ in range(self.iterations_per_call):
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
        return q


def leading_function(
    form: Formulation, solver: str, variables: list[int] | None, calls: int, name: str = "ik_leading"
):
    """q0, targets, tolerances, max_iterations, params → the start of :func:`toolkit.solve_ik`'s
    loop in one compiled call: q0 projected onto the joint limits, then up to ``calls`` calls of
    ITERATIONS_PER_CALL iterations, with the loop's own tests (merit, stall, budget, the solves'
    KKT check).

    ``info`` holds, in order: the :class:`CallState`; the calls taken; 1 if q0 was outside the
    limits; the violation and the merit after the calls, then those of the iterate of least
    merit. Then, in the same output (:class:`LeadLayout`): ``q_now``, ``errors`` and ``position``
    (of the tool) after the calls taken; ``best_q``, ``best_errors`` and ``best_position`` of the
    iterate of least merit; ``path``: the start and q after each call.

    The calls after an event repeat the last q and are not taken (straight-line code has no early
    exit): the answers are those of the same calls made one by one.
    """
    chunk = chunk_function(form, solver, ITERATIONS_PER_CALL, variables, f"{name}_chunk")
    start, update, finish = _loop_functions(form, name)
    raw, targets = ca.MX.sym("q", form.n), ca.MX.sym("targets", form.target_size)
    tolerances, budget = ca.MX.sym("tolerances", len(form.error_parts)), ca.MX.sym("max_iterations")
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
        [ca.vertcat(finish(state, projected, params), *path)],
        ["q", "targets", "tolerances", "max_iterations", "params"],
        ["out"],
    )


def _loop_functions(form: Formulation, name: str) -> tuple[ca.Function, ca.Function, ca.Function]:
    """The loop's state as one SX vector — [state, calls, active, merit, violation, best merit,
    best violation, q (n), errors (m), best q (n), best errors (m)] — and its start, update and
    finish as SX functions (straight-line scalar code) between the chunks of iterations."""
    n, m = form.n, len(form.error_parts)
    raw, targets = ca.SX.sym("q", n), ca.SX.sym("targets", form.target_size)
    tolerances, params = ca.SX.sym("tolerances", m), ca.SX.sym("params", form.param_size)
    numbers = form.symbols(params)[0]

    def measure(q: ca.SX):
        errors, violation = form.error_expressions(q, targets, params), form.violation_expression(q, params)
        return errors, violation, merit_expression(errors, violation, tolerances)

    q = ca.fmin(ca.fmax(raw, numbers["lower"]), numbers["upper"])
    errors, violation, value = measure(q)
    active = value > 1
    state = ca.if_else(active, float(CallState.RUNNING), float(CallState.CONVERGED))
    s0 = ca.vertcat(state, 0, active, value, violation, value, violation, q, errors, q, errors)
    projected = ca.sum1(ca.fabs(q - raw)) > 0
    start = ca.Function(f"{name}_start", [raw, targets, tolerances, params], [s0, q, projected])
    s, qk, worst, allowed = (
        ca.SX.sym("s", 7 + 2 * (n + m)),
        ca.SX.sym("qk", n),
        ca.SX.sym("worst"),
        ca.SX.sym("allowed"),
    )
    s_new, q_new = _update(s, qk, worst, allowed, measure(qk), n, m)
    update = ca.Function(
        f"{name}_update", [s, qk, worst, allowed, targets, tolerances, params], [s_new, q_new]
    )
    state, done, _, value, violation, best_merit, best_violation = (s[i] for i in range(7))
    q, errors = s[7 : 7 + n], s[7 + n : 7 + n + m]
    best_q, best_errors = s[7 + n + m : 7 + 2 * n + m], s[7 + 2 * n + m :]
    position = form.arm(params).casadi.position
    projected = ca.SX.sym("projected")
    info = ca.vertcat(state, done, projected, violation, value, best_violation, best_merit)
    parts = [info, q, errors, position(q), best_q, best_errors, position(best_q)]
    finish = ca.Function(f"{name}_finish", [s, projected, params], [ca.vertcat(*parts)])
    return start, update, finish


def _update(
    s: ca.SX, qk: ca.SX, worst: ca.SX, allowed: ca.SX, measured: tuple[ca.SX, ca.SX, ca.SX], n: int, m: int
):
    """The loop's state after a chunk of iterations that ended at ``qk`` (its solves' worst KKT
    residual ``worst``; ``allowed``: the budget lets it be taken): (new state, new q)."""
    e_k, v_k, m_k = measured
    state, done, active, value, violation, best_merit, best_violation = (s[i] for i in range(7))
    q, errors = s[7 : 7 + n], s[7 + n : 7 + n + m]
    best_q, best_errors = s[7 + n + m : 7 + 2 * n + m], s[7 + 2 * n + m :]
    run = ca.logic_and(active, allowed)
    solved = worst <= RESIDUAL_TOL  # false for NaN too
    taken = ca.logic_and(run, solved)
    better = ca.logic_and(taken, m_k < best_merit)
    progress = m_k < STALL_RATIO * value
    new_state = ca.if_else(ca.logic_and(run, ca.logic_not(solved)), float(CallState.FAILED), state)
    new_state = ca.if_else(ca.logic_and(taken, m_k <= 1), float(CallState.CONVERGED), new_state)
    stalled = ca.logic_and(taken, ca.logic_and(m_k > 1, ca.logic_not(progress)))
    new_state = ca.if_else(stalled, float(CallState.STALLED), new_state)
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
    return s_new, q_new


class _EngineWorkspace:
    """One thread's buffers of an :class:`IKEngine` (the robot's numbers ``geometry`` written
    once into the tool point's function)."""

    def __init__(self, c: Compiled, geometry: np.ndarray, solver: str) -> None:
        self.f = None if c.main is None else BufferedFunction(c.main)
        self.lead = None if c.lead is None else BufferedFunction(c.lead)
        self.evaluate = BufferedFunction(c.measure)
        self.tolerances: tuple | None = None
        self.params: np.ndarray | None = None
        self.position = BufferedFunction(c.position)
        self.position.flat_inputs[1][:] = geometry
        self.p_in, self.p_out = self.position.flat_inputs[0], self.position.flat_outputs[0]
        python_qp = None if c.kind is not None else solver
        self.form, self.solver = c.form, python_qp or FALLBACK
        self.qp = None if python_qp is None else PythonQP(c.form.n, c.form.k, python_qp)
        self._data: BufferedFunction | None = None

    def set_inputs(self, tolerances: tuple, params: np.ndarray) -> None:
        """Write the tolerances and the problem's numbers into the functions' inputs, when they
        are other objects than last time (:meth:`Problem.values` gives one array per change)."""
        if tolerances is not self.tolerances:
            for f in (self.f, self.lead, self.evaluate):
                if f is not None:
                    f.flat_inputs[2][:] = tolerances
            self.tolerances = tolerances
        if params is not self.params:
            for f, k in ((self.f, 3), (self.lead, 4), (self.evaluate, 3)):
                if f is not None:
                    f.flat_inputs[k][:] = params
            self.params = params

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
