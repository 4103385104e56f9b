"""The robot files' schema (pydantic models) and how their validation errors are told."""

from __future__ import annotations

from typing import Annotated, Any, Literal, TypeVar

from pydantic import AfterValidator, BaseModel, ConfigDict, PlainValidator, StrictStr, ValidationError

from ..errors import RobotFileError
from ..geometry.spec import CollisionSpec
from ..suggest import unknown_key
from ..validation import name_problem


def _scalar(value: object) -> object:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"expected a number or an expression string, got {value!r}")
    return value


def _number(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected a number, got {value!r}")
    return float(value)


def _name(value: str) -> str:
    problem = name_problem(value)
    if problem is not None:
        raise ValueError(problem)
    return value


Name = Annotated[StrictStr, AfterValidator(_name)]
"""A robot, joint, link or constraint name, or a file path: non-empty, printable characters only."""
Scalar = Annotated[Any, PlainValidator(_scalar)]
"""A number, or an expression string over the file's parameters."""
Number = Annotated[float, PlainValidator(_number)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class LimitsSpec(_Strict):
    lower: Scalar
    upper: Scalar
    velocity: Scalar
    effort: Scalar


class ActuatorSpec(_Strict):
    torque_constant: Scalar
    gear_ratio: Scalar
    current_limit: Scalar


class JointSpec(_Strict):
    name: Name
    type: Literal["revolute", "prismatic"]
    theta: Scalar
    d: Scalar
    a: Scalar
    alpha: Scalar
    limits: LimitsSpec
    actuator: ActuatorSpec | None = None
    damping: Scalar = 0.0


class BodySpec(_Strict):
    mass: Scalar
    com: list[Scalar]
    inertia: list[Scalar] = [0.0, 0.0, 0.0]


class ConstraintSpec(_Strict):
    name: Name
    coefficients: list[Scalar] | dict[StrictStr, Scalar]
    lower: Scalar
    upper: Scalar
    source: StrictStr = ""


class RobotSpec(_Strict):
    """A DH file."""

    name: Name
    description: StrictStr = ""
    closed_form: StrictStr | None = None
    convention: Literal["dh", "mdh"] = "dh"
    params: dict[StrictStr, Number]
    base: list[list[Scalar]]
    tool: list[list[Scalar]] | None = None
    joints: list[JointSpec]
    bodies: list[BodySpec]
    joint_constraints: list[ConstraintSpec] = []
    collision: CollisionSpec | None = None


class LimitsOverride(_Strict):
    lower: Scalar | None = None
    upper: Scalar | None = None
    velocity: Scalar | None = None
    effort: Scalar | None = None


class UrdfJointSpec(_Strict):
    limits: LimitsOverride | None = None
    actuator: ActuatorSpec | None = None
    damping: Scalar | None = None


class UrdfRobotSpec(_Strict):
    """A YAML that points at a URDF."""

    name: Name
    description: StrictStr = ""
    closed_form: StrictStr | None = None
    urdf: Name
    tool: Name | None = None
    params: dict[StrictStr, Number] = {}
    joints: dict[StrictStr, UrdfJointSpec] = {}
    joint_constraints: list[ConstraintSpec] = []
    collision: CollisionSpec | None = None


def _field_path(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def first_error(exc: ValidationError) -> tuple[str, str, object]:
    """(field path, message, bad value) of the error to report: an unknown key first (a typo
    explains the rest), else the first one."""
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    msg = {"extra_forbidden": "unknown key", "missing": "missing field"}.get(
        err["type"], err["msg"].removeprefix("Value error, ")
    )
    # a union (list or mapping of coefficients) adds its member's name to the path: drop it
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and p.startswith(("list[", "dict["))))
    return _field_path(loc), msg, err.get("input")


_Spec = TypeVar("_Spec", bound=BaseModel)


def every_error(exc: ValidationError, model: type[BaseModel]) -> list[tuple[str, str, object]]:
    """Every (field path, message, bad value) of a validation, once each: unknown keys first
    (each with the close valid keys: a typo explains a missing field), then the rest in the
    schema's order."""
    found: dict[str, tuple[str, str, object]] = {}
    for err in exc.errors():
        loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and p.startswith(("list[", "dict["))))
        where = _field_path(loc)
        if err["type"] == "extra_forbidden":
            msg = unknown_key(model, where)
        elif err["type"] == "missing":
            msg = "missing field"
        else:
            msg = err["msg"].removeprefix("Value error, ")
        found.setdefault(where, (where, msg, err.get("input")))
    errors = list(found.values())
    return [e for e in errors if e[1].startswith("unknown key")] + [
        e for e in errors if not e[1].startswith("unknown key")
    ]


def validated(raw: dict, model: type[_Spec], file: str) -> _Spec:
    """The file checked against its schema; else one error listing every mistake in it (and a
    missing ``params.g``), the first as its field."""
    spec, errors = None, []
    try:
        spec = model.model_validate(raw)
    except ValidationError as exc:
        errors = every_error(exc, model)
    params = raw.get("params", None if model.model_fields["params"].is_required() else {})
    if isinstance(params, dict) and "g" not in params:
        errors.append(("params.g", "missing parameter 'g' (gravity [m/s²])", None))
    if spec is not None and not errors:
        return spec
    (where, msg, value), rest = errors[0], errors[1:]
    text = "; ".join([msg] + [f"{w}: {m}" if w else m for w, m, _ in rest])
    raise RobotFileError(text, file=file, field=where or None, value=value)
