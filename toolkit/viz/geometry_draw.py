"""meshcat scenes of collision geometry: the arm's shapes and the obstacles, placed by Pinocchio's
geometry model (what coal checks), and an arm's motion among obstacles.

:func:`avoidance_scene` draws the arm at the end of a joint-space path (solid) and at its start
(faint), its collision shapes (translucent blue, moving with it in the animation), the
obstacles (translucent orange), the target (red) and the tool's path (blue), and says in the
legend the closest distance along the path. Shapes in meshcat: a capsule is a cylinder and two
balls, a cylinder a cylinder, a box a box, a sphere a ball, a plane a thin square, a mesh its
triangles.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..geometry.scene import CollisionScene
from ..robot import Robot
from .robot_drawing import (
    TARGET_SIZE,
    arm_parts,
    arm_points,
    camera_direction,
    draw_robot,
    frame_camera,
    ground,
    link_radius,
)
from .scene import BLUE, GREY, ORANGE, RED, Scene, lambert_material
from .scene_math import align_y

if TYPE_CHECKING:
    import coal
    import meshcat
    import pinocchio as pin

SHAPE_COLOR, SHAPE_OPACITY = 0x3A7BD5, 0.35
OBSTACLE_OPACITY = 0.55
PLANE_SIDE = 0.6
"""Side of the square drawn for a plane obstacle [m]."""


def _homogeneous(M: pin.SE3) -> np.ndarray:
    """A pinocchio.SE3 as a 4 × 4 array."""
    return np.asarray(M.homogeneous)


def placements(scene: CollisionScene, q: ArrayLike) -> list[np.ndarray]:
    """World ← shape transforms (4 × 4) of every geometry of ``scene`` at q, in its model's order,
    as coal sees them (Pinocchio's ``oMg``: a capsule's z along its segment)."""
    scene.query(np.asarray(q, dtype=float))
    data = scene.state().geometry_data
    return [_homogeneous(data.oMg[i]) for i in range(len(data.oMg))]


def _set_shape(
    node: meshcat.Visualizer, geometry: coal.CollisionGeometry, color: int, opacity: float
) -> None:
    """Draw one coal geometry under ``node`` in its own frame (meshcat's cylinders lie along y)."""
    import coal  # noqa: PLC0415 - coal on use: `import toolkit` stays light
    import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

    material = lambert_material(color, opacity)
    along_z = np.eye(4)
    along_z[:3, :3] = align_y(np.array([0.0, 0.0, 1.0]))
    if isinstance(geometry, coal.Sphere):
        node["body"].set_object(g.Sphere(geometry.radius), material)
    elif isinstance(geometry, (coal.Capsule, coal.Cylinder)):
        half = float(geometry.halfLength)
        node["body"].set_object(g.Cylinder(2 * half, geometry.radius), material)
        node["body"].set_transform(along_z)
        if isinstance(geometry, coal.Capsule):
            for k, z in enumerate((-half, half)):
                node[f"end{k}"].set_object(g.Sphere(geometry.radius), material)
                node[f"end{k}"].set_transform(_shift(z))
    elif isinstance(geometry, coal.Box):
        node["body"].set_object(g.Box((2 * np.asarray(geometry.halfSide)).tolist()), material)
    elif isinstance(geometry, coal.Halfspace):
        square = _shift(-0.001)
        node["body"].set_object(g.Box([PLANE_SIDE, PLANE_SIDE, 0.002]), material)
        node["body"].set_transform(square)
    else:  # a mesh (BVH model)
        vertices = np.array([geometry.vertices()[i] for i in range(geometry.num_vertices)])
        faces = np.array([list(geometry.tri_indices(i)) for i in range(geometry.num_tris)])
        node["body"].set_object(g.TriangularMeshGeometry(vertices, faces), material)


def _shift(z: float) -> np.ndarray:
    T = np.eye(4)
    T[2, 3] = z
    return T


def draw_geometry(
    vis_scene: Scene, scene: CollisionScene, q: ArrayLike, prefix: str = "collision"
) -> list[str]:
    """Draw every geometry of ``scene`` at q (robot shapes blue, obstacles orange, translucent),
    geometry i of its model at node ``prefix/i_NAME``; the node names, in the model's order."""
    objects = scene.geometry_model.geometryObjects
    obstacles = {index for index, _ in scene.obstacles}
    names = []
    for i, (obj, T) in enumerate(zip(objects, placements(scene, q))):
        name = f"{prefix}/{i}_{obj.name.replace('/', '_')}"
        color, opacity = (ORANGE, OBSTACLE_OPACITY) if i in obstacles else (SHAPE_COLOR, SHAPE_OPACITY)
        node = vis_scene.node(name)
        _set_shape(node, obj.geometry, color, opacity)
        node.set_transform(T)
        names.append(name)
    return names


def _animate(vis_scene: Scene, robot: Robot, scene: CollisionScene, qs: np.ndarray, names: list[str]) -> None:
    """The arm and its shapes along ``qs``, played once, held at the end."""
    from meshcat.animation import Animation  # noqa: PLC0415 - meshcat on use

    anim = Animation(default_framerate=30)
    for k, q in enumerate(qs):
        with anim.at_frame(vis_scene.vis, k) as frame:
            for part in arm_parts(robot, q):
                frame[f"world/robot/{part.name}"].set_transform(part.T)
            for name, T in zip(names, placements(scene, q)):
                frame[f"world/{name}"].set_transform(T)
    vis_scene.vis.set_animation(anim, play=True, repetitions=1)
    vis_scene.animated = True
    vis_scene.publish()


def avoidance_scene(
    robot: Robot,
    qs: ArrayLike,
    pairs: object,
    target: ArrayLike | None = None,
    title: str = "",
    frames: int = 90,
    view_direction: ArrayLike | None = None,
) -> Scene:
    """An arm's motion among obstacles (see the module docstring).

    Args:
        robot: The arm (with collision shapes).
        qs: (k, dof) the joint-space path [rad or m], e.g. the steps of a ``DifferentialIK`` run.
        pairs: The pairs checked (as for ``CollisionAvoidance``): their shapes are drawn.
        target: The tool's target [m, world], drawn as a red ball.
        title: The legend's title.
        frames: About this many frames of animation.
        view_direction: From the scene towards the camera (world axes); default front right, above.
    """
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    scene = CollisionScene(robot, pairs)
    view = Scene(title or f"{robot.name} avoiding obstacles")
    draw_robot(view, robot, qs[-1])
    if len(qs) > 1:
        draw_robot(view, robot, qs[0], prefix="start", opacity=0.3)
        view.add_legend("start", GREY, "the arm at the start (faint), at the end (solid)")
    names = draw_geometry(view, scene, qs[-1])
    closest = min(scene.closest(q) for q in qs)
    view.add_legend("shapes", SHAPE_COLOR, "the links' collision capsules (translucent blue)")
    view.add_legend("obstacles", ORANGE, f"obstacles (orange); closest along the path {closest * 1e3:.1f} mm")
    path = np.array([robot.position(q) for q in qs])
    view.polyline("tool_path", path, BLUE)
    view.add_legend("path", BLUE, "the tool's path")
    extra = [path]
    if target is not None:
        view.sphere("target/point", target, TARGET_SIZE * link_radius(robot), RED, opacity=0.6)
        view.add_legend("target", RED, "target point")
        extra.append(np.atleast_2d(target))
    points = np.vstack([np.array(arm_points(robot, qs[[0, -1]])), *extra])
    seen = ground(view, robot, points)
    frame_camera(
        view, np.vstack([points, seen]), camera_direction([]) if view_direction is None else view_direction
    )
    rows = np.unique(np.r_[np.arange(0, len(qs), max(1, len(qs) // frames)), len(qs) - 1])
    _animate(view, robot, scene, qs[rows], names)
    return view
