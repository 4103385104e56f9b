"""What a closed-form family is: small Protocols that any module can meet.

Two kinds, told apart by their ``target``:

- a family of the **tool point** (:class:`ClosedForm`, ``target`` ``"position"``, the default
  when a module does not say): one module in :mod:`toolkit.closed_form` with these names,
  written for one arm of the sheet; a robot file names it with ``closed_form: NAME``. Every
  function takes the robot's parameters (a mapping of name → float, SI units) first.
- a family of the **tool pose** (:class:`PoseClosedForm`, ``target`` ``"pose"``), found from
  the kinematics: a *detector* module (:class:`Detector`) looks at a chain's joint lines at
  q = 0 (:mod:`toolkit.closed_form.screws`) and, when they form its class of arms, returns a
  family object whose numbers are those lines: no parameter names, so a URDF arm is found
  as well as a DH file. ``Robot`` asks the detectors when its file names no family.

The registry (:mod:`toolkit.closed_form.registry`) finds both kinds of module by itself.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from ..description import RobotDescription

SingularFactor = tuple[str, Callable[[Mapping[str, float], np.ndarray], float], str]
"""``(equation, f(params, q), meaning)``: a factor of det J, matched against the symbolic
singular set by value up to a constant, and what it means."""


@runtime_checkable
class ClosedForm(Protocol):
    """A family of arms with closed forms (the bundled ones: ``phantom``, ``rrpr``).

    Attributes:
        name: The name robot files give in ``closed_form:``.
        parameters: The parameter names the formulas read (checked when a file is loaded).
        singular_factors: The known factors of det J with their meaning.
    """

    name: str
    parameters: tuple[str, ...]
    singular_factors: Sequence[SingularFactor]

    def position(self, params: Mapping[str, float], q: np.ndarray) -> np.ndarray:
        """Tool point in world axes (3,) [m]."""

    def jacobian(self, params: Mapping[str, float], q: np.ndarray) -> np.ndarray:
        """Position Jacobian of the tool point in world axes (3 × dof)."""

    def gravity(self, params: Mapping[str, float], q: np.ndarray) -> np.ndarray:
        """Gravity torques ∂V/∂q (dof,) [N·m or N]."""

    def solve(
        self, params: Mapping[str, float], p: np.ndarray, q_hint: np.ndarray | None = None
    ) -> list[np.ndarray]:
        """Every q with ``position(q) = p``, joint limits not applied (``q_hint`` fills free joints)."""


@runtime_checkable
class PoseClosedForm(Protocol):
    """A family of the tool pose, found from a chain's geometry (``spherical_wrist``,
    ``parallel_axes``).

    Attributes:
        name: The class of arms (``Robot.closed_form.name``).
        target: ``"pose"``: ``solve`` takes a 4 × 4 world ← tool transform.
        parameters: ``()``: the numbers are the chain's lines, held by the object.
        singular_factors: The factors of det J of the 6 × 6 pose Jacobian, with their meaning.
    """

    name: str
    target: str
    parameters: tuple[str, ...]
    singular_factors: Sequence[SingularFactor]

    def solve(
        self, params: Mapping[str, float], T: np.ndarray, q_hint: np.ndarray | None = None
    ) -> list[np.ndarray]:
        """Every q with ``T_world_tool(q) = T``, joint limits not applied (``q_hint`` fills the
        joints a singular pose leaves free)."""

    def solve_rows(
        self, params: Mapping[str, float], T: np.ndarray, q_hint: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``solve`` for poses (N, 4, 4): candidates (N, K, dof) and where each is one (N, K)."""


@runtime_checkable
class Detector(Protocol):
    """A module that recognises a class of arms: ``detect(description)`` is its
    :class:`PoseClosedForm` for a chain of the class, else None."""

    name: str

    def detect(self, description: RobotDescription) -> PoseClosedForm | None:
        """The family of this chain, or None."""


def target_of(family: ClosedForm | PoseClosedForm) -> str:
    """``"position"`` (a family of the tool point: ``Robot.ik(p)``) or ``"pose"``
    (``Robot.ik(T)``)."""
    return getattr(family, "target", "position")


# A family may also define ``solve_rows(params, p (N, 3), q_hint (N, dof) or None)`` returning
# ``(Q (N, K, dof), ok (N, K))``: ``solve`` for many points at once, row i's candidates being
# ``solve``'s for p[i]. The batch solvers use it when it is there, and loop over ``solve``
# otherwise.
#
# A family of the pose may also define ``symbolic_candidates(G, hint)``: its branches for one
# rigid motion G = T · M⁻¹ (4 × 4 CasADi SX) as [(q (dof SX scalars), ok)]; ``Robot.ik`` then
# compiles them (:mod:`toolkit.closed_form.compiled`) instead of calling ``solve``.
