"""The symbolic singular set: where the tool point's Jacobian (``task="position"``, 3 × n) or the
tool's pose Jacobian (``task="pose"``, 6 × n) loses rank, over the joint space.

The tool position is built by the same chain code as the CasADi model
(:mod:`toolkit.chain`), with SymPy symbols where the CasADi model has numbers: the
parameters stay symbols, floats become exact (a float angle within 1e-9 rad of a multiple of
π/12 is that multiple of π: a URDF writes π/2 as 1.57079632679), and cos q, sin q of each
revolute joint are polynomial variables, so that everything factors exactly. Columns that are
identically zero (joints that do not move the tool point, like the RRPR's θ4 or a wrist) are
left out.

The pose Jacobian's determinant does not change with the frame it is written in nor with the
point whose velocity it gives (each change multiplies J by a matrix of determinant 1), so it
is written in the frame of the middle link m = n // 2, about the origin of joint m + 1: each
column then depends only on the joints between it and link m, and the entries stay small (the
Puma's and the UR5's det J, factored, in about a second).

J (3 × n, or 6 × n) has a generic rank r (3 for most arms; n for a 2-joint arm). It drops below r
exactly where every r × r minor vanishes. With one minor (n = r = 3) that is det J. With
several (a 2R arm; a 6R arm whose wrist moves the tool point), the factors common to all
minors (their gcd) are the hypersurfaces of the set; the minors divided by the gcd may also
vanish together on a smaller set, which is reported apart (``residual``).

Each factor carries ``.example``: a configuration within the joint limits (and joint
constraints) on it, found by a bracketed root search along each of its joints from many
starts and checked singular by :func:`~toolkit.singularity.singularity`; or None when the
search finds none. "On it" is judged with a tolerance scaled to the factor's coefficients.

The work has a time budget (``budget`` [s]): past it, or when a minor would be too big to
expand, :class:`~toolkit.errors.SolverError` says so in one line.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import combinations, permutations
from typing import Any

import numpy as np
import sympy as sp

from .chain import IDENTITY, Algebra, Step, compose, matmul, motion
from .closed_form import target_of
from .errors import InputError, SolverError
from .expressions import evaluate
from .robot import Robot
from .singularity import TASKS, fmt_vector, singularity, task_jacobian
from .validation import as_positive

DEFAULT_BUDGET = 10.0
"""Seconds the symbolic work may take before it is refused."""
MAX_PRODUCT_TERMS = 3_000_000
"""A minor whose expansion would multiply more terms than this is refused (it would take minutes)."""
MAX_FACTOR_TERMS = 4000
"""A polynomial with more terms than this is not factored (SymPy would take minutes)."""
ANGLE_SNAP = 1e-9
"""A float angle within this [rad] of a multiple of π/12 is that multiple, exactly."""
ON_FACTOR_TOL = 1e-10
"""|f(q)| ≤ this × (sum of |coefficients| of f) counts as on the factor."""
SEARCH_STARTS = 48
SEARCH_GRID = 97


@dataclass
class SingularFactor:
    """One factor of det J (or common to all maximal minors of J) that vanishes on a part of the set.

    Attributes:
        expression: The factor, in the joint names and parameters (SymPy).
        equation: ``expression = 0`` as text.
        joints: The joints it involves.
        meaning: What it means (the family's own words, or what the Jacobian says at the example).
        example: A configuration within the limits on the factor, singular; or None.
    """

    expression: sp.Expr
    equation: str
    joints: list[str]
    meaning: str
    example: np.ndarray | None = None

    def __str__(self) -> str:
        out = f"{self.equation}  [{', '.join(self.joints)}]\n    {self.meaning}"
        if self.example is None:
            return (
                out
                if "no configuration" in self.meaning
                else out + "\n    no configuration within the limits found on it"
            )
        return out + f"\n    example within the limits: q = {_fmt(self.example)}"


@dataclass
class SingularSet:
    """The singular set of a robot's tool point (parameters kept as symbols).

    Attributes:
        robot: The robot's name.
        determinant: det J (square J), or the gcd of the maximal minors, in trigonometric form.
        factors: Its factors with joints, each explained.
        parameter_factors: Factors of parameters only (singular everywhere if one is zero).
        of: What ``determinant`` is (``det J``, ``gcd of the 3 × 3 minors of J (3 × 6)``).
        rank: The generic rank of J.
        task: ``"position"`` (J of the tool point, 3 × n) or ``"pose"`` (6 × n).
        residual: Where J loses rank off the factors, in words (the minors divided by the gcd,
            all zero together: a smaller set), or "" when J is square.
        residual_example: A configuration within the limits there, if one was found.
        everywhere: Set when J is rank-deficient at every configuration (why).
    """

    robot: str
    determinant: sp.Expr
    factors: list[SingularFactor]
    parameter_factors: list[sp.Expr]
    of: str
    rank: int = 3
    residual: str = ""
    residual_example: np.ndarray | None = None
    everywhere: str = ""
    task: str = "position"

    def __str__(self) -> str:
        which = "" if self.task == "position" else " (pose Jacobian)"
        lines = [f"singular set of {self.robot!r}{which}: {self.of} = {self.determinant}"]
        if self.everywhere:
            lines.append(f"  {self.everywhere}")
        if self.factors:
            lines.append(
                "singular where any of these vanishes:"
                if self.rank == (3 if self.task == "position" else 6)
                else f"J loses rank (below {self.rank}) where any of these vanishes:"
            )
            lines += [f"  {f}" for f in self.factors]
        if self.residual:
            where = (
                f"e.g. q = {_fmt(self.residual_example)}"
                if self.residual_example is not None
                else "no configuration within the limits found"
            )
            lines.append(f"  and {self.residual} (a smaller set; {where})")
        if self.parameter_factors:
            lines.append(
                "  (and everywhere if a parameter factor is zero: "
                + ", ".join(str(p) for p in self.parameter_factors)
                + ")"
            )
        return "\n".join(lines)


def _fmt(q: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in q) + ")"


class _Clock:
    def __init__(self, robot: Robot, budget: float) -> None:
        self.robot, self.budget = robot, budget
        self.deadline = time.monotonic() + budget

    def refuse(self, why: str) -> SolverError:
        return SolverError(
            f"singular set of {self.robot.name!r}: {why}; use singularity() at configurations instead",
            file=self.robot.description.source,
        )

    def check(self, stage: str) -> None:
        if time.monotonic() > self.deadline:
            raise self.refuse(f"the symbolic work passed its {self.budget:g} s budget ({stage})")


# -- the symbolic chain -------------------------------------------------------------------

_SPECIAL_ANGLES = 12
"""A float angle within round-off of k·π/12 is written k·π/12 (π/2 multiples first)."""


def _exact_number(value: float) -> sp.Expr:
    return sp.nsimplify(value, rational=True) if value != int(value) else sp.Integer(int(value))


def _exact_angle(value: object) -> sp.Expr:
    if isinstance(value, float):
        twelfths = value / (math.pi / _SPECIAL_ANGLES)
        j = round(twelfths)
        if abs(value - j * math.pi / _SPECIAL_ANGLES) <= ANGLE_SNAP:
            return sp.pi * j / _SPECIAL_ANGLES
        return _exact_number(value)
    return _exact(value)


def _exact(value: object) -> sp.Expr:
    if isinstance(value, float):
        return _exact_number(value)
    if isinstance(value, sp.Basic):
        floats = value.atoms(sp.Float)
        return value.xreplace({f: _exact_number(float(f)) for f in floats}) if floats else value
    return sp.sympify(value)


def _algebra(P: dict[str, sp.Symbol]) -> Algebra:
    def value(v: str | float):
        return _exact(evaluate(v, P, pi=sp.pi))

    def angle(v: str | float):
        return _exact_angle(evaluate(v, P, pi=sp.pi))

    return Algebra(value=value, cos_sin=lambda a: (sp.cos(a), sp.sin(a)), angle=angle)


def _expand(T: Sequence[Sequence[Any]]):
    return [[sp.expand(v) for v in row] for row in T]


@dataclass
class _Variable:
    index: int
    name: str
    revolute: bool
    symbol: sp.Symbol  # the joint's display symbol
    c: sp.Symbol | None
    s: sp.Symbol | None
    x: sp.Symbol | None


def _symbolic_position(robot: Robot, clock: _Clock):
    """Tool position as polynomials in (c_i, s_i) of revolute joints and the prismatic values."""
    desc = robot.description
    P = {k: sp.Symbol(k, real=True) for k in desc.params}
    alg = _algebra(P)
    T = _expand(compose(desc.base_placement.steps, alg))
    variables = []
    for i, joint in enumerate(desc.joints, start=1):
        T = _expand(matmul(T, compose(joint.placement.steps, alg)))
        name = joint.name if joint.name not in P else f"{joint.name}_q"
        display = sp.Symbol(name, real=True)
        axis = [_exact(float(a)) for a in joint.axis]
        if joint.revolute:
            c, s = sp.symbols(f"_c{i} _s{i}", real=True)
            variables.append(_Variable(i - 1, joint.name, True, display, c, s, None))
            T = _expand(matmul(T, motion("revolute", axis, (c, s))))
        else:
            x = sp.Symbol(f"_x{i}", real=True)
            variables.append(_Variable(i - 1, joint.name, False, display, None, None, x))
            T = _expand(matmul(T, motion("prismatic", axis, x)))
        clock.check(f"the forward model, joint {i} of {desc.dof}")
    T = matmul(T, compose(desc.tool_placement.steps, alg))
    return [sp.expand(T[k][3]) for k in range(3)], variables, P


def _variables(robot: Robot, P: dict) -> list[_Variable]:
    """The polynomial variables of the joints: (c, s) of a revolute one, x of a prismatic one."""
    variables = []
    for i, joint in enumerate(robot.description.joints, start=1):
        display = sp.Symbol(joint.name if joint.name not in P else f"{joint.name}_q", real=True)
        if joint.revolute:
            c, s = sp.symbols(f"_c{i} _s{i}", real=True)
            variables.append(_Variable(i - 1, joint.name, True, display, c, s, None))
        else:
            variables.append(
                _Variable(i - 1, joint.name, False, display, None, None, sp.Symbol(f"_x{i}", real=True))
            )
    return variables


def _joint_motion(robot: Robot, v: _Variable, undo: bool = False):
    """Joint v's motion (4 × 4), or its inverse: the rotation by −q is (c, −s)."""
    axis = [_exact(float(a)) for a in robot.description.joints[v.index].axis]
    if v.revolute:
        c, s = v.c, v.s
        assert c is not None and s is not None  # a revolute joint's symbols
        return motion("revolute", axis, (c, -s if undo else s))
    x = v.x
    assert x is not None  # a prismatic joint's symbol
    return motion("prismatic", axis, -x if undo else x)


def _undone(steps: tuple[Step, ...]) -> list[Step] | None:
    """The steps of a joint placement's inverse: reversed, each undone (None for a whole
    transform, ``M``)."""

    def minus(arg: str | float):
        return f"-({arg})" if isinstance(arg, str) else -arg

    out: list[Step] = []
    for kind, arg in reversed(steps):
        if kind == "T":
            out.append(("T", tuple(minus(a) for a in arg)))
        elif kind in ("Rx", "Ry", "Rz", "Tx", "Ty", "Tz"):
            out.append((kind, minus(arg)))
        else:  # a whole transform: not a step of a joint placement (base and tool only)
            return None
    return out


def _pose_columns(robot: Robot, clock: _Clock):
    """The joints' twists (velocity of a reference point, then angular velocity: 6 entries each)
    in the frame of link m = n // 2, about the origin of joint m + 1 (see the module docstring)."""
    desc = robot.description
    P = {k: sp.Symbol(k, real=True) for k in desc.params}
    alg = _algebra(P)
    variables = _variables(robot, P)
    n, m = desc.dof, desc.dof // 2
    undone = {k: _undone(desc.joints[k - 1].placement.steps) for k in range(1, m + 1)}
    if any(steps is None for steps in undone.values()):
        m = 0  # the world frame: nothing to undo
    frames = {}  # joint k's frame in link m's (k ≤ m: after its motion, which keeps its axis)
    T = IDENTITY
    for k in range(m + 1, n + 1):
        frames[k] = T = _expand(matmul(T, compose(desc.joints[k - 1].placement.steps, alg)))
        T = _expand(matmul(T, _joint_motion(robot, variables[k - 1])))
        clock.check(f"the twists, joint {k} of {n}")
    T = IDENTITY
    for k in range(m, 0, -1):
        frames[k] = T
        T = _expand(matmul(T, _joint_motion(robot, variables[k - 1], undo=True)))
        steps = undone[k]
        assert steps is not None  # m = 0 when any is None: this loop does not run
        T = _expand(matmul(T, compose(steps, alg)))
        clock.check(f"the twists, joint {k} of {n}")
    x = [frames[m + 1][i][3] for i in range(3)] if m < n else [0, 0, 0]
    columns = []
    for v in variables:
        F = frames[v.index + 1]
        axis = [_exact(float(a)) for a in desc.joints[v.index].axis]
        w = [sp.expand(sum(F[i][j] * axis[j] for j in range(3))) for i in range(3)]
        if not v.revolute:
            columns.append(w + [0, 0, 0])
            continue
        r = [x[i] - F[i][3] for i in range(3)]
        columns.append(
            [sp.expand(w[(i + 1) % 3] * r[(i + 2) % 3] - w[(i + 2) % 3] * r[(i + 1) % 3]) for i in range(3)]
            + w
        )
    return columns, variables, P


def _position_columns(robot: Robot, clock: _Clock):
    """The columns of the tool point's Jacobian (3 entries each), world axes."""
    p, variables, P = _symbolic_position(robot, clock)
    columns = []
    for v in variables:
        if v.revolute:
            columns.append([sp.expand(-v.s * sp.diff(pk, v.c) + v.c * sp.diff(pk, v.s)) for pk in p])
        else:
            columns.append([sp.expand(sp.diff(pk, v.x)) for pk in p])
    return columns, variables, P


def _trivial(poly: sp.Poly, units: set) -> bool:
    """Whether ``poly`` is a constant times powers of cos² + sin² (checked when it is small)."""
    if poly.is_ground:
        return True
    if len(poly.terms()) > 64:
        return False
    _, factors = sp.factor_list(poly.as_expr())
    return all(f.is_number or sp.expand(f) in units for f, _ in factors)


def _det(M: list[list[sp.Poly]]) -> sp.Poly:
    r = len(M)
    if r == 1:
        return M[0][0]
    if r == 2:
        return M[0][0] * M[1][1] - M[0][1] * M[1][0]
    if r > 3:
        return _laplace(M)
    a, b, c = M[0]
    d, e, f = M[1]
    g, h, i = M[2]
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _laplace(M: list[list[sp.Poly]]) -> sp.Poly:
    """det M by Laplace expansion along the columns, each minor (a set of rows of the columns
    left) made once: 2ʳ minors, where the permutations would be r!; zero entries skipped."""
    r = len(M)
    memo: dict[tuple[int, ...], sp.Poly] = {}

    def minor(rows: tuple[int, ...]) -> sp.Poly:  # rows × the last len(rows) columns
        col = r - len(rows)
        if col == r - 1:
            return M[rows[0]][col]
        if rows not in memo:
            total = None
            for k, row in enumerate(rows):
                if M[row][col].is_zero:
                    continue
                term = M[row][col] * minor(rows[:k] + rows[k + 1 :])
                if k % 2:
                    term = -term
                total = term if total is None else total + term
            memo[rows] = M[0][0] * 0 if total is None else total
        return memo[rows]

    return minor(tuple(range(r)))


def _product_terms(M: list[list[sp.Poly]]) -> int:
    """An upper bound of the term products the expansion of det M makes."""

    r = len(M)
    sizes = [[0 if p.is_zero else len(p.terms()) for p in row] for row in M]
    return sum(math.prod(sizes[k][perm[k]] for k in range(r)) for perm in permutations(range(r)))


def _generic_rank(robot: Robot, columns: list[int], task: str) -> int:
    rng = np.random.default_rng(12345)
    best = 0
    for q in rng.uniform(robot.lower, robot.upper, size=(6, robot.dof)):
        J = task_jacobian(robot, q, task)[:, columns]
        s = np.linalg.svd(J, compute_uv=False)
        if s.size and s[0] > 0:
            best = max(best, int(np.sum(s > 1e-9 * s[0])))
    return best


def singular_set(robot: Robot, budget: float = DEFAULT_BUDGET, task: str = "position") -> SingularSet:
    """Derive where the task Jacobian loses rank, symbolically, each factor explained.

    Args:
        robot: Any arm.
        budget: Seconds the symbolic work may take [s].
        task: ``"position"`` (the tool point's Jacobian, 3 × n) or ``"pose"`` (the 6 × n Jacobian
            of the tool's velocity and angular velocity).

    Returns:
        The factors of det J (square J) or of the gcd of the maximal minors, each with its
        meaning and an example within the limits; the residual set of a non-square J.

    Raises:
        InputError: for a bad budget or task.
        SolverError: past the budget, or when a minor is too big to expand (one line).
    """

    clock = _Clock(robot, as_positive(budget, "budget"))
    if task not in TASKS:
        raise InputError(f"unknown task {task!r} (use one of {', '.join(TASKS)})", field="task")
    m = 3 if task == "position" else 6
    columns, variables, P = (_position_columns if task == "position" else _pose_columns)(robot, clock)
    kept = [(col, v) for col, v in zip(columns, variables) if any(e != 0 for e in col)]
    clock.check("the Jacobian")
    joints = _Joints.of(robot, variables)
    n = len(kept)
    rank = _generic_rank(robot, [v.index for _, v in kept], task) if n else 0
    moving = "" if n == robot.dof else f" moving joints of {robot.dof}"
    shape = f"J ({m} × {n}{moving})"
    if rank == 0:
        never = "the tool point never moves" if task == "position" else "the tool never moves"
        return SingularSet(
            robot.name, sp.Integer(0), [], [], "J", rank=0, everywhere=f"{never}: J = 0", task=task
        )
    everywhere = ""
    if rank < m:
        everywhere = (
            f"J has rank {rank} at most (fewer than {m} independent columns): the tool cannot move "
            f"along {m - rank} direction{'s' if m - rank > 1 else ''} anywhere; below, where the rank "
            "drops further"
        )
    of = "det J" if rank == m == n else f"gcd of the {rank} × {rank} minors of {shape}"
    entries = [col[i] for i in range(m) for col, _ in kept]
    try:
        polys, _opt = sp.parallel_poly_from_expr(entries)
    except sp.PolificationFailed:  # constant entries only (a Cartesian arm)
        polys, _opt = sp.parallel_poly_from_expr(entries, sp.Dummy("unused"))
    Jp = [[polys[i * n + k] for k in range(n)] for i in range(m)]
    units = {sp.expand(v.c**2 + v.s**2) for v in variables if v.revolute}
    gcd, total = _gcd_of_minors(Jp, rank, shape, units, clock)
    if len(gcd.terms()) > MAX_FACTOR_TERMS:
        raise clock.refuse(f"{of} has {len(gcd.terms())} terms, too many to factor")
    joint_factors, param_factors = _split_factors(gcd, units, set(joints.to_trig), set(P.values()))
    clock.check("factoring")
    on = [_on(joints, _numeric(robot, f, P)) for f in joint_factors]
    factors = [
        _factor(robot, f, joints, P, clock, rank, on[:i] + on[i + 1 :], task)
        for i, f in enumerate(joint_factors)
    ]
    factors.sort(key=lambda f: (len(f.joints), f.equation))
    det_trig = sp.factor(sp.trigsimp(sp.factor(gcd.as_expr()).subs(joints.to_trig)))
    residual, residual_example = "", None
    if total > 1:
        residual = (
            f"where all {total} of the {rank} × {rank} minors vanish together"
            if not factors
            else f"where all {total} of the {rank} × {rank} minors divided by the gcd vanish together"
        )
        residual_example = _rank_drop_example(robot, rank, clock, task, [v.index for _, v in kept])
    return SingularSet(
        robot.name, det_trig, factors, param_factors, of, rank, residual, residual_example, everywhere, task
    )


def _gcd_of_minors(
    Jp: list[list[sp.Poly]], rank: int, shape: str, units: set, clock: _Clock
) -> tuple[sp.Poly, int]:
    """The gcd of the rank × rank minors of Jp (the smallest first; stopped once it is trivial),
    and how many minors there are."""
    candidates = []
    for rows in combinations(range(len(Jp)), rank):
        for cols in combinations(range(len(Jp[0])), rank):
            M = [[Jp[i][k] for k in cols] for i in rows]
            candidates.append((_product_terms(M), M))
    candidates.sort(key=lambda c: c[0])  # the smallest minors first: their gcd is the cheapest bound
    total = len(candidates)
    gcd, computed = None, 0
    for size, M in candidates:
        if size > MAX_PRODUCT_TERMS:
            raise clock.refuse(
                f"a {rank} × {rank} minor of {shape} would expand to more than "
                f"{MAX_PRODUCT_TERMS:,} term products"
            )
        d = _det(M)
        computed += 1
        clock.check(f"minor {computed} of {total}")
        if d.is_zero:
            continue
        gcd = d if gcd is None else gcd.gcd(d)
        clock.check(f"the gcd of {computed} of the {total} minors")
        if computed < total and _trivial(gcd, units):
            break  # no factor common to all of them (but cos² + sin² = 1)
    if gcd is None:
        raise clock.refuse(
            f"every {rank} × {rank} minor of {shape} is zero, yet J has rank {rank} numerically"
        )
    return gcd, total


def _split_factors(gcd: sp.Poly, units: set, joint_symbols: set, parameters: set) -> tuple[list, list]:
    """The factors of the gcd in the joints, and those of the parameters alone (cos² + sin² and
    numbers left out)."""
    _, factor_list = sp.factor_list(gcd.as_expr())
    joint_factors, param_factors = [], []
    for base_factor, _power in factor_list:
        if sp.expand(base_factor) in units:
            continue
        if not (base_factor.free_symbols & joint_symbols):
            if base_factor.free_symbols & parameters:
                param_factors.append(base_factor)
            continue
        joint_factors.append(base_factor)
    return joint_factors, param_factors


@dataclass
class _Joints:
    """The polynomial variables of the joints and how to read them."""

    variables: list[_Variable]
    to_trig: dict
    bounds: dict
    index_of: dict

    @staticmethod
    def of(robot: Robot, variables: list[_Variable]) -> _Joints:
        to_trig, bounds, index_of = {}, {}, {}
        for v in variables:
            if v.revolute:
                to_trig[v.c], to_trig[v.s] = sp.cos(v.symbol), sp.sin(v.symbol)
                bounds[v.c] = bounds[v.s] = 1.0
                index_of[v.c] = index_of[v.s] = v.index
            else:
                to_trig[v.x] = v.symbol
                bounds[v.x] = max(1.0, abs(robot.lower[v.index]), abs(robot.upper[v.index]))
                index_of[v.x] = v.index
        return _Joints(variables, to_trig, bounds, index_of)

    def scale(self, poly_expr: sp.Expr) -> float:
        """Σ |coefficient| × the largest value of its monomial within the limits: the factor's size."""
        gens = [g for g in self.to_trig if g in poly_expr.free_symbols]
        if not gens:
            return abs(float(poly_expr)) or 1.0
        total = 0.0
        for monom, coeff in sp.Poly(poly_expr, *gens).terms():
            total += abs(float(coeff)) * math.prod(self.bounds[g] ** e for g, e in zip(gens, monom))
        return total or 1.0

    def function(self, numeric: sp.Expr):
        """``numeric`` (in the polynomial variables) as a numpy function of all joint values."""
        return sp.lambdify(
            [v.symbol for v in self.variables], numeric.subs(self.to_trig), "numpy", dummify=True
        )

    def involved(self, expr: sp.Expr) -> list[int]:
        return sorted({self.index_of[g] for g in expr.free_symbols if g in self.index_of})


def _factor(
    robot: Robot,
    base_factor: sp.Expr,
    joints: _Joints,
    P: dict,
    clock: _Clock,
    rank: int,
    others: list,
    task: str = "position",
) -> SingularFactor:
    trig = sp.simplify(sp.trigsimp(base_factor.subs(joints.to_trig)))
    if trig.could_extract_minus_sign():
        trig = -trig
    involved = joints.involved(base_factor)
    numeric = _numeric(robot, base_factor, P)
    # an example on this factor alone says most; one where others vanish too will do
    example = _example(robot, numeric, joints, involved, rank, clock, others, task)
    if example is None and others:
        example = _example(robot, numeric, joints, involved, rank, clock, [], task)
    clock.check("the examples")
    names = [robot.joint_names[i] for i in involved]
    meaning = _meaning(robot, numeric, joints, example, task)
    return SingularFactor(trig, f"{trig} = 0", names, meaning, example)


def _numeric(robot: Robot, base_factor: sp.Expr, P: dict) -> sp.Expr:
    """The factor at the file's parameter values (exact)."""
    return base_factor.subs({P[k]: _exact(v) for k, v in robot.description.params.items()})


def _on(joints: _Joints, numeric: sp.Expr, tol: float = ON_FACTOR_TOL):
    """(f, tolerance) of a factor: q is on it when |f(q)| ≤ tolerance."""
    return joints.function(numeric), tol * joints.scale(numeric)


def _example(
    robot: Robot,
    numeric: sp.Expr,
    joints: _Joints,
    involved: list[int],
    rank: int,
    clock: _Clock,
    others: list,
    task: str = "position",
) -> np.ndarray | None:
    """A configuration within the limits on the factor (and on none of ``others``, a list of
    (f, tolerance)), checked singular; None if none is found."""
    if not involved:
        return None
    f, tol = _on(joints, numeric)
    lo, hi = robot.lower, robot.upper
    rng = np.random.default_rng(2024)
    starts = np.vstack([(lo + hi) / 2, rng.uniform(lo, hi, size=(SEARCH_STARTS, robot.dof))])
    grid = np.linspace(0.0, 1.0, SEARCH_GRID)

    def value(Q: np.ndarray, fun: Callable[..., Any] = f) -> np.ndarray:
        out = fun(*Q.T)
        return np.broadcast_to(np.asarray(out, dtype=float), (Q.shape[0],))

    def valid(q: np.ndarray) -> bool:
        if abs(float(value(q[None, :])[0])) > tol or not robot.within_limits(q):
            return False
        if any(abs(float(value(q[None, :], g)[0])) <= 1e3 * g_tol for g, g_tol in others):
            return False
        return singularity(robot, q, task=task).rank < rank

    def accept(q: np.ndarray) -> bool:
        clean = np.where(np.abs(q) < 1e-12, 0.0, q)  # round-off of a zero, for the reader
        if valid(clean):
            q[:] = clean
            return True
        return valid(q)

    for q0 in starts:
        for k in involved:
            Q = np.repeat(q0[None, :], SEARCH_GRID, axis=0)
            Q[:, k] = lo[k] + grid * (hi[k] - lo[k])
            F = value(Q)
            for j in np.flatnonzero(F == 0):
                if accept(Q[j]):
                    return Q[j]
            for j in np.flatnonzero(np.sign(F[:-1]) * np.sign(F[1:]) < 0):
                q = _bisect(value, Q[j], Q[j + 1], F[j])
                if accept(q):
                    return q
            q = _golden(value, Q, int(np.argmin(np.abs(F))))  # a touching zero (no sign change)
            if accept(q):
                return q
        clock.check("the search for examples")
    return None


def _bisect(value: Callable[[np.ndarray], np.ndarray], a: np.ndarray, b: np.ndarray, fa: float) -> np.ndarray:
    for _ in range(80):
        m = (a + b) / 2
        fm = float(value(m[None, :])[0])
        if fm == 0 or np.array_equal(m, a) or np.array_equal(m, b):
            return m
        if np.sign(fm) == np.sign(fa):
            a, fa = m, fm
        else:
            b = m
    return (a + b) / 2


def _golden(value: Callable[[np.ndarray], np.ndarray], Q: np.ndarray, j: int) -> np.ndarray:
    a = Q[max(j - 1, 0)].copy()
    b = Q[min(j + 1, len(Q) - 1)].copy()
    ratio = (math.sqrt(5) - 1) / 2
    for _ in range(80):
        c = b - ratio * (b - a)
        d = a + ratio * (b - a)
        if abs(float(value(c[None, :])[0])) < abs(float(value(d[None, :])[0])):
            b = d
        else:
            a = c
    return (a + b) / 2


def _rank_drop_example(
    robot: Robot, rank: int, clock: _Clock, task: str, moving: list[int]
) -> np.ndarray | None:
    """A configuration within the limits where J's rank is below ``rank``: Levenberg–Marquardt
    on the vector of its ``rank`` × ``rank`` minors from random starts, kept in the box; checked
    by :func:`~toolkit.singularity.singularity`. None if none is found."""
    rng = np.random.default_rng(7)
    lo, hi = robot.lower, robot.upper
    rows = 3 if task == "position" else 6
    subsets = [
        (r, c) for r in combinations(range(rows), rank) for c in combinations(range(len(moving)), rank)
    ]

    def minors(q: np.ndarray) -> np.ndarray:
        J = task_jacobian(robot, q, task)[:, moving]
        return np.array([np.linalg.det(J[np.ix_(r, c)]) for r, c in subsets])

    for start in rng.uniform(lo, hi, size=(16, robot.dof)):
        q, damping = start.copy(), 1e-3
        r = minors(q)
        for _ in range(40):
            if robot.within_limits(q) and singularity(robot, q, task=task).rank < rank:
                return q
            h = 1e-7
            A = np.empty((len(r), len(moving)))
            for j, k in enumerate(moving):
                e = np.zeros(robot.dof)
                e[k] = h if q[k] + h <= hi[k] else -h
                A[:, j] = (minors(q + e) - r) / e[k]
            step = np.linalg.solve(A.T @ A + damping * np.eye(len(moving)), -A.T @ r)
            trial = q.copy()
            trial[moving] = np.clip(q[moving] + step, lo[moving], hi[moving])
            r_trial = minors(trial)
            if np.linalg.norm(r_trial) < np.linalg.norm(r):
                q, r, damping = trial, r_trial, max(damping / 10, 1e-12)
            else:
                damping *= 10
        clock.check("the search for a residual example")
    return None


MATCH_TOL = 1e-9
"""A factor matches a family's known one when they agree to this (relative) up to a constant: the
round-off of the family's own lines (a URDF's π/2 to 11 digits) against the exact model."""


def _meaning(robot: Robot, numeric: sp.Expr, joints: _Joints, example: np.ndarray | None, task: str) -> str:
    """The family's words for the factor (a family of the same task's target), else what the
    Jacobian says at the example."""
    params = robot.description.params
    family = robot.closed_form
    if family is not None and target_of(family) == task:
        f = joints.function(numeric)
        rng = np.random.default_rng(0)
        samples = rng.uniform(robot.lower, robot.upper, size=(20, robot.dof))
        ours = np.array([float(f(*q)) for q in samples])
        for _label, known, meaning in family.singular_factors:
            theirs = np.array([known(params, q) for q in samples])
            scale = np.dot(ours, theirs) / max(np.dot(theirs, theirs), 1e-300)
            if np.allclose(ours, scale * theirs, rtol=0, atol=MATCH_TOL * max(np.abs(ours).max(), 1e-300)):
                return meaning
    if example is None:
        return "no configuration within the joint limits was found on this set"
    report = singularity(robot, example, task=task)
    moving = set(robot.moving_joints)
    said = [
        f"lost direction (world) {fmt_vector(u)}, a force along it costs no torque"
        for u in report.lost_directions
    ]
    for v in report.null_motions:
        if set(np.flatnonzero(np.abs(v) > 1e-9)) & moving:
            said.append(f"null motion {fmt_vector(v)}")
    return f"at q = {fmt_vector(example)} on this set: " + "; ".join(said)
