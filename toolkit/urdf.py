"""Reading a URDF file as a serial chain from its root link to a tool link.

The chain is the path of joints from the URDF's root link to the ``tool`` link.
Revolute, continuous and prismatic joints on it keep their origins and axes; fixed joints
are folded into the next placement. Joints off the path (other branches, joints beyond the
tool) are held at zero: the links they carry are rigid parts of the chain link they hang
from, their masses included (as Pinocchio's ``buildReducedModel`` does) and their frames
named. Every link is a named frame. Continuous joints get the range [−π, π] unless a
robot YAML says otherwise.

Errors name the file and the element: ``omni.urdf: joint[elbow].origin.rpy: ...``. Numbers
are held to ±MAX_MAGNITUDE as in a robot YAML, names to printable characters, inertias to
positive semi-definite matrices, and elements to MAX_XML_DEPTH levels of nesting; the tree is
walked without recursion (a chain of thousands of links is read, or refused by the robot's
joint bound, never a RecursionError).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from .chain import IDENTITY_PLACEMENT, Placement, Step, float_algebra
from .errors import RobotFileError
from .validation import MAX_MAGNITUDE, name_problem

MOVABLE = ("revolute", "continuous", "prismatic")
KNOWN_TYPES = (*MOVABLE, "fixed", "floating", "planar")
MAX_XML_DEPTH = 64
"""Deepest nesting of elements accepted (a URDF needs five: robot, link, visual, geometry, mesh)."""
INERTIA_TOL = 1e-9
"""Relative round-off allowed below zero in an inertia's principal moments."""


@dataclass(frozen=True)
class UrdfJoint:
    """A movable joint of the chain, as the URDF gives it.

    ``effort`` and ``velocity`` are None where the URDF gives none (or a value ≤ 0): a robot
    YAML must then give them.
    """

    name: str
    type: str  # revolute | prismatic (continuous joints are revolute here)
    continuous: bool
    placement: Placement
    axis: np.ndarray
    lower: float
    upper: float
    effort: float | None
    velocity: float | None
    damping: float


@dataclass(frozen=True)
class UrdfBody:
    """A link's inertia, on chain link ``joint`` (0 = the root's link), in that link's frame."""

    link: str
    joint: int
    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class UrdfFrame:
    """A link's frame: rigid on chain link ``joint`` at ``placement``."""

    name: str
    joint: int
    placement: Placement


@dataclass(frozen=True)
class UrdfChain:
    """The serial chain of a URDF from its root to ``tool``."""

    name: str
    root: str
    tool: str
    joints: tuple[UrdfJoint, ...]
    bodies: tuple[UrdfBody, ...]
    frames: tuple[UrdfFrame, ...]
    tool_placement: Placement
    locked: tuple[str, ...] = field(default=())
    """Movable joints off the chain, held at zero."""


class _Reader:
    def __init__(self, file: str) -> None:
        self.file = file

    def error(self, message: str, where: str | None = None, value: object = None) -> RobotFileError:
        return RobotFileError(message, file=self.file, field=where, value=value)

    def numbers(
        self,
        element: ET.Element | None,
        attr: str,
        count: int,
        where: str,
        default: tuple[float, ...] | None = None,
    ):
        if element is None or element.get(attr) is None:
            if default is None:
                raise self.error(f"missing attribute {attr!r}", where)
            return list(default)
        text = element.get(attr, "")
        parts = text.split()
        if not all(_NUMBER.fullmatch(p) for p in parts):  # Python's float() also takes "٣" and "1_0"
            raise self.error(f"expected {count} numbers, got {text!r}", f"{where}.{attr}", text)
        values = [float(p) for p in parts]
        if len(values) != count:
            raise self.error(f"expected {count} numbers, got {text!r}", f"{where}.{attr}", text)
        if not all(math.isfinite(v) for v in values):
            raise self.error(f"must be finite, got {text!r}", f"{where}.{attr}", text)
        if any(abs(v) > MAX_MAGNITUDE for v in values):
            raise self.error(
                f"must be within ±{MAX_MAGNITUDE:g} (SI units), got {text!r}", f"{where}.{attr}", text
            )
        return values

    def name(self, element: ET.Element, where: str) -> str:
        """The element's ``name`` attribute: present, non-empty and printable."""
        name = element.get("name")
        if name is None:
            raise self.error("missing attribute 'name'", where)
        problem = name_problem(name)
        if problem is not None:
            raise self.error(problem, f"{where}.name", name)
        return name

    def number(self, element: ET.Element | None, attr: str, where: str, default: float | None = None):
        if element is None or element.get(attr) is None:
            return default
        return self.numbers(element, attr, 1, where)[0]


_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:inf|nan)", re.ASCII | re.IGNORECASE)
"""A number as URDF parsers read it (ASCII digits; inf and nan are read, then refused as not finite)."""


def _check_mimics(reader: _Reader, root: ET.Element) -> None:
    """Every ``<mimic>`` (off the chain too: Pinocchio's parser reads them all) with finite,
    bounded ``multiplier`` and ``offset``."""
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            where = f"joint {joint.get('name', '?')!r}.mimic"
            reader.number(mimic, "multiplier", where)
            reader.number(mimic, "offset", where)


def _listed(names: list[str], most: int = 12) -> str:
    """Names for a one-line message: the first ``most`` of them, and how many in all."""
    shown = ", ".join(names[:most])
    return shown if len(names) <= most else f"{shown}, ... ({len(names):,} in all)"


def _parse(reader: _Reader, text: str) -> ET.Element:
    """The XML's root element, refused past MAX_XML_DEPTH levels while it is read (a deep tree
    is never built: the standard library's writer and Pinocchio's reader recurse on it)."""
    parser: ET.XMLPullParser[ET.Element] = ET.XMLPullParser(events=("start", "end"))
    depth = 0
    root: ET.Element | None = None
    try:
        for start in range(0, len(text), 1 << 16):
            parser.feed(text[start : start + (1 << 16)])
            for event, element in parser.read_events():  # type: ignore[misc]  # start/end events: (str, Element)
                root = cast(ET.Element, element) if root is None else root
                depth += 1 if event == "start" else -1
                if depth > MAX_XML_DEPTH:
                    raise reader.error(f"elements nested deeper than {MAX_XML_DEPTH} levels")
        parser.close()  # raises for a document without an element
        assert root is not None
        return root
    except ET.ParseError as exc:
        line = getattr(exc, "position", (None,))[0]
        raise reader.error(f"not valid XML: {exc}", f"line {line}" if line else None) from None


def _origin_steps(reader: _Reader, element: ET.Element, where: str) -> tuple[Step, ...]:
    origin = element.find("origin")
    xyz = reader.numbers(origin, "xyz", 3, f"{where}.origin", default=(0.0, 0.0, 0.0))
    rpy = reader.numbers(origin, "rpy", 3, f"{where}.origin", default=(0.0, 0.0, 0.0))
    steps: list[Step] = []
    if any(xyz):
        steps.append(("T", tuple(xyz)))
    for kind, angle in (("Rz", rpy[2]), ("Ry", rpy[1]), ("Rx", rpy[0])):  # R = Rz(y) Ry(p) Rx(r)
        if angle:
            steps.append((kind, angle))
    return tuple(steps)


def read_urdf(text: str, file: str, tool: str | None = None) -> UrdfChain:
    """Parse URDF ``text`` (from ``file``, named in errors) into the chain from its root to ``tool``.

    Args:
        text: The URDF's XML.
        file: Its path, for error messages.
        tool: The link that ends the chain; by default the URDF's only leaf link.

    Raises:
        RobotFileError: naming the file and the element of the first problem found.
    """
    reader = _Reader(file)
    root = _parse(reader, text)
    _check_mimics(reader, root)
    if root.tag != "robot":
        raise reader.error(f"the root element must be <robot>, got <{root.tag}>")
    if root.get("name") is not None:
        reader.name(root, "robot")
    links: dict[str, ET.Element] = {}
    for i, link_element in enumerate(root.findall("link")):
        name = reader.name(link_element, f"link[{i}]")
        if name in links:
            raise reader.error(f"duplicate link name {name!r}", f"link[{name}]")
        links[name] = link_element
    if not links:
        raise reader.error("no <link> elements", "robot")
    joints: dict[str, ET.Element] = {}
    parent_of: dict[str, str] = {}  # child link -> joint name
    children: dict[str, list[str]] = {name: [] for name in links}
    for i, joint in enumerate(root.findall("joint")):
        name = reader.name(joint, f"joint[{i}]")
        where = f"joint[{name}]"
        if name in joints:
            raise reader.error(f"duplicate joint name {name!r}", where)
        kind = joint.get("type")
        if kind not in KNOWN_TYPES:
            raise reader.error(
                f"unknown joint type {kind!r} (known: {', '.join(KNOWN_TYPES)})", f"{where}.type"
            )
        ends = []
        for tag in ("parent", "child"):
            element = joint.find(tag)
            link = None if element is None else element.get("link")
            if link is None:
                raise reader.error(f"missing <{tag} link=...>", f"{where}.{tag}")
            if link not in links:
                raise reader.error(f"no link named {link!r}", f"{where}.{tag}", link)
            ends.append(link)
        parent, child = ends
        if child in parent_of:
            raise reader.error(f"link {child!r} already has the parent joint {parent_of[child]!r}", where)
        joints[name] = joint
        parent_of[child] = name
        children[parent].append(name)
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise reader.error(f"expected one root link, found {len(roots)} ({_listed(roots) or 'a loop'})")
    root_link = roots[0]
    leaves = [name for name in links if not children[name]]
    if tool is None:
        if len(leaves) != 1:
            raise reader.error(f"give tool=: the URDF has several leaf links ({_listed(leaves)})", "tool")
        tool = leaves[0]
    if tool not in links:
        raise reader.error(f"no link named {tool!r} (links: {_listed(list(links))})", "tool", tool)
    path: list[str] = []
    link = tool
    while link != root_link:
        path.append(parent_of[link])
        link = _end_link(joints[parent_of[link]], "parent")
        if len(path) > len(joints):
            raise reader.error("the joints form a loop", "joint")
    path.reverse()
    chain_joints, bodies, frames, locked, index_of_link = _walk(
        reader, root_link, links, joints, children, set(path)
    )
    return UrdfChain(
        name=root.get("name") or "urdf",
        root=root_link,
        tool=tool,
        joints=tuple(chain_joints),
        bodies=tuple(bodies),
        frames=tuple(frames),
        tool_placement=index_of_link[tool][1],
        locked=tuple(locked),
    )


def _end_link(joint: ET.Element, tag: str) -> str:
    """The link that a joint's ``<parent>`` or ``<child>`` names (:func:`read_urdf` checked it)."""
    element = joint.find(tag)
    link = None if element is None else element.get("link")
    assert link is not None
    return link


def _walk(
    reader: _Reader,
    root_link: str,
    links: dict[str, ET.Element],
    joints: dict[str, ET.Element],
    children: dict[str, list[str]],
    on_path: set[str],
) -> tuple[list[UrdfJoint], list[UrdfBody], list[UrdfFrame], list[str], dict[str, tuple[int, Placement]]]:
    """Every link from the root, depth first (an explicit stack, no recursion): the chain's
    joints (numbered in path order: each is reached from its parent link), the bodies and frames
    on the chain's links, the movable joints off the chain (locked) and each link's (chain link,
    placement in it)."""
    float_alg = float_algebra({})
    chain_joints: list[UrdfJoint] = []
    bodies: list[UrdfBody] = []
    frames: list[UrdfFrame] = []
    locked: list[str] = []
    index_of_link: dict[str, tuple[int, Placement]] = {}
    stack: list[tuple[bool, str, int, Placement]] = [(True, root_link, 0, IDENTITY_PLACEMENT)]
    while stack:
        is_link, name, k, placement = stack.pop()
        if is_link:
            index_of_link[name] = (k, placement)
            frames.append(UrdfFrame(name, k, placement))
            body = _inertial(reader, links[name], name, k, placement)
            if body is not None:
                bodies.append(body)
            stack.extend((False, jname, k, placement) for jname in reversed(children[name]))
            continue
        joint, where = joints[name], f"joint[{name}]"
        kind = joint.get("type")
        origin = Placement.of(_origin_steps(reader, joint, where), float_alg)
        child = _end_link(joint, "child")
        if name in on_path and kind in MOVABLE:
            if joint.find("mimic") is not None:
                raise reader.error("mimic joints on the chain are not supported", f"{where}.mimic")
            chain_joints.append(_movable(reader, joint, name, kind, placement.then(origin)))
            stack.append((True, child, len(chain_joints), IDENTITY_PLACEMENT))
        else:
            if name in on_path and kind not in MOVABLE + ("fixed",):
                raise reader.error(
                    f"a {kind} joint cannot be on a serial chain of 1-dof joints", f"{where}.type"
                )
            if kind != "fixed":
                locked.append(name)
            stack.append((True, child, k, placement.then(origin)))
    return chain_joints, bodies, frames, locked, index_of_link


def _movable(reader: _Reader, joint: ET.Element, name: str, kind: str, placement: Placement) -> UrdfJoint:
    where = f"joint[{name}]"
    axis = np.array(reader.numbers(joint.find("axis"), "xyz", 3, f"{where}.axis", default=(1.0, 0.0, 0.0)))
    norm = float(np.linalg.norm(axis))
    if norm == 0:
        raise reader.error("the axis must not be zero", f"{where}.axis.xyz")
    if abs(norm - 1) > 1e-12:
        axis = axis / norm
    limit = joint.find("limit")
    if kind == "continuous":
        lower, upper = -math.pi, math.pi
    else:
        if limit is None:
            raise reader.error("missing <limit> (a revolute or prismatic joint needs one)", f"{where}.limit")
        lower = reader.number(limit, "lower", f"{where}.limit", 0.0)
        upper = reader.number(limit, "upper", f"{where}.limit", 0.0)
        if lower > upper:
            raise reader.error(
                f"lower limit {lower} is above the upper limit {upper}", f"{where}.limit.lower"
            )
    effort = reader.number(limit, "effort", f"{where}.limit")
    velocity = reader.number(limit, "velocity", f"{where}.limit")
    damping = reader.number(joint.find("dynamics"), "damping", f"{where}.dynamics", 0.0)
    if damping < 0:
        raise reader.error(f"must be >= 0, got {damping}", f"{where}.dynamics.damping")
    return UrdfJoint(
        name=name,
        type="prismatic" if kind == "prismatic" else "revolute",
        continuous=kind == "continuous",
        placement=placement,
        axis=axis,
        lower=lower,
        upper=upper,
        effort=effort if effort is not None and effort > 0 else None,
        velocity=velocity if velocity is not None and velocity > 0 else None,
        damping=damping,
    )


def _inertial(reader: _Reader, link: ET.Element, name: str, k: int, placement: Placement) -> UrdfBody | None:
    inertial = link.find("inertial")
    if inertial is None:
        return None
    where = f"link[{name}].inertial"
    mass_el = inertial.find("mass")
    mass = reader.number(mass_el, "value", f"{where}.mass")
    if mass is None:
        raise reader.error("missing <mass value=...>", f"{where}.mass")
    if mass < 0:
        raise reader.error(f"must be >= 0, got {mass}", f"{where}.mass.value")
    origin = Placement.of(_origin_steps(reader, inertial, where), float_algebra({}))
    el = inertial.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    values = {key: reader.number(el, key, f"{where}.inertia", 0.0) for key in keys}
    I_local = np.array(
        [
            [values["ixx"], values["ixy"], values["ixz"]],
            [values["ixy"], values["iyy"], values["iyz"]],
            [values["ixz"], values["iyz"], values["izz"]],
        ]
    )
    moments = np.linalg.eigvalsh(I_local)
    if moments[0] < -INERTIA_TOL * max(abs(moments[-1]), abs(moments[0])):
        raise reader.error(
            f"the inertia of link {name!r} must be positive semi-definite, its principal moments are "
            f"{', '.join(f'{m:.4g}' for m in moments)} kg·m²",
            f"{where}.inertia",
        )
    T = placement.matrix @ origin.matrix
    R = T[:3, :3]
    return UrdfBody(name, k, mass, T[:3, 3].copy(), R @ I_local @ R.T)
