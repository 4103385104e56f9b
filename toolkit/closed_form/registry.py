"""The closed-form families, found by themselves: each module of this package that meets
:class:`~toolkit.closed_form.base.ClosedForm` is one, under its ``name``; each that meets
:class:`~toolkit.closed_form.base.Detector` recognises a class of arms from the kinematics.

A third family (or class of arms) is a third module here; nothing else changes.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Mapping
from functools import cache
from types import MappingProxyType
from typing import TYPE_CHECKING

from .base import ClosedForm, Detector, PoseClosedForm

if TYPE_CHECKING:
    from ..description import RobotDescription

_NOT_FAMILIES = frozenset({"base", "compiled", "registry", "screws", "screws_sx"})


def _modules() -> list:
    package = importlib.import_module(__package__)
    names = sorted(m.name for m in pkgutil.iter_modules(package.__path__))
    return [
        importlib.import_module(f"{__package__}.{name}")
        for name in names
        if name not in _NOT_FAMILIES and not name.startswith("_")
    ]


@cache
def families() -> Mapping[str, ClosedForm]:
    """Every family a robot file may name, by name (read-only)."""
    return MappingProxyType({m.name: m for m in _modules() if isinstance(m, ClosedForm)})


@cache
def detectors() -> Mapping[str, Detector]:
    """Every class of arms recognised from the kinematics, by name (read-only)."""
    return MappingProxyType({m.name: m for m in _modules() if isinstance(m, Detector)})


def detect(description: RobotDescription) -> PoseClosedForm | None:
    """The closed-form family of a chain found from its geometry (the first detector, by name,
    that recognises it), or None."""
    for detector in detectors().values():
        found = detector.detect(description)
        if found is not None:
            return found
    return None


def family(name: str) -> ClosedForm:
    """The family called ``name``.

    Raises:
        KeyError: with the known names, when there is none.
    """
    known = families()
    if name not in known:
        raise KeyError(f"unknown closed-form family {name!r} (known: {', '.join(known) or 'none'})")
    return known[name]
