"""Dense QPs solved from Python by name: ProxSuite (``"proxqp"``) or any qpsolvers backend.

``min ½ xᵀ H x + gᵀ x  s.t.  lower_A ≤ A x ≤ upper_A,  lower ≤ x ≤ upper`` (±inf allowed).
``"daqp"`` is DAQP, called directly: exact and deterministic, the toolkit's own fallback
(``FALLBACK``). ``"proxqp"`` is ProxSuite: by default each solve is made by a new solver
object with no initial guess (``update`` on a kept object, even cold and with its
preconditioner made again, carried state over: the same QP solved after others came out 1e-15
apart, or infeasible); ProxSuite 0.8 itself still gives some QPs one of two answers, 1e-15
apart, from one fresh solve to the next. ``warm_start=True`` starts from the previous solution
instead (faster on a sequence of near QPs, and history-dependent to ProxSuite's tolerance);
a misled warm start is retried cold. The status is checked after every solve. Other names go
through ``qpsolvers.solve_qp``.
"""

from __future__ import annotations

from typing import Any

import daqp
import numpy as np

from ..errors import SolverError
from .solvers import AUTO, FALLBACK, IN_GRAPH_SOLVERS

BIG = 1e20
"""Stands for an infinite bound where ProxSuite needs finite numbers."""


def check_solver(solver: str) -> None:
    """Raise a :class:`SolverError` that says what to install if ``solver`` is not available."""
    if solver in ("proxqp", FALLBACK):
        return
    import qpsolvers  # noqa: PLC0415 - qpsolvers on use

    if solver not in qpsolvers.available_solvers:
        installed = ", ".join(sorted(qpsolvers.available_solvers))
        raise SolverError(
            f"QP solver {solver!r} is not installed (use {', '.join(map(repr, AUTO + IN_GRAPH_SOLVERS))}, "
            f"'proxqp' or one of qpsolvers' installed backends: {installed}; "
            f"others install with pip, e.g. 'pip install qpsolvers[{solver}]')",
            field="solver",
        )


class DenseQP:
    """A dense QP of ``n`` variables and ``m`` two-sided rows solved by ``solver``, built once.

    Args:
        n: Variables.
        m: Rows of A.
        solver: ``"proxqp"`` or a qpsolvers backend name.
        eps_abs: Absolute tolerance (ProxSuite, OSQP).
        warm_start: ProxSuite starts from its previous solution (see the module docstring).
    """

    def __init__(self, n: int, m: int, solver: str, eps_abs: float = 1e-10, warm_start: bool = False) -> None:
        check_solver(solver)
        self.n, self.m, self.solver, self.eps_abs = n, m, solver, eps_abs
        self.warm_start = bool(warm_start)
        self.multipliers = np.zeros(m)
        """The rows' multipliers of the last solve (ProxSuite: z, > 0 at an upper bound)."""
        if solver == "proxqp":
            import proxsuite  # noqa: PLC0415 - ProxSuite on use

            self._proxsuite = proxsuite
            self.qp = self._new(self.warm_start)
            self._initialized = False
        elif solver == FALLBACK:
            self._daqp = daqp
        else:
            import qpsolvers  # noqa: PLC0415 - qpsolvers on use

            self._solve_qp = qpsolvers.solve_qp

    def _new(self, warm: bool):
        p = self._proxsuite
        qp = p.proxqp.dense.QP(self.n, 0, self.m, box_constraints=True)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = 10_000
        qp.settings.verbose = False
        guess = p.proxqp.InitialGuess
        qp.settings.initial_guess = guess.WARM_START_WITH_PREVIOUS_RESULT if warm else guess.NO_INITIAL_GUESS
        return qp

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        A: np.ndarray,
        lower_A: np.ndarray,
        upper_A: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> np.ndarray:
        """The solution x (a new array).

        Raises:
            SolverError: when the backend does not solve the QP (its status is checked).
        """
        if self.solver == "proxqp":
            return self._solve_prox(H, g, A, lower_A, upper_A, lower, upper)
        if self.solver == FALLBACK:
            return self._solve_daqp(H, g, A, lower_A, upper_A, lower, upper)
        kwargs: dict[str, Any] = {"eps_abs": self.eps_abs, "eps_rel": 0.0} if self.solver in ("osqp",) else {}
        rows_l, rows_u = np.isfinite(lower_A), np.isfinite(upper_A)
        G = np.vstack([-A[rows_l], A[rows_u]]) if self.m else None
        h = np.concatenate([-lower_A[rows_l], upper_A[rows_u]]) if self.m else None
        if G is not None and G.shape[0] == 0:
            G = h = None
        x = self._solve_qp(H, g, G, h, lb=lower, ub=upper, solver=self.solver, **kwargs)
        if x is None or not np.all(np.isfinite(x)):
            raise SolverError(f"QP solver {self.solver!r} found no solution", field="solver")
        return np.asarray(x, dtype=float)

    def _solve_daqp(
        self,
        H: np.ndarray,
        g: np.ndarray,
        A: np.ndarray,
        lower_A: np.ndarray,
        upper_A: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> np.ndarray:
        """DAQP, called directly (its bounds first, then its rows): an exact dual active-set
        method, deterministic."""
        upper_all = np.concatenate((upper, upper_A)) if self.m else np.asarray(upper, dtype=float)
        lower_all = np.concatenate((lower, lower_A)) if self.m else np.asarray(lower, dtype=float)
        rows = np.ascontiguousarray(A if self.m else np.zeros((0, self.n)), dtype=float)
        x, _, flag, info = self._daqp.solve(
            np.ascontiguousarray(H, dtype=float), np.asarray(g, dtype=float), rows, upper_all, lower_all
        )
        if flag < 1 or not np.all(np.isfinite(x)):
            raise SolverError(f"DAQP did not solve the QP (exit flag {flag})", field="solver")
        self.multipliers = np.asarray(info["lam"], dtype=float)[self.n :].copy()
        return np.asarray(x, dtype=float).copy()

    def _solve_prox(
        self,
        H: np.ndarray,
        g: np.ndarray,
        A: np.ndarray,
        lower_A: np.ndarray,
        upper_A: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> np.ndarray:
        solved = self._proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        c = lambda a: np.minimum(np.maximum(a, -BIG), BIG)  # noqa: E731 (ProxSuite wants finite bounds)
        args = (H, g, None, None, A if self.m else None, c(lower_A), c(upper_A), c(lower), c(upper))
        if not self.warm_start:  # a new solver object: nothing of an earlier solve carries over
            self.qp = self._new(False)
            self.qp.init(*args)
        elif not self._initialized:
            self.qp.init(*args)
            self._initialized = True
        else:
            self.qp.update(H=H, g=g, C=args[4], l=args[5], u=args[6], l_box=args[7], u_box=args[8])
        self.qp.solve()
        if self.qp.results.info.status != solved and self.warm_start:  # a misled warm start: go cold
            self.qp = self._new(False)
            self.qp.init(*args)
            self.qp.solve()
            self.qp.settings.initial_guess = (
                self._proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            )
        if self.qp.results.info.status != solved:
            raise SolverError(f"ProxSuite did not solve the QP ({self.qp.results.info.status})")
        self.multipliers = self.qp.results.z[: self.m].copy()
        return self.qp.results.x.copy()
