"""Haptics: force capability, a simulated device, proxy rendering of a scene, a timed servo loop.

- :func:`force_capability` — the exact polytope of forces the tool can apply at q
  (:mod:`.capability`), and :func:`capability_slice` over a slice of the workspace;
- :class:`Device`, :class:`SimulatedDevice`, :class:`UserHand`, :class:`OpenHapticsDevice`
  (:mod:`.device`);
- :class:`Scene` of :class:`Plane`, :class:`Sphere`, :class:`Box`, :class:`Mesh` (:mod:`.mesh`)
  and the fixtures
  :class:`GuidanceLine`, :class:`GuidancePath` (:mod:`.shapes`), rendered by a
  :class:`Proxy` (:mod:`.proxy`);
- :func:`passivity_bound`, :func:`tool_damping` and the :class:`PassivityController`
  (:mod:`.passivity`);
- :class:`HapticLoop` (:mod:`.loop`), and :func:`stiffness_sweep` with its trials
  :class:`LoopTrial` and :class:`ServoTrial` (:mod:`.stability`);
- the sheet's 1 kHz force servo: :class:`ForceServo` and :class:`MotorModel` (:mod:`.motor`),
  :func:`simulate_wall` rendering a :class:`Plane` wall (:mod:`.servo`).

Plots and meshcat drawing of the haptics live in :mod:`toolkit.viz` (:mod:`toolkit.viz.haptics_plots`,
:mod:`toolkit.viz.haptics_draw`), which this package never imports.
"""

from .capability import CapabilitySlice, ForceCapability, ForceEllipsoid, capability_slice, force_capability
from .device import Device, OpenHapticsDevice, SimulatedDevice, UserHand
from .loop import HapticLoop, LoopResult, LoopTiming, TickState
from .mesh import Mesh
from .motor import ForceServo, MotorModel
from .passivity import PassivityController, passivity_bound, tool_damping
from .proxy import Contact, Proxy
from .servo import ServoTrial, WallSimulation, simulate_wall, wall_force
from .shapes import Box, Fixture, GuidanceLine, GuidancePath, Plane, Scene, Shape, Sphere
from .stability import LoopTrial, StiffnessSweep, Trial, stiffness_sweep

__all__ = [
    "Box",
    "CapabilitySlice",
    "Contact",
    "Device",
    "Fixture",
    "ForceCapability",
    "ForceEllipsoid",
    "ForceServo",
    "GuidanceLine",
    "GuidancePath",
    "HapticLoop",
    "LoopResult",
    "LoopTiming",
    "LoopTrial",
    "Mesh",
    "MotorModel",
    "OpenHapticsDevice",
    "PassivityController",
    "Plane",
    "Proxy",
    "Scene",
    "ServoTrial",
    "Shape",
    "SimulatedDevice",
    "Sphere",
    "StiffnessSweep",
    "TickState",
    "Trial",
    "UserHand",
    "WallSimulation",
    "capability_slice",
    "force_capability",
    "passivity_bound",
    "simulate_wall",
    "stiffness_sweep",
    "tool_damping",
    "wall_force",
]
