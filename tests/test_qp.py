"""The in-graph QP solvers of a step (toolkit.ik.qp): which one ``auto`` compiles, and that
each one's step solves the step's own QP, against DAQP and the box QP's KKT conditions."""

from __future__ import annotations

import daqp
import numpy as np
import pytest

import toolkit
from toolkit.ik.limits import JointLimits, LinearJointLimit, VelocityLimits
from toolkit.ik.qp import in_graph_solver
from toolkit.ik.tasks import PoseTask, PositionTask


def rows(n: int, k: int) -> LinearJointLimit:
    """k loose linear rows on n joints (wide bounds: feasible around q = 0)."""
    G = np.zeros((k, n))
    for i in range(k):
        G[i, i % n] = 1.0
        G[i, (i + 1) % n] = 0.5
    return LinearJointLimit(G, np.full(k, -2.0), np.full(k, 2.0))


def build(name: str, solver: str = "auto", k: int = 0) -> toolkit.DifferentialIK:
    robot = toolkit.load_robot(name)
    task = PositionTask() if robot.dof == 3 else PoseTask()
    constraints = [JointLimits(), VelocityLimits()] + ([rows(robot.dof, k)] if k else [])
    return toolkit.DifferentialIK(robot, [task], constraints, solver=solver, compiled=False, escape=False)


@pytest.mark.parametrize(
    ("name", "k", "expected"),
    [
        ("phantom", 0, "enumerate"),  # 3 variables, box only
        ("phantom", 2, "enumerate"),  # 3 variables and 2 rows: 131 active sets, few enough
        ("phantom", 4, "qrqp"),  # 4 rows: 379 active sets, too many
        ("puma560", 0, "active_set"),  # 6 variables, box only: beyond the enumeration
        ("puma560", 1, "qrqp"),  # 6 variables with a row
    ],
)
def test_auto_picks_the_solver_by_shape(name, k, expected):
    ik = build(name, "auto", k)
    assert ik.qp_solver == expected
    assert in_graph_solver(ik.form) == expected


@pytest.mark.parametrize(("name", "solver", "k"), [("phantom", "active_set", 1), ("puma560", "enumerate", 0)])
def test_a_solver_that_does_not_fit_the_shape_is_refused(name, solver, k):
    with pytest.raises(toolkit.ToolkitError) as info:
        build(name, solver, k)
    assert info.value.field == "solver"


@pytest.mark.parametrize("solver", ["no_such_qp", "", "ENUMERATE"])
def test_an_unknown_solver_name_raises_a_solver_error(solver):
    with pytest.raises(toolkit.SolverError) as info:
        build("phantom", solver)
    assert info.value.field == "solver"
    assert repr(solver) in str(info.value)


def test_a_solver_that_is_not_a_name_is_refused():
    with pytest.raises(toolkit.ToolkitError) as info:
        build("phantom", 3)  # type: ignore[arg-type]
    assert info.value.field == "solver"


def daqp_solution(qp) -> np.ndarray:
    x, _, flag, _ = daqp.solve(
        qp.H,
        qp.g,
        qp.A,
        np.r_[qp.upper, qp.upper_A],
        np.r_[qp.lower, qp.lower_A],
        primal_tol=1e-12,
    )
    assert flag >= 1, flag
    return x


def box_kkt(qp, v: np.ndarray, tol: float) -> None:
    """The box QP's optimality, by hand: H v + g = 0 on free joints, ≥ 0 at a lower bound,
    ≤ 0 at an upper bound, v inside the box."""
    r = qp.H @ v + qp.g
    scale = 1 + np.abs(qp.g).max()
    span = 1e-9 * (1 + np.abs(v))
    assert np.all(v >= qp.lower - span) and np.all(v <= qp.upper + span)
    at_lower, at_upper = v <= qp.lower + span, v >= qp.upper - span
    free = ~(at_lower | at_upper)
    assert np.all(np.abs(r[free]) <= tol * scale)
    assert np.all(r[at_lower & ~at_upper] >= -tol * scale)
    assert np.all(r[at_upper & ~at_lower] <= tol * scale)


CASES = [
    ("phantom", "enumerate", 0),
    ("phantom", "active_set", 0),
    ("phantom", "qrqp", 0),
    ("phantom", "daqp", 0),
    ("phantom", "enumerate", 2),
    ("phantom", "qrqp", 2),
    ("puma560", "active_set", 0),
    ("puma560", "qrqp", 0),
    ("puma560", "daqp", 0),
    ("puma560", "qrqp", 1),
    ("puma560", "daqp", 1),
]


@pytest.mark.parametrize(("name", "solver", "k"), CASES)
def test_the_step_solves_its_own_qp(name, solver, k):
    ik = build(name, solver, k)
    robot = ik.robot
    rng = np.random.default_rng(CASES.index((name, solver, k)))
    lo, hi = robot.lower, robot.upper
    dt, L = 0.01, robot.characteristic_length
    bound_hits = 0
    for trial in range(12):
        q = np.clip(rng.uniform(-1.0, 1.0, robot.dof), lo + 0.05, hi - 0.05)
        j = trial % robot.dof
        q[j] = hi[j] - 1e-3 if trial % 2 else lo[j] + 1e-3  # a joint limit about to bind
        if k:
            ik.constraints[-1].set_bounds(
                ik.constraints[-1].values(q) - 0.01, ik.constraints[-1].values(q) + 0.01
            )
        T = robot.fk(q)
        T[:3, 3] += rng.normal(0, (0.002 if trial < 4 else 0.2) * L, 3)  # small moves, and far ones
        target = T[:3, 3] if robot.dof == 3 else T
        qp = ik.qp(q, target, dt)
        step = ik.step(q, target, dt)
        assert step.status == "ok"
        expected = daqp_solution(qp)
        scale = 1 + np.abs(expected).max()
        np.testing.assert_allclose(step.v, expected, rtol=0, atol=1e-7 * scale)
        if not k:
            box_kkt(qp, step.v, 1e-7)
        active = np.r_[
            step.v - qp.lower, qp.upper - step.v, qp.A @ step.v - qp.lower_A, qp.upper_A - qp.A @ step.v
        ]
        bound_hits += int(np.any(active < 1e-9 * scale))
        np.testing.assert_allclose(step.q, q + step.v * dt, rtol=0, atol=1e-12 + 1e-9 * scale * dt)
    assert 0 < bound_hits < 12  # some steps bound by their limits, some free
