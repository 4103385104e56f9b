"""Design sweeps: a criterion over a grid of robot parameters and joint ranges, from a YAML file.

A sweep file::

    title: PHANTOM L2/L3 for the largest isotropic force over a box
    robot: phantom                  # bundled name, or a robot file's path relative to this file
    params: {}                      # fixed overrides of the robot file's parameters
    parameters:                     # the swept ones: a parameter, or JOINT.lower / JOINT.upper
      L2: {from: 0.08, to: 0.20, steps: 13}
      L3: {values: [0.10, 0.1325, 0.16]}
    criterion:
      kind: isotropic_force         # isotropic_force | workspace_volume | gci
      box: {centre: [0, 0.15, 0.2], half_sizes: [0.05, 0.03, 0.04]}   # [m], isotropic_force only
      points: 5                     # grid points per edge of the box (isotropic_force)
      voxel: 0.005                  # voxel edge [m] (workspace_volume)
    samples: 20000                  # configurations per design (workspace_volume, gci)
    seed: 0

Criteria, each larger-is-better:

- ``isotropic_force`` [N]: the smallest, over the box's grid points, of the best isotropic
  force at that point (over the closed-form IK solutions within the limits; or the one
  ``solve_ik_batch`` finds from the middle of the limits for an arm without closed forms); 0
  when some point is out of reach (the ``coverage`` column says which share is reached);
- ``workspace_volume`` [m³]: the occupied voxels of ``samples`` random configurations
  (:func:`toolkit.batch.workspace_map`);
- ``gci``: the global conditioning index (:func:`toolkit.batch.gci`).

Every design is one task (in-process threads, or a Dask worker rebuilding the design's robot
from the file's text and the design's numbers). The work a file may ask for is bounded:
at most ``MAX_DESIGNS`` designs and ``MAX_WORK`` evaluations (designs × samples or box points).
"""

from __future__ import annotations

import csv
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Annotated, Literal, cast

import numpy as np
from numpy.typing import ArrayLike
from pydantic import BaseModel, ConfigDict, Field, PlainValidator, StrictInt, StrictStr, ValidationError

from ..description import first_error
from ..errors import ProblemFileError, RobotFileError
from ..progress import Progress
from ..robot import Robot, load_robot
from ..validation import is_file
from ..yamlio import load_yaml
from .capability import isotropic_forces
from .dexterity import gci
from .distribute import run_tasks
from .ik import solve_ik_batch
from .kinematics import evaluate_rows
from .payload import RobotPayload, payload_of, robot_from
from .workspace import workspace_map

CRITERIA = ("isotropic_force", "workspace_volume", "gci")
UNITS = {"isotropic_force": "N", "workspace_volume": "m³", "gci": ""}
MAX_STEPS = 1_000
"""Most values of one swept parameter."""
MAX_DESIGNS = 10_000
"""Most designs (the product of the parameters' value counts)."""
MAX_SAMPLES = 10**7
"""Most configurations per design."""
MAX_POINTS = 100
"""Most grid points per edge of the box."""
MAX_WORK = 10**9
"""Most evaluations of a sweep: designs × samples (or × box points)."""


class SweepFileError(ProblemFileError):
    """A sweep file is missing, malformed, names something unknown or asks for too much."""


def _number(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise ValueError(f"expected a finite number, got {value!r}")
    return float(value)


Number = Annotated[float, PlainValidator(_number)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RangeSpec(_Strict):
    from_: Number | None = Field(None, alias="from")
    to: Number | None = None
    steps: StrictInt | None = None
    values: list[Number] | None = None


class BoxSpec(_Strict):
    centre: list[Number]
    half_sizes: list[Number]


class CriterionSpec(_Strict):
    kind: Literal["isotropic_force", "workspace_volume", "gci"]
    box: BoxSpec | None = None
    points: StrictInt = 5
    voxel: Number = 0.005


class SweepSpec(_Strict):
    title: StrictStr = ""
    robot: StrictStr
    params: dict[StrictStr, Number] = {}
    parameters: dict[StrictStr, RangeSpec]
    criterion: CriterionSpec
    samples: StrictInt = 20_000
    seed: StrictInt = 0


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file.

    Attributes:
        file: Its path.
        title: Its title.
        robot: The base robot (file parameters and ``params`` overrides).
        names: The swept parameters, in order.
        values: Each one's values.
        criterion: ``isotropic_force``, ``workspace_volume`` or ``gci``.
        box: (centre, half sizes) [m] for ``isotropic_force``.
        points: Grid points per edge of the box.
        voxel: Voxel edge [m].
        samples: Configurations per design.
        seed: Seed of the draws.
    """

    file: str
    title: str
    robot: Robot
    names: tuple[str, ...]
    values: tuple[tuple[float, ...], ...]
    criterion: str
    box: tuple[tuple[float, ...], tuple[float, ...]] | None
    points: int
    voxel: float
    samples: int
    seed: int

    @property
    def designs(self) -> list[tuple[float, ...]]:
        """Every combination of the values, the last parameter varying fastest."""
        return list(itertools.product(*self.values))

    @property
    def reference(self) -> tuple[float, ...]:
        """The robot file's own values of the swept parameters."""
        return tuple(_current(self.robot, name) for name in self.names)


def _current(robot: Robot, name: str) -> float:
    if name in robot.params:
        return robot.params[name]
    joint, bound = name.rsplit(".", 1)
    k = robot.joint_names.index(joint)
    return float(robot.lower[k] if bound == "lower" else robot.upper[k])


def _values(name: str, spec: RangeSpec, file: str) -> tuple[float, ...]:
    where = f"parameters.{name}"
    if spec.values is not None:
        if spec.from_ is not None or spec.to is not None or spec.steps is not None:
            raise SweepFileError("give either values or from/to/steps", file=file, field=where)
        values = tuple(_checked(v, f"{where}.values", file) for v in spec.values)
    else:
        if spec.from_ is None or spec.to is None or spec.steps is None:
            raise SweepFileError("give from, to and steps (or values)", file=file, field=where)
        start, stop = _checked(spec.from_, f"{where}.from", file), _checked(spec.to, f"{where}.to", file)
        if not 1 <= spec.steps <= MAX_STEPS:
            raise SweepFileError(
                f"must be between 1 and {MAX_STEPS:,}, got {spec.steps:,}", file=file, field=f"{where}.steps"
            )
        if spec.steps > 1 and not start < stop:
            raise SweepFileError(f"empty range: from {start} is not below to {stop}", file=file, field=where)
        values = tuple(np.linspace(start, stop, spec.steps).tolist()) if spec.steps > 1 else (start,)
    if not values:
        raise SweepFileError("empty range: no values", file=file, field=f"{where}.values")
    if len(values) > MAX_STEPS:
        raise SweepFileError(f"at most {MAX_STEPS:,} values, got {len(values):,}", file=file, field=where)
    return values


def _checked(value: float, where: str, file: str) -> float:
    if not math.isfinite(value) or abs(value) > 1e6:
        raise SweepFileError(f"must be a finite number within ±1e6, got {value}", file=file, field=where)
    return float(value)


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file, and load its robot.

    Raises:
        SweepFileError: naming the file and the field: unknown keys or parameters, empty
            ranges, bad numbers, or more work than the bounds allow (the bound in the message).
    """
    path = Path(path)
    file = str(path)
    spec = _spec(path, file)
    robot = _robot(spec, path, file)
    if not spec.parameters:
        raise SweepFileError("name at least one parameter to sweep", file=file, field="parameters")
    for name in spec.parameters:
        _known(robot, name, file)
    values = tuple(_values(name, r, file) for name, r in spec.parameters.items())
    names = tuple(spec.parameters)
    _ranges_hold(robot, names, values, file)
    designs = math.prod(len(v) for v in values)
    if designs > MAX_DESIGNS:
        raise SweepFileError(f"{designs:,} designs: at most {MAX_DESIGNS:,}", file=file, field="parameters")
    c = spec.criterion
    box, per_design = _criterion_work(spec, file)
    if not (math.isfinite(c.voxel) and 1e-4 <= c.voxel <= 1.0):
        raise SweepFileError(f"must be within 1e-4 .. 1 m, got {c.voxel}", file=file, field="criterion.voxel")
    if designs * per_design > MAX_WORK:
        raise SweepFileError(
            f"{designs:,} designs × {per_design:,} evaluations = {designs * per_design:,}: "
            f"at most {MAX_WORK:,}",
            file=file,
            field="samples" if c.kind != "isotropic_force" else "criterion.points",
        )
    if not 0 <= spec.seed < 2**63:
        raise SweepFileError("must be a whole number ≥ 0", file=file, field="seed")
    return Sweep(
        file, spec.title, robot, names, values, c.kind, box, c.points, c.voxel, spec.samples, spec.seed
    )


def _spec(path: Path, file: str) -> SweepSpec:
    """The file's contents, checked against the schema."""
    if not is_file(path):
        raise SweepFileError("no such sweep file", file=file)
    raw = load_yaml(path, SweepFileError)
    if not isinstance(raw, dict):
        raise SweepFileError("expected a mapping with robot, parameters, criterion", file=file)
    try:
        return SweepSpec.model_validate(raw)
    except ValidationError as exc:
        where, msg, value = first_error(exc)
        raise SweepFileError(msg, file=file, field=where, value=value) from None


def _robot(spec: SweepSpec, path: Path, file: str) -> Robot:
    """The sweep's robot (a relative robot file is read beside the sweep file)."""
    robot_ref = spec.robot
    if robot_ref.endswith((".yaml", ".yml", ".urdf")) and not Path(robot_ref).is_absolute():
        robot_ref = str(path.parent / robot_ref)
    try:
        return load_robot(robot_ref, params=spec.params or None)
    except RobotFileError as exc:
        raise SweepFileError(
            str(exc), file=file, field="robot" if "params" not in str(exc) else "params"
        ) from None


def _criterion_work(spec: SweepSpec, file: str) -> tuple[tuple | None, int]:
    """(the box of an isotropic-force criterion, or None; the evaluations per design), checked."""
    c = spec.criterion
    if c.kind != "isotropic_force":
        if c.box is not None:
            raise SweepFileError(f"{c.kind} takes no box", file=file, field="criterion.box")
        if not 1 <= spec.samples <= MAX_SAMPLES:
            raise SweepFileError(
                f"must be between 1 and {MAX_SAMPLES:,}, got {spec.samples:,}", file=file, field="samples"
            )
        return None, spec.samples
    if c.box is None:
        raise SweepFileError("isotropic_force needs a box", file=file, field="criterion.box")
    if len(c.box.centre) != 3 or len(c.box.half_sizes) != 3:
        raise SweepFileError("centre and half_sizes take 3 numbers each", file=file, field="criterion.box")
    if any(h < 0 or not math.isfinite(h) for h in c.box.half_sizes):
        raise SweepFileError("half sizes must be finite and ≥ 0", file=file, field="criterion.box.half_sizes")
    if not 1 <= c.points <= MAX_POINTS:
        raise SweepFileError(
            f"must be between 1 and {MAX_POINTS}, got {c.points:,}", file=file, field="criterion.points"
        )
    return (tuple(c.box.centre), tuple(c.box.half_sizes)), c.points**3


def _known(robot: Robot, name: str, file: str) -> None:
    if name in robot.params:
        return
    if "." in name:
        joint, bound = name.rsplit(".", 1)
        if joint in robot.joint_names and bound in ("lower", "upper"):
            return
    known = ", ".join(list(robot.params) + [f"{j}.lower, {j}.upper" for j in robot.joint_names])
    raise SweepFileError(f"unknown parameter (known: {known})", file=file, field=f"parameters.{name}")


def _ranges_hold(robot: Robot, names: Sequence[str], values: Sequence[Sequence[float]], file: str) -> None:
    """Refuse joint ranges some design would invert (a lower bound above an upper one)."""
    for k, joint in enumerate(robot.joint_names):
        lows = values[names.index(f"{joint}.lower")] if f"{joint}.lower" in names else (robot.lower[k],)
        highs = values[names.index(f"{joint}.upper")] if f"{joint}.upper" in names else (robot.upper[k],)
        if max(lows) > min(highs):
            field = f"parameters.{joint}.lower" if f"{joint}.lower" in names else f"parameters.{joint}.upper"
            raise SweepFileError(
                f"some designs would have {joint}'s lower limit {max(lows)} above its upper limit "
                f"{min(highs)}",
                file=file,
                field=field,
            )


def design_payload(
    base: RobotPayload, robot: Robot, names: Sequence[str], design: Sequence[float]
) -> RobotPayload:
    """The payload of one design: the base robot with these parameter values and joint ranges."""
    params = dict(base.params)
    limits = {k: (lo, up) for k, lo, up in base.limits}
    for name, value in zip(names, design):
        if name in params:
            params[name] = float(value)
        else:
            joint, bound = name.rsplit(".", 1)
            k = robot.joint_names.index(joint)
            lo, up = limits.get(k, (float(robot.lower[k]), float(robot.upper[k])))
            limits[k] = (float(value), up) if bound == "lower" else (lo, float(value))
    return replace(
        base,
        params=tuple(sorted(params.items())),
        limits=tuple((k, lo, up) for k, (lo, up) in sorted(limits.items())),
        fingerprint=(),
    )


def box_points(box: Sequence[ArrayLike], points: int) -> np.ndarray:
    """The grid of ``points``³ points of a box (centre, half sizes) [m], (points³, 3)."""
    centre, half = np.asarray(box[0], float), np.asarray(box[1], float)
    axes = [np.linspace(c - h, c + h, points) if points > 1 else np.array([c]) for c, h in zip(centre, half)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def box_isotropic_force(robot: Robot, points: np.ndarray) -> tuple[float, float]:
    """(the smallest over the points of the best isotropic force there [N], the share of points
    reached): the best over the IK solutions within the limits at each point."""
    if robot.closed_form_target == "position":
        solutions = [robot.ik(p) for p in points]
        owner = np.array([k for k, s in enumerate(solutions) for _ in s], dtype=int)
        q = np.array([q for s in solutions for q in s]).reshape(-1, robot.dof)
    else:
        result = solve_ik_batch(robot, points, workers=1, compiled=False)
        owner = np.flatnonzero(result.converged)
        q = result.q[owner]
    best = np.zeros(len(points))
    if len(q):
        J, g = evaluate_rows(robot, ("jacobian", "gravity"), q, compiled=False)
        np.maximum.at(best, owner, isotropic_forces(J, g, np.asarray(robot.effort_limit)))
    reached = np.zeros(len(points), bool)
    reached[owner] = True
    return (float(best.min()) if reached.all() else 0.0), float(reached.mean())


def _design_task(
    _robot: Robot, base: RobotPayload, names: Sequence[str], design: Sequence[float], sweep_options: dict
) -> tuple[float, float]:
    """The criterion of one design, and its detail (coverage of the box, or samples kept)."""
    robot = robot_from(design_payload(base, _robot, names, design))
    kind = sweep_options["criterion"]
    if kind == "isotropic_force":
        return box_isotropic_force(robot, sweep_options["points"])
    if kind == "workspace_volume":
        m = workspace_map(
            robot,
            sweep_options["samples"],
            voxel=sweep_options["voxel"],
            seed=sweep_options["seed"],
            workers=1,
            compiled=False,
        )
        return m.volume, m.kept / m.samples
    return gci(robot, sweep_options["samples"], seed=sweep_options["seed"], workers=1, compiled=False), 1.0


@dataclass
class SweepResult:
    """Results of :func:`run_sweep`.

    Attributes:
        sweep: The sweep.
        designs: (D, parameters) the swept values of each design.
        criterion: (D,) the criterion of each [its unit: ``UNITS``].
        detail: (D,) the share of the box reached (isotropic_force) or of samples kept.
        reference: The robot file's own design and its (criterion, detail).
    """

    sweep: Sweep
    designs: np.ndarray
    criterion: np.ndarray
    detail: np.ndarray
    reference: tuple[tuple[float, ...], float, float]

    @property
    def best(self) -> int:
        """Index of the best design (the first of equals)."""
        return int(np.argmax(self.criterion))

    def __str__(self) -> str:
        s = self.sweep
        unit = f" {UNITS[s.criterion]}" if UNITS[s.criterion] else ""
        b = self.best

        def named(design: Sequence[float]) -> str:
            return ", ".join(f"{n} = {v:.5g}" for n, v in zip(s.names, design))

        ref_design, ref_value, _ = self.reference
        ratio = self.criterion[b] / ref_value if ref_value > 0 else float("inf")
        return (
            f"{s.title or s.file}: {len(self.criterion):,} designs, criterion {s.criterion}\n"
            f"  best: {named(self.designs[b])}: {self.criterion[b]:.5g}{unit} "
            f"(detail {self.detail[b]:.3g})\n"
            f"  the robot file's design: {named(ref_design)}: {ref_value:.5g}{unit}"
            f" (best / file = {ratio:.3g})"
        )


def run_sweep(
    sweep: Sweep,
    *,
    client: object = None,
    workers: int | None = None,
    progress: Progress | None = None,
) -> SweepResult:
    """Evaluate every design of ``sweep`` (and the robot file's own design), one task each.

    Args:
        sweep: From :func:`load_sweep`.
        client: None (threads), a ``distributed.Client``, a scheduler address or ``"local"``.
        workers: In-process threads (default: one per core).
        progress: Called with (designs done, designs) after each.
    """
    base = payload_of(sweep.robot)
    options = {
        "criterion": sweep.criterion,
        "samples": sweep.samples,
        "voxel": sweep.voxel,
        "seed": sweep.seed,
    }
    if sweep.box is not None:
        options["points"] = box_points(sweep.box, sweep.points)
    designs = sweep.designs + [sweep.reference]
    values = list(
        run_tasks(
            sweep.robot,
            _design_task,
            len(designs),
            lambda k: (base, sweep.names, designs[k], options),
            client=client,
            workers=workers,
            progress=None
            if progress is None
            else (lambda done, total: progress(min(done, total - 1), total - 1)),
        )
    )
    criterion = np.array([v[0] for v in values[:-1]])
    detail = np.array([v[1] for v in values[:-1]])
    reference = cast("tuple[tuple[float, ...], float, float]", (designs[-1], *values[-1]))
    return SweepResult(sweep, np.array(designs[:-1]), criterion, detail, reference)


def write_table(result: SweepResult, path: str | Path) -> Path:
    """Write the designs and their criterion as CSV (``.csv``) or Parquet (``.parquet``, needs pyarrow).

    Raises:
        ProblemFileError: when the file cannot be written, or pyarrow is missing for Parquet.
    """
    path = Path(path)
    names = list(result.sweep.names)
    columns = {n: result.designs[:, k] for k, n in enumerate(names)}
    columns[result.sweep.criterion] = result.criterion
    columns["detail"] = result.detail
    try:
        if path.suffix == ".parquet":
            try:
                import pyarrow as pa  # noqa: PLC0415 - pyarrow on use (tables only)
                import pyarrow.parquet as pq  # noqa: PLC0415 - pyarrow on use (tables only)
            except ImportError:
                raise SweepFileError(
                    "Parquet needs pyarrow (pip install pyarrow); or write .csv", file=str(path)
                ) from None
            pq.write_table(pa.table(columns), path)
        else:
            with path.open("w", newline="") as handle:
                writer = csv.writer(handle)
                writer.writerow(list(columns))
                for row in zip(*columns.values()):
                    writer.writerow([repr(float(v)) for v in row])
    except OSError as exc:
        raise SweepFileError(f"cannot write: {exc.strerror}", file=str(path)) from None
    return path


def plot_sweep(result: SweepResult, path: str | Path) -> Path:
    """A plot of the criterion over the first one or two parameters (the best over the others),
    the best design and the robot file's own marked."""
    from matplotlib.figure import Figure  # noqa: PLC0415 - the object API: no pyplot, no global backend set

    s = result.sweep
    unit = UNITS[s.criterion]
    label = f"{s.criterion} [{unit}]" if unit else s.criterion
    fig = Figure(figsize=(6.4, 4.8))
    ax = fig.subplots()
    try:
        ref = result.reference[0]
        best = result.designs[result.best]
        if len(s.names) == 1:
            ax.plot(result.designs[:, 0], result.criterion, "o-")
            ax.axvline(ref[0], color="grey", ls="--", label="robot file")
            ax.set_xlabel(s.names[0])
            ax.set_ylabel(label)
        else:
            a, b = np.array(s.values[0]), np.array(s.values[1])
            grid = np.full((len(a), len(b)), -np.inf)
            ia = np.searchsorted(a, result.designs[:, 0])
            ib = np.searchsorted(b, result.designs[:, 1])
            np.maximum.at(grid, (ia, ib), result.criterion)
            mesh = ax.pcolormesh(b, a, grid, shading="nearest")
            fig.colorbar(mesh, ax=ax, label=label)
            ax.plot(ref[1], ref[0], "w^", ms=9, label="robot file")
            ax.plot(best[1], best[0], "r*", ms=12, label="best")
            ax.set_xlabel(s.names[1])
            ax.set_ylabel(s.names[0])
        ax.legend(loc="best")
        ax.set_title(s.title or Path(s.file).name, fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise SweepFileError(f"cannot write: {exc.strerror}", file=str(path)) from None
    return Path(path)
