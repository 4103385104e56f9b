"""Closed forms of the bundled arm families, written from the exercise sheet (SPEC §3–4).

Each module gives ``position``, ``jacobian``, ``gravity`` and ``ik`` as plain numpy
functions of the robot's parameters: independent of the DH machinery, so the
CasADi and Pinocchio models can be checked against them. A robot file names its
family with ``closed_form: NAME``.
"""

from __future__ import annotations

from types import ModuleType

from . import phantom, rrpr

FAMILIES: dict[str, ModuleType] = {"phantom": phantom, "rrpr": rrpr}

# Solutions within this distance of a reachable boundary (|cos θ3| = 1, d3 = 0, …) are
# snapped onto it: the round-off of a forward model, not a user's input.
BOUNDARY_TOL = 1e-9
