"""The QP solver names of the whole API, in one place.

A ``solver=`` argument (``DifferentialIK``, ``solve_ik``, ``solve_ik_batch``, ``allocate_force``)
is one of:

- ``AUTO`` (``"auto"``, ``"casadi"``): the best solver compiled into the step's CasADi graph for
  that QP (:func:`toolkit.ik.qp.in_graph_solver`);
- ``IN_GRAPH_SOLVERS``: one of those by name: ``"enumerate"`` (the exact enumeration of active
  sets, for few variables), ``"active_set"`` (primal-dual passes, box-only QPs), ``"qrqp"``
  (CasADi's own active-set solver);
- any other name: a Python-side solve per call (:mod:`toolkit.qp.backends`: ``"proxqp"``,
  ``"daqp"`` or a qpsolvers backend).

``FALLBACK`` is the Python-side solver of the toolkit's own fallbacks.
"""

from __future__ import annotations

AUTO = ("auto", "casadi")
"""Names that let the toolkit choose the in-graph solver."""
IN_GRAPH_SOLVERS = ("enumerate", "active_set", "qrqp")
"""The solvers compiled into the CasADi graph, by name."""
BOX_ONLY_SOLVERS = ("enumerate", "active_set")
"""The in-graph solvers written for box-only QPs (SX graphs)."""
IN_GRAPH = AUTO + IN_GRAPH_SOLVERS
"""Every name solved inside the compiled graph."""
FALLBACK = "daqp"
"""The Python-side solver of the toolkit's own fallbacks (a compiled solve that failed its
check, the nearest force when gravity alone breaks a limit): DAQP, called directly — exact and
deterministic, so that an answer never depends on what was solved before."""


def is_auto(solver: object) -> bool:
    """Whether ``solver`` lets the toolkit choose the in-graph solver."""
    return solver in AUTO


def is_in_graph(solver: object) -> bool:
    """Whether ``solver`` is solved inside the compiled graph (else by a Python-side backend)."""
    return solver in IN_GRAPH
