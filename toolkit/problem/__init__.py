"""Problem files: load, run, check, report (see :mod:`toolkit.problem.schema` for the format)."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ValidationError

from ..description import first_error
from ..errors import InputError, ProblemFileError, RobotFileError, SolverError
from ..expressions import MATH_FUNCTIONS, ExpressionError, evaluate
from ..robot import Robot, load_robot
from ..yamlio import load_yaml
from .runners import RUNNERS, Context, Outcome
from .schema import KINDS, CheckSpec, ProblemSpec

JSON_VERSION = 1


@dataclass
class Problem:
    """A validated problem file, its robot loaded."""

    file: str
    spec: ProblemSpec
    inputs: BaseModel
    options: BaseModel
    robot: Robot

    @property
    def kind(self) -> str:
        return self.spec.kind


@dataclass
class CheckResult:
    quantity: str
    op: str
    expected: object
    value: object
    tol: float
    passed: bool
    note: str = ""


@dataclass
class ProblemResult:
    """What running a problem gave: results, units, series for plots, and the checks."""

    problem: Problem
    outcome: Outcome
    checks: list[CheckResult] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def status(self) -> str:
        return "passed" if self.passed else "failed"

    def to_json(self) -> dict:
        """The stable JSON shape of one problem (see the README)."""
        p = self.problem
        return {
            "file": p.file,
            "title": p.spec.title,
            "source": p.spec.source,
            "robot": p.robot.name,
            "kind": p.kind,
            "status": self.status,
            "results": {k: to_jsonable(v) for k, v in self.outcome.results.items()},
            "units": self.outcome.units,
            "checks": [
                {
                    "quantity": c.quantity,
                    "op": c.op,
                    "value": to_jsonable(c.value),
                    "expected": to_jsonable(c.expected),
                    "tol": c.tol,
                    "passed": c.passed,
                    "note": c.note,
                }
                for c in self.checks
            ],
        }

    def __str__(self) -> str:
        return format_result(self)


def _validation_error(exc: ValidationError, file: str, prefix: str = "") -> ProblemFileError:
    where, msg, value = first_error(exc)
    return ProblemFileError(
        msg, file=file, field=f"{prefix}{where}" if where else prefix.rstrip(".") or None, value=value
    )


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file, and load its robot.

    Raises:
        ProblemFileError: naming the file and the field of the first problem found.
    """
    path = Path(path)
    file = str(path)
    if not path.is_file():
        raise ProblemFileError("no such problem file", file=file)
    raw = load_yaml(path, ProblemFileError)
    if not isinstance(raw, dict):
        raise ProblemFileError("expected a mapping with title, robot, kind, inputs, expect", file=file)
    try:
        spec = ProblemSpec.model_validate(raw)
    except ValidationError as exc:
        raise _validation_error(exc, file) from None
    if spec.kind not in KINDS:
        raise ProblemFileError(
            f"unknown kind {spec.kind!r} (known: {', '.join(sorted(KINDS))})",
            file=file,
            field="kind",
            value=spec.kind,
        )
    input_model, option_model, _ = KINDS[spec.kind]
    try:
        inputs = input_model.model_validate(spec.inputs)
    except ValidationError as exc:
        raise _validation_error(exc, file, "inputs.") from None
    try:
        options = option_model.model_validate(spec.options)
    except ValidationError as exc:
        raise _validation_error(exc, file, "options.") from None
    robot_ref = spec.robot
    if robot_ref.endswith((".yaml", ".yml")) and not Path(robot_ref).is_absolute():
        robot_ref = str(path.parent / robot_ref)
    try:
        robot = load_robot(robot_ref, params=spec.params or None)
    except RobotFileError as exc:
        if exc.file is not None and not Path(exc.file).is_file():  # the file named by `robot`
            raise ProblemFileError(
                f"no such robot file: {exc.file}", file=file, field="robot", value=spec.robot
            ) from None
        if exc.file is None or "params." in (exc.field or ""):
            field_name = "params" + (exc.field or "").removeprefix("params") if exc.field else "robot"
            raise ProblemFileError(exc.message, file=file, field=field_name, value=spec.robot) from None
        raise ProblemFileError(str(exc), file=file, field="robot", value=spec.robot) from None  # inside it
    return Problem(file=file, spec=spec, inputs=inputs, options=options, robot=robot)


def run_problem(problem: Problem, progress: Callable[[float], None] | None = None) -> ProblemResult:
    """Run a loaded problem and evaluate its checks.

    Args:
        problem: A problem from :func:`load_problem`.
        progress: Called during long runs (simulations, scans) with the fraction done.
    """
    context = Context(problem.robot, problem.inputs, problem.options, problem.file)
    if progress is not None:
        context.progress = progress
    try:
        outcome = RUNNERS[problem.kind](context)
    except (InputError, SolverError) as exc:  # an argument from the file: say which field
        field_name = exc.field
        for section in ("options", "inputs"):
            if field_name in getattr(problem.spec, section):
                field_name = f"{section}.{field_name}"
        raise ProblemFileError(exc.message, file=problem.file, field=field_name, value=exc.value) from None
    result = ProblemResult(problem, outcome)
    for k, check in enumerate(problem.spec.expect):
        result.checks.append(_check(problem, outcome, check, f"expect[{k}]"))
    return result


# -- checks ---------------------------------------------------------------------------------

_PATH = re.compile(r"^([A-Za-z_][A-Za-z0-9_.]*)((?:\[\d+\])*)$")


def _lookup(problem: Problem, results: dict, quantity: str, where: str):
    m = _PATH.match(quantity)
    if not m or m.group(1) not in results:
        known = ", ".join(sorted(results))
        raise ProblemFileError(
            f"unknown quantity {quantity!r} for kind {problem.kind} (known: {known})",
            file=problem.file,
            field=f"{where}.quantity",
            value=quantity,
        )
    value = results[m.group(1)]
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


def _resolve(problem: Problem, value, where: str):
    """Numbers and expressions → floats (lists → arrays); booleans and other strings as they are."""
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, list):
        items = [_resolve(problem, v, f"{where}[{k}]") for k, v in enumerate(value)]
        if all(isinstance(i, (float, np.ndarray)) for i in items):
            try:
                return np.array(items, dtype=float)
            except ValueError:
                raise ProblemFileError("rows of different lengths", file=problem.file, field=where) from None
        return items
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return float(evaluate(value, problem.robot.description.params, functions=MATH_FUNCTIONS))
        except (ExpressionError, ZeroDivisionError, OverflowError):
            return value
    raise ProblemFileError(
        f"expected a number, an expression, a list or a boolean, got {value!r}",
        file=problem.file,
        field=where,
    )


def _numeric(problem: Problem, actual, expected, quantity: str, where: str) -> tuple[np.ndarray, np.ndarray]:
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


def _check(problem: Problem, outcome: Outcome, spec: CheckSpec, where: str) -> CheckResult:
    actual = _lookup(problem, outcome.results, spec.quantity, where)
    expected = _resolve(problem, spec.value, f"{where}.value")
    op, tol = spec.op, spec.tol
    if op == "is":
        passed = bool(actual == expected) if not isinstance(actual, np.ndarray) else False
    elif op == "contains":
        items = list(actual) if isinstance(actual, (list, tuple, np.ndarray)) else [actual]
        if isinstance(expected, str):
            passed = any(isinstance(i, str) and expected in i for i in items)
        else:
            e = np.asarray(expected, dtype=float)
            passed = any(np.shape(i) == e.shape and np.allclose(i, e, atol=tol, rtol=0) for i in items)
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
    return CheckResult(spec.quantity, op, expected, actual, tol, passed, spec.note)


# -- output ---------------------------------------------------------------------------------


def to_jsonable(value):
    """numpy arrays and scalars to lists and floats, recursively."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {k: to_jsonable(v) for k, v in value.items()}
    return value


def _fmt(value) -> str:
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=6, suppress_small=True, max_line_width=100).replace(
            "\n", "\n" + " " * 27
        )
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list) and value and isinstance(value[0], (np.ndarray, str, list)):
        inner = "\n".join(" " * 27 + (_fmt(v) if not isinstance(v, str) else v) for v in value)
        return f"({len(value)})\n{inner}"
    return str(value)


def format_result(result: ProblemResult) -> str:
    p = result.problem
    lines = [f"== {p.file}: {p.spec.title}  [{p.kind}, robot {p.robot.name}]"]
    if p.spec.question:
        lines.append(f"   question: {' '.join(p.spec.question.split())}")
    for key, value in result.outcome.results.items():
        if key == "frames" or value is None:
            continue
        unit = result.outcome.units.get(key, "")
        lines.append(f"   {key:<22} {_fmt(value)}{('  [' + unit + ']') if unit else ''}")
    for c in result.checks:
        expected = _fmt(c.expected) if not isinstance(c.expected, str) else repr(c.expected)
        tol = f" (tol {c.tol:g})" if c.op not in ("is",) and not isinstance(c.expected, str) else ""
        lines.append(
            f"   check {c.quantity} {c.op} {expected}{tol}: {'ok' if c.passed else 'FAILED'}"
            + (f"  ({c.note})" if c.note else "")
        )
    n_ok = sum(c.passed for c in result.checks)
    lines.append(f"   {result.status.upper()} ({n_ok}/{len(result.checks)} checks)")
    return "\n".join(lines)


def _natural(path: Path) -> list:
    """Sort key putting rrpr_2 before rrpr_11."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def problem_files(path: str | Path) -> list[Path]:
    """The problem files of a path: itself, or every ``*.yaml`` of a directory, sorted."""
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.yaml"), key=_natural)
        if not files:
            raise ProblemFileError("no *.yaml problem files in this directory", file=str(path))
        return files
    if not path.exists():
        raise ProblemFileError("no such problem file or directory", file=str(path))
    return [path]


__all__ = [
    "CheckResult",
    "JSON_VERSION",
    "Problem",
    "ProblemResult",
    "load_problem",
    "problem_files",
    "run_problem",
    "to_jsonable",
]
