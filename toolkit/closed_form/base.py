"""What a closed-form family is: a small Protocol that any module can meet.

A family is one module in :mod:`toolkit.closed_form` with these names; the registry
(:mod:`toolkit.closed_form.registry`) finds it by itself, and a robot file names it with
``closed_form: NAME``. Every function takes the robot's parameters (a mapping of name →
float, SI units) first.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

SingularFactor = tuple[str, Callable[[Mapping[str, float], np.ndarray], float], str]
"""``(equation, f(params, q), meaning)``: a factor of det J, matched against the symbolic
singular set by value up to a constant, and what it means."""


@runtime_checkable
class ClosedForm(Protocol):
    """A family of arms with closed forms (the bundled ones: ``phantom``, ``rrpr``).

    Attributes:
        name: The name robot files give in ``closed_form:``.
        parameters: The parameter names the formulas read (checked when a file is loaded).
        singular_factors: The known factors of det J with their meaning.
    """

    name: str
    parameters: tuple[str, ...]
    singular_factors: Sequence[SingularFactor]

    def position(self, params: Mapping[str, float], q: np.ndarray) -> np.ndarray:
        """Tool point in world axes (3,) [m]."""

    def jacobian(self, params: Mapping[str, float], q: np.ndarray) -> np.ndarray:
        """Position Jacobian of the tool point in world axes (3 × dof)."""

    def gravity(self, params: Mapping[str, float], q: np.ndarray) -> np.ndarray:
        """Gravity torques ∂V/∂q (dof,) [N·m or N]."""

    def solve(self, params: Mapping[str, float], p: np.ndarray, q_hint=None) -> list[np.ndarray]:
        """Every q with ``position(q) = p``, joint limits not applied (``q_hint`` fills free joints)."""


# A family may also define ``solve_rows(params, p (N, 3), q_hint (N, dof) or None)`` returning
# ``(Q (N, K, dof), ok (N, K))``: ``solve`` for many points at once, row i's candidates being
# ``solve``'s for p[i]. The batch solvers use it when it is there, and loop over ``solve``
# otherwise.
