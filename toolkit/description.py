"""Robot description files: schema, validation and resolution to numbers.

A robot file (``robots/NAME.yaml``) holds named parameters, a fixed base
transform, one standard-DH row per joint and one body per joint. Every number
field may be an expression over the parameters (see :mod:`toolkit.expressions`).
Loading validates the whole file and resolves it to a :class:`RobotDescription`
of plain floats; any problem raises :class:`~toolkit.errors.RobotFileError`
naming the file and the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, PlainValidator, StrictStr, ValidationError

from .bundled import bundled_robots, robots_dir
from .errors import RobotFileError
from .expressions import ExpressionError, evaluate
from .yamlio import load_yaml


def _scalar(value: object) -> object:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"expected a number or an expression string, got {value!r}")
    return value


def _number(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected a number, got {value!r}")
    return float(value)


Scalar = Annotated[Any, PlainValidator(_scalar)]
"""A number, or an expression string over the file's parameters."""
Number = Annotated[float, PlainValidator(_number)]


MAX_MAGNITUDE = 1e6
"""Largest magnitude of any number in a robot file (SI units): beyond it, the squares and
products of the models overflow or lose all precision; no small arm needs it."""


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
    name: StrictStr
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


class RobotSpec(_Strict):
    name: StrictStr
    description: StrictStr = ""
    closed_form: Literal["phantom", "rrpr"] | None = None
    params: dict[StrictStr, Number]
    base: list[list[Scalar]]
    joints: list[JointSpec]
    bodies: list[BodySpec]


@dataclass(frozen=True)
class Joint:
    """One joint: its standard-DH row and limits, resolved to numbers.

    ``theta`` [rad] and ``d`` [m] are the row's constant offsets; the joint value
    adds to ``theta`` (revolute) or ``d`` (prismatic).
    """

    name: str
    type: str
    theta: float
    d: float
    a: float
    alpha: float
    lower: float
    upper: float
    velocity: float
    effort: float
    damping: float = 0.0
    torque_constant: float | None = None
    gear_ratio: float | None = None
    current_limit: float | None = None
    expressions: dict[str, str | float] = field(default_factory=dict, compare=False)

    @property
    def revolute(self) -> bool:
        return self.type == "revolute"


@dataclass(frozen=True)
class Body:
    """The body moved by a joint: mass [kg], centre of mass in that joint's DH frame [m],
    principal moments of inertia about the centre of mass along the frame's axes [kg·m²]."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class RobotDescription:
    """A robot file, validated and resolved to numbers (SI units)."""

    name: str
    params: dict[str, float]
    base: np.ndarray
    joints: tuple[Joint, ...]
    bodies: tuple[Body, ...]
    closed_form: str | None
    source: str
    description: str = ""
    base_expressions: tuple[tuple[object, ...], ...] = ()

    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def gravity(self) -> float:
        """Magnitude of gravity [m/s²], the parameter ``g``; it acts along −z of the world."""
        return self.params["g"]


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
    return _field_path(err["loc"]), msg, err.get("input")


def find_robot_file(name_or_path: str | Path) -> Path:
    """Path of a bundled robot by name (``"phantom"``), or of a given YAML file."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        if not candidate.is_file():
            raise RobotFileError("no such robot file", file=str(candidate))
        return candidate
    bundled = robots_dir() / f"{name_or_path}.yaml"
    if bundled.is_file():
        return bundled
    known = ", ".join(bundled_robots())
    raise RobotFileError(
        f"unknown robot {str(name_or_path)!r} (bundled: {known}; or give a path to a .yaml file)"
    )


def load_description(name_or_path: str | Path, params: dict[str, float] | None = None) -> RobotDescription:
    """Read, validate and resolve a robot file.

    Args:
        name_or_path: A bundled robot's name or the path to a robot YAML file.
        params: Parameter values overriding the file's (e.g. ``{"L1": 0.0}``); each
            name must already exist in the file.

    Raises:
        RobotFileError: naming the file and field of the first problem found.
    """
    path = find_robot_file(name_or_path)
    file = str(path)
    raw = load_yaml(path, RobotFileError)
    if not isinstance(raw, dict):
        raise RobotFileError("expected a mapping with name, params, base, joints, bodies", file=file)
    try:
        spec = RobotSpec.model_validate(raw)
    except ValidationError as exc:
        where, msg, value = first_error(exc)
        raise RobotFileError(msg, file=file, field=where, value=value) from None
    return _resolve(spec, file, params or {})


def _resolve(spec: RobotSpec, file: str, overrides: dict[str, float]) -> RobotDescription:
    params: dict[str, float] = {}
    for key, value in spec.params.items():
        if key == "pi" or not key.isidentifier():
            raise RobotFileError(
                "a parameter name must be an identifier other than 'pi'", file=file, field=f"params.{key}"
            )
        params[key] = float(value)
    for key, value in overrides.items():
        if key not in params:
            raise RobotFileError(
                f"cannot override unknown parameter (known: {', '.join(params)})",
                file=file,
                field=f"params.{key}",
            )
        params[key] = float(value)
    for key, value in params.items():
        if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
            raise RobotFileError(
                f"must be a finite number within ±{MAX_MAGNITUDE:g}, got {value}",
                file=file,
                field=f"params.{key}",
            )
    if "g" not in params:
        raise RobotFileError("missing parameter 'g' (gravity [m/s²])", file=file, field="params.g")

    def num(expr: object, where: str, *, positive: bool = False, nonneg: bool = False) -> float:
        try:
            value = float(evaluate(expr, params))
        except (ExpressionError, ZeroDivisionError, OverflowError) as exc:
            raise RobotFileError(str(exc), file=file, field=where, value=expr) from None
        if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
            raise RobotFileError(
                f"must be finite and within ±{MAX_MAGNITUDE:g} (SI units), got {value}",
                file=file,
                field=where,
                value=expr,
            )
        if positive and value <= 0:
            raise RobotFileError(f"must be > 0, got {value}", file=file, field=where, value=expr)
        if nonneg and value < 0:
            raise RobotFileError(f"must be >= 0, got {value}", file=file, field=where, value=expr)
        return value

    base = _resolve_base(spec.base, file, num)
    if not spec.joints:
        raise RobotFileError("a robot needs at least one joint", file=file, field="joints")
    joints = []
    for i, j in enumerate(spec.joints):
        w = f"joints[{i}]"
        lower = num(j.limits.lower, f"{w}.limits.lower")
        upper = num(j.limits.upper, f"{w}.limits.upper")
        if lower > upper:
            raise RobotFileError(
                f"lower limit {lower} is above the upper limit {upper}",
                file=file,
                field=f"{w}.limits.lower",
                value=j.limits.lower,
            )
        act = j.actuator
        joints.append(
            Joint(
                name=j.name,
                type=j.type,
                theta=num(j.theta, f"{w}.theta"),
                d=num(j.d, f"{w}.d"),
                a=num(j.a, f"{w}.a"),
                alpha=num(j.alpha, f"{w}.alpha"),
                lower=lower,
                upper=upper,
                velocity=num(j.limits.velocity, f"{w}.limits.velocity", positive=True),
                effort=num(j.limits.effort, f"{w}.limits.effort", positive=True),
                damping=num(j.damping, f"{w}.damping", nonneg=True),
                torque_constant=None
                if act is None
                else num(act.torque_constant, f"{w}.actuator.torque_constant", positive=True),
                gear_ratio=None
                if act is None
                else num(act.gear_ratio, f"{w}.actuator.gear_ratio", positive=True),
                current_limit=None
                if act is None
                else num(act.current_limit, f"{w}.actuator.current_limit", positive=True),
                expressions={"theta": j.theta, "d": j.d, "a": j.a, "alpha": j.alpha},
            )
        )
    names = [j.name for j in joints]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise RobotFileError(f"duplicate joint name {n!r}", file=file, field=f"joints[{i}].name")
    if len(spec.bodies) != len(joints):
        raise RobotFileError(
            f"expected one body per joint ({len(joints)}), got {len(spec.bodies)}", file=file, field="bodies"
        )
    bodies = []
    for i, b in enumerate(spec.bodies):
        w = f"bodies[{i}]"
        if len(b.com) != 3:
            raise RobotFileError(f"expected 3 coordinates, got {len(b.com)}", file=file, field=f"{w}.com")
        if len(b.inertia) != 3:
            raise RobotFileError(
                f"expected 3 principal moments, got {len(b.inertia)}", file=file, field=f"{w}.inertia"
            )
        bodies.append(
            Body(
                mass=num(b.mass, f"{w}.mass", nonneg=True),
                com=np.array([num(c, f"{w}.com[{k}]") for k, c in enumerate(b.com)]),
                inertia=np.array([num(c, f"{w}.inertia[{k}]", nonneg=True) for k, c in enumerate(b.inertia)]),
            )
        )
    return RobotDescription(
        name=spec.name,
        params=params,
        base=base,
        joints=tuple(joints),
        bodies=tuple(bodies),
        closed_form=spec.closed_form,
        source=file,
        description=spec.description,
        base_expressions=tuple(tuple(row) for row in spec.base),
    )


def _resolve_base(rows: list[list[object]], file: str, num) -> np.ndarray:
    if len(rows) != 4 or any(len(r) != 4 for r in rows):
        raise RobotFileError("expected a 4 × 4 homogeneous transform", file=file, field="base")
    base = np.array([[num(v, f"base[{i}][{k}]") for k, v in enumerate(r)] for i, r in enumerate(rows)])
    rot = base[:3, :3]
    if not np.allclose(base[3], [0, 0, 0, 1], atol=1e-12):
        raise RobotFileError("last row must be [0, 0, 0, 1]", file=file, field="base[3]")
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
        raise RobotFileError(
            "the rotation part must be orthonormal with determinant +1", file=file, field="base"
        )
    return base
