"""A problem file's checks: each names a quantity (a result, a variable, an indexed entry or
an expression over them) and an expected value, held within a tolerance or as ``contains``."""

from __future__ import annotations

import ast
import re
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ProblemFileError
from ..expressions import ExpressionError, evaluate
from .results import CheckResult, Problem
from .runners import Outcome
from .schema import CheckSpec

_PATH = re.compile(r"^([A-Za-z_][A-Za-z0-9_.]*)((?:\[\d+\])*)$")


_INDEXED = re.compile(r"\b[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])+")


def _numpy_function(f: Callable, name: str) -> Callable:
    def call(*args: Any):
        with np.errstate(invalid="raise", divide="raise", over="raise"):
            try:
                return f(*args)
            except FloatingPointError as exc:
                raise ValueError(f"{name}: {exc}") from None

    return call


def _matvec(A: ArrayLike, x: ArrayLike):
    return np.einsum("...ij,...j->...i", np.asarray(A, dtype=float), np.asarray(x, dtype=float))


_NUMPY_FUNCTIONS: dict[str, Callable] = {
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "sqrt": np.sqrt,
    "atan2": np.arctan2,
    "acos": np.arccos,
    "asin": np.arcsin,
    "atan": np.arctan,
    "abs": np.abs,
    "max": np.max,
    "min": np.min,
    "norm": lambda x: np.linalg.norm(x, axis=-1),
    "transpose": lambda A: np.swapaxes(np.asarray(A, dtype=float), -1, -2),
    "matvec": _matvec,
}

CHECK_FUNCTIONS: dict[str, Callable] = {
    name: _numpy_function(f, name) for name, f in _NUMPY_FUNCTIONS.items()
}
"""Functions the checks' expressions may call: those of the inputs, element-wise over arrays
(a variable may be an array over servo ticks), and ``max``, ``min``, ``norm`` (last axis),
``transpose(A)`` (last two axes) and ``matvec(A, x)`` (A x, per leading index)."""


def _names(problem: Problem, outcome: Outcome) -> dict[str, object]:
    return {**problem.robot.description.params, **outcome.variables}


def _lookup(problem: Problem, outcome: Outcome, quantity: str, where: str):
    """A result (or a variable) by name, indexed: ``frames[3]``, ``solutions[0][2]``."""
    m = _PATH.match(quantity)
    table = {**outcome.variables, **outcome.results}
    if not m or m.group(1) not in table:
        known = ", ".join(sorted(outcome.results))
        raise ProblemFileError(
            f"unknown quantity {quantity!r} for kind {problem.kind} (known: {known})",
            file=problem.file,
            field=f"{where}.quantity",
            value=quantity,
        )
    value: Any = table[m.group(1)]
    for index in re.findall(r"\[(\d+)\]", m.group(2)):
        try:
            value = value[int(index)]
        except (IndexError, TypeError, KeyError):
            raise ProblemFileError(
                f"index [{index}] out of range in {quantity!r}",
                file=problem.file,
                field=f"{where}.quantity",
                value=quantity,
            ) from None
    return value


def _quantity(problem: Problem, outcome: Outcome, quantity: str, where: str):
    """A result path, or an expression over results, variables and parameters
    (``position[0]**2 + position[1]**2``)."""
    if _PATH.match(quantity):
        return _lookup(problem, outcome, quantity, where)
    picked: dict[str, object] = {}

    def pick(match: re.Match) -> str:
        name = f"_quantity{len(picked)}"
        picked[name] = _lookup(problem, outcome, match.group(0), where)
        return name

    text = _INDEXED.sub(pick, quantity)
    numeric = {k: v for k, v in outcome.results.items() if isinstance(v, (float, int, np.ndarray))}
    names = {**_names(problem, outcome), **numeric, **picked}
    try:
        unknown = sorted(
            {n.id for n in ast.walk(ast.parse(text, mode="eval")) if isinstance(n, ast.Name)}
            - set(names)
            - set(CHECK_FUNCTIONS)
            - {"pi"}
        )
    except SyntaxError:
        unknown = []
    try:
        if unknown:
            raise ExpressionError(f"unknown name {unknown[0]!r}")
        return evaluate(text, names, functions=CHECK_FUNCTIONS)
    except (ExpressionError, ZeroDivisionError, OverflowError, TypeError) as exc:
        message = str(exc).replace(text, quantity) if not unknown else str(exc)
        raise ProblemFileError(
            f"cannot evaluate quantity {quantity!r}: {message} (results: {', '.join(sorted(numeric))})",
            file=problem.file,
            field=f"{where}.quantity",
            value=quantity,
        ) from None


def _leaves(value: object, where: str, problem: Problem) -> tuple[tuple[int, ...], list]:
    """The shape of a nested list and its leaves in order; ragged lists are refused."""
    if not isinstance(value, list):
        return (), [value]
    parts = [_leaves(v, f"{where}[{k}]", problem) for k, v in enumerate(value)]
    shapes = {shape for shape, _ in parts}
    if len(shapes) > 1:
        raise ProblemFileError("rows of different lengths", file=problem.file, field=where)
    inner = shapes.pop() if shapes else ()
    return (len(value), *inner), [leaf for _, leaves in parts for leaf in leaves]


def resolve(problem: Problem, value: object, where: str, names: dict, strict: bool = False):
    """Numbers and expressions → floats (lists → arrays), other strings and booleans as they are.

    A list whose entries are arrays (over servo ticks, say) becomes an array whose leading axes
    are those of the entries and whose last axes are the list's: ``[0, cos(theta2)]`` over
    1,500 ticks is (1500, 2). ``strict``: a string that is not an expression is an error.
    """
    if isinstance(value, list):
        shape, leaves = _leaves(value, where, problem)
        items = [resolve(problem, v, f"{where}[{k}]", names, strict) for k, v in enumerate(leaves)]
        if not all(isinstance(i, (float, np.ndarray)) and not isinstance(i, bool) for i in items):
            return [resolve(problem, v, f"{where}[{k}]", names, strict) for k, v in enumerate(value)]
        if not items:
            return np.zeros(shape)
        arrays = np.broadcast_arrays(*[np.asarray(i, dtype=float) for i in items])
        stacked = np.stack(arrays).reshape(shape + arrays[0].shape)
        return np.moveaxis(stacked, range(len(shape)), range(-len(shape), 0)) if arrays[0].ndim else stacked
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            x = evaluate(value, names, functions=CHECK_FUNCTIONS)
        except (ExpressionError, ZeroDivisionError, OverflowError, TypeError) as exc:
            if strict:
                raise ProblemFileError(
                    f"cannot evaluate {value!r}: {exc}", file=problem.file, field=where
                ) from None
            return value
        x = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(x)):
            raise ProblemFileError(f"{value!r} is not finite", file=problem.file, field=where, value=value)
        return float(x) if x.ndim == 0 else x
    raise ProblemFileError(
        f"expected a number, an expression, a list or a boolean, got {value!r}",
        file=problem.file,
        field=where,
    )


def _numeric(
    problem: Problem, actual: object, expected: object, quantity: str, where: str
) -> tuple[np.ndarray, np.ndarray]:
    try:
        a = np.asarray(actual, dtype=float)
        e = np.asarray(expected, dtype=float)
    except (TypeError, ValueError):
        raise ProblemFileError(
            f"{quantity} is not numeric, or the value is not: use op 'is' or 'contains'",
            file=problem.file,
            field=f"{where}.op",
        ) from None
    if e.shape != a.shape and e.size != 1:
        raise ProblemFileError(
            f"expected a value of shape {a.shape}, got shape {e.shape}",
            file=problem.file,
            field=f"{where}.value",
        )
    return a, e


def _holds(problem: Problem, outcome: Outcome, spec: CheckSpec, where: str) -> tuple[object, object, bool]:
    """(value, expected value, passed) of one check on one outcome."""
    actual = _quantity(problem, outcome, spec.quantity, where)
    op, tol = spec.op, spec.tol
    if op in ("is", "contains") and isinstance(spec.value, str):
        expected = spec.value  # a literal: a status, a joint name, a substring
    else:
        strict = op not in ("is", "contains")
        expected = resolve(problem, spec.value, f"{where}.value", _names(problem, outcome), strict)
    if op == "is":
        try:
            if isinstance(expected, np.ndarray):  # numbers: bool(x == array) is ambiguous
                raise ValueError
            passed = bool(actual == expected) if not isinstance(actual, np.ndarray) else False
        except ValueError:  # a list of arrays against a list
            raise ProblemFileError(
                "op 'is' compares one value (a status, a name, a boolean, a number) or a list of booleans "
                "or names: use '==' for numbers",
                file=problem.file,
                field=f"{where}.value",
                value=spec.value,
            ) from None
    elif op == "contains":
        passed = _contains(problem, actual, expected, spec, where)
    else:
        a, e = _numeric(problem, actual, expected, spec.quantity, where)
        if op == "==":
            passed = bool(np.allclose(a, e, atol=tol, rtol=0))
        elif op == "<=":
            passed = bool(np.all(a <= e + tol))
        elif op == ">=":
            passed = bool(np.all(a >= e - tol))
        else:  # parallel
            na, ne = np.linalg.norm(a), np.linalg.norm(e)
            passed = bool(na > 0 and ne > 0 and abs(a.ravel() @ e.ravel()) >= (1 - tol) * na * ne)
    return actual, expected, passed


def _is_numeric(value: object) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return False
    try:
        return np.asarray(value).dtype.kind in "iuf"
    except (TypeError, ValueError):  # a ragged list
        return False


def _contains(problem: Problem, actual: object, expected: object, spec: CheckSpec, where: str) -> bool:
    """Whether a result (a list, an array or one value) holds ``expected``: a substring of one
    of its strings, a boolean among its booleans, or an array equal to one of its numeric items
    within ``tol``. A value of another type than every item is a mistake of the file."""
    items = list(actual) if isinstance(actual, (list, tuple, np.ndarray)) else [actual]
    if isinstance(expected, str):
        return any(isinstance(i, str) and expected in i for i in items)
    if isinstance(expected, bool):
        comparable: list[Any] = [i for i in items if isinstance(i, (bool, np.bool_))]
        found = any(bool(i) is expected for i in comparable)
    elif expected is not None and _is_numeric(expected):
        e = np.asarray(expected, dtype=float)
        comparable = [i for i in items if _is_numeric(i)]
        found = any(np.shape(i) == e.shape and np.allclose(i, e, atol=spec.tol, rtol=0) for i in comparable)
    else:
        comparable, found = [], False
    if items and not comparable:
        kinds = sorted({type(i).__name__ for i in items})
        raise ProblemFileError(
            f"{spec.quantity} holds {', '.join(kinds)}: it cannot contain {spec.value!r} (give a string to "
            "find in its text, a boolean or numbers like its items)",
            file=problem.file,
            field=f"{where}.value",
            value=spec.value,
        )
    return found


def run_check(problem: Problem, outcomes: list[Outcome], spec: CheckSpec, where: str) -> CheckResult:
    """A check at every configuration: it passes when it holds at each."""
    held = [_holds(problem, o, spec, where) for o in outcomes]
    if len(held) == 1:
        actual, expected, passed = held[0]
        return CheckResult(spec.quantity, spec.op, expected, actual, spec.tol, passed, spec.note)
    failed = [k for k, (_, _, ok) in enumerate(held) if not ok]
    return CheckResult(
        spec.quantity,
        spec.op,
        [e for _, e, _ in held],
        [a for a, _, _ in held],
        spec.tol,
        not failed,
        spec.note,
        failed,
    )
