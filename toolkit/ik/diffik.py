"""QP differential IK: one QP per step for the joint velocity, from tasks and constraints.

``DifferentialIK(robot, tasks, constraints, solver)`` builds the step once: the QP of
:mod:`toolkit.ik.qp` (tasks of :mod:`toolkit.ik.tasks`, constraints of
:mod:`toolkit.ik.limits`), its solver inside the same CasADi function where it can be,
compiled to C where a compiler exists and called through preallocated per-thread buffers:
one call per step, no allocation (see :mod:`toolkit.fast`). Then ``q_next = q + v dt``.

The default is the tool point's position task with the robot's joint limits, velocity
limits and the file's coupled limits (``joint_constraints``), as the toolkit always did.

``solver="auto"`` picks the exact enumeration of the box's active sets when the QP is
box-only and has at most four variables, else CasADi's ``qrqp`` in the graph on the
always-feasible slack form (constraints that cannot hold are relaxed and reported); any
other name (``"proxqp"``, a qpsolvers backend) solves the same QP from Python. Every solve
is checked: a failed one gives ``status="failed"`` with q held, never a silent zero step.

At an exact singularity of a position task (σ_min ≤ 10⁻³ σ_max) whose error lies along the
lost direction, the step adds a bias along the null motion, on the side with room in the
joint limits (:mod:`toolkit.ik.escape`), and reports it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..aliases import Target
from ..cache import ENGINES, CompiledFunction, CompileInfo, compile_function
from ..errors import InputError, SolverError
from ..fast import BufferedFunction, PerThread, PerThreadFunction
from ..qp.solvers import FALLBACK, IN_GRAPH, is_auto
from ..robot import Robot
from ..validation import as_positive, as_vector
from .escape import escape_motion
from .formulation import Formulation, Problem, StepSettings
from .limits import Constraint, LinearJointLimit, default_constraints
from .parameters import GENERATION
from .qp import RESIDUAL_TOL, STAT_NAMES, PythonQP, in_graph_solver, qp_data, step_function
from .tasks import PoseTask, PositionTask, Task, frame_function

MIN_DT = 1e-9
"""The shortest step accepted by :meth:`DifferentialIK.step` [s] (shorter ones overflow the QP)."""

ESCAPE_SIGMA_RATIO = 1e-3
"""σ_min/σ_max at or below which a step looks for a null-motion escape (an exact stall)."""

_SIGMA_MIN, _DAMPING, _OUTSIDE, _SLACK = (
    STAT_NAMES.index(k) for k in ("sigma_min", "damping", "outside", "slack")
)
_ERRORS = len(STAT_NAMES)
"""Where a step's statistics hold each number (then the errors before, then after)."""
FIRST_RETRY = 8
"""Steps made with the whole compiled step after its free minimiser's branch missed, before
that branch is tried again (where the limits bind, they bind for a while: the branch would
only add its cost)."""
_SHAPE3, _SHAPE44, _LAST_ROW = (3,), (4, 4), [0.0, 0.0, 0.0, 1.0]


class StepResult:
    """One differential-IK step.

    Attributes:
        q: Next joint values, within the limits [rad or m].
        v: Joint velocity of the step [rad/s or m/s].
        error: The first task's error before the step (‖p* − p‖ [m] for a position task).
        sigma_min: Smallest singular value of the tasks' stacked Jacobian at the start.
        damping: λ² used.
        escape: Null-motion bias added to leave a singularity, or None.
        projected: The start was outside the joint limits and q was projected onto them.
        errors: Each task's error before the step, in task order.
        errors_after: Each task's error after the step (at ``q``), in task order.
        status: ``ok``; ``relaxed`` (a constraint could not hold this step, from outside it:
            the step moves back as far as it can); ``failed`` (the QP solve failed its check:
            q is held).
        slack: The largest relaxation of a constraint row [its units per s].

    The numbers are read from the step's statistics when asked for (a step in a 1 kHz loop
    makes one of these and may read none of them); they are read-only. ``sigma_min`` of a step
    whose compiled code only bounded it (more than 3 task rows, far from a singularity) is
    computed when first read.
    """

    __slots__ = ("q", "v", "escape", "status", "_stats", "_m", "_sigma")

    def __init__(
        self,
        q: np.ndarray,
        v: np.ndarray,
        stats: list[float],
        n_errors: int,
        escape: np.ndarray | None = None,
        status: str = "ok",
        sigma: tuple[DifferentialIK, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.q, self.v, self.escape, self.status = q, v, escape, status
        self._stats, self._m = stats, n_errors  # STAT_NAMES, the errors before, the errors after
        self._sigma = sigma  # (solver, q, targets) of the start where the stats' σ_min is NaN

    @property
    def error(self) -> float:
        """The first task's error before the step."""
        return self._stats[_ERRORS]

    @property
    def error_before(self) -> float:
        """The first task's error before the step (the same as ``error``)."""
        return self._stats[_ERRORS]

    @property
    def sigma_min(self) -> float:
        """Smallest singular value of the stacked Jacobian at the start."""
        value = self._stats[_SIGMA_MIN]
        if value != value and self._sigma is not None:  # NaN: the step proved it large, not computed
            ik, q, targets = self._sigma
            value = self._stats[_SIGMA_MIN] = ik.sigma_range(q, targets)[0]
        return value

    @property
    def damping(self) -> float:
        """λ² used."""
        return self._stats[_DAMPING]

    @property
    def projected(self) -> bool:
        """The start was outside the joint limits."""
        return self._stats[_OUTSIDE] > 0

    @property
    def slack(self) -> float:
        """The largest relaxation of a constraint row."""
        return self._stats[_SLACK]

    @property
    def errors(self) -> list[float]:
        """Each task's error before the step (a new list)."""
        return self._stats[_ERRORS : _ERRORS + self._m]

    @property
    def errors_after(self) -> list[float]:
        """Each task's error after the step, at ``q`` (a new list)."""
        if self.status == "failed":  # q is held
            return self.errors
        return self._stats[_ERRORS + self._m :]

    @property
    def error_after(self) -> float:
        """The first task's error after the step, at ``q``."""
        return self.errors_after[0]

    def __repr__(self) -> str:
        fields = ("q", "v", "error", "errors", "errors_after", "sigma_min", "damping", "escape")
        shown = ", ".join(f"{name}={getattr(self, name)!r}" for name in fields)
        return (
            f"StepResult({shown}, projected={self.projected}, status={self.status!r}, slack={self.slack!r})"
        )

    def __str__(self) -> str:
        s = (
            f"q = {np.array2string(self.q, precision=5)}, error {self.error:.3e} m, "
            f"σ_min {self.sigma_min:.3e}, λ² {self.damping:.2e}"
        )
        if self.escape is not None:
            s += f", escape along {np.array2string(self.escape, precision=3)}"
        if self.status != "ok":
            s += f", {self.status.upper()}" + (
                f" (slack {self.slack:.2e})" if self.status == "relaxed" else ""
            )
        return s + (", start projected onto the limits" if self.projected else "")


@dataclass(frozen=True)
class QP:
    """A step's QP in numpy: minimise ½ vᵀ H v + gᵀ v subject to ``lower_A ≤ A v ≤ upper_A``
    and ``lower ≤ v ≤ upper`` (±inf allowed)."""

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    lower_A: np.ndarray
    upper_A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


REGULARIZATION = 1e-8
"""μ0 / L², added to H's diagonal. A redundant arm's H is singular but for it: at 1e-9 the
in-graph solver failed on some of the Panda's collision-tracking steps, where collision rows
met its null space (``benchmarks/bench_geometry.py`` counts them; the CHANGELOG says when)."""


def _step_settings(robot: Robot, damping: float | None, sigma_threshold: float | None) -> StepSettings:
    """The differential IK's settings: 5 % of the arm's characteristic length for λ_max and ε
    unless given, μ0 = 1e-8 L² (REGULARIZATION: a redundant arm's H is singular but for μ0)."""
    L = robot.characteristic_length
    return StepSettings(
        damping=0.05 * L if damping is None else damping,
        sigma_threshold=0.05 * L if sigma_threshold is None else sigma_threshold,
        regularization=REGULARIZATION * L * L,
    )


def _solver_kind(solver: object, form: Formulation) -> str:
    """The in-graph solver compiled for ``solver`` (``"auto"``/``"casadi"``: the best that
    applies), or the Python-side backend's name (checked: a missing one fails here)."""
    if not isinstance(solver, str):
        raise InputError(f"expected a solver name, got {solver!r}", field="solver")
    if solver not in IN_GRAPH:
        PythonQP(form.n, form.k, solver)  # fail now, not in a thread, if it is missing
        return solver
    kind = in_graph_solver(form) if is_auto(solver) else solver
    if kind == "enumerate" and not form.enumerable():
        raise InputError(
            "the enumeration needs at most 4 joints and few constraint rows (use 'auto')", field="solver"
        )
    if kind == "active_set" and not form.box_only:
        raise InputError("the active-set passes are for box constraints only (use 'auto')", field="solver")
    return kind


class StepEngine:
    """The compiled step of one shape of problem (:class:`toolkit.ik.formulation.Problem`):
    built once per shape and solver, shared by every :class:`DifferentialIK` of that shape
    (``toolkit.cache.ENGINES``); the numbers come in at each step."""

    def __init__(self, problem: Problem, solver: str, mode: str | None) -> None:
        self.form = Formulation(problem)
        self.kind = _solver_kind(solver, self.form)
        self.in_graph = self.kind in IN_GRAPH
        self.step: CompiledFunction | None = None
        self.first: CompiledFunction | None = None
        if self.in_graph:
            q, targets = problem.sample()
            n = self.form.n
            sample = [q, targets, np.array([1e-3]), np.zeros(n), np.zeros(1), problem.values()]
            self.step = compile_function(step_function(self.form, self.kind, "diffik_step"), mode, sample)
            free = step_function(self.form, self.kind, "diffik_step", free_branch=True)
            self.first = None if free is None else compile_function(free, mode, sample)

    def workspace(self, problem: Problem) -> _Workspace:
        return _Workspace(self, problem)


def step_engine(problem: Problem, solver: str, mode: str | None) -> StepEngine:
    """The :class:`StepEngine` of ``problem``'s shape, built once (the engine cache is bounded)."""
    key = ("diffik", problem.shape_key(), solver, mode)
    return ENGINES.get(key, lambda: StepEngine(problem, solver, mode))


class DifferentialIK:
    """QP differential IK of one problem; its compiled step is shared by every problem of the
    same shape.

    Args:
        robot: The arm.
        tasks: The tasks (:mod:`toolkit.ik.tasks`), the first one's target is a step's
            default ``target``. Default: ``[PositionTask("tool", gain=gain)]``.
        constraints: The constraints (:mod:`toolkit.ik.limits`), used as given. Default:
            :func:`~toolkit.ik.limits.default_constraints` (joint limits, velocity limits and
            the robot file's ``joint_constraints``).
        solver: ``"auto"`` (or ``"casadi"``), ``"enumerate"``, ``"qrqp"`` (the QP inside one
            compiled CasADi function), ``"proxqp"`` or any qpsolvers name (Python-side).
        gain: Gain of the default position task, in (0, 1].
        damping: λ_max of the singularity-robust damping [m]; default 5 % of the arm's
            characteristic length.
        sigma_threshold: ε, the σ_min below which damping starts; default 5 % of the
            characteristic length.
        escape: Leave exact singularities of a position task along the null motion.
        compiled: Compile the step to C (in the background, as ``TOOLKIT_COMPILE`` says) when a
            compiler exists; False: interpreted.

    Every number is an input of the compiled step: change a task's ``weight``, a plane's
    ``offset``, ``ik.settings.damping`` (or ``ik.damping``) between two steps and the next one
    uses it, with nothing built. Thread-safe: one ``DifferentialIK`` may serve several threads;
    each thread steps through its own buffers (and its own QP for Python-side solvers), so
    results are those of a single thread, bit for bit.
    """

    def __init__(
        self,
        robot: Robot,
        tasks: Sequence[Task] | None = None,
        constraints: Sequence[Constraint] | None = None,
        *,
        solver: str = "auto",
        gain: float = 1.0,
        damping: float | None = None,
        sigma_threshold: float | None = None,
        escape: bool = True,
        compiled: bool = True,
    ) -> None:
        self.robot = robot
        self.settings = _step_settings(robot, damping, sigma_threshold)
        tasks = [PositionTask("tool", gain=gain)] if tasks is None else list(tasks)
        constraints = default_constraints(robot) if constraints is None else list(constraints)
        self.problem = Problem(robot, tasks, constraints, self.settings)
        self.tasks, self.constraints = self.problem.tasks, self.problem.constraints
        self.solver, self.escape = solver, bool(escape)
        self.engine = step_engine(self.problem, solver, None if compiled else "off")
        self.form, self.qp_solver = self.engine.form, self.engine.kind
        self._workspaces = PerThread(lambda: self.engine.workspace(self.problem))
        self._escape_task = self._find_escape_task()
        self._escape_ratio = -math.inf if self._escape_task is None else ESCAPE_SIGMA_RATIO
        """σ_min/σ_max at or below which a step looks for an escape (−inf: never; σ ≥ 0, and
        −inf · 0 is NaN, so not even at a zero Jacobian)."""
        self._single_position = len(self.tasks) == 1 and isinstance(self.tasks[0], PositionTask)
        self._single_pose = len(self.tasks) == 1 and isinstance(self.tasks[0], PoseTask)
        self._q_shape = (robot.dof,)
        self._n_errors = len(self.form.error_parts)
        if self.problem.live_slices():  # per-step inputs (distances) first; the plain steps stay as they are
            # per-instance methods (instance attributes shadow the class's), without a dispatch per call
            vars(self).update(step=self._step_live, step_fast=self._step_fast_live, qp=self._qp_live)

    damping = property(
        lambda self: self.settings.damping,
        lambda self, value: setattr(self.settings, "damping", value),
        doc="λ_max of the singularity-robust damping [m] (a parameter: set it between steps).",
    )
    sigma_threshold = property(
        lambda self: self.settings.sigma_threshold,
        lambda self, value: setattr(self.settings, "sigma_threshold", value),
        doc="ε, the σ_min below which damping starts (a parameter).",
    )

    @property
    def compile_info(self) -> CompileInfo:
        """How the step is evaluated now: compiled C code, or interpreted (and why)."""
        step = self.engine.step
        if step is not None:
            return step.info
        return CompileInfo(False, f"Python-side QP ({self.solver})")

    def _workspace(self) -> _Workspace:
        """This thread's workspace, its numbers read again if a parameter changed."""
        w = self._workspaces.get()
        if w.generation != GENERATION.value:
            w.refresh()
        return w

    def _find_escape_task(self):
        first = self.tasks[0]
        if not (self.escape and isinstance(first, PositionTask) and first.axes == "xyz"):
            return None
        if first.frame == "tool":
            return self.robot.position, self.robot.jacobian
        T = frame_function(self.robot, first.frame)
        q = ca.SX.sym("q", self.robot.dof)
        J = ca.Function("J", [q], [ca.jacobian(T(q)[:3, 3], q)])
        return (lambda x: np.asarray(T(x))[:3, 3]), (lambda x: np.asarray(J(x)))

    # -- targets -----------------------------------------------------------------------
    def _take_target(self, w: _Workspace, target: Target | None) -> None:
        """Write the step's target into the buffers (a single position task's float64 point is
        written by :meth:`step` itself): a float64 4 × 4 transform for a single pose task with an
        in-graph solver as it is (the hot path: the compiled step's ``finite`` flag catches a
        NaN or a rotation that is not one, and :meth:`step` then says which), anything else
        through the tasks' parsers."""
        if (
            self._single_pose
            and w.in_graph
            and type(target) is np.ndarray
            and target.shape == _SHAPE44
            and target.dtype == np.float64
            and target[3].tolist() == _LAST_ROW
        ):
            assert w.pose_t is not None  # a pose task has 12 targets
            w.pose_t[...] = target[:3].T
            return
        self._write_targets(w, target)

    def _write_targets(self, w: _Workspace, target: Target | None) -> None:
        """Write the step's target(s) into the buffer (the first task's, or one per task). A
        float64 point for a single position task is written by :meth:`step` itself (its
        finiteness checked by the compiled step's ``finite`` flag); others come here."""
        if self._single_position:
            w.point[...] = as_vector(target, 3, "target")
            return
        self.problem.write_targets(target, w.targets)

    # -- the step ----------------------------------------------------------------------
    def _evaluate(self, w: _Workspace, q: np.ndarray, dt: float):
        """One compiled evaluation; returns this thread's (q_next, v, stats) buffers. When the
        compiled solve fails its check (the enumeration finds the hard QP infeasible: a start
        outside a row; or qrqp does not converge), DAQP solves the slack form instead (``FALLBACK``)."""
        if w.in_graph:
            w.q_in[...] = q
            w.dt_in[0] = dt
            first = w.first
            if first is not None:  # the free minimiser's branch alone: the step, where it is inside
                if w.skip_first:  # it missed a step ago: the velocity or joint limits bind
                    w.skip_first -= 1
                else:
                    first.evaluate()
                    if w.first_inside.item(0) == 1.0:
                        return w.first_q_next, w.first_v, w.first_stats
                    w.skip_first = FIRST_RETRY
            return self._whole(w, q, dt)
        return self._python_step(w, q, dt)

    def _whole(self, w: _Workspace, q: np.ndarray, dt: float):
        """The whole compiled step (the inputs are in the workspace already), or the Python-side
        one when it fails."""
        stats = w.stats
        stats[5] = stats[6] = np.nan  # not written if the compiled function fails
        w.f.evaluate()
        if stats.item(5) <= RESIDUAL_TOL:  # False for NaN too
            return w.q_next, w.v, stats
        if stats.item(6) == 0.0:  # evaluated, but an input was not finite
            return w.q_next, w.v, stats
        return self._python_step(w, q, dt)

    def _python_step(self, w: _Workspace, q: np.ndarray, dt: float):
        """The step with the QP solved from Python (its data from the compiled data function)."""
        data = w.data()
        data.flat_inputs[0][:] = q
        data.flat_inputs[1][:] = w.targets
        data.flat_inputs[2][0] = dt
        data.flat_inputs[3][:] = w.v_bias
        data.flat_inputs[4][0] = w.w_bias[0]
        data.flat_inputs[5][:] = w.params
        data.evaluate()
        H, g, A, lA, uA, lb, ub, errors, base = data.outputs
        try:
            v, slack = w.python_qp().solve(H, g.ravel(), A, lA.ravel(), uA.ravel(), lb.ravel(), ub.ravel())
            residual = 0.0
        except SolverError:  # the backend's failure is reported as the step's status
            v, slack, residual = np.zeros(self.form.n), 0.0, np.inf
        np.copyto(w.v_py, v)
        np.clip(q + v * dt, self.robot.lower, self.robot.upper, out=w.q_py)
        limits = [c for c in self.constraints if isinstance(c, LinearJointLimit)]
        if limits:  # exactly within the rows, as the compiled step (Formulation.finish)
            inside = w.q_py
            for c in limits:
                inside = c.pull_inside_values(inside)
            np.clip(inside, self.robot.lower, self.robot.upper, out=w.q_py)
        finite = bool(np.all(np.isfinite(v)) and np.all(np.isfinite(w.q_py)))
        if not finite:
            w.q_py[:] = np.nan
        w.stats_py[:4] = base.ravel()
        w.stats_py[4], w.stats_py[5], w.stats_py[6] = slack, residual, float(finite)
        m = len(self.form.error_parts)
        w.stats_py[7 : 7 + m] = errors.ravel()
        if finite:
            after = w.errors_function()
            after.flat_inputs[0][:] = w.q_py
            after.flat_inputs[1][:] = w.targets
            after.flat_inputs[2][:] = w.params
            after.evaluate()
            w.stats_py[7 + m :] = after.flat_outputs[0]
        else:
            w.stats_py[7 + m :] = np.nan
        return w.q_py, w.v_py, w.stats_py

    def step(self, q: ArrayLike, target: Target | None = None, dt: float = 1e-3) -> StepResult:
        """One step from ``q`` towards ``target`` over ``dt`` [s].

        Args:
            q: Joint values [rad or m].
            target: The first task's target (a point [m, world] for a position task, a 3 × 3
                rotation, a 4 × 4 transform), or a sequence with one entry per task (None for
                tasks without one).
            dt: Step duration [s], ≥ 1e-9.

        Returns:
            A :class:`StepResult`; its ``q`` is within the joint limits and finite.

        Raises:
            InputError: for a q or target of the wrong shape or not finite, or a bad dt.
        """
        if not (type(q) is np.ndarray and q.shape == self._q_shape and q.dtype == np.float64):
            q = as_vector(q, self.form.n, "q", check_finite=False)
        if not (type(dt) is float and MIN_DT <= dt < math.inf):
            dt = as_positive(dt, "dt")
            if dt < MIN_DT:
                raise InputError(f"must be at least {MIN_DT:g} s, got {dt!r}", field="dt")
        w = self._workspaces.get()
        if w.generation != GENERATION.value:  # a parameter changed: read the numbers again
            w.refresh()
        if (
            self._single_position
            and type(target) is np.ndarray
            and target.shape == _SHAPE3
            and target.dtype == np.float64
        ):
            w.point[...] = target  # the hot path (a NaN is caught by the step's finite flag)
        else:
            self._take_target(w, target)
        q_next, v, stats = self._evaluate(w, q, dt)
        info = stats.tolist()
        if info[6] != 1.0:  # NaN or inf somewhere, or a target rotation that is not one: say which
            as_vector(q, self.form.n, "q")
            self.problem.write_targets(target, np.empty(self.problem.target_size))
            as_vector(w.targets, None, "target")
            raise InputError("the step's result is not finite (values too large?)", field="q")
        escape = None
        if info[0] <= self._escape_ratio * info[3]:
            escape = self._escape(w, q, dt)
            if escape is not None:
                q_next, v, stats = self._evaluate(w, q, dt)
                w.v_bias[:], w.w_bias[0] = 0.0, 0.0
                info = stats.tolist()
        sigma = (self, q.copy(), w.targets.copy()) if info[0] != info[0] else None  # NaN: not computed
        if info[5] <= RESIDUAL_TOL:
            status = "relaxed" if info[4] > 0 else "ok"
            return StepResult(q_next.copy(), v.copy(), info, self._n_errors, escape, status, sigma)
        return StepResult(q.copy(), np.zeros(self.form.n), info, self._n_errors, escape, "failed", sigma)

    # -- constraints with per-step inputs (CollisionAvoidance) --------------------------
    def _update_live(self, q: np.ndarray) -> None:
        """Write each such constraint's inputs at q (coal's distances) into this thread's buffers."""
        w = self._workspaces.get()
        if w.generation != GENERATION.value:
            w.refresh()
        for constraint, rows in w.live:
            constraint.fill(self.robot, q, rows)

    def _step_live(self, q: ArrayLike, target: Target | None = None, dt: float = 1e-3) -> StepResult:
        """:meth:`step` with the per-step inputs at q first (q checked first: coal needs it finite)."""
        q = as_vector(q, self.form.n, "q")
        self._update_live(q)
        return DifferentialIK.step(self, q, target, dt)

    def _step_fast_live(self, q: np.ndarray, target: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`step_fast` with the per-step inputs at q first (a NaN in q gives a q of NaN)."""
        self._update_live(q)
        return DifferentialIK.step_fast(self, q, target, dt)

    def _qp_live(self, q: ArrayLike, target: Target | None = None, dt: float = 1e-3) -> QP:
        """:meth:`qp` with the per-step inputs at q."""
        q = as_vector(q, self.robot.dof, "q")
        self._update_live(q)
        return DifferentialIK.qp(self, q, target, dt)

    @cached_property
    def _sigma(self) -> PerThreadFunction:
        """The exact σ function's per-thread buffers (built when first needed: interpreted)."""
        return PerThreadFunction(self.form.sigma_function())

    def sigma_range(self, q: ArrayLike, target: Target | None = None) -> tuple[float, float]:
        """(σ_min, σ_max) of the tasks' stacked, weighted Jacobian at q (``target`` as for
        :meth:`step`; a flat target vector is taken as it is)."""
        q = as_vector(q, self.form.n, "q")
        w = self._workspace()
        if isinstance(target, np.ndarray) and target.shape == (self.problem.target_size,):
            targets = target
        else:
            targets = np.empty(self.problem.target_size)
            self.problem.write_targets(target, targets)
        f = self._sigma.get()
        f.flat_inputs[0][:], f.flat_inputs[1][:], f.flat_inputs[2][:] = q, targets, w.params
        f.evaluate()
        return float(f.flat_outputs[0][0]), float(f.flat_outputs[1][0])

    def _escape(self, w: _Workspace, q: np.ndarray, dt: float) -> np.ndarray | None:
        """The null-motion bias at an exact singularity (see :mod:`toolkit.ik.escape`), set into
        the buffers, or None."""
        position, jacobian = self._escape_task
        found = escape_motion(
            self.robot, q, w.targets[:3].copy(), ESCAPE_SIGMA_RATIO, position=position, jacobian=jacobian
        )
        if found is None:
            return None
        direction, needed = found
        speed = min(
            self.tasks[0].gain * needed / dt,
            float(np.min(self.robot.velocity_limit / np.maximum(np.abs(direction), 1e-12))),
        )
        escape = direction * speed
        w.v_bias[:], w.w_bias[0] = escape, 1.0
        return escape

    def step_fast(self, q: np.ndarray, target: np.ndarray, dt: float) -> np.ndarray:
        """The hot-path step: no argument checks, no escape, no report.

        ``q`` and ``target`` must be float arrays of the right shapes — a point (3,) for a single
        position task, a 4 × 4 transform for a single pose task (its rotation taken as it is),
        else what :meth:`step` takes (then checked) — and ``dt`` ≥ 1e-9 s: nothing else is
        checked. A NaN or an infinity in them, or a result that is not finite (values too
        large), gives a q of NaN (never a valid-looking q). The returned array is this
        thread's buffer, overwritten by its next call: copy it to keep it. A failed QP solve
        (in-graph solvers check each one) holds q.

        Raises:
            InputError: for a target of another shape.
        """
        w = self._workspaces.get()
        if w.generation != GENERATION.value:
            w.refresh()
        try:
            if self._single_position:
                w.point[...] = target
            elif self._single_pose and target.shape == _SHAPE44:
                assert w.pose_t is not None  # a pose task has 12 targets
                w.pose_t[...] = target[:3].T
            else:
                self.problem.write_targets(target, w.targets)
        except (ValueError, TypeError, IndexError, AttributeError):
            shape = "a point (3,)" if self._single_position else "a 4 × 4 transform"
            message = (
                f"expected {shape} as a float array, got {type(target).__name__} of shape {np.shape(target)}"
            )
            raise InputError(message, field="target") from None
        q_next, _, stats = self._evaluate(w, q, dt)
        if stats.item(6) != 1.0:  # an input, or the result, was not finite
            q_next[:] = np.nan
        elif stats.item(5) > RESIDUAL_TOL:
            q_next[:] = q
        return q_next

    def qp(self, q: ArrayLike, target: Target | None = None, dt: float = 1e-3) -> QP:
        """The QP that :meth:`step` solves at ``q`` (without its escape bias), in numpy."""
        q = as_vector(q, self.robot.dof, "q")
        dt = as_positive(dt, "dt")
        if dt < MIN_DT:
            raise InputError(f"must be at least {MIN_DT:g} s, got {dt!r}", field="dt")
        w = self._workspace()
        self._write_targets(w, target)
        as_vector(w.targets, None, "target")  # finite (the step checks its own result instead)
        data = w.data()
        data.flat_inputs[0][:] = q
        data.flat_inputs[1][:] = w.targets
        data.flat_inputs[2][0] = dt
        data.flat_inputs[3][:] = 0.0
        data.flat_inputs[4][0] = 0.0
        data.flat_inputs[5][:] = w.params
        data.evaluate()
        H, g, A, lA, uA, lb, ub = (o.copy() for o in data.outputs[:7])
        if not (np.all(np.isfinite(H)) and np.all(np.isfinite(g))):
            raise InputError("the QP is not finite (values too large?)", field="target")
        return QP(H, g.ravel(), A, lA.ravel(), uA.ravel(), lb.ravel(), ub.ravel())


class _Workspace:
    """One thread's buffers of a :class:`DifferentialIK`: the step function's inputs and
    outputs (its ``params`` written when a parameter changed), and the Python-side QP (the
    configured backend, or DAQP as the fallback of the compiled solve), made on first use."""

    def __init__(self, engine: StepEngine, problem: Problem) -> None:
        self.engine, self.problem, self.form = engine, problem, engine.form
        form = engine.form
        self.f = BufferedFunction(engine.step if engine.step is not None else qp_data(form))
        self.first = None if engine.first is None else BufferedFunction(engine.first, inputs_of=self.f)
        """The free minimiser's branch of the step (:func:`step_function`'s ``free_branch``), on
        the whole step's inputs: called first, the whole step where it misses. Straight-line SX
        code: its call cannot fail, so its outputs need no NaN marks."""
        self.skip_first = 0
        """Steps left before the branch is tried again, after it missed (FIRST_RETRY)."""
        self.q_in, self.targets, self.dt_in, self.v_bias, self.w_bias, self.params = self.f.flat_inputs
        self.point = self.targets[:3]
        """The first three targets (a position task's point), a view."""
        self.pose_t = self.targets[:12].reshape(4, 3) if self.targets.size >= 12 else None
        """A first pose task's targets as the transpose of a transform's top three rows (they
        hold R by columns, then the translation), a view."""
        if self.first is not None:
            self.first_q_next, self.first_v, self.first_stats, self.first_inside = self.first.flat_outputs
        self.in_graph = engine.in_graph
        self.solver = FALLBACK if engine.in_graph else engine.kind
        self.qp = None if engine.in_graph else PythonQP(form.n, form.k, engine.kind)
        self._data: BufferedFunction | None = None
        self._errors: BufferedFunction | None = None
        n = form.n
        if engine.in_graph:
            self.q_next, self.v, self.stats = self.f.flat_outputs
        self.q_py, self.v_py = np.zeros(n), np.zeros(n)
        self.stats_py = np.zeros(len(STAT_NAMES) + 2 * len(form.error_parts))
        self.live = [(c, self.params[s].reshape(c.row_count, -1)) for c, s in problem.live_slices()]
        """(constraint, its per-step rows: a view of ``params``) of the constraints with per-step inputs."""
        self.generation = -1
        self.refresh()

    def refresh(self) -> None:
        """Write the problem's numbers (and the targets' defaults) into the inputs, the per-step
        inputs of this step kept."""
        self.generation = GENERATION.value
        kept = [rows.copy() for _, rows in self.live]
        self.params[:] = self.problem.values()
        for (_, rows), values in zip(self.live, kept):
            rows[...] = values
        self.targets[:] = self.problem.defaults()

    def python_qp(self) -> PythonQP:
        if self.qp is None:
            self.qp = PythonQP(self.form.n, self.form.k, self.solver)
        return self.qp

    def errors_function(self) -> BufferedFunction:
        """The tasks' error norms at a q (for the Python-side step's errors after it)."""
        if self._errors is None:
            self._errors = BufferedFunction(self.form.errors_function())
        return self._errors

    def data(self) -> BufferedFunction:
        """The QP-data function's buffers (built on first use)."""
        if not self.in_graph:  # the configured function is the data function itself
            return self.f
        if self._data is None:
            self._data = BufferedFunction(qp_data(self.form))
        return self._data
