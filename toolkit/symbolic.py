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

:func:`build_parametric` builds the same functions of (q, r), r the file's numbers
(:class:`Inputs`): what the solvers compile, so that robots of one *structure* — the same file
with other lengths, masses or joint ranges — share the compiled code, their numbers an input.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from .chain import Matrix, axis_alignment, matmul, motion, transform_point

if TYPE_CHECKING:
    from .description import RobotDescription
from .errors import InputError

TOOL = "tool"
"""The name of the tool frame, in every robot."""


def _to_sx(matrix: Matrix) -> ca.SX:
    return ca.vertcat(*[ca.horzcat(*row) for row in matrix])  # type: ignore[return-value]  # SX in, SX out; casadi's stub says Sparsity


class Constants:
    """The description's numbers as Python floats (folded into the expressions)."""

    def scalar(self, value: float, structural: bool = True) -> float:
        return float(value)

    def vector(self, values: Sequence[float] | np.ndarray, structural: bool = True) -> list:
        return [self.scalar(v, structural) for v in values]

    def matrix(self, T: np.ndarray) -> Matrix:
        return [[float(v) for v in row] for row in T]


class Inputs(Constants):
    """The description's numbers as entries of one input vector ``r``, each a symbol, except, in
    the placements, the exact 0, 1 and −1: they stay constants, the chain's *structure* (what
    its expressions skip or keep; a quarter-turn twist, a zero DH length). Masses and centres
    of mass are always inputs (the file may give a centre of mass that a length moves: the
    Puma's link 3 is at x = a3 − 0.0203 = 0). Two robots whose files differ only in other
    numbers build the same expressions of (q, r)."""

    def __init__(self) -> None:
        self.symbols: list[ca.SX] = []
        self.values: list[float] = []

    def scalar(self, value: float, structural: bool = True):
        value = float(value)
        if structural and value in (0.0, 1.0, -1.0):
            return value
        symbol = ca.SX.sym(f"r{len(self.symbols)}")
        self.symbols.append(symbol)
        self.values.append(value)
        return symbol

    def matrix(self, T: np.ndarray) -> Matrix:
        return [self.vector(row) for row in np.asarray(T)[:3]] + [[0, 0, 0, 1]]

    @property
    def r(self) -> ca.SX:
        return ca.vertcat(*self.symbols) if self.symbols else ca.SX(0, 1)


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


def chain_frames(desc: RobotDescription, q: ca.SX, numbers: Constants | None = None) -> ChainFrames:
    """Every link frame of the chain as nested lists of SX scalars (the description's numbers
    read through ``numbers``: constants by default)."""
    numbers = numbers or Constants()
    links = [numbers.matrix(desc.base)]
    placed = []
    for i, joint in enumerate(desc.joints):
        F = matmul(links[-1], numbers.matrix(joint.placement.matrix))
        placed.append(F)
        value = (ca.cos(q[i]), ca.sin(q[i])) if joint.revolute else q[i]
        links.append(matmul(F, motion(joint.type, [float(a) for a in joint.axis], value)))
    tool = matmul(links[-1], numbers.matrix(desc.tool_placement.matrix))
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


def _expressions(desc: RobotDescription, q: ca.SX, numbers: Constants) -> dict:
    """Every expression of the model, dense, by name (``frames``: the named frames' T_world)."""
    chain = chain_frames(desc, q, numbers)
    T_tool = _to_sx(chain.tool)
    p = T_tool[:3, 3]
    linear, angular, drawing = [], [], []
    for i, joint in enumerate(desc.joints):
        F = _to_sx(chain.joints[i])
        z = F[:3, :3] @ ca.DM(np.asarray(joint.axis, dtype=float))
        linear.append(ca.cross(z, p - F[:3, 3]) if joint.revolute else z)
        angular.append(z if joint.revolute else ca.SX.zeros(3, 1))
        align = np.eye(4)
        align[:3, :3] = axis_alignment(joint.axis)
        drawing.append(F @ ca.DM(align))
    drawing.append(T_tool)
    V: ca.SX | float = 0
    coms: list[ca.SX] = []
    for body in desc.bodies:
        com = transform_point(chain.links[body.joint], numbers.vector(body.com, structural=False))
        coms.append(ca.vertcat(*com))
        V = V + numbers.scalar(body.mass * desc.gravity, structural=False) * com[2]
    V = V + 0 * q[0]
    J_geo = ca.horzcat(*linear)
    named = {
        frame.name: _to_sx(matmul(chain.links[frame.joint], numbers.matrix(frame.placement.matrix)))
        for frame in desc.frames
        if frame.name != TOOL
    }
    named[TOOL] = T_tool
    dense = {
        "T_tool": T_tool,
        "p": p,
        "J": ca.jacobian(p, q),
        "J_geo": J_geo,
        "J_pose": ca.vertcat(J_geo, ca.horzcat(*angular)),
        "g": ca.gradient(V, q),
        "frames": ca.horzcat(*drawing),
        "coms": ca.horzcat(*coms) + 0 * q[0] if coms else ca.DM.zeros(3, 0),
    }
    out: dict[str, Any] = {name: ca.densify(value) for name, value in dense.items()}
    out["V"] = V
    out["named"] = {name: ca.densify(T) for name, T in named.items()}
    return out


_FUNCTIONS = (
    # name, expression, output name
    ("fk", "T_tool", "T_world_tool"),
    ("position", "p", "p_world"),
    ("jacobian", "J", "J"),
    ("jacobian_geometric", "J_geo", "J"),
    ("gravity", "g", "g"),
    ("potential", "V", "V"),
    ("frames", "frames", "frames"),
    ("jacobian_pose", "J_pose", "J"),
    ("com_positions", "coms", "com_world"),
)


def _model(desc: RobotDescription, numbers: Constants) -> SymbolicModel:
    """The model's functions of q (and, for :class:`Inputs`, of the numbers' vector r)."""
    q = ca.SX.sym("q", desc.dof)
    e = _expressions(desc, q, numbers)
    inputs, names = [q], ["q"]
    if isinstance(numbers, Inputs):
        inputs, names = [q, numbers.r], ["q", "r"]

    def function(name: str, outputs: list, output_names: list[str]) -> ca.Function:
        return ca.Function(name, inputs, outputs, names, output_names)

    functions = {name: function(name, [e[key]], [out]) for name, key, out in _FUNCTIONS}
    functions["kinematics"] = function("kinematics", [e["p"], e["J"]], ["p_world", "J"])
    named = {
        frame: function(_function_name(frame), [T], ["T_world_frame"]) for frame, T in e["named"].items()
    }
    return SymbolicModel(q=q, frame_functions=MappingProxyType(named), **functions)


def build_symbolic(desc: RobotDescription) -> SymbolicModel:
    """Build every CasADi ``Function`` of the robot (of q) from its description."""
    return _model(desc, Constants())


@dataclass(frozen=True)
class ParametricModel:
    """The robot's functions of (q, r): r holds the description's numbers (:class:`Inputs`), so
    that robots of the same *structure* (the same file but for its numbers) share them, and
    the solvers' compiled code with them.

    Attributes:
        model: The functions, each with inputs ``q`` and ``r``.
        values: r for this robot.
        structure: A digest of the expressions: equal for two robots exactly when their
            functions of (q, r) are the same.
    """

    model: SymbolicModel
    values: np.ndarray
    structure: str

    def at(self, r: ca.SX | ca.MX | np.ndarray) -> BoundModel:
        """The functions at this r (a symbol or a value), called with q alone."""
        return BoundModel(self.model, r)


class BoundModel:
    """A :class:`ParametricModel`'s functions at a fixed r, with :class:`SymbolicModel`'s
    interface (``fk(q)``, ``frame(name)(q)``, ``frame_names``…)."""

    __slots__ = ("_model", "_r")

    def __init__(self, model: SymbolicModel, r: ca.SX | ca.MX | np.ndarray) -> None:
        self._model, self._r = model, r

    def __getattr__(self, name: str):
        if name.startswith("_") or name not in (*self._model.names, "com_positions"):
            raise AttributeError(name)
        f = getattr(self._model, name)
        return lambda q: f(q, self._r)

    @property
    def frame_names(self) -> tuple[str, ...]:
        return self._model.frame_names

    def frame(self, name: str):
        f = self._model.frame(name)
        return lambda q: f(q, self._r)


def build_parametric(desc: RobotDescription) -> ParametricModel:
    """The robot's :class:`ParametricModel`."""
    numbers = Inputs()
    model = _model(desc, numbers)
    q, r = model.q, numbers.r
    functions = [getattr(model, name) for name in model.names] + list(model.frame_functions.values())
    outputs = [out for f in functions for out in f.call([q, r])]
    names = [f"{f.name()}:{f.name_out(k)}" for f in functions for k in range(f.n_out())]
    everything = ca.Function("structure", [q, r], outputs, ["q", "r"], names)
    structure = hashlib.sha256(everything.serialize().encode()).hexdigest()
    return ParametricModel(model, np.asarray(numbers.values, dtype=float), structure)
