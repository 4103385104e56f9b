"""Solving the QP of one IK step (:mod:`toolkit.ik.formulation`) inside compiled CasADi
functions, and the functions the solvers call: a differential-IK step, chunks of full-IK
iterations, the merit of an iterate.

Every function here takes the problem's numbers as its last input, ``params``
(:meth:`toolkit.ik.formulation.Problem.values`): it is built once per shape of problem.

Solving (``solver``):

- ``"enumerate"``: box-only QPs of at most ``MAX_ENUMERATED`` variables, exactly, by trying
  every active set (:mod:`toolkit.qp.enumeration`) — straight-line code;
- ``"active_set"``: larger box-only QPs, by primal-dual active-set passes, checked;
- ``"qrqp"``: CasADi's active-set ``qrqp`` inside the same compiled function, on the QP
  with one slack s ≥ 0 per row (``lower_A ≤ A v + s``, ``A v − s ≤ upper_A``) at the exact
  penalty ρ Σ s (ρ above any multiplier): the QP is always feasible, and when the hard QP
  is feasible its solution is the hard one (s = 0); a positive slack is a relaxed
  constraint, reported. Every solve is checked in the graph by its KKT conditions
  (stationarity, feasibility, signs of the multipliers): the ``residual`` output;
- a Python-side backend by name (``"proxqp"`` or any qpsolvers name) on the same slack
  QP, its status checked (:class:`PythonQP`).

The two box-only solvers try the free minimiser first and run only when it leaves the box
(a CasADi switch, :func:`_switched`): most steps and iterations have no active bound, and
their compiled call then skips the solve; the enumeration also tries the active-set passes
before enumerating. The answer is the same, to round-off (each is the exact solution).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from ..aliases import BoxSolver, Expr
from ..errors import SolverError
from ..qp.backends import DenseQP
from ..qp.enumeration import active_set_box_qp, enumerated_box_qp, enumerated_qp, spd_solve
from ..qp.solvers import BOX_ONLY_SOLVERS, IN_GRAPH_SOLVERS
from .formulation import Formulation

BIG = 1e20
"""Stands for an infinite bound where an exact enumeration needs finite numbers."""
QRQP_OPTIONS: dict[str, Any] = {
    "print_iter": False,
    "print_header": False,
    "print_info": False,
    "error_on_fail": False,
    "constr_viol_tol": 1e-10,
    "dual_inf_tol": 1e-10,
    "max_iter": 200,
}
IK_PASSES = 3
"""Primal-dual active-set passes per full-IK iteration (:func:`toolkit.qp.enumeration.active_set_box_qp`)."""
RESIDUAL_TOL = 1e-7
"""Largest relative KKT residual of a solve that counts as solved."""
STAT_NAMES = ("sigma_min", "damping", "outside", "sigma_max", "slack", "residual", "finite")
"""The entries of a step's ``stats`` output, before the tasks' errors (``Formulation.error_parts``)."""


def _finite(x: Expr):
    return ca.fmin(ca.fmax(x, -BIG), BIG)


def slack_qp(data: dict):
    """The always-feasible QP with one slack per row, in the variables x = [v; s]: returns
    (H, g, A, lower_A, upper_A, lower_x, upper_x) as CasADi expressions.

    Rows (made unit first, so the penalty bounds every multiplier): hard, ``min(lower_A, 0) ≤
    A v ≤ max(upper_A, 0)`` — a row that holds at q holds after the step, a row broken at q
    gets no worse; soft, ``lower_A ≤ A v + s`` and ``A v − s ≤ upper_A`` at the cost ρ Σ s —
    a broken row comes back as far as the others allow. v = 0 meets the hard rows, so the QP
    is feasible whenever the box holds 0 (q within its joint limits)."""
    H, g, A, lA, uA, lb, ub = (data[k] for k in ("H", "g", "A", "lA", "uA", "lb", "ub"))
    n, k = H.shape[0], A.shape[0]
    if k:
        norms = ca.fmax(ca.sqrt(ca.sum2(A * A)), 1e-12)
        A, lA, uA = A / ca.repmat(norms, 1, n), lA / norms, uA / norms
    scale = (
        1 + ca.mmax(ca.fabs(g)) + ca.mmax(ca.fabs(H)) * (1 + ca.mmax(ca.fabs(_finite(ca.vertcat(lb, ub)))))
    )
    rho = 1e3 * scale
    mu_s = 1e-6 * ca.trace(H) / n
    H_aug = ca.blockcat([[H, ca.DM.zeros(n, k)], [ca.DM.zeros(k, n), mu_s * ca.DM.eye(k)]])
    g_aug = ca.vertcat(g, rho * ca.DM.ones(k))
    eye, zeros = ca.DM.eye(k), ca.DM.zeros(k, k)
    A_aug = ca.vertcat(ca.horzcat(A, zeros), ca.horzcat(A, eye), ca.horzcat(A, -eye))
    inf = np.inf * ca.DM.ones(k)
    l_aug = ca.vertcat(ca.fmin(lA, 0), lA, -inf)
    u_aug = ca.vertcat(ca.fmax(uA, 0), inf, uA)
    lx = ca.vertcat(lb, ca.DM.zeros(k))
    ux = ca.vertcat(ub, inf)
    return H_aug, g_aug, A_aug, l_aug, u_aug, lx, ux


def kkt_residual(
    H: Expr, g: Expr, A: Expr, lA: Expr, uA: Expr, lx: Expr, ux: Expr, x: Expr, lam_a: Expr, lam_x: Expr
):
    """Relative KKT residual of (x, λ) for ``min ½xᵀHx + gᵀx, lA ≤ Ax ≤ uA, lx ≤ x ≤ ux``
    with CasADi's sign convention (λ > 0 at an upper bound, < 0 at a lower one): the worst
    of stationarity, primal feasibility and complementarity (with the multipliers' signs).

    Complementarity is measured per bound as ``min(|λ| / λ-scale, gap / bound-scale)``: a
    multiplier must vanish, or its bound hold with equality, each relative to its own scale.
    (A product ``|λ| · gap`` over the product of the scales lets a wrong multiplier through
    when a large penalty in g or an infinite bound inflates a scale: qrqp's VM has returned a
    non-optimal point, with a multiplier on a free variable, that such a test passed.)"""
    ax = A @ x
    stationarity = H @ x + g + A.T @ lam_a + lam_x
    scale = 1 + ca.mmax(ca.fabs(g)) + ca.mmax(ca.fabs(H @ x))
    # the size of the finite bounds (an infinite one, 1e20 once made finite, would hide every
    # primal violation behind it)
    bound_scale = 1 + ca.mmax(ca.fmin(ca.fabs(ca.vertcat(lx, ux, x)), 1e6))
    primal = ca.vertcat(lA - ax, ax - uA, lx - x, x - ux, 0)

    def unmet(lam: Expr, gap: Expr):  # ~0 when λ ~ 0 or the bound is met with equality
        return ca.fmin(lam / scale, ca.fmin(ca.fabs(gap), BIG) / bound_scale)

    comp = ca.vertcat(
        unmet(ca.fmax(lam_a, 0), uA - ax),
        unmet(ca.fmax(-lam_a, 0), ax - lA),
        unmet(ca.fmax(lam_x, 0), ux - x),
        unmet(ca.fmax(-lam_x, 0), x - lx),
        0,
    )
    return ca.fmax(
        ca.fmax(ca.mmax(ca.fabs(stationarity)) / scale, ca.mmax(primal) / bound_scale), ca.mmax(comp)
    )


def _symbols(form: Formulation, sym: Callable[..., ca.SX | ca.MX]):
    n = form.n
    return (
        sym("q", n),
        sym("targets", form.target_size),
        sym("dt"),
        sym("v_bias", n),
        sym("w_bias"),
        sym("params", form.param_size),
    )


INPUT_NAMES = ["q", "targets", "dt", "v_bias", "w_bias", "params"]


def data_function(form: Formulation) -> ca.Function:
    """q, targets, dt, v_bias, w_bias → H, g, A, lower_A, upper_A, lower, upper, errors, stats."""
    q, targets, dt, v_bias, w_bias, params = _symbols(form, ca.SX.sym)
    d = form.expressions(q, dt, targets, v_bias, w_bias, params)
    stats = ca.vertcat(d["sigma_min"], d["damping"], d["outside"], d["sigma_max"])
    outputs = [ca.densify(d[k]) for k in ("H", "g", "A", "lA", "uA", "lb", "ub", "errors")] + [stats]
    names = ["H", "g", "A", "lower_A", "upper_A", "lower", "upper", "errors", "stats"]
    return ca.Function("ik_qp_data", [q, targets, dt, v_bias, w_bias, params], outputs, INPUT_NAMES, names)


def qp_data(form: Formulation) -> ca.Function:
    """:func:`data_function` of ``form``, built once."""
    if "data" not in form.function_memo:
        form.function_memo["data"] = data_function(form)
    return form.function_memo["data"]


def _scatter(v_sub: Expr, variables: list[int], n: int):
    return ca.vertcat(*[v_sub[variables.index(k)] if k in variables else 0 for k in range(n)])


class _FreeFirst:
    """A box-QP solver for the fast branch of :func:`_switched`: the free minimiser, with a
    record of whether each solve's lay in the box (when every one did, it is the solution)."""

    def __init__(self, solver: str) -> None:
        self.solver = solver
        self.inside: list[ca.SX] = []

    def __call__(self, H: Expr, g: Expr, lb: Expr, ub: Expr):
        x = spd_solve(H, -g)
        inside = ca.logic_and(ca.mmax(ca.vertcat(lb - x, x - ub)) <= 0, ca.fabs(ca.sum1(x)) < ca.inf)
        self.inside.append(inside)
        return x, (ca.DM(0.0) if self.solver == "enumerate" else _box_measure(H, g, lb, ub, x))


class _ActiveSetFirst:
    """A box-QP solver for the middle branch of :func:`_switched` with the enumeration: the
    active-set passes, with a record of whether each solve's KKT measure says it is the
    solution (to round-off); where one is not, the enumeration runs."""

    def __init__(self, displacement: bool) -> None:
        self.solve = _box_solver("active_set", displacement)
        self.inside: list[ca.SX] = []

    def __call__(self, H: Expr, g: Expr, lb: Expr, ub: Expr):
        x, residual = self.solve(H, g, lb, ub)
        self.inside.append(residual <= ACTIVE_SET_ACCEPT)
        return x, ca.DM(0.0)


ACTIVE_SET_ACCEPT = 1e-12
"""Largest relative KKT measure of the active-set passes that the enumerating solver takes as
its solution (the enumeration's own, to round-off) without enumerating."""


def _box_measure(H: Expr, g: Expr, lb: Expr, ub: Expr, x: Expr):
    """The free x's KKT measure (its gradient in units of x) relative to the bounds' size."""
    scale = 1.0 / ca.fmax(ca.trace(H), 1e-300)
    return ca.mmax(ca.fabs(H @ x + g)) * scale / (1 + ca.mmax(ca.fmin(ca.fabs(ca.vertcat(lb, ub)), 1e6)))


def _box_solver(solver: str, displacement: bool):
    """H, g, lb, ub → (x, residual) of a box-only QP by the named in-graph solver."""
    if solver == "enumerate":
        return lambda H, g, lb, ub: (enumerated_box_qp(H, g, lb, ub), ca.DM(0.0))

    def active_set(H: Expr, g: Expr, lb: Expr, ub: Expr):
        # the full IK iterates anyway: three passes (a rare miss is flagged and re-solved); a
        # differential-IK step takes n + 2
        x, measure = active_set_box_qp(H, g, lb, ub, IK_PASSES if displacement else None)
        return x, measure / (1 + ca.mmax(ca.fmin(ca.fabs(ca.vertcat(lb, ub)), 1e6)))

    return active_set


def _solve(
    form: Formulation,
    solver: str,
    args: tuple,
    variables: list[int] | None,
    name: str,
    box: BoxSolver | None = None,
):
    """One QP in the graph: (v, slack, residual, base stats, errors) at ``args`` = (q, targets,
    dt, v_bias, w_bias, params). ``q`` and the others are
    SX for box-only ``"enumerate"`` and ``"active_set"``, MX otherwise; ``variables``
    restricts the QP to some joints; ``box`` replaces the box-only QP's solver (H, g, lb, ub →
    x, residual)."""
    n = form.n
    q, targets, dt, v_bias, w_bias, params = args
    sub = variables if variables is not None else list(range(n))
    if solver in BOX_ONLY_SOLVERS:
        d = form.expressions(q, dt, targets, v_bias, w_bias, params)
        H, g, lb, ub = d["H"][sub, sub], d["g"][sub], _finite(d["lb"][sub]), _finite(d["ub"][sub])
        base = ca.vertcat(d["sigma_min"], d["damping"], d["outside"], d["sigma_max"])
        if isinstance(box, _FreeFirst) and form.bounds_sigma:  # no σ: λ² = 0 where "undamped"
            H, base = d["H_free"][sub, sub], ca.vertcat(math.nan, 0.0, d["outside"], math.nan)
            box.inside.append(d["undamped"] > 0)
        if form.box_only:
            x, residual = (box or _box_solver(solver, form.settings.displacement))(H, g, lb, ub)
            return _scatter(x, sub, n), ca.DM(0.0), residual, base, d["errors"]
        A, lA, uA = d["A"][:, sub], _finite(d["lA"]), _finite(d["uA"])
        x, residual = staged_enumeration(form, variables)(H, g, lb, ub, A, lA, uA)
        return _scatter(x, sub, n), ca.DM(0.0), residual, base, d["errors"]
    H, g, A, lA, uA, lb, ub, errors, base = qp_data(form)(q, targets, dt, v_bias, w_bias, params)
    x, slack, residual = staged_qrqp(form, len(sub), name)(
        H[sub, sub], g[sub], A[:, sub], lA, uA, lb[sub], ub[sub]
    )
    v = _scatter(x, sub, n) if variables is not None else x
    return v, slack, residual, base, errors


def _conic(name: str, n: int, m: int, max_iter: int = QRQP_OPTIONS["max_iter"]) -> ca.Function:
    options = dict(QRQP_OPTIONS, max_iter=max_iter)
    return ca.conic(name, "qrqp", {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity.dense(m, n)}, options)


HARD_ITERATIONS = 50
"""qrqp's iterations on the hard QP (stage 2 of :func:`staged_qrqp`) before the slack form
takes over: a feasible IK step's takes a few."""


def _unit_rows(A: Expr, lA: Expr, uA: Expr):
    """The rows made unit (a zero row stays zero, its bounds scaled by 1e12)."""
    norms = ca.fmax(ca.sqrt(ca.sum2(A * A)), 1e-12)
    return A / ca.repmat(norms, 1, A.shape[1]), lA / norms, uA / norms


def staged_qrqp(form: Formulation, m: int, name: str) -> ca.Function:
    """H, g, A, lower_A, upper_A, lb, ub → (x, slack, residual): the QP with rows by qrqp, in
    three stages, each run only when the one before did not solve it (short-circuit switches):

    1. the box-only QP by the primal-dual active-set passes: when its KKT measure is below
       RESIDUAL_TOL and every row holds there, it is the solution (the feasible set is inside
       the box's) — most steps, whose rows do not bind;
    2. qrqp on the hard QP (rows made unit), at most HARD_ITERATIONS iterations, taken when its
       KKT residual is below RESIDUAL_TOL;
    3. qrqp on the always-feasible slack form (:func:`slack_qp`): the rows that cannot hold are
       relaxed, the largest relaxation is ``slack``.

    ``residual`` is the KKT residual of the stage that answered (0 for the first)."""
    key = ("staged_qrqp", m)
    if key in form.function_memo:
        return form.function_memo[key]
    k, displacement = form.k, form.settings.displacement
    H, g, lb, ub = ca.SX.sym("H", m, m), ca.SX.sym("g", m), ca.SX.sym("lb", m), ca.SX.sym("ub", m)
    A, lA, uA = ca.SX.sym("A", k, m), ca.SX.sym("lA", k), ca.SX.sym("uA", k)
    x1, measure = _box_solver("active_set", displacement)(H, g, _finite(lb), _finite(ub))
    ax = A @ x1
    tol = 1e-12 * (1 + ca.fmin(ca.fabs(ca.vertcat(lA, uA)), 1e6))
    holds = ca.logic_and(
        measure <= RESIDUAL_TOL, ca.mmax(ca.vertcat(ca.vertcat(lA - ax, ax - uA) - tol, 0)) <= 0
    )
    box = ca.Function(f"{name}_box_stage", [H, g, lb, ub, A, lA, uA], [x1, holds])
    args = [
        ca.MX.sym(label, a.sparsity())
        for label, a in zip("H g lb ub A lA uA".split(), [H, g, lb, ub, A, lA, uA])
    ]
    Hm, gm, lbm, ubm, Am, lAm, uAm = args
    x_box, ok = box(*args)
    An, lAn, uAn = _unit_rows(Am, lAm, uAm)
    hard = _conic(f"{name}_hard_qp", m, k, HARD_ITERATIONS)(
        h=Hm, g=gm, a=An, lba=lAn, uba=uAn, lbx=lbm, ubx=ubm
    )
    x2 = hard["x"]
    residual2 = kkt_residual(Hm, gm, An, lAn, uAn, lbm, ubm, x2, hard["lam_a"], hard["lam_x"])
    Ha, ga, Aa, la, ua, lx, ux = slack_qp(
        {"H": Hm, "g": gm, "A": Am, "lA": lAm, "uA": uAm, "lb": lbm, "ub": ubm}
    )
    soft = _conic(f"{name}_qp", m + k, 3 * k)(h=Ha, g=ga, a=Aa, lba=la, uba=ua, lbx=lx, ubx=ux)
    x3 = soft["x"]
    residual3 = kkt_residual(Ha, ga, Aa, la, ua, lx, ux, x3, soft["lam_a"], soft["lam_x"])
    third = ca.vertcat(x3[:m], ca.mmax(ca.vertcat(x3[m:], 0)), residual3)
    later = ca.if_else(residual2 <= RESIDUAL_TOL, ca.vertcat(x2, 0, residual2), third, True)
    out = ca.if_else(ok, ca.vertcat(x_box, 0, 0), later, True)
    names = ["H", "g", "A", "lA", "uA", "lb", "ub"]
    order = [Hm, gm, Am, lAm, uAm, lbm, ubm]
    form.function_memo[key] = ca.Function(
        f"{name}_staged_qrqp", order, [out[:m], out[m], out[m + 1]], names, ["x", "slack", "residual"]
    )
    return form.function_memo[key]


def staged_enumeration(form: Formulation, variables: list[int] | None = None) -> ca.Function:
    """H, g, lb, ub, A, lower_A, upper_A → (x, residual): the exact QP with rows, in two stages.

    Stage 1 solves the box-only QP (the free minimiser when it lies in the box, else by its
    3ⁿ active sets: :func:`_switched`); if every row holds at that solution it is the
    solution of the whole QP (its feasible set is inside the box's).
    Only when a row is active does stage 2, the enumeration with the rows
    (:func:`toolkit.qp.enumeration.enumerated_qp`), run: a short-circuit ``if_else``, so
    the compiled step pays for it only then. It first tries the active sets of the rows
    alone, every variable free (8 for two rows), and enumerates them all (131 for three
    joints and two rows) only when their KKT measure is above ACTIVE_SET_ACCEPT: tracking
    along a limit rarely has a joint at its bound too. The residual is the KKT measure
    relative to the bounds' size: ~0 when the hard QP is feasible, positive when it is not
    (a start outside a row: the caller then solves the slack form instead).
    """
    m = form.n if variables is None else len(variables)
    key = ("staged", m)
    if key not in form.function_memo:
        H, g = ca.SX.sym("H", m, m), ca.SX.sym("g", m)
        lb, ub = ca.SX.sym("lb", m), ca.SX.sym("ub", m)
        A, lA, uA = ca.SX.sym("A", form.k, m), ca.SX.sym("lA", form.k), ca.SX.sym("uA", form.k)
        args = [H, g, lb, ub, A, lA, uA]

        def box_stage(box: BoxSolver):
            x_box, _ = box(H, g, lb, ub)
            ax = A @ x_box
            slack = 1e-12 * (1 + ca.fmin(ca.fabs(ca.vertcat(lA, uA)), 1e6))
            return [x_box, ca.mmax(ca.vertcat(lA - ax, ax - uA) - slack) <= 0]

        names = ["H", "g", "lb", "ub", "A", "lA", "uA"]
        box = _switched(form, "enumerate", "box_stage", args, box_stage, names, ["x", "holds"])
        bound_scale = 1 + ca.mmax(ca.fmin(ca.fabs(ca.vertcat(lb, ub, lA, uA)), 1e6))
        x, measure = enumerated_qp(H, g, lb, ub, A, lA, uA, min_rows=1, free_only=True)
        rows_free = ca.Function("rows_free_stage", args, [x, measure / bound_scale])
        x, measure = enumerated_qp(H, g, lb, ub, A, lA, uA, min_rows=1)  # stage 1 broke a row
        rows = ca.Function("rows_stage", args, [x, measure / bound_scale])
        margs = [ca.MX.sym(f"a{i}", a.sparsity()) for i, a in enumerate(args)]
        x1, ok = box(*margs)
        x2, residual2 = rows_free(*margs)
        # one short-circuit switch on both outputs each (two would evaluate a stage twice)
        out2 = ca.if_else(
            residual2 <= ACTIVE_SET_ACCEPT, ca.vertcat(x2, residual2), ca.vertcat(*rows(*margs)), True
        )
        out = ca.if_else(ok, ca.vertcat(x1, 0), out2, True)
        form.function_memo[key] = ca.Function("staged_enumeration", margs, [out[:m], out[m]])
    return form.function_memo[key]


def in_graph_solver(form: Formulation, variables: list[int] | None = None) -> str:
    """What ``solver="auto"`` compiles: the exact enumeration where it applies, the
    primal-dual active-set passes for larger box-only QPs, qrqp otherwise."""
    if form.enumerable(variables):
        return "enumerate"
    return "active_set" if form.box_only else "qrqp"


def _in_graph_symbols(form: Formulation, solver: str, variables: list[int] | None = None):
    if solver not in IN_GRAPH_SOLVERS:
        raise ValueError(f"unknown in-graph solver {solver!r}")
    if solver == "enumerate" and not form.enumerable(variables):
        raise ValueError("the enumeration needs at most 4 variables and few rows")
    if solver == "active_set" and not form.box_only:
        raise ValueError("the active-set passes are for box-only QPs")
    mx = solver == "qrqp" or (solver == "enumerate" and not form.box_only)  # calls with if_else
    return _symbols(form, ca.MX.sym if mx else ca.SX.sym)


def _first_branch(
    form: Formulation,
    solver: str,
    name: str,
    symbols: list,
    build: Callable[[BoxSolver], list[ca.SX]],
    first: str = "free",
):
    """The fast branch of :func:`_switched` alone, an SX Function of the same inputs: the
    outputs of ``build`` with the free minimiser (or the active-set passes) as the box QP's
    solver, then ``inside``: 1 when every solve's answer is the solution (then the outputs are
    those of the switched function), else 0."""
    free = _FreeFirst(solver) if first == "free" else _ActiveSetFirst(form.settings.displacement)
    fast_out = [ca.densify(o) for o in build(free)]
    inside = free.inside[0]
    for flag in free.inside[1:]:
        inside = ca.logic_and(inside, flag)
    return ca.Function(f"{name}_free", symbols, fast_out + [inside])


def _switched(
    form: Formulation,
    solver: str,
    name: str,
    symbols: list,
    build: Callable[[BoxSolver], list[ca.SX]],
    names_in: list[str],
    names_out: list[str],
    slow: ca.Function | None = None,
    first: str = "free",
):
    """A Function of ``build(box)`` (SX outputs, ``box`` the box QP's solver) that tries the
    free minimiser first: when it lies in the box at every solve, it is the solution and the
    outputs are the fast branch's; only otherwise does the branch with ``solver`` run (a CasADi
    switch: compiled code evaluates one branch, not both), or ``slow`` (a Function of the same
    signature that gives the same answers, e.g. one switched solve after another). With the
    enumeration, the branch after the free minimiser first tries the active-set passes
    (``first="active_set"``) and enumerates only where they miss. For box-only
    ``"enumerate"`` and ``"active_set"``; ``symbols`` are SX."""
    fast = _first_branch(form, solver, name, symbols, build, first)
    shapes = [fast.sparsity_out(i) for i in range(fast.n_out() - 1)]
    if slow is None and first == "free" and solver == "enumerate":
        slow = _switched(form, solver, f"{name}_as", symbols, build, names_in, names_out, first="active_set")
    if slow is None:
        slow_out = [ca.densify(o) for o in build(_box_solver(solver, form.settings.displacement))]
        slow = ca.Function(f"{name}_solve", symbols, slow_out)
    skip = ca.Function(f"{name}_skip", symbols, [ca.SX.zeros(sp) for sp in shapes])
    switch = ca.Function.conditional(f"{name}_switch", [slow], skip)  # 0: solve; else skip
    args = [ca.MX.sym(label, a.sparsity()) for label, a in zip(names_in, symbols)]
    *fast_values, inside = fast(*args)
    slow_values = switch(inside, *args)
    outputs = [ca.if_else(inside, a, b) for a, b in zip(fast_values, slow_values)]
    return ca.Function(name, args, outputs, names_in, names_out)


def _switchable(form: Formulation, solver: str) -> bool:
    return form.box_only and solver in BOX_ONLY_SOLVERS


def step_function(form: Formulation, solver: str, name: str = "ik_step", free_branch: bool = False):
    """q, targets, dt, v_bias, w_bias → q_next, v, stats: one Function with the QP inside
    (``solver`` is ``"enumerate"``, ``"active_set"`` or ``"qrqp"``; box-only QPs try the free
    minimiser first, :func:`_switched`). ``stats`` holds STAT_NAMES (``finite`` is 1 when
    q_next is finite, 0 when any input was not), then the tasks' errors before the step, then
    after it.

    With ``free_branch``: the free minimiser's branch alone (:func:`_first_branch`, a fourth
    output ``inside``), or None where there is no such branch (rows, or qrqp). Calling it first
    and the whole function only where ``inside`` is 0 gives the same answers, without the
    switch's cost on the common path."""
    symbols = _in_graph_symbols(form, solver)
    q, targets, dt, v_bias, w_bias, params = symbols

    def build(box: BoxSolver | None = None):
        v, slack, residual, base, errors = _solve(form, solver, symbols, None, name, box)
        q_next = form.finish(q, v, dt, targets, params)
        # σ_min and σ_max (base[0], base[3]) are NaN where the fast branch did not compute them
        finite = ca.fabs(ca.sum1(q_next) + ca.sum1(errors) + base[1] + base[2]) < ca.inf
        finite = ca.logic_and(finite, form.targets_valid(targets))  # hot paths pass them unparsed
        after = form.error_expressions(q_next, targets, params)
        return [q_next, v, ca.vertcat(base, slack, residual, finite, errors, after)]

    names_out = ["q_next", "v", "stats"]
    if free_branch:
        return _first_branch(form, solver, name, list(symbols), build) if _switchable(form, solver) else None
    if _switchable(form, solver):
        return _switched(form, solver, name, list(symbols), build, INPUT_NAMES, names_out)
    return ca.Function(name, list(symbols), build(), INPUT_NAMES, names_out)


CONSTRAINT_TOL = 1e-10
"""Largest violation of a row constraint a full-IK solution may have [rad, m]."""


def merit_expression(errors: Expr, violation: Expr, tolerances: Expr):
    """The full IK's merit: max(violation / CONSTRAINT_TOL, max_i errors_i / tolerances_i), ≤ 1
    when every task is within its tolerance and every constraint holds (an infinite tolerance
    leaves its error out)."""
    return ca.fmax(violation / CONSTRAINT_TOL, ca.mmax(errors / tolerances))


def chunk_function(
    form: Formulation, solver: str, iterations: int, variables: list[int] | None = None, name: str = "ik_iter"
) -> ca.Function:
    """q, targets → q after ``iterations`` full-IK iterations (``form`` in displacement form),
    and the largest KKT residual of their solves.

    Box-only QPs try the free minimiser first (:func:`_switched`), for the whole chunk at once
    (one SX function, no switch per iteration) and, when some iteration's leaves the box,
    iteration by iteration: the answers are those of the iterations made one by one."""
    q, targets, _, _, _, params = _in_graph_symbols(form, solver, variables)
    one, zeros = ca.DM(1.0), ca.DM.zeros(form.n)

    def build(box: BoxSolver | None = None):
        qk, worst = q, ca.DM(0.0)
        for _ in range(iterations):
            args = (qk, targets, one, zeros, ca.DM(0.0), params)
            v, _, residual, _, _ = _solve(form, solver, args, variables, name, box)
            qk, worst = form.finish(qk, v, one, targets, params), ca.fmax(worst, residual)
        return [qk, worst]

    names = (["q", "targets", "params"], ["q_next", "residual"])
    symbols = [q, targets, params]
    if not _switchable(form, solver):
        return ca.Function(f"{name}_{iterations}", symbols, build(), *names)
    if iterations == 1:
        return _switched(form, solver, f"{name}_1", symbols, build, *names)
    one_by_one = chunk_function(form, solver, 1, variables, name)
    Q, T, P = (
        ca.MX.sym("q", form.n),
        ca.MX.sym("targets", form.target_size),
        ca.MX.sym("params", form.param_size),
    )
    qk: ca.MX = Q
    worst: ca.MX | ca.DM = ca.DM(0.0)
    for _ in range(iterations):
        qk, residual = one_by_one(qk, T, P)
        worst = ca.fmax(worst, residual)
    slow = ca.Function(f"{name}_{iterations}_stepwise", [Q, T, P], [qk, worst], *names)
    return _switched(form, solver, f"{name}_{iterations}", symbols, build, *names, slow=slow)


def iterations_function(
    form: Formulation, solver: str, iterations: int, variables: list[int] | None = None, name: str = "ik_iter"
) -> ca.Function:
    """q, targets, tolerances → q after ``iterations`` full-IK iterations (``form`` in
    displacement form, :func:`chunk_function`), the tasks' error norms there (see
    ``Formulation.error_parts``), the row constraints' largest violation there, the largest KKT
    residual of the solves, and the merit there (:func:`merit_expression`; ``tolerances``:
    one per error)."""
    chunk = chunk_function(form, solver, iterations, variables, name)
    q, targets = ca.MX.sym("q", form.n), ca.MX.sym("targets", form.target_size)
    tolerances = ca.MX.sym("tolerances", len(form.error_parts))
    params = ca.MX.sym("params", form.param_size)
    qk, worst = chunk(q, targets, params)
    errors, violation = form.error_expressions(qk, targets, params), form.violation_expression(qk, params)
    return ca.Function(
        name,
        [q, targets, tolerances, params],
        [qk, errors, violation, worst, merit_expression(errors, violation, tolerances)],
        ["q", "targets", "tolerances", "params"],
        ["q_next", "errors", "violation", "residual", "merit"],
    )


def measure_function(form: Formulation, name: str = "ik_measure") -> ca.Function:
    """q, targets, tolerances → the tasks' error norms at q, the row constraints' largest
    violation, and the merit (:func:`merit_expression`)."""
    q, targets = ca.SX.sym("q", form.n), ca.SX.sym("targets", form.target_size)
    tolerances = ca.SX.sym("tolerances", len(form.error_parts))
    params = ca.SX.sym("params", form.param_size)
    errors, violation = form.error_expressions(q, targets, params), form.violation_expression(q, params)
    return ca.Function(
        name,
        [q, targets, tolerances, params],
        [errors, violation, merit_expression(errors, violation, tolerances)],
        ["q", "targets", "tolerances", "params"],
        ["errors", "violation", "merit"],
    )


class PythonQP:
    """The slack QP (:func:`slack_qp`) solved from Python by ProxSuite (``"proxqp"``) or by any
    qpsolvers backend (:class:`toolkit.qp.backends.DenseQP`), its status checked. One per
    thread (it keeps a warm start)."""

    def __init__(self, n: int, k: int, solver: str) -> None:
        self.n, self.k = n, k
        self.qp = DenseQP(n + k, 3 * k, solver)  # box only (k = 0): the QP itself

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        A: np.ndarray,
        lA: np.ndarray,
        uA: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
    ) -> tuple[np.ndarray, float]:
        """(v, largest slack) of the slack QP built from the hard QP's data.

        Raises:
            SolverError: when the backend fails.
        """
        if self.k == 0:  # box only: the QP itself, no slack
            x = self.qp.solve(H, g, A, lA, uA, lb, ub)
            primal = max(0.0, float(np.max(lb - x)), float(np.max(x - ub)))
            scale = 1 + float(np.abs(np.clip(np.concatenate((lb, ub)), -1e6, 1e6)).max())
            if not np.all(np.isfinite(x)) or primal > 1e-8 * scale:  # checked, not trusted
                raise SolverError(f"the {self.qp.solver} solution breaks its bounds by {primal:.2e}")
            return x, 0.0
        Ha, ga, Aa, la, ua, lx, ux = _numpy_slack_qp(H, g, A, lA, uA, lb, ub)
        x = self.qp.solve(Ha, ga, Aa, la, ua, lx, ux)
        scale = 1 + np.abs(np.clip(np.concatenate((lx, ux, la, ua)), -1e6, 1e6)).max()
        ax = Aa @ x
        primal = max(0.0, np.max(lx - x), np.max(x - ux), np.max(la - ax), np.max(ax - ua))
        if not np.all(np.isfinite(x)) or primal > 1e-8 * scale:  # checked, not trusted
            raise SolverError(f"the {self.qp.solver} solution breaks its constraints by {primal:.2e}")
        return x[: self.n].copy(), float(max(0.0, x[self.n :].max()))


def _numpy_slack_qp(
    H: np.ndarray,
    g: np.ndarray,
    A: np.ndarray,
    lA: np.ndarray,
    uA: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
):
    """:func:`slack_qp` in numpy."""
    n, k = H.shape[0], A.shape[0]
    if k:
        norms = np.maximum(np.linalg.norm(A, axis=1), 1e-12)
        A, lA, uA = A / norms[:, None], lA / norms, uA / norms
    bounds = np.abs(np.clip(np.concatenate((lb, ub)), -BIG, BIG)).max()
    scale = 1 + np.abs(g).max() + np.abs(H).max() * (1 + bounds)
    rho, mu_s = 1e3 * scale, 1e-6 * np.trace(H) / n
    Ha = np.zeros((n + k, n + k))
    Ha[:n, :n] = H
    Ha[n:, n:] = mu_s * np.eye(k)
    ga = np.concatenate((g, np.full(k, rho)))
    eye, zeros = np.eye(k), np.zeros((k, k))
    Aa = np.block([[A, zeros], [A, eye], [A, -eye]])
    inf = np.full(k, np.inf)
    la = np.concatenate((np.minimum(lA, 0), lA, -inf))
    ua = np.concatenate((np.maximum(uA, 0), inf, uA))
    return Ha, ga, Aa, la, ua, np.concatenate((lb, np.zeros(k))), np.concatenate((ub, inf))
