"""Problem files: load, run, check, report (see :mod:`toolkit.problem.schema` for the format)."""

from __future__ import annotations

import ast
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ValidationError

from ..description import first_error
from ..errors import InputError, ProblemFileError, RobotFileError, SolverError
from ..expressions import ExpressionError, evaluate
from ..robot import Robot, load_robot
from ..suggest import did_you_mean, unknown_key
from ..validation import exists, is_dir, is_file
from ..yamlio import load_yaml
from .runners import RUNNERS, Context, Outcome
from .schema import KINDS, CheckSpec, ProblemSpec
from .work import check_work

JSON_VERSION = 1


@dataclass
class Problem:
    """A validated problem file, its robot loaded.

    ``runs`` holds the inputs of each run: one per entry of ``configurations`` (each merged
    over ``inputs``), or ``[inputs]`` when the file has none.
    """

    file: str
    spec: ProblemSpec
    inputs: BaseModel
    options: BaseModel
    robot: Robot
    runs: list[BaseModel] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.runs:
            self.runs = [self.inputs]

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
    failed_configurations: list[int] = field(default_factory=list)
    """Indices of the configurations where the check failed (several configurations only)."""


@dataclass
class ProblemResult:
    """What running a problem gave: one :class:`Outcome` per configuration, and the checks.

    ``outcome`` is the one outcome, or, for several configurations, their results stacked
    (each result a list over the configurations, ``configurations`` the inputs of each) with
    the first one's series (its ``q`` the configurations' q stacked).
    """

    problem: Problem
    outcomes: list[Outcome]
    checks: list[CheckResult] = field(default_factory=list)

    @property
    def outcome(self) -> Outcome:
        if len(self.outcomes) == 1:
            return self.outcomes[0]
        first = self.outcomes[0]
        keys = list(dict.fromkeys(k for o in self.outcomes for k in o.results))
        results = {"configurations": [run.model_dump() for run in self.problem.runs]}
        results.update({k: [o.results.get(k) for o in self.outcomes] for k in keys})
        series = dict(first.series)
        if all("q" in o.series for o in self.outcomes):
            series["q"] = np.concatenate([np.asarray(o.series["q"]) for o in self.outcomes])
        return Outcome(results, first.units, series)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def status(self) -> str:
        return "passed" if self.passed else "failed"

    def to_json(self) -> dict:
        """The stable JSON shape of one problem (see docs/reference/problem-file.md)."""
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


def _validation_error(
    exc: ValidationError, file: str, prefix: str = "", model: type[BaseModel] | None = None
) -> ProblemFileError:
    where, msg, value = first_error(exc)
    if msg == "unknown key" and model is not None and where:
        msg = unknown_key(model, where)
    return ProblemFileError(
        msg, file=file, field=f"{prefix}{where}" if where else prefix.rstrip(".") or None, value=value
    )


def _inputs(model: type[BaseModel], inputs: dict, configuration: dict | None, k: int, file: str) -> BaseModel:
    """The inputs of one run: ``inputs``, with configuration k's keys replacing its own. An
    error names ``configurations[k].…`` for a key the configuration set, ``inputs.…`` otherwise."""
    merged = inputs if configuration is None else {**inputs, **configuration}
    try:
        return model.model_validate(merged)
    except ValidationError as exc:
        where, _, _ = first_error(exc)
        top = re.split(r"[.\[]", where or "")[0]
        in_configuration = configuration is not None and (top in configuration or top not in inputs)
        raise _validation_error(
            exc, file, f"configurations[{k}]." if in_configuration else "inputs.", model
        ) from None


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file, and load its robot.

    Raises:
        ProblemFileError: naming the file and the field of the first problem found.
    """
    path = Path(path)
    file = str(path)
    if not is_file(path):
        raise ProblemFileError("no such problem file", file=file)
    raw = load_yaml(path, ProblemFileError)
    if not isinstance(raw, dict):
        raise ProblemFileError("expected a mapping with title, robot, kind, inputs, expect", file=file)
    try:
        spec = ProblemSpec.model_validate(raw)
    except ValidationError as exc:
        raise _validation_error(exc, file, model=ProblemSpec) from None
    if spec.kind not in KINDS:
        raise ProblemFileError(
            f"unknown kind {spec.kind!r} (known: {', '.join(sorted(KINDS))})",
            file=file,
            field="kind",
            value=spec.kind,
        )
    input_model, option_model, _ = KINDS[spec.kind]
    try:
        options = option_model.model_validate(spec.options)
    except ValidationError as exc:
        raise _validation_error(exc, file, "options.", option_model) from None
    runs = [_inputs(input_model, spec.inputs, c, k, file) for k, c in enumerate(spec.configurations)]
    inputs = runs[0] if runs else _inputs(input_model, spec.inputs, None, 0, file)
    robot_ref = spec.robot
    if robot_ref.endswith((".yaml", ".yml")) and not Path(robot_ref).is_absolute():
        robot_ref = str(path.parent / robot_ref)
    try:
        robot = load_robot(robot_ref, params=spec.params or None)
    except RobotFileError as exc:
        if exc.file is not None and not is_file(Path(exc.file)):  # the file named by `robot`
            raise ProblemFileError(
                f"no such robot file: {exc.file}", file=file, field="robot", value=spec.robot
            ) from None
        if exc.file is None or "params." in (exc.field or ""):
            field_name = "params" + (exc.field or "").removeprefix("params") if exc.field else "robot"
            raise ProblemFileError(exc.message, file=file, field=field_name, value=spec.robot) from None
        raise ProblemFileError(str(exc), file=file, field="robot", value=spec.robot) from None  # inside it
    check_work(file, spec.kind, runs or [inputs], options, robot.description.params)
    return Problem(file=file, spec=spec, inputs=inputs, options=options, robot=robot, runs=runs)


def run_problem(problem: Problem, progress: Callable[[float], None] | None = None) -> ProblemResult:
    """Run a loaded problem (once per configuration) and evaluate its checks.

    Args:
        problem: A problem from :func:`load_problem`.
        progress: Called during long runs (simulations, scans) with the fraction done.
    """
    outcomes = []
    n = len(problem.runs)
    for k, inputs in enumerate(problem.runs):
        context = Context(problem.robot, inputs, problem.options, problem.file)
        if progress is not None:
            context.progress = lambda f, k=k: progress((k + f) / n)
        outcomes.append(_run_one(problem, context, k))
    result = ProblemResult(problem, outcomes)
    for k, check in enumerate(problem.spec.expect):
        result.checks.append(_check(problem, outcomes, check, f"expect[{k}]"))
    return result


def _run_one(problem: Problem, context: Context, k: int) -> Outcome:
    """One run; a field of ``inputs`` that configuration k set is named ``configurations[k].…``."""
    overrides = problem.spec.configurations[k] if problem.spec.configurations else {}
    try:
        try:
            return RUNNERS[problem.kind](context)
        except (InputError, SolverError) as exc:  # an argument from the file: say which field
            field_name = exc.field
            for section in ("options", "inputs"):
                if field_name in getattr(problem.spec, section):
                    field_name = f"{section}.{field_name}"
            raise ProblemFileError(
                exc.message, file=problem.file, field=field_name, value=exc.value
            ) from None
    except ProblemFileError as exc:
        key = re.match(r"inputs\.([A-Za-z_0-9]+)", exc.field or "")
        if key and key.group(1) in overrides:
            exc = ProblemFileError(
                exc.message,
                file=exc.file,
                field=f"configurations[{k}]." + exc.field.removeprefix("inputs."),
                value=exc.value,
            )
        raise exc from None


# -- checks ---------------------------------------------------------------------------------

_PATH = re.compile(r"^([A-Za-z_][A-Za-z0-9_.]*)((?:\[\d+\])*)$")
_INDEXED = re.compile(r"\b[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])+")


def _numpy_function(f: Callable, name: str) -> Callable:
    def call(*args):
        with np.errstate(invalid="raise", divide="raise", over="raise"):
            try:
                return f(*args)
            except FloatingPointError as exc:
                raise ValueError(f"{name}: {exc}") from None

    return call


def _matvec(A, x):
    return np.einsum("...ij,...j->...i", np.asarray(A, dtype=float), np.asarray(x, dtype=float))


CHECK_FUNCTIONS: dict[str, Callable] = {
    name: _numpy_function(f, name)
    for name, f in {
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
    }.items()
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
    value = table[m.group(1)]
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


def _leaves(value, where: str, problem: Problem) -> tuple[tuple[int, ...], list]:
    """The shape of a nested list and its leaves in order; ragged lists are refused."""
    if not isinstance(value, list):
        return (), [value]
    parts = [_leaves(v, f"{where}[{k}]", problem) for k, v in enumerate(value)]
    shapes = {shape for shape, _ in parts}
    if len(shapes) > 1:
        raise ProblemFileError("rows of different lengths", file=problem.file, field=where)
    inner = shapes.pop() if shapes else ()
    return (len(value), *inner), [leaf for _, leaves in parts for leaf in leaves]


def _resolve(problem: Problem, value, where: str, names: dict, strict: bool = False):
    """Numbers and expressions → floats (lists → arrays), other strings and booleans as they are.

    A list whose entries are arrays (over servo ticks, say) becomes an array whose leading axes
    are those of the entries and whose last axes are the list's: ``[0, cos(theta2)]`` over
    1,500 ticks is (1500, 2). ``strict``: a string that is not an expression is an error.
    """
    if isinstance(value, list):
        shape, leaves = _leaves(value, where, problem)
        items = [_resolve(problem, v, f"{where}[{k}]", names, strict) for k, v in enumerate(leaves)]
        if not all(isinstance(i, (float, np.ndarray)) and not isinstance(i, bool) for i in items):
            return [_resolve(problem, v, f"{where}[{k}]", names, strict) for k, v in enumerate(value)]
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


def _holds(problem: Problem, outcome: Outcome, spec: CheckSpec, where: str) -> tuple[object, object, bool]:
    """(value, expected value, passed) of one check on one outcome."""
    actual = _quantity(problem, outcome, spec.quantity, where)
    op, tol = spec.op, spec.tol
    if op in ("is", "contains") and isinstance(spec.value, str):
        expected = spec.value  # a literal: a status, a joint name, a substring
    else:
        strict = op not in ("is", "contains")
        expected = _resolve(problem, spec.value, f"{where}.value", _names(problem, outcome), strict)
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


def _contains(problem: Problem, actual, expected, spec: CheckSpec, where: str) -> bool:
    """Whether a result (a list, an array or one value) holds ``expected``: a substring of one
    of its strings, a boolean among its booleans, or an array equal to one of its numeric items
    within ``tol``. A value of another type than every item is a mistake of the file."""
    items = list(actual) if isinstance(actual, (list, tuple, np.ndarray)) else [actual]
    if isinstance(expected, str):
        return any(isinstance(i, str) and expected in i for i in items)
    if isinstance(expected, bool):
        comparable = [i for i in items if isinstance(i, (bool, np.bool_))]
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


def _check(problem: Problem, outcomes: list[Outcome], spec: CheckSpec, where: str) -> CheckResult:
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


def _unsigned_zeros(value: np.ndarray) -> np.ndarray:
    """Entries that print as 0 (round-off beside larger ones, or −0.0) made +0.0, so that no
    ``-0.`` is printed."""
    if value.dtype.kind != "f" or value.size == 0:
        return value
    biggest = float(np.max(np.abs(value))) if np.all(np.isfinite(value)) else 0.0
    small = np.abs(value) < max(1e-300, 0.5e-6 * biggest)
    return np.where(small, 0.0, value) + 0.0


def _fmt(value) -> str:
    if isinstance(value, np.ndarray):
        value = _unsigned_zeros(value)
        return np.array2string(value, precision=6, suppress_small=True, max_line_width=100).replace(
            "\n", "\n" + " " * 27
        )
    if isinstance(value, float):
        return f"{value + 0.0:.6g}"
    if isinstance(value, list) and value and isinstance(value[0], (np.ndarray, str, list)):
        inner = "\n".join(" " * 27 + (_fmt(v) if not isinstance(v, str) else v) for v in value)
        return f"({len(value)})\n{inner}"
    return str(value)


def _format_results(outcome: Outcome, lines: list[str]) -> None:
    for key, value in outcome.results.items():
        if key == "frames" or value is None:
            continue
        unit = outcome.units.get(key, "")
        lines.append(f"   {key:<22} {_fmt(value)}{('  [' + unit + ']') if unit else ''}")


def _inputs_line(inputs: BaseModel) -> str:
    return ", ".join(f"{k} = {v}" for k, v in inputs.model_dump(exclude_defaults=True).items())


def format_result(result: ProblemResult) -> str:
    p = result.problem
    lines = [f"== {p.file}: {p.spec.title}  [{p.kind}, robot {p.robot.name}]"]
    if p.spec.question:
        lines.append(f"   question: {' '.join(p.spec.question.split())}")
    n = len(result.outcomes)
    for k, outcome in enumerate(result.outcomes):
        if n > 1:
            lines.append(f"   -- configuration {k + 1} of {n}: {_inputs_line(p.runs[k])}")
        _format_results(outcome, lines)
    for c in result.checks:
        tol = f" (tol {c.tol:g})" if c.op not in ("is",) and not isinstance(c.expected, str) else ""
        status = "ok" if c.passed else "FAILED"
        if n > 1:
            lines.append(
                f"   check {c.quantity} {c.op} its expected value at each of {n} configurations"
                f"{tol}: {status}"
            )
            for k in c.failed_configurations:
                lines.append(
                    f"      at configuration {k + 1}: {_fmt(c.value[k])}, expected {_fmt(c.expected[k])}"
                )
        else:
            expected = _fmt(c.expected) if not isinstance(c.expected, str) else repr(c.expected)
            lines.append(f"   check {c.quantity} {c.op} {expected}{tol}: {status}")
        if c.note:
            lines[-1 - (len(c.failed_configurations) if n > 1 else 0)] += f"  ({c.note})"
    n_ok = sum(c.passed for c in result.checks)
    if result.checks:
        lines.append(f"   {result.status.upper()} ({n_ok}/{len(result.checks)} checks)")
    else:
        lines.append("   ran, no checks")
    return "\n".join(lines)


def _natural(path: Path) -> list:
    """Sort key putting rrpr_2 before rrpr_11."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def resolve_problem(ref: str | Path) -> Path | None:
    """A path that exists, or the bundled problem of that name (``phantom_4_statics``, with or
    without ``.yaml``), or None."""
    from ..bundled import problems_dir

    path = Path(ref)
    if exists(path):
        return path
    if len(path.parts) == 1:
        bundled = problems_dir() / (path.name if path.suffix == ".yaml" else f"{path.name}.yaml")
        if is_file(bundled):
            return bundled
    return None


def is_problem_file(path: Path) -> bool:
    """Whether ``path`` is a YAML file whose top level has a ``kind`` (robot files have none)."""
    if not is_file(path) or path.suffix not in (".yaml", ".yml"):
        return False
    raw = load_yaml(path, ProblemFileError)
    return isinstance(raw, dict) and "kind" in raw


def problem_files(path: str | Path) -> list[Path]:
    """The problem files of a path: itself, every ``*.yaml`` of a directory (sorted), or the
    bundled problem of that name."""
    path = resolve_problem(path) or Path(path)
    if is_dir(path):
        files = sorted(path.glob("*.yaml"), key=_natural)
        if not files:
            raise ProblemFileError("no *.yaml problem files in this directory", file=str(path))
        return files
    if not exists(path):
        raise ProblemFileError("no such problem file or directory" + _near(path), file=str(path))
    return [path]


def _near(path: Path) -> str:
    """`` (did you mean 'phantom_4_statics'?)`` for a mistyped problem: the bundled names, or the
    files beside it; or ``""``."""
    from ..bundled import bundled_problems

    if len(path.parts) == 1:
        hint = did_you_mean(path.stem, bundled_problems())
    elif path.parent.is_dir():
        hint = did_you_mean(path.name, [p.name for p in path.parent.glob("*.y*ml")])
    else:
        hint = ""
    return f" ({hint})" if hint else ""


__all__ = [
    "CheckResult",
    "JSON_VERSION",
    "Problem",
    "ProblemResult",
    "is_problem_file",
    "load_problem",
    "problem_files",
    "resolve_problem",
    "run_problem",
    "to_jsonable",
]
