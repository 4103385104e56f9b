"""The safe expression evaluator of robot and problem files (toolkit.expressions): values
against Python's own arithmetic and math, symbols from CasADi and SymPy, and every construct
outside the grammar refused with an ExpressionError that says why."""

from __future__ import annotations

import math

import casadi as ca
import pytest
import sympy

from toolkit.expressions import MATH_FUNCTIONS, MAX_DEPTH, MAX_LENGTH, ExpressionError, evaluate

PARAMS = {"L1": 0.3, "L2": 0.25, "d2": 0.1}


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("pi/2", math.pi / 2),
        ("-L1", -0.3),
        ("d2 - L2", 0.1 - 0.25),
        ("+L1", 0.3),
        ("2 * (L1 + L2) ** 2", 2 * 0.55**2),
        ("2 ** -1", 0.5),
        ("-2 ** 2", -4.0),  # ** binds tighter than unary minus, as in Python
        ("1 - 2 - 3", -4.0),  # left to right
        ("2 ** 3 ** 2", 512.0),  # right to left
        ("1e-3 * 5", 0.005),
        ("  L1 / 4  ", 0.075),
        ("0.5", 0.5),
    ],
)
def test_values_follow_python_arithmetic(text, expected):
    value = evaluate(text, PARAMS)
    assert value == pytest.approx(expected, rel=1e-15, abs=1e-15)
    assert isinstance(value, float)


@pytest.mark.parametrize("number", [3, -2, 0.25])
def test_numbers_pass_through_as_floats(number):
    value = evaluate(number, {})
    assert value == number and type(value) is float


@pytest.mark.parametrize("text", [True, False])
def test_booleans_are_not_numbers(text):
    with pytest.raises(ExpressionError, match="expected a number or an expression"):
        evaluate(text, {})


def test_integer_literals_are_floats_so_division_is_true_division():
    assert evaluate("1/2", {}) == 0.5
    assert type(evaluate("7", {})) is float


def test_pi_is_the_given_value_even_over_a_parameter_named_pi():
    """``pi`` is bound to the ``pi`` argument: math.pi by default, sympy.pi for symbolic work
    (number literals stay floats: ``pi/2`` is ``0.5·π``, which the caller rationalises)."""
    assert evaluate("pi", {"pi": 3.0}) == math.pi
    half = evaluate("pi/2", {}, pi=sympy.pi)
    assert half.has(sympy.pi) and sympy.nsimplify(half) == sympy.pi / 2


def test_sympy_symbols_give_a_symbolic_expression():
    """Over SymPy symbols the value is an expression in them (and π) equal to the same
    expression written in SymPy, once the float literals are rationalised."""
    a, b = sympy.symbols("a b")
    value = evaluate("a**2 - 2*a*b + b**2 - pi", {"a": a, "b": b}, pi=sympy.pi)
    assert value.free_symbols == {a, b} and value.has(sympy.pi)
    assert sympy.expand(sympy.nsimplify(value) - ((a - b) ** 2 - sympy.pi)) == 0


def test_casadi_symbols_give_a_function_of_them():
    """The same expression over CasADi SX evaluates to the float answer."""
    L1, L2 = ca.SX.sym("L1"), ca.SX.sym("L2")
    expr = evaluate("2 * (L1 + L2) ** 2 - L1 / L2", {"L1": L1, "L2": L2})
    f = ca.Function("f", [L1, L2], [expr])
    assert float(f(0.3, 0.25)) == pytest.approx(2 * 0.55**2 - 0.3 / 0.25, rel=1e-15)


def test_functions_are_callable_only_when_given():
    """With the problem files' table, sin/atan2/sqrt/abs equal math's; without it, a call is
    refused (robot files allow none)."""
    value = evaluate("atan2(L1, -L2) + sqrt(d2) - abs(-L1) * cos(pi/3)", PARAMS, functions=MATH_FUNCTIONS)
    assert value == pytest.approx(math.atan2(0.3, -0.25) + math.sqrt(0.1) - 0.3 * 0.5, rel=1e-15)
    with pytest.raises(ExpressionError, match=r"only numbers, parameter names, pi and \+ - \* / \*\* are"):
        evaluate("sin(L1)", PARAMS)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("sqrt(-1)", r"sqrt\(\) in 'sqrt\(-1\)': math domain error"),
        ("atan2(1)", r"atan2\(\) in 'atan2\(1\)'"),
        ("acos(2)", r"acos\(\) in"),
        ("sin(x=1)", "the functions abs, acos"),  # no keyword arguments
        ("exp(1)", "the functions abs, acos"),  # not in the table
        ("math.sin(1)", "the functions abs, acos"),
    ],
)
def test_bad_calls_are_expression_errors(text, message):
    with pytest.raises(ExpressionError, match=message):
        evaluate(text, {}, functions=MATH_FUNCTIONS)


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os').system('true')",
        "L1.real",
        "L1 if L2 else d2",
        "L1 < L2",
        "L1 % 2",
        "L1 // 2",
        "[L1]",
        "'text'",
        "lambda: 1",
        "True",
        "None",
        "L1 & 1",
        "~1",
        "not L1",
        "1j",
    ],
)
def test_anything_outside_the_grammar_is_refused(text):
    with pytest.raises(ExpressionError, match="are allowed"):
        evaluate(text, PARAMS)


def test_unknown_names_list_the_known_ones():
    with pytest.raises(
        ExpressionError, match=r"unknown parameter 'L3' in 'L1 \+ L3' \(known: pi, L1, L2, d2\)"
    ):
        evaluate("L1 + L3", PARAMS)
    with pytest.raises(ExpressionError, match=r"\(known: pi, none\)"):
        evaluate("x", {})


@pytest.mark.parametrize("text", ["1 +", "(1", "", "   ", "1 2", "L1 = 2", "import os"])
def test_syntax_errors(text):
    with pytest.raises(ExpressionError, match="cannot parse expression"):
        evaluate(text, PARAMS)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("1/0", r"division by zero in '1/0'"),
        ("L1 / (L2 - L2)", "division by zero"),
        ("0 ** -1", "division by zero"),
        ("10 ** 400", r"the value of '10 \*\* 400' is too large"),
        ("(-8) ** 0.5", "is not a real number"),
        ("(-L1) ** (1/3)", "is not a real number"),
    ],
)
def test_arithmetic_faults_are_expression_errors(text, message):
    with pytest.raises(ExpressionError, match=message):
        evaluate(text, PARAMS)


def test_length_and_depth_limits():
    """At most MAX_LENGTH characters and MAX_DEPTH levels; a long message is shortened to 60
    characters. Just under both limits evaluates."""
    assert evaluate("+".join(["1"] * 40), {}) == 40.0
    with pytest.raises(ExpressionError, match=f"too long \\({MAX_LENGTH + 1:,} characters"):
        evaluate("1" * (MAX_LENGTH + 1), {})
    deep = "-" * (MAX_DEPTH + 5) + "1"
    with pytest.raises(ExpressionError, match=f"nested too deeply \\(at most {MAX_DEPTH} levels\\)") as error:
        evaluate(deep, {})
    assert "..." in str(error.value) and len(str(error.value)) < 150
    assert evaluate("-" * (MAX_DEPTH - 4) + "1", {}) == (-1.0) ** (MAX_DEPTH - 4)


def test_expression_error_is_a_value_error():
    assert issubclass(ExpressionError, ValueError)
