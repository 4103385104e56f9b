"""A URDF (alone, or with a robot YAML that adds what it lacks) resolved to the general chain."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RobotFileError
from ..geometry.spec import resolve_collision
from ..urdf import UrdfChain, UrdfJoint, read_urdf
from .model import MAX_JOINTS, Body, Joint, NamedFrame, RobotDescription
from .resolve import Numbers, actuator_fields, closed_form_name, constraint_rows
from .schema import LimitsOverride, UrdfJointSpec, UrdfRobotSpec


def from_urdf(
    text: str,
    urdf_file: str,
    tool: str | None,
    params: dict[str, float],
    name: str | None,
    spec: UrdfRobotSpec | None,
    yaml_file: str | None,
) -> RobotDescription:
    """The URDF's chain to ``tool`` as a description, with what the robot YAML ``spec`` (read
    from ``yaml_file``; None for a URDF alone) adds: limits, damping, actuators, constraints."""
    chain = read_urdf(text, urdf_file, tool)
    _check_chain(chain, urdf_file)
    file = yaml_file or urdf_file
    num = Numbers(file, params)
    overrides = {} if spec is None else spec.joints
    names = [j.name for j in chain.joints]
    for key in overrides:
        if key not in names:
            raise RobotFileError(
                f"no joint named {key!r} on the chain to {chain.tool!r} (joints: {', '.join(names)})",
                file=file,
                field=f"joints.{key}",
            )
    joints = [_joint(uj, overrides.get(uj.name), num, urdf_file, yaml_file) for uj in chain.joints]
    frames = tuple(NamedFrame(f.name, f.joint, f.placement) for f in chain.frames)
    return RobotDescription(
        name=name or chain.name,
        params=params,
        base=np.eye(4),
        joints=tuple(joints),
        bodies=tuple(Body(b.mass, b.com, b.inertia, b.joint) for b in chain.bodies),
        closed_form=closed_form_name(None if spec is None else spec.closed_form, params, file),
        source=file,
        description="" if spec is None else spec.description,
        convention="urdf",
        tool_placement=chain.tool_placement,
        frames=frames,
        joint_constraints=() if spec is None else constraint_rows(spec.joint_constraints, joints, num, file),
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


def _check_chain(chain: UrdfChain, urdf_file: str) -> None:
    """A chain of 1 to MAX_JOINTS movable joints, else a file error naming ``tool``."""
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


def _joint(
    uj: UrdfJoint, over: UrdfJointSpec | None, num: Numbers, urdf_file: str, yaml_file: str | None
) -> Joint:
    """One URDF joint, its limits and damping as the YAML's ``over`` (or None) gives them."""
    file = yaml_file or urdf_file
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
                f"robot YAML ({w}.limits.{key})",
                file=file,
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
    return Joint(
        name=uj.name,
        type=uj.type,
        placement=uj.placement,
        axis=uj.axis,
        damping=damping,
        continuous=uj.continuous,
        **values,
        **actuator_fields(None if over is None else over.actuator, num, w),
    )
