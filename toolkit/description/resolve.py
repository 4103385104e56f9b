"""What resolving a DH file and a URDF share: parameters, numbers and expressions checked
field by field, actuators, joint constraints, fixed transforms."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..closed_form import family
from ..coupled_limits import conflict
from ..errors import InputError, RobotFileError
from ..expressions import ExpressionError, evaluate
from ..validation import MAX_MAGNITUDE, as_finite
from .model import ConstraintRow, Joint
from .schema import ActuatorSpec, ConstraintSpec


def resolved_params(declared: dict[str, float], overrides: dict[str, float], file: str) -> dict[str, float]:
    params: dict[str, float] = {}
    for key, value in declared.items():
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
        try:
            params[key] = as_finite(value, "params")
        except InputError as exc:
            raise RobotFileError(exc.message, file=file, field=f"params.{key}", value=value) from None
    for key, value in params.items():
        if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
            raise RobotFileError(
                f"must be a finite number within ±{MAX_MAGNITUDE:g}, got {value}",
                file=file,
                field=f"params.{key}",
            )
    if "g" not in params:
        raise RobotFileError("missing parameter 'g' (gravity [m/s²])", file=file, field="params.g")
    return params


class Numbers:
    """Numbers and expressions of one file → floats, naming the field on error."""

    def __init__(self, file: str, params: dict[str, float]) -> None:
        self.file, self.params = file, params

    def __call__(
        self,
        expr: str | float | int,
        where: str,
        *,
        positive: bool = False,
        nonneg: bool = False,
        infinite: bool = False,
    ) -> float:
        try:
            value = float(evaluate(expr, self.params))
        except (ExpressionError, ZeroDivisionError, OverflowError) as exc:
            raise RobotFileError(str(exc), file=self.file, field=where, value=expr) from None
        if math.isnan(value) or (not infinite and not math.isfinite(value)):
            raise RobotFileError(f"must be finite, got {value}", file=self.file, field=where, value=expr)
        if math.isfinite(value) and abs(value) > MAX_MAGNITUDE:
            raise RobotFileError(
                f"must be within ±{MAX_MAGNITUDE:g} (SI units), got {value}",
                file=self.file,
                field=where,
                value=expr,
            )
        if positive and value <= 0:
            raise RobotFileError(f"must be > 0, got {value}", file=self.file, field=where, value=expr)
        if nonneg and value < 0:
            raise RobotFileError(f"must be >= 0, got {value}", file=self.file, field=where, value=expr)
        return value


def closed_form_name(name: str | None, params: dict[str, float], file: str) -> str | None:
    if name is None:
        return None
    try:
        fam = family(name)
    except KeyError as exc:
        raise RobotFileError(exc.args[0], file=file, field="closed_form", value=name) from None
    missing = [p for p in fam.parameters if p not in params]
    if missing:
        raise RobotFileError(
            f"the {name!r} closed forms need the parameters {', '.join(missing)}", file=file, field="params"
        )
    return name


def actuator_fields(act: ActuatorSpec | None, num: Numbers, w: str) -> dict[str, Any]:
    """The actuator's keywords of :class:`Joint` (floats, or None without an actuator)."""
    if act is None:
        return {"torque_constant": None, "gear_ratio": None, "current_limit": None}
    return {
        "torque_constant": num(act.torque_constant, f"{w}.actuator.torque_constant", positive=True),
        "gear_ratio": num(act.gear_ratio, f"{w}.actuator.gear_ratio", positive=True),
        "current_limit": num(act.current_limit, f"{w}.actuator.current_limit", positive=True),
    }


def unique_names(names: list[str], file: str) -> None:
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise RobotFileError(f"duplicate joint name {n!r}", file=file, field=f"joints[{i}].name")


def constraint_rows(
    rows: list[ConstraintSpec], joints: Sequence[Joint], num: Numbers, file: str
) -> tuple[ConstraintRow, ...]:
    """The rows, resolved and checked: each must leave some configuration within the joint
    limits, and so must all of them together (:mod:`toolkit.coupled_limits`)."""
    names = [j.name for j in joints]
    out = []
    for i, row in enumerate(rows):
        w = f"joint_constraints[{i}]"
        if isinstance(row.coefficients, dict):
            unknown = [k for k in row.coefficients if k not in names]
            if unknown:
                raise RobotFileError(
                    f"no joint named {unknown[0]!r} (joints: {', '.join(names)})",
                    file=file,
                    field=f"{w}.coefficients.{unknown[0]}",
                )
            coefficients = np.array(
                [num(row.coefficients.get(n, 0.0), f"{w}.coefficients.{n}") for n in names], dtype=float
            )
        else:
            if len(row.coefficients) != len(names):
                raise RobotFileError(
                    f"expected {len(names)} coefficients (one per joint: {', '.join(names)}), "
                    f"got {len(row.coefficients)}",
                    file=file,
                    field=f"{w}.coefficients",
                )
            coefficients = np.array(
                [num(c, f"{w}.coefficients[{k}]") for k, c in enumerate(row.coefficients)], dtype=float
            )
        if not np.any(coefficients):
            raise RobotFileError(
                "the coefficients must not all be zero", file=file, field=f"{w}.coefficients"
            )
        lower = num(row.lower, f"{w}.lower", infinite=True)
        upper = num(row.upper, f"{w}.upper", infinite=True)
        if lower > upper or lower == math.inf or upper == -math.inf:
            raise RobotFileError(
                f"lower bound {lower} and upper bound {upper} admit no joint values",
                file=file,
                field=f"{w}.lower",
            )
        coefficients.setflags(write=False)
        out.append(ConstraintRow(row.name, coefficients, lower, upper, row.source))
    box = np.array([j.lower for j in joints]), np.array([j.upper for j in joints])
    found = conflict([(r.coefficients, r.lower, r.upper) for r in out], *box)
    if found is not None:
        which, reason = found
        raise RobotFileError(
            f"no configuration within the joint limits satisfies "
            f"{' and '.join(repr(out[i].name) for i in which)}: {reason}",
            file=file,
            field="joint_constraints" + (f"[{which[0]}]" if len(which) == 1 else ""),
        )
    return tuple(out)


def resolve_transform(rows: list[list[Any]], file: str, num: Numbers, name: str) -> np.ndarray:
    if len(rows) != 4 or any(len(r) != 4 for r in rows):
        raise RobotFileError("expected a 4 × 4 homogeneous transform", file=file, field=name)
    T = np.array([[num(v, f"{name}[{i}][{k}]") for k, v in enumerate(r)] for i, r in enumerate(rows)])
    rot = T[:3, :3]
    if not np.allclose(T[3], [0, 0, 0, 1], atol=1e-12):
        raise RobotFileError("last row must be [0, 0, 0, 1]", file=file, field=f"{name}[3]")
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
        raise RobotFileError(
            "the rotation part must be orthonormal with determinant +1", file=file, field=name
        )
    return T
