"""Collision geometry: the robot's shapes, obstacles, and distances through Pinocchio and coal.

- :mod:`.spec`: the ``collision:`` section of a robot YAML (capsules, spheres, boxes, cylinders,
  meshes on the links) and :class:`LinkShape`;
- :mod:`.urdf_collision`: a URDF's ``<collision>`` elements;
- :mod:`.obstacles`: ``Sphere``, ``Box``, ``Capsule``, ``Plane``, ``Mesh``, placed by a pose that
  is a parameter;
- :mod:`.scene`: distances and witness points of geometry pairs (coal, Pinocchio's geometry
  model): :class:`~toolkit.geometry.scene.CollisionScene`, :class:`~toolkit.geometry.scene.Distances`.

Importing this package loads neither coal nor Pinocchio: :mod:`.scene` does, on first use.
"""

import importlib

from .obstacles import Box, Capsule, Mesh, Obstacle, Plane, Sphere
from .spec import CollisionGeometry, LinkShape

_LAZY = {"CollisionScene": "scene", "Distances": "scene", "scene_for": "scene"}


def __getattr__(name: str):
    """:mod:`.scene`'s names, imported on first use (coal and Pinocchio with them)."""
    if name not in _LAZY:
        raise AttributeError(f"module 'toolkit.geometry' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    globals()[name] = value
    return value


__all__ = [
    "Box",
    "Capsule",
    "CollisionGeometry",
    "CollisionScene",
    "Distances",
    "LinkShape",
    "Mesh",
    "Obstacle",
    "Plane",
    "Sphere",
    "scene_for",
]
