"""The exact small QPs of toolkit.qp.enumeration, compiled from CasADi SX, against scipy
(``lsq_linear`` for box QPs, SLSQP and ``linprog`` for rows), numpy and worked examples."""

from __future__ import annotations

from functools import cache
from itertools import product

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import linprog, lsq_linear, minimize

from toolkit.qp.enumeration import (
    _active_sets,
    active_set_box_qp,
    enumerated_box_qp,
    enumerated_projection_qp,
    enumerated_qp,
    enumerated_qp_size,
    spd_solve,
)


def _spd(rng, n: int, floor: float = 0.1) -> np.ndarray:
    A = rng.normal(size=(n, n))
    return A @ A.T + floor * np.eye(n)


def _box_reference(H, g, lb, ub) -> np.ndarray:
    """min ½ xᵀHx + gᵀx on the box as bounded least squares: H = L Lᵀ, ‖Lᵀx + L⁻¹g‖²/2."""
    L = np.linalg.cholesky(H)
    return lsq_linear(L.T, -np.linalg.solve(L, g), bounds=(lb, ub), method="bvls", tol=1e-14).x


def _random_box(rng, n):
    lb = rng.uniform(-1.0, 0.0, n)
    return lb, lb + rng.uniform(0.1, 1.5, n)


@cache
def _box_function(n: int) -> ca.Function:
    H, g, lb, ub = (
        ca.SX.sym(s, *d) for s, d in (("H", (n, n)), ("g", (n, 1)), ("lb", (n, 1)), ("ub", (n, 1)))
    )
    return ca.Function("box", [H, g, lb, ub], [enumerated_box_qp(H, g, lb, ub)])


@cache
def _qp_function(n: int, k: int, min_rows: int = 0, free_only: bool = False) -> ca.Function:
    H, g = ca.SX.sym("H", n, n), ca.SX.sym("g", n)
    lb, ub, C = ca.SX.sym("lb", n), ca.SX.sym("ub", n), ca.SX.sym("C", k, n)
    lo, hi = ca.SX.sym("lo", k), ca.SX.sym("hi", k)
    x, measure = enumerated_qp(H, g, lb, ub, C, lo, hi, min_rows=min_rows, free_only=free_only)
    return ca.Function("qp", [H, g, lb, ub, C, lo, hi], [x, measure])


def _qp(n, k, *args, **options):
    x, measure = _qp_function(n, k, **options)(*args)
    return np.array(x).ravel(), float(measure)


# -- box QPs --------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_enumerated_box_qp_is_the_bounded_least_squares_solution(n):
    """60 random strictly convex box QPs (unconstrained optima often outside the box): the
    same x as scipy's bounded least squares."""
    rng = np.random.default_rng(n)
    f = _box_function(n)
    for _ in range(60):
        H, g = _spd(rng, n), 2 * rng.normal(size=n)
        lb, ub = _random_box(rng, n)
        x = np.array(f(H, g, lb, ub)).ravel()
        np.testing.assert_allclose(x, _box_reference(H, g, lb, ub), atol=1e-9)


def test_enumerated_box_qp_by_hand():
    """H = I, g = (−2, 0.5): the unconstrained optimum (2, −0.5) clipped to [−1, 1]² is (1, −0.5);
    a fixed variable (lb = ub) stays there; an optimum exactly on a bound (ν = 0) is found."""
    f = _box_function(2)
    np.testing.assert_allclose(np.array(f(np.eye(2), [-2, 0.5], [-1, -1], [1, 1])).ravel(), [1, -0.5])
    np.testing.assert_allclose(np.array(f(np.eye(2), [-2, 0.5], [0.3, -1], [0.3, 1])).ravel(), [0.3, -0.5])
    np.testing.assert_allclose(np.array(f(np.eye(2), [-1, 0.5], [-1, -1], [1, 1])).ravel(), [1, -0.5])


def test_enumeration_refuses_more_than_four_variables():
    H, g = ca.SX.sym("H", 5, 5), ca.SX.sym("g", 5)
    with pytest.raises(ValueError, match="n ≤ 4"):
        enumerated_box_qp(H, g, g, g)
    with pytest.raises(ValueError, match="n ≤ 4"):
        enumerated_qp(H, g, g, g, ca.SX.sym("C", 1, 5), ca.SX.sym("lo"), ca.SX.sym("hi"))


# -- QPs with rows -----------------------------------------------------------------------------


def _cost(H, g, x) -> float:
    return 0.5 * x @ H @ x + g @ x


def _slsqp(H, g, lb, ub, C, lo, hi, start) -> np.ndarray:
    rows = [{"type": "ineq", "fun": lambda x: C @ x - lo, "jac": lambda x: C}]
    rows.append({"type": "ineq", "fun": lambda x: hi - C @ x, "jac": lambda x: -C})
    solved = minimize(
        lambda x: 0.5 * x @ H @ x + g @ x,
        start,
        jac=lambda x: H @ x + g,
        bounds=list(zip(lb, ub)),
        constraints=rows,
        method="SLSQP",
        options={"ftol": 1e-13, "maxiter": 500},
    )
    x = solved.x  # SLSQP may stop on a line search at the optimum: only its point is used
    assert np.all(x >= lb - 1e-8) and np.all(x <= ub + 1e-8)
    assert np.all(C @ x >= lo - 1e-8) and np.all(C @ x <= hi + 1e-8)
    return x


@pytest.mark.parametrize(("n", "k"), [(1, 1), (2, 1), (2, 2), (3, 2), (4, 1)])
def test_enumerated_qp_matches_scipy_on_feasible_qps(n, k):
    """40 random QPs with a box and k two-sided rows, feasible (a point p inside both): x is
    feasible, its cost is no more than SLSQP's, it is SLSQP's x, and the measure is ~0."""
    rng = np.random.default_rng(10 * n + k)
    for _ in range(40):
        H, g = _spd(rng, n), 3 * rng.normal(size=n)
        lb, ub = _random_box(rng, n)
        p = rng.uniform(lb, ub)
        C = rng.normal(size=(k, n))
        lo, hi = C @ p - rng.uniform(0.0, 0.3, k), C @ p + rng.uniform(0.0, 0.3, k)
        x, measure = _qp(n, k, H, g, lb, ub, C, lo, hi)
        assert measure < 1e-9
        assert np.all(x >= lb - 1e-9) and np.all(x <= ub + 1e-9)
        assert np.all(C @ x >= lo - 1e-9) and np.all(C @ x <= hi + 1e-9)
        reference = _slsqp(H, g, lb, ub, C, lo, hi, p)
        assert _cost(H, g, x) <= _cost(H, g, reference) + 1e-10
        np.testing.assert_allclose(x, reference, atol=1e-5)


def test_enumerated_qp_one_sided_rows_and_a_duplicated_row():
    """A row ``x0 + x1 ≤ 1`` with no lower bound (−inf), given twice (dependent rows: the ε
    regularisation keeps the candidates finite): min ½‖x − (2, 2)‖² gives (0.5, 0.5)."""
    C = np.array([[1.0, 1.0], [1.0, 1.0]])
    lo, hi = np.full(2, -np.inf), np.ones(2)
    x, measure = _qp(2, 2, np.eye(2), [-2.0, -2.0], [-5, -5], [5, 5], C, lo, hi)
    np.testing.assert_allclose(x, [0.5, 0.5], atol=1e-9)
    assert measure < 1e-9


def test_enumerated_qp_infeasible_has_a_positive_measure():
    """Rows that the box cannot meet (scipy's linprog finds no feasible point): the measure is
    positive, so the caller knows to relax."""
    rng = np.random.default_rng(4)
    lb, ub = -np.ones(3), np.ones(3)
    C = rng.normal(size=(2, 3))
    lo = np.array([np.abs(C[0]).sum() + 0.5, -10.0])  # beyond the box's reach of row 0
    hi = np.array([lo[0] + 1.0, 10.0])
    A_ub = np.vstack([C, -C])
    assert linprog(np.zeros(3), A_ub=A_ub, b_ub=np.r_[hi, -lo], bounds=list(zip(lb, ub))).status == 2
    _, measure = _qp(3, 2, _spd(rng, 3), rng.normal(size=3), lb, ub, C, lo, hi)
    assert measure > 0.1


def test_min_rows_and_free_only_restrict_the_active_sets():
    """``free_only`` is exact when the solution has no variable at a bound and reports a large
    measure when it has; ``min_rows=1`` is exact when a row is active."""
    H, g = np.eye(2), np.array([-2.0, -2.0])
    C, lo, hi = np.array([[1.0, 1.0]]), np.array([-np.inf]), np.array([1.0])
    x, measure = _qp(2, 1, H, g, [-5, -5], [5, 5], C, lo, hi, free_only=True)
    np.testing.assert_allclose(x, [0.5, 0.5], atol=1e-12)
    assert measure < 1e-9
    _, measure = _qp(2, 1, H, g, [-5, 0.8], [5, 5], C, lo, hi, free_only=True)  # x1 = 0.8 bound
    assert measure > 0.1
    x, measure = _qp(2, 1, H, g, [-5, 0.8], [5, 5], C, lo, hi, min_rows=1)
    np.testing.assert_allclose(x, [0.2, 0.8], atol=1e-12)
    assert measure < 1e-9


@pytest.mark.parametrize(("n", "k"), [(1, 1), (2, 3), (3, 2), (4, 4)])
def test_enumerated_qp_size_counts_the_active_sets(n, k):
    """The formula equals the number of sets :func:`_active_sets` yields; n = k = 1 by hand:
    free with no row, free with the row at either bound, at lb, at ub: 5."""
    assert enumerated_qp_size(n, k) == sum(1 for _ in _active_sets(n, k, 0, False))
    assert enumerated_qp_size(1, 1) == 5
    brute = 0
    for pattern in product((0, -1, 1), repeat=n):
        for rows in product((0, -1, 1), repeat=k):  # each row inactive or at one of its bounds
            brute += sum(1 for r in rows if r) <= pattern.count(0)
    assert enumerated_qp_size(n, k) == brute


# -- weighted projections ---------------------------------------------------------------------


@cache
def _projection_function(m: int, k: int) -> ca.Function:
    w, x0, A = ca.SX.sym("w", m), ca.SX.sym("x0", m), ca.SX.sym("A", m, k)
    lower, upper = ca.SX.sym("lower", k), ca.SX.sym("upper", k)
    return ca.Function(
        "projection", [w, x0, A, lower, upper], [enumerated_projection_qp(w, x0, A, lower, upper)]
    )


def _project(w, x0, A, lower, upper):
    m, k = np.shape(A)
    return np.array(_projection_function(m, k)(w, x0, A, lower, upper)).ravel()


@pytest.mark.parametrize(("m", "k"), [(1, 2), (2, 2), (2, 3), (3, 3), (3, 5)])
def test_enumerated_projection_matches_scipy(m, k):
    """40 random weighted projections onto ``lower ≤ Aᵀx ≤ upper`` (0 inside): SLSQP's point,
    within the rows, and no farther from x0 in the W-norm."""
    rng = np.random.default_rng(100 + 10 * m + k)
    for _ in range(40):
        w = rng.uniform(0.2, 3.0, m)
        A = rng.normal(size=(m, k))
        lower, upper = -rng.uniform(0.1, 1.0, k), rng.uniform(0.1, 1.0, k)
        x0 = 2 * rng.normal(size=m)
        x = _project(w, x0, A, lower, upper)
        assert np.all(A.T @ x >= lower - 1e-9) and np.all(A.T @ x <= upper + 1e-9)
        reference = _slsqp(
            np.diag(w), -w * x0, np.full(m, -np.inf), np.full(m, np.inf), A.T, lower, upper, 0 * x0
        )
        assert w @ (x - x0) ** 2 <= w @ (reference - x0) ** 2 + 1e-10
        np.testing.assert_allclose(x, reference, atol=1e-5)


def test_enumerated_projection_of_a_far_point_onto_a_square():
    """x0 = (10⁶, 3 × 10⁵) onto the square |x_i| ≤ 0.2 (A = I): the corner (0.2, 0.2) to the
    precision of x0 itself (ε ‖x0‖, 2 × 10⁻¹⁰); a point inside is its own projection."""
    A, lower, upper = np.eye(2), -0.2 * np.ones(2), 0.2 * np.ones(2)
    far = _project([1.0, 1.0], [1e6, 3e5], A, lower, upper)
    np.testing.assert_allclose(far, [0.2, 0.2], rtol=0, atol=4 * np.finfo(float).eps * 1e6)
    np.testing.assert_array_equal(_project([1.0, 2.0], [0.1, -0.05], A, lower, upper), [0.1, -0.05])


def test_enumerated_projection_with_dependent_rows():
    """The same row twice (a singular configuration): the NaN candidates lose, and the answer
    is the projection onto the tighter bound, x = 1 for x0 = 3 under x ≤ 1 and x ≤ 2."""
    x = _project([1.0], [3.0], np.array([[1.0, 1.0]]), np.array([-5.0, -5.0]), np.array([1.0, 2.0]))
    np.testing.assert_allclose(x, [1.0], atol=1e-12)


def test_enumerated_projection_infeasible_returns_the_least_violating_candidate():
    """1 ≤ x ≤ 2 and 3 ≤ x ≤ 4 cannot both hold. The candidates are x0 = 10 and the four bounds;
    relative to each row's bound, x = 2 violates the second by 1/4, x = 3 the first by 1/2,
    x = 1 and 4 more: x = 2 is returned."""
    x = _project([1.0], [10.0], np.array([[1.0, 1.0]]), np.array([1.0, 3.0]), np.array([2.0, 4.0]))
    np.testing.assert_allclose(x, [2.0], atol=1e-12)


# -- the SPD solve and the general box QP -------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_spd_solve_matches_numpy(n):
    """LDLᵀ on random SPD matrices (condition up to ~10⁴): numpy's solve, as SX and on DM."""
    rng = np.random.default_rng(n)
    M, b = ca.SX.sym("M", n, n), ca.SX.sym("b", n)
    f = ca.Function("solve", [M, b], [spd_solve(M, b)])
    for _ in range(30):
        A, v = _spd(rng, n, floor=1e-3), rng.normal(size=n)
        np.testing.assert_allclose(np.array(f(A, v)).ravel(), np.linalg.solve(A, v), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(
        np.array(spd_solve(ca.DM(A), ca.DM(v))).ravel(), np.linalg.solve(A, v), rtol=1e-8
    )


@cache
def _active_set_function(n: int, passes: int | None) -> ca.Function:
    H, g, lb, ub = ca.SX.sym("H", n, n), ca.SX.sym("g", n), ca.SX.sym("lb", n), ca.SX.sym("ub", n)
    x, measure = active_set_box_qp(H, g, lb, ub, passes)
    return ca.Function("active_set", [H, g, lb, ub], [x, measure])


@pytest.mark.parametrize("n", [2, 5, 7])
def test_active_set_box_qp_matches_bounded_least_squares(n):
    """Random diagonally dominant box QPs of 2 to 7 variables (the IK step's kind): x is scipy's,
    and whenever the measure says ~0, x is the solution; most are solved."""
    rng = np.random.default_rng(30 + n)
    f = _active_set_function(n, None)
    solved = 0
    for _ in range(40):
        H = _spd(rng, n) + n * np.eye(n)
        g, (lb, ub) = 3 * rng.normal(size=n), _random_box(rng, n)
        x, measure = (np.array(v).ravel() for v in f(H, g, lb, ub))
        reference = _box_reference(H, g, lb, ub)
        if measure[0] < 1e-9:
            np.testing.assert_allclose(x, reference, atol=1e-8)
            solved += 1
        else:
            assert np.abs(x - reference).max() > 1e-9
    assert solved >= 36


def test_active_set_box_qp_measure_reports_too_few_passes():
    """No pass (x = the clipped unconstrained optimum) on a coupled QP whose answer differs
    from the clip (1, −1): the measure is positive; with the default passes it is ~0 and x is
    the solution, (1, −0.4) by hand (x0 at ub, then x1 + 0.9 − 0.5 = 0)."""
    H = np.array([[1.0, 0.9], [0.9, 1.0]])
    g, lb, ub = np.array([-2.0, -0.5]), np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    reference = np.array([1.0, -0.4])
    np.testing.assert_allclose(_box_reference(H, g, lb, ub), reference, atol=1e-12)
    x0, m0 = (np.array(v).ravel() for v in _active_set_function(2, 0)(H, g, lb, ub))
    assert np.abs(x0 - reference).max() > 1e-3 and m0[0] > 1e-3
    x, m = (np.array(v).ravel() for v in _active_set_function(2, None)(H, g, lb, ub))
    np.testing.assert_allclose(x, reference, atol=1e-12)
    assert m[0] < 1e-12
