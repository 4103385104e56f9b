"""Robot description files: schema, validation and resolution to one general chain.

A robot is either

- a **DH file** (``robots/NAME.yaml``): named parameters, a fixed base transform, one DH row
  per joint (``convention: dh``, standard, the default; or ``mdh``, modified DH after Craig),
  one body per joint, an optional ``tool`` transform; every number may be an expression over
  the parameters (see :mod:`toolkit.expressions`);
- a **URDF** (``load_robot("arm.urdf", tool="link")``), read by :mod:`toolkit.urdf`;
- a **YAML that points at a URDF** (``urdf: arm.urdf``, ``tool: link``) and adds what a URDF
  lacks: named parameters, per-joint limits, actuators and damping, ``joint_constraints``,
  ``closed_form``.

Any of them may declare ``joint_constraints`` (rows ``{name, coefficients, lower, upper,
source}``: ``lower ≤ coefficients · q ≤ upper``). Loading validates the whole file and
resolves it to a :class:`RobotDescription`: the joints of the general chain of
:mod:`toolkit.chain` (placement before the joint, axis, type), the bodies and named frames on
its links. Any problem raises :class:`~toolkit.errors.RobotFileError` naming the file and
the field (or the URDF element).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, PlainValidator, StrictStr, ValidationError

from .bundled import bundled_robots, robots_dir
from .chain import IDENTITY_PLACEMENT, Placement, Step, float_algebra
from .coupled_limits import conflict
from .dh import row_steps
from .errors import InputError, RobotFileError
from .expressions import ExpressionError, evaluate
from .geometry.spec import CollisionGeometry, CollisionSpec, resolve_collision
from .suggest import did_you_mean, unknown_key
from .validation import MAX_MAGNITUDE, as_finite, exists, is_file, name_problem
from .yamlio import MAX_FILE_BYTES, load_yaml

URDF_SUFFIXES = (".urdf",)
YAML_SUFFIXES = (".yaml", ".yml")
DEFAULT_GRAVITY = 9.81
"""[m/s²] for a URDF loaded on its own (a robot YAML gives ``g``)."""
MAX_JOINTS = 16
"""Most joints of a robot (YAML or URDF chain): more than twice a 7-joint arm's. Building the
models grows fast with the joint count (measured here, a first DifferentialIK with its C
compilation: 2 s at 7 joints, 19 s at 16, 171 s at 24; 380 s at 64 joints without compiling),
so a larger file is refused at load rather than left to run for minutes."""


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


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint of the chain, resolved to numbers.

    ``placement`` is the joint's frame in the frame of the link before it (link 0 is the base
    frame); the joint turns about, or slides along, the unit ``axis`` of that frame. For a DH
    file ``theta`` [rad], ``d``, ``a`` [m] and ``alpha`` [rad] are its row (the joint value adds
    to ``theta`` or ``d``); they are None for a URDF joint.
    """

    name: str
    type: str
    lower: float
    upper: float
    velocity: float
    effort: float
    placement: Placement = IDENTITY_PLACEMENT
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]), compare=False)
    damping: float = 0.0
    torque_constant: float | None = None
    gear_ratio: float | None = None
    current_limit: float | None = None
    theta: float | None = None
    d: float | None = None
    a: float | None = None
    alpha: float | None = None
    continuous: bool = False
    expressions: dict[str, str | float] = field(default_factory=dict, compare=False)

    @property
    def revolute(self) -> bool:
        return self.type == "revolute"


@dataclass(frozen=True, eq=False)
class Body:
    """The mass carried by chain link ``joint`` (1..n; 0 is the base, which nothing moves):
    mass [kg], centre of mass in that link's frame [m], inertia about the centre of mass in
    the link's axes (3 × 3) [kg·m²]. For a DH file, link i is joint i's DH frame (the file's
    ``com`` is in DH frame i, turned into link i's frame here)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    joint: int = 0


@dataclass(frozen=True, eq=False)
class NamedFrame:
    """A frame a task may name: rigid on chain link ``joint`` (0 = base frame) at ``placement``."""

    name: str
    joint: int
    placement: Placement


@dataclass(frozen=True, eq=False)
class ConstraintRow:
    """``lower ≤ coefficients · q ≤ upper`` (±inf allowed), with its citation."""

    name: str
    coefficients: np.ndarray
    lower: float
    upper: float
    source: str = ""


@dataclass(frozen=True, eq=False)
class RobotDescription:
    """A robot file, validated and resolved to the general chain (SI units).

    Attributes:
        base: World ← link 0 (4 × 4).
        joints: The chain's joints, in order.
        bodies: Masses on the chain's links.
        tool_placement: Tool frame in the last link's frame.
        frames: Named frames (DH frames, or URDF links), ``tool`` not included.
        convention: ``dh``, ``mdh`` or ``urdf``.
        urdf_text: The URDF's text, for a robot read from one (Pinocchio parses it itself).
        locked: URDF joints off the chain, held at zero.
        collision: The file's ``collision:`` section (:mod:`toolkit.geometry.spec`), or None (a
            URDF robot's then come from its ``<collision>`` elements).
    """

    name: str
    params: dict[str, float]
    base: np.ndarray
    joints: tuple[Joint, ...]
    bodies: tuple[Body, ...]
    closed_form: str | None
    source: str
    description: str = ""
    convention: str = "dh"
    base_placement: Placement = IDENTITY_PLACEMENT
    tool_placement: Placement = IDENTITY_PLACEMENT
    frames: tuple[NamedFrame, ...] = ()
    joint_constraints: tuple[ConstraintRow, ...] = ()
    urdf_text: str | None = None
    urdf_file: str | None = None
    tool_link: str | None = None
    locked: tuple[str, ...] = ()
    collision: CollisionGeometry | None = None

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


def _validated(raw: dict, model: type[_Spec], file: str) -> _Spec:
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


def _bundled_files() -> list[str]:
    return sorted(p.name for p in robots_dir().iterdir() if p.suffix in YAML_SUFFIXES + URDF_SUFFIXES)


def find_robot_file(name_or_path: str | Path) -> Path:
    """Path of a bundled robot by name (``"phantom"``), of a given YAML or URDF file, or of a
    bundled file by its file name (``"omni.urdf"``: :func:`toolkit.bundled.path`) when no such
    file is here."""
    candidate = Path(name_or_path)
    if candidate.suffix in YAML_SUFFIXES + URDF_SUFFIXES or exists(candidate):
        if is_file(candidate):
            return candidate
        bundled = robots_dir() / candidate.name
        if len(candidate.parts) == 1 and is_file(bundled):
            return bundled
        if is_file(bundled):
            hint = f"a bundled file is named without a folder: {candidate.name!r}"
        else:
            hint = did_you_mean(candidate.name, _bundled_files()) if len(candidate.parts) == 1 else ""
        raise RobotFileError("no such robot file" + (f" ({hint})" if hint else ""), file=str(candidate))
    bundled = robots_dir() / f"{name_or_path}.yaml"
    if is_file(bundled):
        return bundled
    urdfs = [f for f in _bundled_files() if f.endswith(URDF_SUFFIXES)]  # a YAML's name is the robot's
    hint = did_you_mean(str(name_or_path), bundled_robots() + urdfs)
    known = ", ".join(bundled_robots())
    raise RobotFileError(
        f"unknown robot {str(name_or_path)!r} ({hint + ' ' if hint else ''}bundled: {known}; "
        "or give a path to a .yaml or .urdf file)"
    )


def _read_text(path: Path, file: str) -> str:
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise RobotFileError(f"file too large ({size:,} bytes; at most {MAX_FILE_BYTES:,})", file=file)
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotFileError(f"cannot read: {getattr(exc, 'strerror', None) or exc}", file=file) from None


def load_description(
    name_or_path: str | Path, params: dict[str, float] | None = None, tool: str | None = None
) -> RobotDescription:
    """Read, validate and resolve a robot file (DH YAML, URDF, or a YAML pointing at a URDF).

    Args:
        name_or_path: A bundled robot's name or the path to a ``.yaml`` or ``.urdf`` file.
        params: Parameter values overriding the file's (e.g. ``{"L1": 0.0}``); each
            name must already exist in the file (a URDF on its own has only ``g``).
        tool: For a URDF (or a YAML pointing at one): the link that ends the chain.

    Raises:
        RobotFileError: naming the file and field of the first problem found.
    """
    path = find_robot_file(name_or_path)
    file = str(path)
    if path.suffix in URDF_SUFFIXES:
        params_ = _params({"g": DEFAULT_GRAVITY}, params or {}, file)
        return _from_urdf(_read_text(path, file), file, tool, params_, name=None, spec=None, yaml_file=None)
    raw = load_yaml(path, RobotFileError)
    if not isinstance(raw, dict):
        raise RobotFileError("expected a mapping with name, params, base, joints, bodies", file=file)
    if "urdf" in raw:
        uspec = _validated(raw, UrdfRobotSpec, file)
        params_ = _params(uspec.params, params or {}, file)
        urdf_path = (
            (path.parent / uspec.urdf).resolve() if not Path(uspec.urdf).is_absolute() else Path(uspec.urdf)
        )
        if not is_file(urdf_path):
            raise RobotFileError(
                f"no such URDF file {uspec.urdf!r}", file=file, field="urdf", value=uspec.urdf
            )
        text = _read_text(urdf_path, str(urdf_path))
        return _from_urdf(text, str(urdf_path), tool or uspec.tool, params_, uspec.name, uspec, file)
    if tool is not None:
        raise RobotFileError(
            "tool= is for URDF robots (a DH file's tool is its `tool:` transform)", file=file
        )
    spec = _validated(raw, RobotSpec, file)
    return _resolve_dh(spec, file, _params(spec.params, params or {}, file))


def _params(declared: dict[str, float], overrides: dict[str, float], file: str) -> dict[str, float]:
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


class _Numbers:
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


def _closed_form(name: str | None, params: dict[str, float], file: str) -> str | None:
    if name is None:
        return None
    from .closed_form import family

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


def _resolve_dh(spec: RobotSpec, file: str, params: dict[str, float]) -> RobotDescription:
    num = _Numbers(file, params)
    algebra = float_algebra(params)
    base = _resolve_transform(spec.base, file, num, "base")
    if spec.tool is not None:
        _resolve_transform(spec.tool, file, num, "tool")
    if not spec.joints:
        raise RobotFileError("a robot needs at least one joint", file=file, field="joints")
    if len(spec.joints) > MAX_JOINTS:
        raise RobotFileError(f"{len(spec.joints):,} joints; at most {MAX_JOINTS}", file=file, field="joints")
    conv = spec.convention
    rows: list[tuple[Step, ...]] = []
    joints: list[dict[str, Any]] = []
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
        row = {k: num(getattr(j, k), f"{w}.{k}") for k in ("theta", "d", "a", "alpha")}
        rows.append(row_steps(conv, j.theta, j.d, j.a, j.alpha))
        joints.append(
            dict(
                name=j.name,
                type=j.type,
                lower=lower,
                upper=upper,
                velocity=num(j.limits.velocity, f"{w}.limits.velocity", positive=True),
                effort=num(j.limits.effort, f"{w}.limits.effort", positive=True),
                damping=num(j.damping, f"{w}.damping", nonneg=True),
                **_actuator(j.actuator, num, w),
                **row,
                expressions={"theta": j.theta, "d": j.d, "a": j.a, "alpha": j.alpha},
            )
        )
    _unique_names([j["name"] for j in joints], file)
    n = len(joints)
    # placements before each z-axis joint, the tool in the last link, DH frame k on link k
    if conv == "dh":
        before = [()] + rows[:-1]
        dh_frames = [rows[k - 1] if k else () for k in range(n + 1)]
        tool_steps = rows[-1]
    else:
        before = rows
        dh_frames = [() for _ in range(n + 1)]
        tool_steps = ()
    if spec.tool is not None:
        tool_steps = tool_steps + (("M", tuple(tuple(r) for r in spec.tool)),)
    placements = [Placement.of(steps, algebra) for steps in before]
    resolved = tuple(Joint(placement=placements[i], **joints[i]) for i in range(n))
    frames = tuple(NamedFrame(f"frame{k}", k, Placement.of(dh_frames[k], algebra)) for k in range(n + 1))
    if len(spec.bodies) != n:
        raise RobotFileError(
            f"expected one body per joint ({n}), got {len(spec.bodies)}", file=file, field="bodies"
        )
    bodies = []
    for i, b in enumerate(spec.bodies):
        w = f"bodies[{i}]"
        if len(b.com) != 3:
            raise RobotFileError(f"expected 3 coordinates, got {len(b.com)}", file=file, field=f"{w}.com")
        if len(b.inertia) not in (3, 6):
            raise RobotFileError(
                "expected 3 principal moments or 6 entries (ixx, iyy, izz, ixy, iyz, ixz), "
                f"got {len(b.inertia)}",
                file=file,
                field=f"{w}.inertia",
            )
        com = np.array([num(c, f"{w}.com[{k}]") for k, c in enumerate(b.com)])
        entries = [num(c, f"{w}.inertia[{k}]", nonneg=k < 3) for k, c in enumerate(b.inertia)]
        xx, yy, zz, xy, yz, xz = entries if len(entries) == 6 else [*entries, 0.0, 0.0, 0.0]
        inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        S = frames[i + 1].placement.matrix  # DH frame i+1 in link i+1
        R = S[:3, :3]
        bodies.append(
            Body(
                mass=num(b.mass, f"{w}.mass", nonneg=True),
                com=R @ com + S[:3, 3],
                inertia=R @ inertia @ R.T,
                joint=i + 1,
            )
        )
    return RobotDescription(
        name=spec.name,
        params=params,
        base=base,
        joints=resolved,
        bodies=tuple(bodies),
        closed_form=_closed_form(spec.closed_form, params, file),
        source=file,
        description=spec.description,
        convention=conv,
        base_placement=Placement.of((("M", tuple(tuple(r) for r in spec.base)),), algebra),
        tool_placement=Placement.of(tool_steps, algebra),
        frames=frames,
        joint_constraints=_constraints(spec.joint_constraints, resolved, num, file),
        collision=resolve_collision(
            spec.collision, [f.name for f in frames] + ["tool"], params, file, Path(file).parent
        ),
    )


def _actuator(act: ActuatorSpec | None, num: _Numbers, w: str) -> dict[str, Any]:
    """The actuator's keywords of :class:`Joint` (floats, or None without an actuator)."""
    if act is None:
        return {"torque_constant": None, "gear_ratio": None, "current_limit": None}
    return {
        "torque_constant": num(act.torque_constant, f"{w}.actuator.torque_constant", positive=True),
        "gear_ratio": num(act.gear_ratio, f"{w}.actuator.gear_ratio", positive=True),
        "current_limit": num(act.current_limit, f"{w}.actuator.current_limit", positive=True),
    }


def _unique_names(names: list[str], file: str) -> None:
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise RobotFileError(f"duplicate joint name {n!r}", file=file, field=f"joints[{i}].name")


def _constraints(
    rows: list[ConstraintSpec], joints: Sequence[Joint], num: _Numbers, file: str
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


def _resolve_transform(rows: list[list[Any]], file: str, num: _Numbers, name: str) -> np.ndarray:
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


def _from_urdf(
    text: str,
    urdf_file: str,
    tool: str | None,
    params: dict[str, float],
    name: str | None,
    spec: UrdfRobotSpec | None,
    yaml_file: str | None,
) -> RobotDescription:
    from .urdf import read_urdf

    chain = read_urdf(text, urdf_file, tool)
    if len(chain.joints) > MAX_JOINTS:
        raise RobotFileError(
            f"{len(chain.joints):,} movable joints from {chain.root!r} to {chain.tool!r}; "
            f"at most {MAX_JOINTS}",
            file=urdf_file,
            field="tool",
        )
    if not chain.joints:
        raise RobotFileError(
            f"no movable joint between the root link {chain.root!r} and {chain.tool!r}",
            file=urdf_file,
            field="tool",
        )
    file = yaml_file or urdf_file
    num = _Numbers(file, params)
    names = [j.name for j in chain.joints]
    overrides = {} if spec is None else spec.joints
    for key in overrides:
        if key not in names:
            raise RobotFileError(
                f"no joint named {key!r} on the chain to {chain.tool!r} (joints: {', '.join(names)})",
                file=file,
                field=f"joints.{key}",
            )
    joints = []
    for uj in chain.joints:
        over = overrides.get(uj.name)
        w = f"joints.{uj.name}"
        lim = over.limits if over is not None and over.limits is not None else LimitsOverride()
        values: dict[str, Any] = {}
        for key in ("lower", "upper", "velocity", "effort"):
            given = getattr(lim, key)
            if given is not None:
                values[key] = num(given, f"{w}.limits.{key}", positive=key in ("velocity", "effort"))
            else:
                values[key] = getattr(uj, key)
            if values[key] is None:
                raise RobotFileError(
                    f"the URDF gives no {key} > 0 for joint {uj.name!r}: give it in its <limit> or in a "
                    "robot "
                    f"YAML ({w}.limits.{key})",
                    file=urdf_file if yaml_file is None else file,
                    field=f"joint[{uj.name}].limit.{key}" if yaml_file is None else f"{w}.limits.{key}",
                )
        if values["lower"] > values["upper"]:
            raise RobotFileError(
                f"lower limit {values['lower']} is above the upper limit {values['upper']}",
                file=file,
                field=f"{w}.limits.lower",
            )
        damping = uj.damping
        if over is not None and over.damping is not None:
            damping = num(over.damping, f"{w}.damping", nonneg=True)
        joints.append(
            Joint(
                name=uj.name,
                type=uj.type,
                placement=uj.placement,
                axis=uj.axis,
                damping=damping,
                continuous=uj.continuous,
                **values,
                **_actuator(None if over is None else over.actuator, num, w),
            )
        )
    bodies = tuple(Body(b.mass, b.com, b.inertia, b.joint) for b in chain.bodies)
    frames = tuple(NamedFrame(f.name, f.joint, f.placement) for f in chain.frames)
    constraints = () if spec is None else _constraints(spec.joint_constraints, joints, num, file)
    return RobotDescription(
        name=name or chain.name,
        params=params,
        base=np.eye(4),
        joints=tuple(joints),
        bodies=bodies,
        closed_form=_closed_form(None if spec is None else spec.closed_form, params, file),
        source=file,
        description="" if spec is None else spec.description,
        convention="urdf",
        tool_placement=chain.tool_placement,
        frames=frames,
        joint_constraints=constraints,
        urdf_text=text,
        urdf_file=urdf_file,
        tool_link=chain.tool,
        locked=chain.locked,
        collision=None
        if spec is None
        else resolve_collision(
            spec.collision, [f.name for f in frames] + ["tool"], params, file, Path(file).parent
        ),
    )
