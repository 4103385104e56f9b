"""Loading a problem file (checked by its kind's schema) and running it."""

from __future__ import annotations

import re
from pathlib import Path

from pydantic import BaseModel, ValidationError

from ..description import first_error
from ..errors import InputError, ProblemFileError, RobotFileError, SolverError
from ..progress import Progress, part
from ..robot import load_robot
from ..suggest import unknown_key
from ..validation import is_file
from ..yamlio import load_yaml
from .checks import run_check
from .results import Problem, ProblemResult
from .runners import RUNNERS, Context, Outcome
from .schema import KINDS, ProblemSpec
from .work import check_work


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


def run_problem(problem: Problem, progress: Progress | None = None) -> ProblemResult:
    """Run a loaded problem (once per configuration) and evaluate its checks.

    Args:
        problem: A problem from :func:`load_problem`.
        progress: Called during long runs (simulations, scans) with (units done, units): each
            configuration an equal part, in the units of its runner.
    """
    outcomes = []
    n = len(problem.runs)
    for k, inputs in enumerate(problem.runs):
        context = Context(problem.robot, inputs, problem.options, problem.file)
        share = part(progress, k, n)
        if share is not None:
            context.progress = share
        outcomes.append(_run_one(problem, context, k))
    result = ProblemResult(problem, outcomes)
    for k, check in enumerate(problem.spec.expect):
        result.checks.append(run_check(problem, outcomes, check, f"expect[{k}]"))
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
                field=f"configurations[{k}]." + (exc.field or "").removeprefix("inputs."),
                value=exc.value,
            )
        raise exc from None
