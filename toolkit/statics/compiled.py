"""The compiled statics of :func:`toolkit.allocate_force`: τ = Jᵀ F + g and the checks of the
rows in one call, and the exact nearest force by enumeration; one of each per robot structure
(:attr:`toolkit.robot.Robot.structure`) and number of rows, the robot's and the rows' numbers
inputs (``toolkit.cache.ENGINES``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..cache import ENGINES, CompiledFunction, compile_function
from ..fast import BufferedFunction, PerThread
from ..linalg import singular_value_range
from ..qp.backends import DenseQP
from ..qp.enumeration import enumerated_projection_qp
from .rows import EffortRows

if TYPE_CHECKING:
    from ..robot import Robot

FLAGS = ("ratio", "within", "tau_sum", "gravity_ok", "force_max")
"""The ``flags`` output of the statics: σ_min/σ_max, τ within the rows, Σ τ (finite?), g within
the rows, the largest |F_i| [N]."""


def _rows_symbols(k: int, n: int, sym: Callable[..., ca.SX | ca.MX] = ca.SX.sym):
    rows = sym("rows", 2 * k + k * n)
    return rows, rows[:k], rows[k : 2 * k], ca.reshape(rows[2 * k :], k, n)


def _statics_function(robot: Robot, k: int) -> ca.Function:
    n, model = robot.dof, robot.parametric.model
    q, F, r = ca.SX.sym("q", n), ca.SX.sym("F", 3), ca.SX.sym("r", model.kinematics.size1_in(1))
    rows, lo, hi, R = _rows_symbols(k, n)
    _, J = model.kinematics(q, r)
    g = model.gravity(q, r)
    sigma_min, sigma_max = singular_value_range(J)
    ratio = ca.DM(0.0) if n < 3 else sigma_min / ca.fmax(sigma_max, 1e-300)  # < 3 joints: always lost
    tau = J.T @ F + g
    within = ca.mmax(ca.vertcat(lo - R @ tau, R @ tau - hi)) <= 0
    gravity_ok = ca.mmax(ca.vertcat(lo - R @ g, R @ g - hi)) <= 0
    flags = ca.vertcat(ratio, within, ca.sum1(tau), gravity_ok, ca.mmax(ca.fabs(F)))
    return ca.Function(
        "statics",
        [q, F, rows, r],
        [ca.densify(tau), ca.densify(J), ca.densify(g), flags],
        ["q", "F", "rows", "r"],
        ["tau", "J", "g", "flags"],
    )


def _nearest_function(robot: Robot, k: int) -> ca.Function:
    """The exact nearest-force QP: the enumeration of
    :func:`toolkit.qp.enumeration.enumerated_projection_qp` on the rows (a joint that cannot
    move the tool adds no effort row)."""
    n = robot.dof
    moving = list(robot.moving_joints)
    keep = [i for i in range(k) if i >= n or i in moving]
    J, g = ca.SX.sym("J", 3, n), ca.SX.sym("g", n)
    F, w = ca.SX.sym("F", 3), ca.SX.sym("w", 3)
    rows, lo, hi, R = _rows_symbols(k, n)
    R = R[keep, :]
    Rg = R @ g
    A = J @ R.T  # one column per row: lower ≤ Aᵀ F ≤ upper
    clip = lambda b: ca.fmin(ca.fmax(b, -1e20), 1e20)  # noqa: E731 (the enumeration's finite bounds)
    force = enumerated_projection_qp(w, F, A, clip(lo[keep]) - Rg, clip(hi[keep]) - Rg)
    return ca.Function("nearest_force", [J, g, F, w, rows], [force], ["J", "g", "F", "w", "rows"], ["force"])


class Allocator:
    """The compiled statics of one robot structure and number of rows, shared by threads (each
    evaluates through its own :class:`Workspace`) and by the robots of that structure."""

    def __init__(self, robot: Robot, k: int) -> None:
        self.robot, self.k = robot, k
        self.statics = compile_function(_statics_function(robot, k))
        self._nearest: CompiledFunction | None = None
        self.workspaces = PerThread(lambda: Workspace(self))

    def nearest(self) -> CompiledFunction:
        """The nearest-force function (built on first use: most allocations never saturate)."""
        if self._nearest is None:
            self._nearest = compile_function(_nearest_function(self.robot, self.k))
        return self._nearest


def allocator(robot: Robot, rows: EffortRows) -> Allocator:
    """The :class:`Allocator` of ``robot``'s structure and as many rows as ``rows``, built once."""
    key = ("allocator", robot.structure, rows.k)
    return ENGINES.get(key, lambda: Allocator(robot, rows.k))


class Workspace:
    """One thread's buffers of an :class:`Allocator`, and its Python-side QPs (made on first use)."""

    def __init__(self, allocator: Allocator) -> None:
        self.allocator = allocator
        self.f = BufferedFunction(allocator.statics)
        self.q_in, self.F_in, self.rows_in, self.r_in = self.f.flat_inputs
        self.tau, _, self.g, self.flags = self.f.flat_outputs
        self.J = self.f.outputs[1]
        self._rows: np.ndarray | None = None
        self._geometry: np.ndarray | None = None
        self._nearest: BufferedFunction | None = None
        self.qps: dict[str, DenseQP] = {}

    def evaluate(self, q: np.ndarray, F: np.ndarray, rows: EffortRows, geometry: np.ndarray) -> list[float]:
        """The statics at (q, F) within ``rows`` of the robot of numbers ``geometry``
        (``Robot.parametric.values``): their flags (``FLAGS``), the outputs in the buffers
        ``tau``, ``J``, ``g``."""
        if rows.values is not self._rows:  # the rows' numbers: written when they are other ones
            self.rows_in[:] = rows.values
            self._rows = rows.values
        if geometry is not self._geometry:  # so are the robot's
            self.r_in[:] = geometry
            self._geometry = geometry
        self.q_in[:] = q
        self.F_in[:] = F
        self.f.evaluate()
        return self.flags.tolist()

    def nearest(
        self, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray, rows: EffortRows
    ) -> np.ndarray:
        """The nearest-force QP (gravity within the rows) in one compiled call, exact by
        enumeration."""
        if self._nearest is None:
            self._nearest = BufferedFunction(self.allocator.nearest())
        f = self._nearest
        f.inputs[0][:] = J
        f.flat_inputs[1][:], f.flat_inputs[2][:], f.flat_inputs[3][:] = g, F, w
        f.flat_inputs[4][:] = rows.values
        f.evaluate()
        return f.flat_outputs[0].copy()

    def qp(self, name: str, n: int, m: int, solver: str) -> DenseQP:
        """This thread's Python-side QP of that name and size."""
        if name not in self.qps:
            self.qps[name] = DenseQP(n, m, solver)
        return self.qps[name]
