"""Closed forms of arm families, written from the exercise sheet (SPEC §3–4).

Each family is a module giving ``position``, ``jacobian``, ``gravity`` and ``solve`` (IK) as
plain numpy functions of the robot's parameters, independent of the chain machinery, so the
CasADi and Pinocchio models can be checked against them (the
:class:`~toolkit.closed_form.base.ClosedForm` Protocol). A robot file names its family with
``closed_form: NAME``; :func:`~toolkit.closed_form.registry.families` finds them.
"""

from __future__ import annotations

from .base import ClosedForm
from .registry import families, family

__all__ = ["BOUNDARY_TOL", "ClosedForm", "families", "family"]

# Solutions within this distance of a reachable boundary (|cos θ3| = 1, d3 = 0, …) are
# snapped onto it: the round-off of a forward model, not a user's input.
BOUNDARY_TOL = 1e-9
