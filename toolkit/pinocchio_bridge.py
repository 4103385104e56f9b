"""Pinocchio model and URDF export from the same robot description.

Pinocchio puts each joint's motion at the joint frame. For a standard-DH row,
``Rz(θ0 + q) Tz(d) Tx(a) Rx(α) = Rz(q) · [Rz(θ0) Tz(d) Tx(a) Rx(α)]`` (and
``Tz(d0 + q) = Tz(q) Tz(d0)`` commutes with ``Rz(θ)``), so joint i is a
``RZ`` or ``PZ`` joint placed at DH frame i−1, and the row's constant part
``S_i`` is the placement of DH frame i in joint i. The ``tool`` frame is DH
frame n; frames ``frame1``..``frameN`` are the DH frames.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .description import RobotDescription
from .dh import cos_sin


def constant_part(joint) -> np.ndarray:
    """``S = Rz(θ0) Tz(d0) Tx(a) Rx(α)``: DH frame i in the frame of joint i (q = 0)."""
    ct, st = cos_sin(joint.theta)
    cal, sal = cos_sin(joint.alpha)
    return np.array(
        [
            [ct, -st * cal, st * sal, joint.a * ct],
            [st, ct * cal, -ct * sal, joint.a * st],
            [0.0, sal, cal, joint.d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.array(T[:3, :3]), np.array(T[:3, 3]))


def _body_inertia(body, S: np.ndarray) -> pin.Inertia:
    R = S[:3, :3]
    lever = S[:3, :3] @ body.com + S[:3, 3]
    I_com = R @ np.diag(body.inertia) @ R.T
    return pin.Inertia(body.mass, lever, I_com)


def build_pinocchio(desc: RobotDescription) -> pin.Model:
    """A Pinocchio model of the robot, with its ``tool`` frame and limits."""
    model = pin.Model()
    model.name = desc.name
    model.gravity.linear = np.array([0.0, 0.0, -desc.gravity])
    parent = 0
    placement = desc.base
    for joint, body in zip(desc.joints, desc.bodies):
        jmodel = pin.JointModelRZ() if joint.revolute else pin.JointModelPZ()
        parent = model.addJoint(parent, jmodel, _se3(placement), joint.name)
        S = constant_part(joint)
        model.appendBodyToJoint(parent, _body_inertia(body, S), pin.SE3.Identity())
        model.addFrame(pin.Frame(f"frame{parent}", parent, _se3(S), pin.FrameType.OP_FRAME))
        placement = S
    model.addFrame(pin.Frame("tool", parent, _se3(placement), pin.FrameType.OP_FRAME))
    model.lowerPositionLimit = np.array([j.lower for j in desc.joints])
    model.upperPositionLimit = np.array([j.upper for j in desc.joints])
    model.velocityLimit = np.array([j.velocity for j in desc.joints])
    model.effortLimit = np.array([j.effort for j in desc.joints])
    model.damping = np.array([j.damping for j in desc.joints])
    return model


def _origin(T: np.ndarray) -> str:
    xyz = " ".join(f"{v:.17g}" for v in T[:3, 3])
    rpy = " ".join(f"{v:.17g}" for v in pin.rpy.matrixToRpy(T[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def to_urdf(desc: RobotDescription) -> str:
    """URDF text of the robot: links ``world``, ``frame0``, ``link1``..``linkN``, ``tool``."""
    out = [
        '<?xml version="1.0"?>',
        f'<robot name="{desc.name}">',
        '  <link name="world"/>',
        '  <link name="frame0"/>',
        '  <joint name="base" type="fixed"><parent link="world"/><child link="frame0"/>'
        f"{_origin(desc.base)}</joint>",
    ]
    parent_link, placement = "frame0", np.eye(4)
    for i, (joint, body) in enumerate(zip(desc.joints, desc.bodies), start=1):
        S = constant_part(joint)
        inertia = _body_inertia(body, S)
        I_c = inertia.inertia
        out.append(
            f'  <link name="link{i}"><inertial>'
            f'<origin xyz="{" ".join(f"{v:.17g}" for v in inertia.lever)}" rpy="0 0 0"/>'
            f'<mass value="{body.mass:.17g}"/>'
            f'<inertia ixx="{I_c[0, 0]:.17g}" ixy="{I_c[0, 1]:.17g}" ixz="{I_c[0, 2]:.17g}" '
            f'iyy="{I_c[1, 1]:.17g}" iyz="{I_c[1, 2]:.17g}" izz="{I_c[2, 2]:.17g}"/></inertial></link>'
        )
        kind = "revolute" if joint.revolute else "prismatic"
        out.append(
            f'  <joint name="{joint.name}" type="{kind}"><parent link="{parent_link}"/>'
            f'<child link="link{i}"/>{_origin(placement)}<axis xyz="0 0 1"/>'
            f'<limit lower="{joint.lower:.17g}" upper="{joint.upper:.17g}" '
            f'effort="{joint.effort:.17g}" velocity="{joint.velocity:.17g}"/>'
            f'<dynamics damping="{joint.damping:.17g}"/></joint>'
        )
        parent_link, placement = f"link{i}", S
    out.append('  <link name="tool"/>')
    out.append(
        f'  <joint name="tool_joint" type="fixed"><parent link="{parent_link}"/>'
        f'<child link="tool"/>{_origin(placement)}</joint>'
    )
    out.append("</robot>")
    return "\n".join(out) + "\n"
