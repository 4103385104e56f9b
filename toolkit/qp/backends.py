"""QP backends by name, for box-constrained QPs ``min ½ xᵀHx + gᵀx, lb ≤ x ≤ ub``.

- ``"casadi"`` (default of the solvers): the QP is inside the step's CasADi graph
  (exact active-set enumeration up to four variables, CasADi's ``qrqp`` beyond), compiled
  to C when a compiler exists.
- ``"proxqp"``: a ProxSuite dense QP built once with box constraints, then
  ``update`` + ``solve``, warm-started, at ``eps_abs = 1e-9``.
- any other name: ``qpsolvers.solve_qp(..., solver=name)`` (``daqp``, ``osqp``, …).
"""

from __future__ import annotations

import numpy as np

from ..errors import SolverError

QRQP_OPTIONS = {"print_iter": False, "print_header": False, "print_info": False, "error_on_fail": False}


class ProxQPBox:
    """A ProxSuite dense QP with n variables and box constraints only, allocated once."""

    def __init__(self, n: int, eps_abs: float = 1e-9) -> None:
        import proxsuite

        self.qp = proxsuite.proxqp.dense.QP(n, 0, 0, box_constraints=True)
        self.qp.settings.eps_abs = eps_abs
        self.qp.settings.eps_rel = 0.0
        self.qp.settings.verbose = False
        self.qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self._initialized = False
        self._empty = np.zeros((0, n))
        self._none = np.zeros(0)

    def solve(self, H: np.ndarray, g: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        if not self._initialized:
            self.qp.init(H, g, self._empty, self._none, self._empty, self._none, self._none, lb, ub)
            self._initialized = True
        else:
            self.qp.update(H=H, g=g, l_box=lb, u_box=ub)
        self.qp.solve()
        return self.qp.results.x


class QPSolversBox:
    """``qpsolvers.solve_qp`` with a named solver."""

    def __init__(self, n: int, solver: str) -> None:
        import qpsolvers

        if solver not in qpsolvers.available_solvers:
            raise SolverError(
                f"QP solver {solver!r} is not installed (use 'casadi', or one of qpsolvers' installed "
                f"backends: {', '.join(sorted(qpsolvers.available_solvers))}; others install with pip, "
                f"e.g. 'pip install qpsolvers[{solver}]')",
                field="solver",
            )
        self.solver = solver
        self._solve_qp = qpsolvers.solve_qp

    def solve(self, H: np.ndarray, g: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        kwargs = {"eps_abs": 1e-9, "eps_rel": 0.0} if self.solver in ("proxqp", "osqp") else {}
        x = self._solve_qp(H, g, lb=lb, ub=ub, solver=self.solver, **kwargs)
        if x is None:
            raise SolverError(f"QP solver {self.solver!r} found no solution", field="solver")
        return x


def python_backend(n: int, solver: str):
    """The Python-side QP for ``solver`` (``"proxqp"`` or a qpsolvers name)."""
    return ProxQPBox(n) if solver == "proxqp" else QPSolversBox(n, solver)
