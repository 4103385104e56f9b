"""The QP of one IK step as CasADi expressions of q, the targets and the parameters.

At joint values q, with tasks t (error e_t, Jacobian J_t, weight w_t, gain k_t) and
constraints, a differential-IK step solves for the joint velocity v

    min_v  ½ vᵀ H v + gᵀ v
    s.t.   lower_A ≤ A v ≤ upper_A,   lower ≤ v ≤ upper

    H = Σ_t w_t J_tᵀ J_t + (λ² + μ0) I + w_b I       g = −Σ_t w_t J_tᵀ k_t e_t / dt − w_b v_b

(a posture task in the null space adds ``w N`` and ``−w N v_post`` with N the projector
on the null space of the other tasks' stacked Jacobian). λ² is the singularity-robust
damping of Nakamura–Hanafusa / Chiaverini, ``λ² = λ_max² (1 − (σ_min/ε)²)`` when σ_min < ε,
σ_min the smallest of the min(m, n) singular values of the stacked weighted Jacobian of the
tasks that have targets (closed forms up to 3, Jacobi sweeps beyond: :mod:`toolkit.linalg`).
The box comes from the velocity limits and from the joint limits (``(lower − q)/dt …``),
the latter clipped into the former so that a start outside its limits moves back at the
largest allowed speed. The rows come from linear joint limits and half-spaces.

The full IK (``displacement=True``) solves the same QP for Δ = v with dt = 1: no velocity
limits but a trust region ``|Δ| ≤ trust``, and the Levenberg–Marquardt damping
``λ² = μ ‖e‖²`` (Yamashita–Fukushima) instead of Chiaverini's.

**Numbers are inputs.** Every number above — the tasks' weights and gains, the constraints'
bounds, planes and scales, the settings (λ_max, ε, μ0, μ, trust), the robot's joint and speed
limits and length — is an entry of one ``params`` input vector, laid out by
:class:`Problem`: a :class:`Formulation` is built once per *shape* (the robot, the kinds and
sizes of the tasks and constraints, the solver) and serves every problem of that shape.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol, cast

import casadi as ca
import numpy as np

from ..aliases import Expr, Target
from ..errors import InputError
from ..linalg import singular_value_bounds, singular_value_range
from ..qp.enumeration import MAX_ENUMERATED, enumerated_qp_size
from ..validation import as_positive
from .limits import Constraint, JointLimits, LinearJointLimit, VelocityLimits
from .parameters import GENERATION, Parameter, Parameterized
from .tasks import PostureTask, Task

if TYPE_CHECKING:
    from ..robot import Robot

MAX_CANDIDATES = 250
"""Most active sets the enumeration tries with rows (3 joints and 2 rows: 131): beyond, the
generated code grows past what pays (measured in ``benchmarks/bench_open_core.py``)."""


def _nonnegative(name: str):
    return lambda owner, value: as_positive(value, name, allow_zero=True)


def _positive(name: str):
    return lambda owner, value: as_positive(value, name)


def _trust(owner: StepSettings, value: float) -> float:
    value = float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else value
    if value == np.inf:
        return np.inf
    return as_positive(value, "trust")


class LiveConstraint(Protocol):
    """A constraint with per-step inputs (:class:`toolkit.ik.avoidance.CollisionAvoidance`):
    its last ``live_size`` parameters, ``row_count`` rows of them, are written by :meth:`fill`
    before each step."""

    row_count: int
    live_size: int

    def fill(self, robot: Robot, q: np.ndarray, out: np.ndarray) -> int:
        """Write the rows at q into ``out`` (row_count, -1); the number of rows in use."""
        ...


class StepSettings(Parameterized):
    """Numbers of a step's QP (parameters); lengths in m, angles in rad.

    Attributes:
        damping: λ_max of the singularity-robust damping (differential IK).
        sigma_threshold: ε, the σ_min below which that damping starts.
        regularization: μ0, added to H's diagonal (strict convexity).
        levenberg_marquardt: μ of the full IK's damping μ ‖e‖².
        trust: Bound on each |Δq| of a full-IK iteration [rad or m] (inf: none).
        displacement: The full-IK form (dt = 1, no velocity limits, LM damping): its shape.
    """

    damping = Parameter(_nonnegative("damping"), "λ_max of the singularity-robust damping.")
    sigma_threshold = Parameter(_positive("sigma_threshold"), "ε, the σ_min below which damping starts.")
    regularization = Parameter(_nonnegative("regularization"), "μ0, added to H's diagonal.")
    levenberg_marquardt = Parameter(_nonnegative("levenberg_marquardt"), "μ of the full IK's damping μ ‖e‖².")
    trust = Parameter(_trust, "Bound on each |Δq| of a full-IK iteration [rad or m].")

    def __init__(
        self,
        damping: float,
        sigma_threshold: float,
        regularization: float,
        levenberg_marquardt: float = 0.0,
        trust: float = np.inf,
        displacement: bool = False,
    ) -> None:
        self.damping, self.sigma_threshold, self.regularization = damping, sigma_threshold, regularization
        self.levenberg_marquardt, self.trust = levenberg_marquardt, trust
        self.displacement = bool(displacement)
        self._seal()


class RobotNumbers(Parameterized):
    """The robot's numbers a step reads, as parameters: its geometry (the file's numbers, see
    :class:`toolkit.symbolic.Inputs`), joint limits [rad or m], speed limits [rad/s or m/s] and
    its characteristic length [m] (``Robot.characteristic_length``)."""

    geometry = Parameter(lambda owner, v: np.asarray(v, dtype=float), "The chain's numbers (r).")
    lower = Parameter(lambda owner, v: np.asarray(v, dtype=float), "Lower joint limits.")
    upper = Parameter(lambda owner, v: np.asarray(v, dtype=float), "Upper joint limits.")
    velocity = Parameter(lambda owner, v: np.asarray(v, dtype=float), "Joint speed limits.")
    length = Parameter(lambda owner, v: float(v), "The arm's characteristic length [m].")

    def __init__(self, robot: Robot) -> None:
        self.geometry = robot.parametric.values
        self.lower, self.upper = robot.lower, robot.upper
        self.velocity, self.length = robot.velocity_limit, robot.characteristic_length
        self._seal()


class SymbolicArm:
    """What tasks and constraints build their expressions from inside a solver: the robot's
    :attr:`~toolkit.robot.Robot.parametric` model at the symbols of its numbers (``casadi``,
    called with q alone), its joint count, joint kinds (``revolute``) and frame names. It holds no
    number of the robot."""

    __slots__ = ("casadi", "dof", "frame_names", "revolute")

    def __init__(self, robot: Robot, geometry: Expr) -> None:
        self.casadi = robot.parametric.at(geometry)
        self.dof, self.frame_names = robot.dof, list(robot.frame_names)
        self.revolute = tuple(t == "revolute" for t in robot.joint_types)


def _checked(
    robot: Robot, tasks: Sequence[Task], constraints: Sequence[Constraint]
) -> tuple[list[Task], list[Constraint]]:
    if not tasks:
        raise InputError("at least one task is needed", field="tasks")
    for t in tasks:
        if not isinstance(t, Task):
            raise InputError(f"not a task: {t!r} (use PositionTask, PoseTask, …)", field="tasks")
        t.bind(robot)
    for c in constraints:
        if not isinstance(c, Constraint):
            raise InputError(
                f"not a constraint: {c!r} (use JointLimits, LinearJointLimit, HalfSpace, …)",
                field="constraints",
            )
        c.bind(robot)
    return list(tasks), list(constraints)


class Problem:
    """One solver's own objects: the robot, its numbers, the settings, the tasks and the
    constraints. Its :meth:`values` are the ``params`` input, its :meth:`defaults` the targets'
    defaults, each made again only when a parameter has changed somewhere (one integer
    compare otherwise)."""

    def __init__(
        self, robot: Robot, tasks: Sequence[Task], constraints: Sequence[Constraint], settings: StepSettings
    ) -> None:
        self.robot = robot
        self.tasks, self.constraints = _checked(robot, tasks, constraints)
        self.settings = settings
        self.numbers = RobotNumbers(robot)
        self.owners: list[Parameterized] = [self.numbers, settings, *self.tasks, *self.constraints]
        offsets = np.cumsum([0] + [t.target_size for t in self.tasks])
        self.target_slices = [slice(int(a), int(b)) for a, b in zip(offsets[:-1], offsets[1:])]
        self.target_size = int(offsets[-1])
        self._values: tuple[int, np.ndarray] | None = None
        self._defaults: tuple[int, np.ndarray] | None = None

    def shape_key(self) -> tuple:
        """What the compiled functions of this problem depend on: the robot's structure, the
        kinds and sizes of the tasks, constraints and settings (not their numbers)."""
        return (self.robot.structure, *(owner.shape_key() for owner in self.owners))

    def values(self) -> np.ndarray:
        """The ``params`` vector now (read-only; made again after a parameter change)."""
        cached = self._values
        if cached is not None and cached[0] == GENERATION.value:
            return cached[1]
        generation = GENERATION.value
        values = np.concatenate([owner.parameter_values() for owner in self.owners])
        values.setflags(write=False)
        self._values = (generation, values)
        return values

    def sample(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, targets) where every compiled function of this problem is well-posed: q in the
        middle of the joint limits, each task's :meth:`~toolkit.ik.tasks.Task.example_target`
        (what a compiled library is checked at, :func:`toolkit.cache.compile_function`)."""
        q = (self.robot.lower + self.robot.upper) / 2
        targets = np.empty(self.target_size)
        examples: list[Any] = [t.example_target() for t in self.tasks]
        # a task of one's own without an example target (nor a default): zeros of its size
        examples = [
            np.zeros(t.target_size)
            if e is None and t.target_size and t.default_target(self.robot) is None
            else e
            for t, e in zip(self.tasks, examples)
        ]
        self.write_targets(examples, targets)
        return q, targets

    def live_slices(self) -> list[tuple[LiveConstraint, slice]]:
        """(constraint, slice of ``params``) of each constraint with per-step inputs (its
        ``live_size`` last parameters: the solver writes them each step, e.g. distances)."""
        out: list[tuple[LiveConstraint, slice]] = []
        at = 0
        for owner in self.owners:
            at += int(owner.parameter_values().size)
            size = getattr(owner, "live_size", 0)
            if size:
                out.append((cast(LiveConstraint, owner), slice(at - size, at)))
        return out

    def defaults(self) -> np.ndarray:
        """The flat target vector with each task's default (zeros where a task needs one)."""
        cached = self._defaults
        if cached is not None and cached[0] == GENERATION.value:
            return cached[1]
        generation = GENERATION.value
        flat = np.zeros(self.target_size)
        for task, s in zip(self.tasks, self.target_slices):
            default = task.default_target(self.robot)
            if default is not None:
                flat[s] = default
        flat.setflags(write=False)
        self._defaults = (generation, flat)
        return flat

    def write_targets(self, target: Target | None, out: np.ndarray) -> None:
        """Write the flat target vector into ``out`` from ``target``: the first task's target, or
        a list or tuple with one entry per task (None: the task's default, :meth:`defaults`).

        Raises:
            InputError: for a bad target, or none for a task that needs one.
        """
        tasks = self.tasks
        per_task = (
            isinstance(target, (list, tuple))
            and len(target) == len(tasks)
            and all(t is None or not np.isscalar(t) for t in target)
        )
        entries: list[Any] = (
            list(cast(Sequence, target)) if per_task else [target] + [None] * (len(tasks) - 1)
        )
        out[:] = self.defaults()
        for k, (task, value, s) in enumerate(zip(tasks, entries, self.target_slices)):
            if value is None:
                if task.needs_target:
                    raise InputError(f"task {k} ({task.label}) needs a target", field="target")
                continue
            out[s] = task.parse_target(self.robot, value, f"target[{k}]" if per_task else "target")

    @property
    def error_parts(self) -> list[tuple[int, str]]:
        """(task index, kind) of each entry of the ``errors`` output, in order."""
        return [(k, part) for k, t in enumerate(self.tasks) for part in t.parts]


UNDAMPED_RATIO = 1e-2
"""σ_min / σ_max at or above which (with σ_min ≥ ε) a step's fast branch skips the exact σ_min: far
from the escape's 1e-3 (``toolkit.ik.diffik.ESCAPE_SIGMA_RATIO``), and a Gram matrix conditioned
well enough (κ ≤ 1e4) for its LDLᵀ bound to hold to round-off."""


def parameter_symbols(owners: list[Parameterized], params: Expr) -> list[dict]:
    """Each owner's parameters as named slices of the ``params`` symbol (arrays reshaped)."""
    out, at = [], 0
    for owner in owners:
        symbols = {}
        for name, shape in owner.parameter_layout():
            size = int(np.prod(shape)) if shape else 1
            part = params[at : at + size]
            symbols[name] = ca.reshape(part, *shape) if len(shape) == 2 else part
            at += size
        out.append(symbols)
    return out


class Formulation:
    """The QP's CasADi expressions for one shape of :class:`Problem` (built from the first
    problem of that shape; its numbers are inputs, never read from the objects)."""

    def __init__(self, problem: Problem) -> None:
        self._robot = problem.robot  # its structure only: SymbolicArm reads no number of it
        self.tasks, self.constraints, self.settings = problem.tasks, problem.constraints, problem.settings
        self.owners = problem.owners
        self.n = problem.robot.dof
        self.target_slices, self.target_size = problem.target_slices, problem.target_size
        self.param_size = int(problem.values().size)
        self.error_parts = problem.error_parts
        self.row_constraints = [c for c in self.constraints if c.row_count > 0]
        self.linear_limits = [c for c in self.constraints if isinstance(c, LinearJointLimit)]
        self.k = sum(c.row_count for c in self.row_constraints)
        self.joint_limits = any(isinstance(c, JointLimits) for c in self.constraints)
        self.velocity_limited = not self.settings.displacement and any(
            isinstance(c, VelocityLimits) for c in self.constraints
        )
        self.function_memo: dict[object, ca.Function] = {}
        self._keys: list[str] = []

    @property
    def box_only(self) -> bool:
        return self.k == 0

    def enumerable(self, variables: list[int] | None = None) -> bool:
        """Whether the exact enumeration applies: at most MAX_ENUMERATED variables, and box-only
        or few enough active sets with the rows (``MAX_CANDIDATES``)."""
        n = self.n if variables is None else len(variables)
        if n > MAX_ENUMERATED:
            return False
        return self.box_only or enumerated_qp_size(n, self.k) <= MAX_CANDIDATES

    def symbols(self, params: Expr) -> tuple[dict, dict, list[dict], list[dict]]:
        """(robot numbers, settings, per task, per constraint) parameter symbols of ``params``;
        each constraint's dict also holds the robot's numbers as ``"robot"``."""
        numbers, settings, *rest = parameter_symbols(self.owners, params)
        tasks, constraints = rest[: len(self.tasks)], rest[len(self.tasks) :]
        for c in constraints:
            c["robot"] = numbers
        return numbers, settings, tasks, constraints

    def targets_valid(self, targets: Expr):
        """1 where every task's target passes its ``target_valid`` (rotations are rotations)."""
        flag = ca.DM(1.0)
        for task, s in zip(self.tasks, self.target_slices):
            flag = ca.logic_and(flag, task.target_valid(targets[s]))
        return flag

    def arm(self, params: Expr) -> SymbolicArm:
        """The robot at the geometry symbols of ``params`` (see :class:`SymbolicArm`)."""
        return SymbolicArm(self._robot, self.symbols(params)[0]["geometry"])

    # -- the functions of symbolic q (built once; callable on any expression) ---------------
    def errors_function(self) -> ca.Function:
        """q, targets, params → the tasks' error norms (see ``error_parts``)."""
        if "errors" not in self.function_memo:
            q, targets, params = self._symbols()
            _, _, task_p, _ = self.symbols(params)
            arm, out = self.arm(params), []
            for task, s, p in zip(self.tasks, self.target_slices, task_p):
                e, _ = task.residual(arm, q, targets[s], p)
                out.extend(task.error_norms(e, p))
            self.function_memo["errors"] = ca.Function("errors", [q, targets, params], [ca.vertcat(*out)])
        return self.function_memo["errors"]

    def sigma_function(self) -> ca.Function:
        """q, targets, params → σ_min, σ_max of the tasks' stacked Jacobian, exactly (what a step's
        fast branch skips where it proves no damping is needed, :attr:`bounds_sigma`)."""
        if "sigma" not in self.function_memo:
            q, targets, params = self._symbols()
            d = self.expressions(q, ca.DM(1.0), targets, ca.DM.zeros(self.n), ca.DM(0.0), params)
            outputs = [d["sigma_min"], d["sigma_max"]]
            self.function_memo["sigma"] = ca.Function("sigma", [q, targets, params], outputs)
        return self.function_memo["sigma"]

    def violation_function(self) -> ca.Function:
        """q, params → the largest violation of the row constraints at q [their units], 0 inside."""
        if "violation" not in self.function_memo:
            q, _, params = self._symbols()
            if self.row_constraints:
                _, lA, uA = self._rows(q, ca.DM(1.0), params, displacement=True)
                value = ca.mmax(ca.vertcat(lA, -uA, 0))
            else:
                value = ca.DM(0.0) + 0 * q[0]
            self.function_memo["violation"] = ca.Function("violation", [q, params], [value])
        return self.function_memo["violation"]

    def error_expressions(self, q: Expr, targets: Expr, params: Expr):
        """The tasks' error norms at q (see ``error_parts``), a column."""
        return self.errors_function()(q, targets, params)

    def violation_expression(self, q: Expr, params: Expr):
        """The largest violation of the row constraints at q [their units], 0 inside."""
        return self.violation_function()(q, params)

    def expressions(
        self,
        q: Expr,
        dt: Expr | ca.DM,
        targets: Expr,
        v_bias: Expr | ca.DM,
        w_bias: Expr | ca.DM,
        params: Expr,
    ) -> dict:
        """The QP's CasADi expressions at any (SX or MX) arguments; see the module docstring."""
        if "expressions" not in self.function_memo:
            qs, ts, ps = self._symbols()
            dts, vb, wb = ca.SX.sym("dt"), ca.SX.sym("v_bias", self.n), ca.SX.sym("w_bias")
            d = self._build(qs, dts, ts, vb, wb, ps)
            self._keys = list(d)
            self.function_memo["expressions"] = ca.Function(
                "expressions", [qs, dts, ts, vb, wb, ps], [d[k] for k in self._keys]
            )
        values = self.function_memo["expressions"](q, dt, targets, v_bias, w_bias, params)
        return dict(zip(self._keys, values))

    def _symbols(self):
        return (
            ca.SX.sym("q", self.n),
            ca.SX.sym("targets", self.target_size),
            ca.SX.sym("params", self.param_size),
        )

    # -- building ----------------------------------------------------------------------------
    def _build(
        self,
        q: Expr,
        dt: Expr | ca.DM,
        targets: Expr,
        v_bias: Expr | ca.DM,
        w_bias: Expr | ca.DM,
        params: Expr,
    ) -> dict:
        """The QP's expressions at symbolic arguments."""
        numbers, st, task_p, _ = self.symbols(params)
        eye = ca.DM.eye(self.n)
        H = (st["regularization"] + w_bias) * eye
        g = -w_bias * v_bias
        primary, errors, posture, arm = [], [], [], self.arm(params)
        for task, s, p in zip(self.tasks, self.target_slices, task_p):
            e, J = task.residual(arm, q, targets[s], p)
            errors.extend(task.error_norms(e, p))
            if isinstance(task, PostureTask) and task.null_space:
                posture.append((e, p))
                continue
            H = H + p["weight"] * (J.T @ J)
            g = g - p["weight"] * (J.T @ (p["gain"] * e / dt))
            if task.needs_target:
                primary.append((ca.sqrt(p["weight"]) * J, e))
        J_s = ca.vertcat(*[J for J, _ in primary]) if primary else None
        sigma_min, sigma_max, lam2 = self._damping(J_s, primary, st)
        H_free, H = H, H + lam2 * eye
        for e, p in posture:
            N = eye if J_s is None else eye - J_s.T @ ca.solve(J_s @ J_s.T + self._mu(numbers), J_s)
            H, H_free = H + p["weight"] * N, H_free + p["weight"] * N
            g = g - p["weight"] * (N @ (p["gain"] * e / dt))
        lb, ub = self._box(q, dt, params)
        A, lA, uA = self._rows(q, dt, params)
        outside = ca.sum1(ca.fmax(numbers["lower"] - q, 0) + ca.fmax(q - numbers["upper"], 0))
        return {
            "H": H,
            "g": g,
            "A": A,
            "lA": lA,
            "uA": uA,
            "lb": lb,
            "ub": ub,
            "errors": ca.vertcat(*errors),
            "sigma_min": sigma_min,
            "sigma_max": sigma_max,
            "damping": lam2,
            "outside": outside,
            "H_free": H_free,
            "undamped": self._undamped(J_s, st),
        }

    @property
    def bounds_sigma(self) -> bool:
        """The step's fast branch bounds σ_min instead of computing it (:meth:`_undamped`): a
        differential IK whose stacked Jacobian has more than 3 rows (the Jacobi sweeps of its
        Gram matrix cost about 9,000 operations for 6 rows; the bounds about 700)."""
        rows = sum(t.rows for t in self.tasks if t.needs_target and not isinstance(t, PostureTask))
        return not self.settings.displacement and rows > 3

    def _undamped(self, J_s: Expr | None, st: dict):
        """1 where the bounds of :func:`~toolkit.linalg.singular_value_bounds` prove that
        σ_min ≥ ε (so λ² = 0: ``H_free`` is the QP's H) with room for the bounds' round-off,
        and that σ_min ≥ UNDAMPED_RATIO σ_max (far from a singularity: no escape); else 0, and
        the step computes σ_min exactly. Always 1 without :attr:`bounds_sigma`."""
        if J_s is None or not self.bounds_sigma:
            return ca.DM(1.0)
        floor, ceiling = singular_value_bounds(cast(ca.SX, J_s))  # SX: the bounds are written with SX
        margin = ca.logic_and(floor >= st["sigma_threshold"] * (1 + 1e-3), floor >= UNDAMPED_RATIO * ceiling)
        return ca.if_else(margin, 1.0, 0.0)

    def _mu(self, numbers: dict):
        """The posture projector's regularisation, (1e-6 L)² I."""
        rows = sum(t.rows for t in self.tasks if t.needs_target)
        return (1e-6 * numbers["length"]) ** 2 * ca.DM.eye(rows)

    def _damping(self, J_s: Expr | None, primary: list[tuple[Expr, Expr]], st: dict):
        """(σ_min, σ_max, λ²): Chiaverini's damping in the differential IK, μ ‖e‖² in the full IK."""
        if primary and not self.settings.displacement:  # the full IK damps by its error, not by σ_min
            assert J_s is not None  # the primary tasks' stacked Jacobian
            sigma_min, sigma_max = singular_value_range(J_s)
        else:
            sigma_min, sigma_max = ca.DM(0.0), ca.DM(0.0)
        if self.settings.displacement:
            lam2 = (
                st["levenberg_marquardt"] * ca.sumsqr(ca.vertcat(*[e for _, e in primary]))
                if primary
                else 0.0
            )
        else:
            eps, lam = st["sigma_threshold"], st["damping"]
            lam2 = ca.if_else(sigma_min < eps, lam**2 * (1 - (sigma_min / eps) ** 2), 0.0)
        return sigma_min, sigma_max, lam2

    def _box(self, q: Expr, dt: Expr | ca.DM, params: Expr):
        numbers, st, _, constraint_p = self.symbols(params)
        n = self.n
        if self.settings.displacement:
            vmax = st["trust"] * ca.DM.ones(n)
        elif self.velocity_limited:
            scales = [
                p["scale"] for c, p in zip(self.constraints, constraint_p) if isinstance(c, VelocityLimits)
            ]
            scale = scales[0] if len(scales) == 1 else ca.mmin(ca.vertcat(*scales))
            vmax = scale * numbers["velocity"]
        else:
            vmax = ca.inf * ca.DM.ones(n)
        if not self.joint_limits:
            return -vmax, vmax
        lo = (numbers["lower"] - q) / dt
        hi = (numbers["upper"] - q) / dt
        # clipped into the speed box: from outside the limits, move back as fast as allowed
        return ca.fmin(ca.fmax(lo, -vmax), vmax), ca.fmin(ca.fmax(hi, -vmax), vmax)

    def _rows(self, q: Expr, dt: Expr | ca.DM, params: Expr, displacement: bool | None = None):
        if not self.row_constraints:
            return ca.DM.zeros(0, self.n), ca.DM.zeros(0, 1), ca.DM.zeros(0, 1)
        mode = self.settings.displacement if displacement is None else displacement
        _, _, _, constraint_p = self.symbols(params)
        arm = self.arm(params)
        parts = [
            c.rows(arm, q, dt, mode, p) for c, p in zip(self.constraints, constraint_p) if c.row_count > 0
        ]
        return tuple(ca.vertcat(*[part[i] for part in parts]) for i in range(3))

    def finish(self, q: Expr, v: Expr, dt: Expr | ca.DM, targets: Expr, params: Expr):
        """q_next from v: clipped onto the joint limits (round-off), pulled exactly inside the
        linear limits a step meets (:meth:`LinearJointLimit.pull_inside`), NaN if anything (q,
        v, dt, the targets) was not finite: the QP's clipping could otherwise turn an infinite
        target into a valid-looking step."""
        numbers, _, _, constraint_p = self.symbols(params)
        lower, upper = numbers["lower"], numbers["upper"]
        finite = ca.fabs(ca.sum1(q) + ca.sum1(v) + dt + ca.sum1(targets)) < ca.inf  # params: checked when set
        stepped = q + v * dt
        if self.joint_limits:
            stepped = ca.fmin(ca.fmax(stepped, lower), upper)
        for c, p in zip(self.constraints, constraint_p):
            if isinstance(c, LinearJointLimit):  # a row met by the QP is met exactly, not to its round-off
                stepped = c.pull_inside(stepped, p)
        if self.linear_limits and self.joint_limits:
            stepped = ca.fmin(ca.fmax(stepped, lower), upper)
        return ca.if_else(finite, stepped, np.nan)
