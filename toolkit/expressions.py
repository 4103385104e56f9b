"""Safe evaluation of the small arithmetic expressions allowed in robot files.

A field may hold a number or an expression over the file's parameters, such as
``pi/2``, ``-L1`` or ``d2 - L2``: numbers, parameter names, ``pi``, the operators
``+ - * / **`` and parentheses. Nothing else is evaluated (no calls, no attributes).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping
from typing import Any

_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}
_UNARY: dict[type, Callable[[Any], Any]] = {ast.USub: lambda a: -a, ast.UAdd: lambda a: a}


MAX_LENGTH = 2000
"""Longest expression accepted [characters]."""
MAX_DEPTH = 100
"""Deepest nesting of operations accepted (``1+1+…+1`` of 1,000 terms is 1,000 deep)."""


class ExpressionError(ValueError):
    """An expression uses something other than numbers, names and + - * / **."""


MATH_FUNCTIONS: dict[str, Callable[..., float]] = {
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "sqrt": math.sqrt,
    "atan2": math.atan2,
    "acos": math.acos,
    "asin": math.asin,
    "atan": math.atan,
    "abs": abs,
}
"""Functions a problem file's expressions may call (robot files allow none)."""


def evaluate(
    text: str | float | int,
    names: Mapping[str, Any],
    pi: Any = math.pi,
    functions: Mapping[str, Callable[..., Any]] | None = None,
) -> Any:
    """Evaluate ``text`` with ``names`` bound (numbers, or symbols of any algebra).

    Args:
        text: A number, or an expression string such as ``"pi/2"`` or ``"-L1"``.
        names: Values of the parameter names the expression may use.
        pi: The value bound to ``pi`` (``math.pi``, or ``sympy.pi`` for exact work).
        functions: Functions the expression may call by name (none by default).

    Raises:
        ExpressionError: on syntax errors, unknown names or forbidden constructs.
    """
    if isinstance(text, bool):
        raise ExpressionError(f"expected a number or an expression, got {text!r}")
    if isinstance(text, (int, float)):
        return float(text)
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression too long ({len(text):,} characters; at most {MAX_LENGTH:,})")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, RecursionError, MemoryError, ValueError):
        raise ExpressionError(f"cannot parse expression {_short(text)}") from None
    if _depth(tree.body) > MAX_DEPTH:
        raise ExpressionError(f"expression nested too deeply (at most {MAX_DEPTH} levels): {_short(text)}")
    try:
        value = _eval(tree.body, names, pi, text, functions or {})
    except OverflowError:
        raise ExpressionError(f"the value of {_short(text)} is too large") from None
    except ZeroDivisionError:
        raise ExpressionError(f"division by zero in {_short(text)}") from None
    if isinstance(value, complex):
        raise ExpressionError(f"the value of {_short(text)} is not a real number")
    return value


def _short(text: str) -> str:
    return repr(text) if len(text) <= 60 else repr(text[:57] + "...")


def _depth(node: ast.AST) -> int:
    """Nesting depth of an expression tree, without recursion (so any tree can be measured)."""
    deepest, stack = 0, [(node, 1)]
    while stack:
        current, level = stack.pop()
        deepest = max(deepest, level)
        stack.extend((child, level + 1) for child in ast.iter_child_nodes(current))
    return deepest


def _eval(
    node: ast.AST, names: Mapping[str, Any], pi: Any, text: str, functions: Mapping[str, Callable[..., Any]]
) -> Any:
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, (int, float))
        and not isinstance(node.value, bool)
    ):
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id == "pi":
            return pi
        if node.id in names:
            return names[node.id]
        known = ", ".join(sorted(names)) or "none"
        raise ExpressionError(f"unknown parameter {node.id!r} in {text!r} (known: pi, {known})")
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return _BINARY[type(node.op)](
            _eval(node.left, names, pi, text, functions), _eval(node.right, names, pi, text, functions)
        )
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_eval(node.operand, names, pi, text, functions))
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in functions
        and not node.keywords
    ):
        args = [_eval(a, names, pi, text, functions) for a in node.args]
        try:
            return functions[node.func.id](*args)
        except (ValueError, TypeError, OverflowError) as exc:
            raise ExpressionError(f"{node.func.id}() in {text!r}: {exc}") from None
    allowed = "numbers, parameter names, pi and + - * / **"
    if functions:
        allowed += " and the functions " + ", ".join(sorted(functions))
    raise ExpressionError(f"only {allowed} are allowed: {text!r}")
