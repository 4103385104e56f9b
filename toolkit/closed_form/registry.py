"""The closed-form families, found by themselves: each module of this package that meets
:class:`~toolkit.closed_form.base.ClosedForm` is one, under its ``name``.

A third family is a third module here; nothing else changes.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Mapping
from functools import cache
from types import MappingProxyType

from .base import ClosedForm

_NOT_FAMILIES = frozenset({"base", "registry"})


@cache
def families() -> Mapping[str, ClosedForm]:
    """Every family, by name (read-only)."""
    package = importlib.import_module(__package__)
    found: dict[str, ClosedForm] = {}
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name in _NOT_FAMILIES or info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__package__}.{info.name}")
        if isinstance(module, ClosedForm):
            found[module.name] = module
    return MappingProxyType(found)


def family(name: str) -> ClosedForm:
    """The family called ``name``.

    Raises:
        KeyError: with the known names, when there is none.
    """
    known = families()
    if name not in known:
        raise KeyError(f"unknown closed-form family {name!r} (known: {', '.join(known) or 'none'})")
    return known[name]
