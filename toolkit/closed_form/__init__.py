"""Closed forms of arm families, written from the exercise sheet (docs/tutorials/sheet.md).

Each family is a module giving ``position``, ``jacobian``, ``gravity`` and ``solve`` (IK) as
plain numpy functions of the robot's parameters, independent of the chain machinery, so the
CasADi and Pinocchio models can be checked against them (the
:class:`~toolkit.closed_form.base.ClosedForm` Protocol). A robot file names its family with
``closed_form: NAME``; :func:`~toolkit.closed_form.registry.families` finds them.

Two classes of 6R arms are recognised from the kinematics instead, whatever the file
(:func:`~toolkit.closed_form.registry.detect`): a spherical wrist (Pieper's case,
:mod:`.spherical_wrist`) and three consecutive parallel axes (the UR family,
:mod:`.parallel_axes`); their families solve for the tool pose (a 4 × 4 transform).
"""

from __future__ import annotations

from .base import ClosedForm, Detector, PoseClosedForm, target_of
from .registry import detect, detectors, families, family

__all__ = [
    "BOUNDARY_TOL",
    "ClosedForm",
    "Detector",
    "PoseClosedForm",
    "detect",
    "detectors",
    "families",
    "family",
    "target_of",
]

# Solutions within this distance of a reachable boundary (|cos θ3| = 1, d3 = 0, …) are
# snapped onto it: the round-off of a forward model, not a user's input.
BOUNDARY_TOL = 1e-9
