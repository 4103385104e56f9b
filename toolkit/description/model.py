"""A robot file resolved: :class:`RobotDescription`, its joints, bodies, named frames and
constraint rows, in numbers."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..chain import IDENTITY_PLACEMENT, Placement
from ..geometry.spec import CollisionGeometry

DEFAULT_GRAVITY = 9.81
"""[m/s²] for a URDF loaded on its own (a robot YAML gives ``g``)."""
MAX_JOINTS = 16
"""Most joints of a robot (YAML or URDF chain): more than twice a 7-joint arm's. Building the
models grows fast with the joint count (measured here, a first DifferentialIK with its C
compilation: 2 s at 7 joints, 19 s at 16, 171 s at 24; 380 s at 64 joints without compiling),
so a larger file is refused at load rather than left to run for minutes."""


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
