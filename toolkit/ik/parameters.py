"""Numbers of tasks, constraints and solvers as inputs of the compiled functions, not constants.

A task's weight, a plane's offset, a limit's bounds, the damping of a step: each is a
:class:`Parameter` of its object. The compiled step takes them all as one input vector
(``params``), so an engine — the compiled functions of one *shape* of problem (the robot, the
kinds and sizes of tasks and constraints, the solver) — serves every choice of the numbers:

>>> plane.offset = 0.31      # the next step keeps out of the moved plane; nothing is built
>>> task.weight = 2.0

Setting a parameter checks the value (a bad one raises ``InputError`` naming it and leaves the
old one) and moves a process-wide generation counter; a solver holding the object compares
that counter at each step (one integer compare) and reads the numbers again only when it
moved. Array parameters are stored read-only: change them by assignment
(``plane.normal = (0, 0, 1)``), never in place.

:meth:`Parameterized.shape_key` names what the compiled code depends on (the object's type
and its non-numeric settings, the sizes of its parameters), :meth:`parameter_values` what it
reads at run time.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InputError


class _Generation:
    """A counter moved by every parameter change in the process (read without a lock: a step
    that reads a stale value reads the numbers again at its next call)."""

    __slots__ = ("value",)

    def __init__(self) -> None:
        self.value = 0


GENERATION = _Generation()
_COUNTER = itertools.count(1)


def generation() -> int:
    """The process-wide count of parameter changes."""
    return GENERATION.value


class Parameter:
    """A number (or a fixed-shape array) of a task, constraint or solver, checked when set.

    Args:
        check: ``check(owner, value)`` → the value to store (a float, or a numpy array of the
            parameter's size), raising ``InputError`` for a bad one.
        doc: What the number is, with its unit.
    """

    def __init__(self, check: Callable[[Any, Any], Any], doc: str = "", compiled: bool = True) -> None:
        self.check = check
        self.__doc__ = doc
        self.compiled = compiled
        """An input of the compiled functions (False: read by the solver in Python, e.g. a
        default target)."""
        self.name = ""

    def __set_name__(self, owner: type[Parameterized], name: str) -> None:
        self.name = name
        owner._parameter_names = (*getattr(owner, "_parameter_names", ()), name)
        if self.compiled:
            owner._compiled_names = (*getattr(owner, "_compiled_names", ()), name)

    def __get__(self, obj: object, owner: type | None = None) -> Any:
        if obj is None:
            return self
        try:
            return obj.__dict__[self.name]
        except KeyError:
            raise AttributeError(self.name) from None

    def __set__(self, obj: object, value: Any) -> None:
        checked = self.check(obj, value)
        stored: Any  # a read-only float array, a float or None
        if isinstance(checked, np.ndarray):
            stored = np.array(checked, dtype=float)
            stored.setflags(write=False)
        else:
            stored = None if checked is None else float(checked)
        old = obj.__dict__.get(self.name)
        if self.compiled and old is not None and np.shape(old) != np.shape(stored):
            raise InputError(
                f"must keep its shape {np.shape(old)} (the compiled step depends on it), "
                f"got {np.shape(stored)}",
                field=self.name,
            )
        obj.__dict__[self.name] = stored
        GENERATION.value = next(_COUNTER)


class Parameterized:
    """Objects with :class:`Parameter` attributes (tasks, constraints, solver settings).

    After its constructor ends (:meth:`_seal`), an object's other public attributes — its
    shape: a frame, axes, a flag — are fixed: setting one raises ``InputError`` (make a new
    object), so that a solver's compiled code always matches the objects it holds.
    """

    _parameter_names: tuple[str, ...] = ()
    _compiled_names: tuple[str, ...] = ()
    _not_shape: tuple[str, ...] = ("name", "label", "source")
    """Settings that name or describe an object without changing its compiled code."""

    def _seal(self) -> None:
        self.__dict__["_sealed"] = True
        self.__dict__.pop("_shape_key", None)

    def __setattr__(self, name: str, value: object) -> None:
        if (
            self.__dict__.get("_sealed")
            and not name.startswith("_")
            and name not in self._parameter_names
            and name not in self._not_shape
        ):
            raise InputError(
                f"is part of this {type(self).__name__}'s shape, fixed when it was made "
                f"(make a new one; its numbers {', '.join(self._parameter_names) or '(none)'} can be set)",
                field=name,
            )
        object.__setattr__(self, name, value)

    def parameter_layout(self) -> list[tuple[str, tuple[int, ...]]]:
        """(name, shape) of each compiled parameter, in a fixed order."""
        return [(name, np.shape(getattr(self, name))) for name in self._compiled_names]

    def parameter_symbols(self, p: dict | None) -> dict:
        """``p`` (the parameters as symbols, by name), or when None the values held now, as
        CasADi constants (for a residual built outside a solver)."""
        if p is not None:
            return p
        return {name: ca.DM(np.asarray(getattr(self, name), dtype=float)) for name in self._compiled_names}

    def parameter_values(self) -> np.ndarray:
        """Every compiled parameter's value, flattened in :meth:`parameter_layout`'s order (arrays
        column by column, as CasADi reads them)."""
        parts = [np.ravel(getattr(self, name), order="F") for name in self._compiled_names]
        return np.concatenate(parts) if parts else np.zeros(0)

    def shape_key(self) -> tuple:
        """What the compiled code of this object depends on: its type, its settings that are not
        parameters (a frame name, axes, a flag), and each compiled parameter's shape (computed
        once the object is sealed: its shape cannot change)."""
        cached = self.__dict__.get("_shape_key")
        if cached is not None:
            return cached
        skip = set(self._parameter_names) | set(self._not_shape)
        settings = sorted(
            (k, _frozen(v)) for k, v in vars(self).items() if not k.startswith("_") and k not in skip
        )
        key = (type(self).__name__, tuple(settings), tuple(self.parameter_layout()))
        if self.__dict__.get("_sealed"):
            self.__dict__["_shape_key"] = key
        return key


def _frozen(value: object):
    if isinstance(value, np.ndarray):
        return ("array", value.shape, tuple(value.ravel().tolist()))
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, _frozen(v)) for k, v in value.items()))
    return value
