"""The CasADi model of a robot, built once from its general chain (:mod:`toolkit.chain`).

Functions (each named, with named inputs and outputs, for users' own problems):

========================  =====================  ===========================================
name                      input                  output
========================  =====================  ===========================================
``fk``                    ``q`` (dof)            ``T_world_tool`` (4 × 4)
``position``              ``q``                  ``p_world`` (3) [m]
``jacobian``              ``q``                  ``J`` (3 × dof), ∂p/∂q by differentiation
``jacobian_geometric``    ``q``                  ``J`` (3 × dof), z_k × (p − o_k) / z_k
``jacobian_pose``         ``q``                  ``J`` (6 × dof): tool point velocity, then
                                                 angular velocity, world axes
``gravity``               ``q``                  ``g`` (dof) = ∂V/∂q [N·m or N]
``potential``             ``q``                  ``V`` [J]
``frames``                ``q``                  the drawing frames, 4 × 4(n+1) side by side
``kinematics``            ``q``                  ``p_world``, ``J`` (the hot path's one call)
========================  =====================  ===========================================

``frame(name)`` gives the ``T_world_<name>`` function of any named frame (see
:attr:`SymbolicModel.frame_names`). The *drawing frames* are, for each joint k, its frame
with z along its axis and origin on it (for standard DH: DH frame k−1), then the tool frame.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .chain import Matrix, axis_alignment, matmul, motion, transform_point

if TYPE_CHECKING:
    from .description import RobotDescription
from .errors import InputError

TOOL = "tool"
"""The name of the tool frame, in every robot."""


def _to_sx(matrix: Matrix) -> ca.SX:
    return ca.vertcat(*[ca.horzcat(*row) for row in matrix])


def _floats(T: np.ndarray) -> Matrix:
    return [[float(v) for v in row] for row in T]


@dataclass(frozen=True)
class ChainFrames:
    """The chain evaluated in CasADi at symbolic q.

    Attributes:
        links: World ← link k, k = 0..n.
        joints: World ← the frame of joint k (placed, before its motion), k = 1..n.
        tool: World ← tool.
    """

    links: list[Matrix]
    joints: list[Matrix]
    tool: Matrix


def chain_frames(desc: RobotDescription, q: ca.SX) -> ChainFrames:
    """Every link frame of the chain as nested lists of SX scalars."""
    links = [_floats(desc.base)]
    placed = []
    for i, joint in enumerate(desc.joints):
        F = matmul(links[-1], _floats(joint.placement.matrix))
        placed.append(F)
        value = (ca.cos(q[i]), ca.sin(q[i])) if joint.revolute else q[i]
        links.append(matmul(F, motion(joint.type, [float(a) for a in joint.axis], value)))
    tool = matmul(links[-1], _floats(desc.tool_placement.matrix))
    return ChainFrames(links, placed, tool)


@dataclass(frozen=True)
class SymbolicModel:
    """CasADi ``Function``s of one robot; see the module docstring for the list."""

    fk: ca.Function
    position: ca.Function
    jacobian: ca.Function
    jacobian_geometric: ca.Function
    gravity: ca.Function
    potential: ca.Function
    frames: ca.Function
    kinematics: ca.Function
    q: ca.SX
    jacobian_pose: ca.Function | None = None
    frame_functions: Mapping[str, ca.Function] = field(default_factory=dict)
    com_positions: ca.Function | None = None
    """The bodies' centres of mass in world, 3 × (bodies) [m]."""

    def __getitem__(self, name: str) -> ca.Function:
        return getattr(self, name)

    @property
    def names(self) -> tuple[str, ...]:
        return (
            "fk",
            "position",
            "jacobian",
            "jacobian_geometric",
            "jacobian_pose",
            "gravity",
            "potential",
            "frames",
            "kinematics",
        )

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Every named frame: DH frames ``frame0``..``frameN`` or the URDF's links, and ``tool``."""
        return tuple(self.frame_functions)

    def frame(self, name: str) -> ca.Function:
        """``T_world_<name>(q)`` (4 × 4) of a named frame.

        Raises:
            InputError: for an unknown name, listing the valid ones.
        """
        try:
            return self.frame_functions[name]
        except (KeyError, TypeError):
            raise InputError(
                f"unknown frame {name!r} (frames: {', '.join(self.frame_functions)})", field="frame"
            ) from None


def _function_name(frame: str) -> str:
    return "frame_" + re.sub(r"\W", "_", frame)


def build_symbolic(desc: RobotDescription) -> SymbolicModel:
    """Build every CasADi ``Function`` of the robot from its description."""
    n = desc.dof
    q = ca.SX.sym("q", n)
    chain = chain_frames(desc, q)
    T_tool = _to_sx(chain.tool)
    p = T_tool[:3, 3]
    J = ca.jacobian(p, q)
    linear, angular = [], []
    for i, joint in enumerate(desc.joints):
        F = _to_sx(chain.joints[i])
        z = F[:3, :3] @ ca.DM(np.asarray(joint.axis, dtype=float))
        origin = F[:3, 3]
        if joint.revolute:
            linear.append(ca.cross(z, p - origin))
            angular.append(z)
        else:
            linear.append(z)
            angular.append(ca.SX.zeros(3, 1))
    J_geo = ca.horzcat(*linear)
    J_pose = ca.vertcat(J_geo, ca.horzcat(*angular))
    V = 0
    coms = []
    for body in desc.bodies:
        com = transform_point(chain.links[body.joint], [float(c) for c in body.com])
        coms.append(ca.vertcat(*com))
        V = V + body.mass * desc.gravity * com[2]
    V = V + 0 * q[0]
    com_positions = ca.densify(ca.horzcat(*coms) + 0 * q[0]) if coms else ca.DM.zeros(3, 0)
    g = ca.gradient(V, q)
    drawing = []
    for i, joint in enumerate(desc.joints):
        align = np.eye(4)
        align[:3, :3] = axis_alignment(joint.axis)
        drawing.append(_to_sx(chain.joints[i]) @ ca.DM(align))
    drawing.append(T_tool)
    all_frames = ca.horzcat(*drawing)
    qn = ["q"]
    T_tool, p, J, J_geo, J_pose, g, all_frames = (
        ca.densify(x) for x in (T_tool, p, J, J_geo, J_pose, g, all_frames)
    )
    named: dict[str, ca.Function] = {}
    for frame in desc.frames:
        if frame.name == TOOL:
            continue
        T = ca.densify(_to_sx(matmul(chain.links[frame.joint], _floats(frame.placement.matrix))))
        named[frame.name] = ca.Function(_function_name(frame.name), [q], [T], qn, ["T_world_frame"])
    named[TOOL] = ca.Function(_function_name(TOOL), [q], [T_tool], qn, ["T_world_frame"])
    return SymbolicModel(
        fk=ca.Function("fk", [q], [T_tool], qn, ["T_world_tool"]),
        position=ca.Function("position", [q], [p], qn, ["p_world"]),
        jacobian=ca.Function("jacobian", [q], [J], qn, ["J"]),
        jacobian_geometric=ca.Function("jacobian_geometric", [q], [J_geo], qn, ["J"]),
        gravity=ca.Function("gravity", [q], [g], qn, ["g"]),
        potential=ca.Function("potential", [q], [V], qn, ["V"]),
        frames=ca.Function("frames", [q], [all_frames], qn, ["frames"]),
        kinematics=ca.Function("kinematics", [q], [p, J], qn, ["p_world", "J"]),
        q=q,
        jacobian_pose=ca.Function("jacobian_pose", [q], [J_pose], qn, ["J"]),
        frame_functions=MappingProxyType(named),
        com_positions=ca.Function("com_positions", [q], [com_positions], qn, ["com_world"]),
    )
