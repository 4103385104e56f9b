"""The CasADi model of a robot, built once from its DH description.

Functions (each named, with named inputs and outputs, for users' own problems):

========================  =====================  ===========================================
name                      input                  output
========================  =====================  ===========================================
``fk``                    ``q`` (dof)            ``T_world_tool`` (4 × 4)
``position``              ``q``                  ``p_world`` (3) [m]
``jacobian``              ``q``                  ``J`` (3 × dof), ∂p/∂q by differentiation
``jacobian_geometric``    ``q``                  ``J`` (3 × dof), z_{i−1} × O_{i−1}O_n / z_{i−1}
``gravity``               ``q``                  ``g`` (dof) = ∂V/∂q [N·m or N]
``potential``             ``q``                  ``V`` [J]
``frames``                ``q``                  every DH frame 0..n, 4 × 4(n+1) side by side
``kinematics``            ``q``                  ``p_world``, ``J`` (the hot path's one call)
========================  =====================  ===========================================
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import dh
from .description import RobotDescription


def _to_sx(matrix: dh.Matrix) -> ca.SX:
    return ca.vertcat(*[ca.horzcat(*row) for row in matrix])


def dh_rows_casadi(desc: RobotDescription, q: ca.SX) -> list[dh.Matrix]:
    """The DH transforms ``T(i-1, i)(q)`` as nested lists of SX scalars."""
    rows = []
    for i, joint in enumerate(desc.joints):
        theta = joint.theta + q[i] if joint.revolute else joint.theta
        d = joint.d + q[i] if not joint.revolute else joint.d
        if joint.revolute:
            cos_t, sin_t = ca.cos(theta), ca.sin(theta)
        else:
            cos_t, sin_t = (c + 0 * q[i] for c in dh.cos_sin(theta))
        rows.append(dh.dh_transform(cos_t, sin_t, d + 0 * q[i], joint.a, *dh.cos_sin(joint.alpha)))
    return rows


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

    def __getitem__(self, name: str) -> ca.Function:
        return getattr(self, name)

    @property
    def names(self) -> tuple[str, ...]:
        return (
            "fk",
            "position",
            "jacobian",
            "jacobian_geometric",
            "gravity",
            "potential",
            "frames",
            "kinematics",
        )


def extreme_eigenvalues_sym3(M):
    """(smallest, largest) eigenvalues of a symmetric 3 × 3 CasADi matrix, in closed form
    (the trigonometric method; no iterations, so it compiles into straight-line code)."""
    p1 = M[0, 1] ** 2 + M[0, 2] ** 2 + M[1, 2] ** 2
    q = (M[0, 0] + M[1, 1] + M[2, 2]) / 3
    p2 = (M[0, 0] - q) ** 2 + (M[1, 1] - q) ** 2 + (M[2, 2] - q) ** 2 + 2 * p1
    p = ca.sqrt(p2 / 6)
    safe_p = ca.if_else(p > 1e-300, p, 1.0)
    B = (M - q * ca.DM.eye(3)) / safe_p
    r = ca.fmin(ca.fmax(ca.det(B) / 2, -1.0), 1.0)
    phi = ca.acos(r) / 3
    smallest = ca.if_else(p > 1e-300, q + 2 * safe_p * ca.cos(phi + 2 * np.pi / 3), q)
    largest = ca.if_else(p > 1e-300, q + 2 * safe_p * ca.cos(phi), q)
    return smallest, largest


def build_symbolic(desc: RobotDescription) -> SymbolicModel:
    """Build every CasADi ``Function`` of the robot from its description."""
    n = desc.dof
    q = ca.SX.sym("q", n)
    base = [[float(v) for v in row] for row in desc.base]
    frames = dh.chain(base, dh_rows_casadi(desc, q))
    T_tool = _to_sx(frames[-1])
    p = T_tool[:3, 3]
    J = ca.jacobian(p, q)
    columns = []
    for i, joint in enumerate(desc.joints):
        F = _to_sx(frames[i])
        z, origin = F[:3, 2], F[:3, 3]
        columns.append(ca.cross(z, p - origin) if joint.revolute else z)
    J_geo = ca.horzcat(*columns)
    V = 0
    for i, body in enumerate(desc.bodies):
        com = dh.transform_point(frames[i + 1], [float(c) for c in body.com])
        V = V + body.mass * desc.gravity * com[2]
    V = V + 0 * q[0]
    g = ca.gradient(V, q)
    all_frames = ca.horzcat(*[_to_sx(f) for f in frames])
    qn = ["q"]
    T_tool, p, J, J_geo, g, all_frames = (ca.densify(x) for x in (T_tool, p, J, J_geo, g, all_frames))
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
    )
