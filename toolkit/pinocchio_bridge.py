"""Pinocchio model and URDF export from the same robot description.

Pinocchio puts each joint's motion at the joint frame, after its placement in the parent
joint's frame: that is the general chain of :mod:`toolkit.chain` as it is (for the first
joint, the placement follows the ``base`` transform). A joint along ±x, ±y or ±z is an
``RX``/``RY``/``RZ`` (``PX``/…) joint, any other axis an unaligned one. Each named frame
(DH frames ``frame0``..``frameN``, or the URDF's links) and ``tool`` is an operational frame.

A robot read from a URDF gets its Pinocchio model from Pinocchio's own URDF parser (the
independent check of ours): the joints off the chain are locked at zero with
``buildReducedModel``, continuous joints on the chain are given to it as revolute ones (one
coordinate each), and the limits, damping and gravity are the robot file's. What our reader
takes as a default and Pinocchio's (urdfdom) requires is written in first: the robot's name, a
missing ``<inertia>`` or inertia entry (0), a joint's missing ``<limit>`` effort and velocity
(the robot file's on the chain, 0 off it).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from .chain import is_basis_axis
from .description import Joint, RobotDescription

TOOL = "tool"


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.array(T[:3, :3]), np.array(T[:3, 3]))


def _joint_model(joint: Joint) -> pin.JointModel:
    k = is_basis_axis(joint.axis)
    if joint.revolute:
        if k is not None:
            return (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)[k]()
        return pin.JointModelRevoluteUnaligned(np.asarray(joint.axis, dtype=float))
    if k is not None:
        return (pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ)[k]()
    return pin.JointModelPrismaticUnaligned(np.asarray(joint.axis, dtype=float))


def _set_limits(model: pin.Model, desc: RobotDescription) -> None:
    model.gravity.linear = np.array([0.0, 0.0, -desc.gravity])
    model.lowerPositionLimit = np.array([j.lower for j in desc.joints])
    model.upperPositionLimit = np.array([j.upper for j in desc.joints])
    model.velocityLimit = np.array([j.velocity for j in desc.joints])
    model.effortLimit = np.array([j.effort for j in desc.joints])
    model.damping = np.array([j.damping for j in desc.joints])


def build_pinocchio(desc: RobotDescription) -> pin.Model:
    """A Pinocchio model of the robot, with its named frames, ``tool`` frame and limits."""
    if desc.urdf_text is not None:
        return _from_urdf(desc)
    model = pin.Model()
    model.name = desc.name
    for k, joint in enumerate(desc.joints, start=1):
        placement = joint.placement.matrix if k > 1 else desc.base @ joint.placement.matrix
        model.addJoint(k - 1, _joint_model(joint), _se3(placement), joint.name)
    for body in desc.bodies:
        inertia = pin.Inertia(body.mass, np.array(body.com), np.array(body.inertia))
        if body.joint == 0:
            continue  # carried by the world: no effect on the joints
        model.appendBodyToJoint(body.joint, inertia, pin.SE3.Identity())
    for frame in desc.frames:
        placement = frame.placement.matrix if frame.joint else desc.base @ frame.placement.matrix
        model.addFrame(pin.Frame(frame.name, frame.joint, _se3(placement), pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame(TOOL, desc.dof, _se3(desc.tool_placement.matrix), pin.FrameType.OP_FRAME))
    _set_limits(model, desc)
    return model


_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _fill_defaults(root: ET.Element, desc: RobotDescription) -> None:
    """Write in the values our URDF reader defaults and urdfdom refuses to do without."""
    if not root.get("name"):
        root.set("name", desc.name)
    for inertial in root.iter("inertial"):
        inertia = inertial.find("inertia")
        inertia = ET.SubElement(inertial, "inertia") if inertia is None else inertia
        for key in _INERTIA_KEYS:
            if inertia.get(key) is None:
                inertia.set(key, "0")
    chain = {j.name: j for j in desc.joints}
    for element in root.findall("joint"):
        if element.get("type") in ("revolute", "prismatic"):
            limit = element.find("limit")
            limit = ET.SubElement(element, "limit") if limit is None else limit
            joint = chain.get(element.get("name", ""))
            for key in ("effort", "velocity"):
                if limit.get(key) is None:
                    limit.set(key, repr(getattr(joint, key)) if joint is not None else "0")


def _from_urdf(desc: RobotDescription) -> pin.Model:
    assert desc.urdf_text is not None  # called for a description read from a URDF
    root = ET.fromstring(desc.urdf_text)
    _fill_defaults(root, desc)
    chain = {j.name: j for j in desc.joints}
    for element in root.findall("joint"):
        joint = chain.get(element.get("name", ""))
        if joint is not None and element.get("type") == "continuous":
            element.set("type", "revolute")
            limit = element.find("limit")
            if limit is None:
                limit = ET.SubElement(element, "limit")
            limit.set("lower", repr(joint.lower))
            limit.set("upper", repr(joint.upper))
            limit.set("effort", repr(joint.effort))
            limit.set("velocity", repr(joint.velocity))
    full = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    lock = [jid for jid in range(1, full.njoints) if full.names[jid] not in chain]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    model.name = desc.name
    tool_id = model.getFrameId(desc.tool_link, pin.FrameType.BODY)
    if not model.existFrame(TOOL):
        tool = model.frames[tool_id]
        model.addFrame(pin.Frame(TOOL, tool.parentJoint, tool.placement, pin.FrameType.OP_FRAME))
    _set_limits(model, desc)
    return model


def _origin(T: np.ndarray) -> str:
    xyz = " ".join(f"{v:.17g}" for v in T[:3, 3])
    rpy = " ".join(f"{v:.17g}" for v in pin.rpy.matrixToRpy(np.array(T[:3, :3])))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _unique(name: str, taken: set[str]) -> str:
    out, k = name, 1
    while out in taken:
        out, k = f"{name}_{k}", k + 1
    taken.add(out)
    return out


def _inertial(mass: float, com: np.ndarray, inertia: np.ndarray) -> str:
    I = inertia  # noqa: E741
    return (
        f'<inertial><origin xyz="{" ".join(f"{v:.17g}" for v in com)}" rpy="0 0 0"/>'
        f'<mass value="{mass:.17g}"/>'
        f'<inertia ixx="{I[0, 0]:.17g}" ixy="{I[0, 1]:.17g}" ixz="{I[0, 2]:.17g}" '
        f'iyy="{I[1, 1]:.17g}" iyz="{I[1, 2]:.17g}" izz="{I[2, 2]:.17g}"/></inertial>'
    )


def to_urdf(desc: RobotDescription) -> str:
    """URDF text of the robot: root ``world``, one link per chain link, the named frames as
    fixed child links, and ``tool``.

    Chain link k is named after a named frame that coincides with it (``frame0``, a URDF's
    links), else ``link{k}``; loading the text back with ``tool="tool"`` gives the same chain,
    every named frame included. Names are kept unique across links and joints.
    """
    n = desc.dof
    frame_names = {f.name for f in desc.frames}
    root_is_link0 = bool(np.array_equal(desc.base, np.eye(4))) and any(
        f.name == "world" and f.joint == 0 and f.placement.is_identity for f in desc.frames
    )  # a URDF whose root link is called world
    taken: set[str] = {"world", TOOL} | {j.name for j in desc.joints}
    link_names = _link_names(desc, root_is_link0, taken, frame_names)
    masses: dict[int, list] = {k: [] for k in range(n + 1)}
    for body in desc.bodies:
        masses[body.joint].append(body)
    out = ['<?xml version="1.0"?>', f'<robot name="{_escape(desc.name)}">']
    if not root_is_link0:
        base_joint = _unique("base", taken | frame_names)
        taken.add(base_joint)
        out.append('  <link name="world"/>')
        out.append(
            f'  <joint name="{_escape(base_joint)}" type="fixed"><parent link="world"/>'
            f'<child link="{_escape(link_names[0])}"/>{_origin(desc.base)}</joint>'
        )
    for k, name in enumerate(link_names):
        out.append(f'  <link name="{_escape(name)}">{_lumped(masses[k])}</link>')
        if k == 0:
            continue
        out.append(_joint_element(desc.joints[k - 1], link_names[k - 1], name))
    for frame in desc.frames:
        if frame.name in link_names or frame.name == TOOL:
            continue
        name = _unique(frame.name, taken)
        joint_name = _unique(name + "_joint", taken | frame_names)
        taken.add(joint_name)
        out.append(f'  <link name="{_escape(name)}"/>')
        out.append(
            f'  <joint name="{_escape(joint_name)}" type="fixed">'
            f'<parent link="{_escape(link_names[frame.joint])}"/><child link="{_escape(name)}"/>'
            f"{_origin(frame.placement.matrix)}</joint>"
        )
    tool_joint = _unique("tool_joint", taken | frame_names)
    out.append(f'  <link name="{TOOL}"/>')
    out.append(
        f'  <joint name="{_escape(tool_joint)}" type="fixed"><parent link="{_escape(link_names[n])}"/>'
        f'<child link="{TOOL}"/>{_origin(desc.tool_placement.matrix)}</joint>'
    )
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _link_names(
    desc: RobotDescription, root_is_link0: bool, taken: set[str], frame_names: set[str]
) -> list[str]:
    """The URDF names of chain links 0..n (added to ``taken``): a named frame that coincides
    with the link, else ``link{k}`` (``frame0`` for link 0, ``world`` for a root called so)."""
    names: list[str] = []
    for k in range(desc.dof + 1):
        if k == 0 and root_is_link0:
            names.append("world")
            continue
        same = [
            f.name for f in desc.frames if f.joint == k and f.placement.is_identity and f.name not in taken
        ]
        name = same[0] if same else _unique(f"link{k}" if k else "frame0", taken | frame_names)
        taken.add(name)
        names.append(name)
    return names


def _joint_element(joint: Joint, parent: str, child: str) -> str:
    """The ``<joint>`` element of a chain joint between links ``parent`` and ``child``."""
    kind = "revolute" if joint.revolute else "prismatic"
    axis = " ".join(f"{v:.17g}" for v in joint.axis)
    return (
        f'  <joint name="{_escape(joint.name)}" type="{kind}">'
        f'<parent link="{_escape(parent)}"/>'
        f'<child link="{_escape(child)}"/>{_origin(joint.placement.matrix)}<axis xyz="{axis}"/>'
        f'<limit lower="{joint.lower:.17g}" upper="{joint.upper:.17g}" '
        f'effort="{joint.effort:.17g}" velocity="{joint.velocity:.17g}"/>'
        f'<dynamics damping="{joint.damping:.17g}"/></joint>'
    )


def _lumped(bodies: list) -> str:
    """One inertial element for the bodies on one link (masses, centre of mass, parallel axes)."""
    if not bodies:
        return ""
    total = pin.Inertia.Zero()
    for b in bodies:
        total += pin.Inertia(b.mass, np.array(b.com), np.array(b.inertia))
    return _inertial(total.mass, np.array(total.lever), np.array(total.inertia))


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace(">", "&gt;")
