"""A DH file (standard or modified) resolved to the general chain."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..chain import Placement, Step, float_algebra
from ..dh import row_steps
from ..errors import RobotFileError
from ..geometry.spec import resolve_collision
from .model import MAX_JOINTS, Body, Joint, NamedFrame, RobotDescription
from .resolve import (
    Numbers,
    actuator_fields,
    closed_form_name,
    constraint_rows,
    resolve_transform,
    unique_names,
)
from .schema import RobotSpec


def resolve_dh(spec: RobotSpec, file: str, params: dict[str, float]) -> RobotDescription:
    """The DH file's description: its joints and DH frames placed, its bodies in link frames."""
    num = Numbers(file, params)
    algebra = float_algebra(params)
    base = resolve_transform(spec.base, file, num, "base")
    if spec.tool is not None:
        resolve_transform(spec.tool, file, num, "tool")
    if not spec.joints:
        raise RobotFileError("a robot needs at least one joint", file=file, field="joints")
    if len(spec.joints) > MAX_JOINTS:
        raise RobotFileError(f"{len(spec.joints):,} joints; at most {MAX_JOINTS}", file=file, field="joints")
    rows, joints = _joints(spec, num, file)
    placements, frames, tool_steps = _frames(spec, rows, algebra)
    resolved = tuple(Joint(placement=placements[i], **joints[i]) for i in range(len(joints)))
    return RobotDescription(
        name=spec.name,
        params=params,
        base=base,
        joints=resolved,
        bodies=_bodies(spec, frames, num, file),
        closed_form=closed_form_name(spec.closed_form, params, file),
        source=file,
        description=spec.description,
        convention=spec.convention,
        base_placement=Placement.of((("M", tuple(tuple(r) for r in spec.base)),), algebra),
        tool_placement=Placement.of(tool_steps, algebra),
        frames=frames,
        joint_constraints=constraint_rows(spec.joint_constraints, resolved, num, file),
        collision=resolve_collision(
            spec.collision, [f.name for f in frames] + ["tool"], params, file, Path(file).parent
        ),
    )


def _joints(spec: RobotSpec, num: Numbers, file: str) -> tuple[list[tuple[Step, ...]], list[dict[str, Any]]]:
    """Each joint's DH row (as chain steps) and its :class:`Joint` keywords but the placement."""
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
        rows.append(row_steps(spec.convention, j.theta, j.d, j.a, j.alpha))
        joints.append(
            dict(
                name=j.name,
                type=j.type,
                lower=lower,
                upper=upper,
                velocity=num(j.limits.velocity, f"{w}.limits.velocity", positive=True),
                effort=num(j.limits.effort, f"{w}.limits.effort", positive=True),
                damping=num(j.damping, f"{w}.damping", nonneg=True),
                **actuator_fields(j.actuator, num, w),
                **row,
                expressions={"theta": j.theta, "d": j.d, "a": j.a, "alpha": j.alpha},
            )
        )
    unique_names([j["name"] for j in joints], file)
    return rows, joints


def _frames(
    spec: RobotSpec, rows: list[tuple[Step, ...]], algebra: Any
) -> tuple[list[Placement], tuple[NamedFrame, ...], tuple[Step, ...]]:
    """The placements before each z-axis joint, the DH frames (frame k on link k) and the
    tool's steps in the last link, by the file's convention (standard or modified DH)."""
    n = len(rows)
    if spec.convention == "dh":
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
    frames = tuple(NamedFrame(f"frame{k}", k, Placement.of(dh_frames[k], algebra)) for k in range(n + 1))
    return placements, frames, tool_steps


def _bodies(spec: RobotSpec, frames: tuple[NamedFrame, ...], num: Numbers, file: str) -> tuple[Body, ...]:
    """One body per joint, its centre of mass and inertia moved from DH frame i+1 into link i+1."""
    n = len(frames) - 1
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
    return tuple(bodies)
