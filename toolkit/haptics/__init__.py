"""Haptics: force capability, a simulated device, proxy rendering of a scene, a timed servo loop.

- :func:`force_capability` — the exact polytope of forces the tool can apply at q
  (:mod:`.capability`), and :func:`capability_map` over a slice of the workspace;
- :class:`Device`, :class:`SimulatedDevice`, :class:`UserHand`, :class:`OpenHapticsDevice`
  (:mod:`.device`);
- :class:`Scene` of :class:`Plane`, :class:`Sphere`, :class:`Box`, :class:`Mesh` (:mod:`.mesh`)
  and the fixtures
  :class:`GuidanceLine`, :class:`GuidancePath` (:mod:`.shapes`), rendered by a
  :class:`Proxy` (:mod:`.proxy`);
- :func:`passivity_bound` and the :class:`PassivityController` (:mod:`.passivity`);
- :class:`HapticLoop` (:mod:`.loop`), and :func:`stiffness_sweep` (:mod:`.stability`).

Plots (:mod:`.plots`) and meshcat drawing (:mod:`.draw`) are imported on use.
"""

from .capability import CapabilityMap, ForceCapability, ForceEllipsoid, capability_map, force_capability
from .device import Device, OpenHapticsDevice, SimulatedDevice, UserHand
from .loop import HapticLoop, LoopResult, LoopTiming, TickState
from .mesh import Mesh
from .passivity import PassivityController, passivity_bound
from .proxy import Contact, Proxy
from .shapes import Box, Fixture, GuidanceLine, GuidancePath, Plane, Scene, Shape, Sphere
from .stability import StiffnessSweep, stiffness_sweep

__all__ = [
    "Box",
    "CapabilityMap",
    "Contact",
    "Device",
    "Fixture",
    "ForceCapability",
    "ForceEllipsoid",
    "GuidanceLine",
    "GuidancePath",
    "HapticLoop",
    "LoopResult",
    "LoopTiming",
    "Mesh",
    "OpenHapticsDevice",
    "PassivityController",
    "Plane",
    "Proxy",
    "Scene",
    "Shape",
    "SimulatedDevice",
    "Sphere",
    "StiffnessSweep",
    "TickState",
    "UserHand",
    "capability_map",
    "force_capability",
    "passivity_bound",
    "stiffness_sweep",
]
