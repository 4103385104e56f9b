"""Full IK: iterated QP steps to a tolerance, with stall detection and escapes.

- :mod:`.engine`: the compiled iterations of one shape of problem (:class:`IKEngine`) and what
  its calls return (:class:`Iterate`, :class:`Lead`, :class:`CallState`);
- :mod:`.search`: one call's problem and state;
- :mod:`.strategies`: how a call starts, iterates and escapes a stall, in order;
- :mod:`.driver`: :func:`solve_ik`, the short loop over them.

:func:`toolkit.solve_ik_batch` drives the same engine and strategies on arrays of targets.
"""

from .driver import (
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_RESTARTS,
    MAX_ITERATIONS,
    MAX_RESTARTS,
    IKOptions,
    solve_ik,
)
from .engine import (
    INFO,
    ITERATIONS_PER_CALL,
    LEAD_INFO,
    STALL_RATIO,
    CallState,
    IKEngine,
    Iterate,
    default_problem,
    engine_for,
    ik_settings,
)
from .result import IKResult
from .strategies import nearest_closed_form_solution, spread_starts

closed_form_restart = nearest_closed_form_solution
"""The closed-form solution :func:`solve_ik` restarts from (the name batch and tests know)."""

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_RESTARTS",
    "INFO",
    "ITERATIONS_PER_CALL",
    "LEAD_INFO",
    "MAX_ITERATIONS",
    "MAX_RESTARTS",
    "STALL_RATIO",
    "CallState",
    "IKEngine",
    "IKOptions",
    "IKResult",
    "Iterate",
    "closed_form_restart",
    "default_problem",
    "engine_for",
    "ik_settings",
    "nearest_closed_form_solution",
    "solve_ik",
    "spread_starts",
]
