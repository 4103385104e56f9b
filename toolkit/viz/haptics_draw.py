"""The meshcat scene of a haptics problem: its shapes, fixtures, the proxy's path and the device's,
drawn with :class:`toolkit.viz.scene.Scene`'s primitives (meshcat loads on use).

Colours: shapes orange (translucent; a mesh its triangles), fixtures magenta, the proxy's path
green and its last position a green ball, the device's tool path blue; capability problems: the
polytope's vertices as small red balls around the tool point, scaled to 1 cm per newton.
"""

from __future__ import annotations

import numpy as np

from ..haptics.mesh import Mesh
from ..haptics.shapes import Box, GuidanceLine, GuidancePath, Plane, Sphere
from .scene_math import align_y

SHAPE, FIXTURE, PROXY, DEVICE = 0xF08C00, 0xC000C0, 0x2A9D3A, 0x1F5FD0
PLANE_SIZE = 0.12
"""Side of the square drawn for a plane [m]."""


def draw_haptic_scene(scene, series) -> list[np.ndarray]:
    """Draw what ``series`` holds (a haptic scene or a force capability) into ``scene``
    (a :class:`toolkit.viz.scene.Scene`); returns points for the camera to take in."""
    extra: list[np.ndarray] = []
    if "haptic_scene" in series:
        extra += _shapes(scene, series["haptic_scene"], series["proxy_path"][-1])
        proxy, device = series["proxy_path"], series["device_path"]
        step = max(1, len(proxy) // 400)
        scene.polyline("haptics/proxy_path", proxy[::step], PROXY)
        scene.polyline("haptics/device_path", device[::step], DEVICE)
        scene.sphere("haptics/proxy", proxy[-1], 0.003, PROXY)
        extra += [proxy[0], proxy[-1]]
    if "capability_vertices" in series and len(series["capability_vertices"]):
        centre = series["capability_position"]
        for k, v in enumerate(series["capability_vertices"]):
            scene.sphere(f"capability/vertex{k}", centre + 0.01 * v, 0.002, 0xD62828)
            extra.append(centre + 0.01 * v)
    return extra


def _shapes(scene, haptic_scene, near: np.ndarray) -> list[np.ndarray]:
    import meshcat.geometry as g  # noqa: PLC0415 - meshcat loads on use

    material = g.MeshLambertMaterial(color=SHAPE, opacity=0.45, transparent=True)
    points = []
    for k, shape in enumerate(haptic_scene.shapes):
        node = scene.node(f"haptics/shape{k}")
        T = np.eye(4)
        if isinstance(shape, Sphere):
            node.set_object(g.Sphere(shape.radius), material)
            T[:3, 3] = shape.centre
        elif isinstance(shape, Box):
            node.set_object(g.Box(list(2 * shape.half_sizes)), material)
            T[:3, :3], T[:3, 3] = shape.rotation, shape.centre
        elif isinstance(shape, Mesh):  # its triangles, in world coordinates already
            node.set_object(
                g.TriangularMeshGeometry(np.asarray(shape.vertices), np.asarray(shape.faces)), material
            )
            points += [shape.vertices.min(axis=0), shape.vertices.max(axis=0)]
        elif isinstance(shape, Plane):  # a thin slab just inside the solid, centred under the proxy
            node.set_object(g.Box([PLANE_SIZE, PLANE_SIZE, 0.002]), material)
            z_to_y = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
            T[:3, :3] = align_y(shape.normal) @ z_to_y
            T[:3, 3] = shape.support(near)[0] - 0.001 * shape.normal
        node.set_transform(T)
        points.append(T[:3, 3])
    for k, fixture in enumerate(haptic_scene.fixtures):
        if isinstance(fixture, GuidanceLine):
            a, b = fixture.point - 0.06 * fixture.direction, fixture.point + 0.06 * fixture.direction
            scene.segment(f"haptics/fixture{k}", a, b, 0.0012, FIXTURE)
        elif isinstance(fixture, GuidancePath):
            scene.polyline(f"haptics/fixture{k}", fixture.points, FIXTURE)
    return points
