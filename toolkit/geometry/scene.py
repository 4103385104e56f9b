"""Distances between a robot's links and obstacles, through Pinocchio's geometry model and coal.

A :class:`CollisionScene` holds the geometry pairs of one pair list on one robot, in a
``pinocchio.GeometryModel``: the robot's shapes (:func:`robot_shapes`) attached to their chain
links, the obstacles to the world. A query at q runs Pinocchio's forward kinematics, places the
shapes, moves the obstacles to their poses now, and asks coal for every pair's distance and
witness points (``pinocchio.computeDistances``): signed distances (negative: the penetration
depth), with ``points_b − points_a = distance · normal``.

Pairs (``pairs``): a list of ``(A, B)`` and of ``"self"``. ``A`` and ``B`` are each a link name,
an obstacle (:mod:`toolkit.geometry.obstacles`), ``"robot"`` (every link with a shape) or a list
of those; each pair of shapes between them is a geometry pair. ``"self"`` is every pair of links
that are not adjacent on the chain (nor on the same chain link, nor in the file's
``collision.ignore``). Naming an adjacent pair, or a link without a shape, is an error.

Thread-safe: each thread queries through its own Pinocchio data, geometry model copy and data.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..cache import ENGINES
from ..errors import InputError
from ..fast import PerThread
from ..ik.parameters import GENERATION
from .obstacles import Obstacle
from .spec import CollisionGeometry, LinkShape
from .urdf_collision import urdf_collision

if TYPE_CHECKING:
    from ..description import RobotDescription
    from ..fast import Memo


class SceneRobot(Protocol):
    """What a collision scene reads of its robot (a :class:`~toolkit.robot.Robot`, which
    imports this module: hence a protocol)."""

    @property
    def description(self) -> RobotDescription:
        """The robot file's contents."""

    @property
    def memo(self) -> Memo:
        """Objects built once per robot, by key."""

    @property
    def identity(self) -> int:
        """A number of this robot object, unique in the process."""

    @property
    def frame_names(self) -> list[str]:
        """The frames a task may name."""

    @property
    def joint_names(self) -> list[str]:
        """The chain's joints, in order."""

    def pinocchio(self) -> pin.Model:
        """A new Pinocchio model of the same file."""


GJK_TOLERANCE = 1e-12
"""coal's GJK tolerance for the pairs it solves iteratively (box, cylinder, mesh) [m]: the
closed-form pairs (spheres, capsules, half-spaces) are exact anyway."""
TOOL = "tool"


@dataclass(frozen=True, eq=False)
class Geometry:
    """One shape of a scene: its name, the chain link that carries it (0: the world or the base)
    and either a robot's :class:`LinkShape` (on link ``link``) or an :class:`Obstacle`."""

    name: str
    chain: int
    link: str | None = None
    shape: LinkShape | None = None
    obstacle: Obstacle | None = None


@dataclass(frozen=True)
class Distances:
    """Distances of geometry pairs at one configuration (world axes).

    Attributes:
        pairs: (name of a, name of b) of each pair.
        distance: (k,) signed distances [m]; negative: the shapes overlap by that depth.
        points_a: (k, 3) witness points on a [m].
        points_b: (k, 3) witness points on b [m].
        normal: (k, 3) unit normals from a to b: ``points_b − points_a = distance · normal``.
    """

    pairs: tuple[tuple[str, str], ...]
    distance: np.ndarray
    points_a: np.ndarray
    points_b: np.ndarray
    normal: np.ndarray

    def __str__(self) -> str:
        lines = [f"{a} – {b}: {d * 1e3:.3f} mm" for (a, b), d in zip(self.pairs, self.distance)]
        return "\n".join(lines) if lines else "(no pairs)"


def robot_shapes(robot: SceneRobot) -> CollisionGeometry:
    """The robot's collision shapes: its file's ``collision:`` section, else (a URDF robot) its
    URDF's ``<collision>`` elements; read once per robot."""

    def read() -> CollisionGeometry:
        desc = robot.description
        declared = getattr(desc, "collision", None)
        if declared is not None:
            return declared
        if desc.urdf_text is not None:
            return urdf_collision(desc.urdf_text, desc.urdf_file or desc.source, robot.frame_names)
        return CollisionGeometry()

    return robot.memo.get(("collision_shapes",), read)


def _link_placement(robot: SceneRobot, link: str) -> tuple[int, np.ndarray]:
    """(chain index, link frame in that chain link's frame, 4 × 4) of a named frame; chain link
    0 is the world (its placement then includes the base)."""
    desc = robot.description
    if link == TOOL:
        return desc.dof, np.asarray(desc.tool_placement.matrix)
    frame = next(f for f in desc.frames if f.name == link)
    placement = np.asarray(frame.placement.matrix)
    return frame.joint, (desc.base @ placement if frame.joint == 0 else placement)


def link_geometries(robot: SceneRobot) -> dict[str, list[Geometry]]:
    """The robot's shapes as :class:`Geometry` objects, by link (in the file's order; a link's
    second shape is named ``link/1``, and so on), built once per robot."""

    def build() -> dict[str, list[Geometry]]:
        out: dict[str, list[Geometry]] = {}
        for shape in robot_shapes(robot).shapes:
            chain, _ = _link_placement(robot, shape.link)
            items = out.setdefault(shape.link, [])
            name = shape.link if not items else f"{shape.link}/{len(items)}"
            items.append(Geometry(name, chain, shape.link, shape))
        return out

    return robot.memo.get(("link_geometries",), build)


def _side(robot: SceneRobot, item: object, where: str) -> list[Geometry]:
    """The geometries of one side of a pair."""
    links = link_geometries(robot)
    if isinstance(item, Obstacle):
        return [Geometry(item.name, 0, obstacle=item)]
    if item == "robot":
        return [g for items in links.values() for g in items]
    if isinstance(item, str):
        if item not in links:
            known = ", ".join(links) or "none: give the robot file a collision: section"
            raise InputError(
                f"link {item!r} has no collision shape (links with shapes: {known})", field=where
            )
        return list(links[item])
    if isinstance(item, Sequence):
        return [g for k, sub in enumerate(item) for g in _side(robot, sub, f"{where}[{k}]")]
    raise InputError(f"expected a link name, an obstacle or 'robot', got {item!r}", field=where)


def _ignored(robot: SceneRobot) -> set[frozenset]:
    return {frozenset(pair) for pair in robot_shapes(robot).ignore}


def _self_pairs(robot: SceneRobot) -> list[tuple[Geometry, Geometry]]:
    """Every pair of shapes on links neither adjacent nor on one chain link, nor ignored by the file."""
    shapes = [g for items in link_geometries(robot).values() for g in items]
    ignored = _ignored(robot)
    return [
        (a, b)
        for i, a in enumerate(shapes)
        for b in shapes[i + 1 :]
        if abs(a.chain - b.chain) > 1 and frozenset((a.link, b.link)) not in ignored
    ]


def expand_pairs(robot: SceneRobot, pairs: object) -> list[tuple[Geometry, Geometry]]:
    """The geometry pairs of a pair list (see the module docstring), each once, in order.

    Raises:
        InputError: naming ``pairs[i]`` for a malformed entry, a link without shapes, a pair of
            one link with itself or with an adjacent link, or a pair of two obstacles.
    """
    if isinstance(pairs, str):
        pairs = [pairs]
    if not isinstance(pairs, Sequence) or not pairs:
        raise InputError("expected a non-empty list of (a, b) pairs or 'self'", field="pairs")
    out, seen = [], set()
    for i, entry in enumerate(pairs):
        where = f"pairs[{i}]"
        if entry == "self":
            found = _self_pairs(robot)
        elif isinstance(entry, (tuple, list)) and len(entry) == 2:
            found = _explicit(robot, entry, where)
        else:
            raise InputError(f"expected (a, b) or 'self', got {entry!r}", field=where)
        for a, b in found:
            key = frozenset((id(a), id(b)))
            if key not in seen:
                seen.add(key)
                out.append((a, b))
    if not out:
        links = ", ".join(link_geometries(robot)) or "none: give the robot file a collision: section"
        raise InputError(f"no pair of shapes to check (links with a collision shape: {links})", field="pairs")
    return out


def _explicit(robot: SceneRobot, entry: Sequence[object], where: str) -> list[tuple[Geometry, Geometry]]:
    """The geometry pairs of one (A, B) entry, refusing pairs that always touch or mean nothing."""
    A, B = _side(robot, entry[0], f"{where}[0]"), _side(robot, entry[1], f"{where}[1]")
    named = all(isinstance(e, str) and e != "robot" for e in entry)  # two links, by name
    ignored = set() if named else _ignored(robot)
    found = []
    for a in A:
        for b in B:
            if a.obstacle is not None and b.obstacle is not None:
                raise InputError(f"{a.name} and {b.name} are both obstacles: nothing moves them", field=where)
            both_links = a.link is not None and b.link is not None
            if both_links and abs(a.chain - b.chain) <= 1:
                if named:
                    raise InputError(
                        f"{a.link} and {b.link} are on one chain link or adjacent ones: left out of "
                        "self-collision (they meet at their joint)",
                        field=where,
                    )
                continue  # "robot" or a list against a link: its neighbours are left out
            if both_links and frozenset((a.link, b.link)) in ignored:
                continue
            found.append((a, b))
    if not found:
        raise InputError("no pair of shapes to check", field=where)
    return found


def coal_geometry(shape: LinkShape):
    """A new coal geometry of a robot's shape (a mesh read from its file)."""
    if shape.kind == "sphere":
        return coal.Sphere(shape.radius)
    if shape.kind == "capsule":
        return coal.Capsule(shape.radius, shape.length)
    if shape.kind == "cylinder":
        return coal.Cylinder(shape.radius, shape.length)
    if shape.kind == "box":
        return coal.Box(*(2.0 * shape.half_sizes))
    try:
        return coal.MeshLoader().load(shape.file, np.asarray(shape.half_sizes, dtype=float))
    except Exception as exc:  # coal raises its own error types for unreadable files
        raise InputError(
            f"{shape.where}: cannot read the mesh {shape.file!r}: {exc}", field="collision"
        ) from None


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.array(T[:3, :3]), np.array(T[:3, 3]))


class _ThreadState:
    """One thread's Pinocchio data, geometry model copy (its obstacles at their poses) and data,
    and references to the pairs' distance results (read without copying the vector)."""

    def __init__(self, scene: CollisionScene) -> None:
        self.data = scene.model.createData()
        self.geometry_model = scene.geometry_model.copy()
        self.geometry_data = self.geometry_model.createData()
        for request in self.geometry_data.distanceRequests:
            request.gjk_tolerance = GJK_TOLERANCE
            request.enable_signed_distance = True
        results = self.geometry_data.distanceResults
        self.results = [results[i] for i in range(len(results))]
        self.generation = -1

    def place_obstacles(self, scene: CollisionScene) -> None:
        """The obstacles' poses now into this thread's geometry model."""
        objects = self.geometry_model.geometryObjects
        for index, obstacle in scene.obstacles:
            objects[index].placement = _se3(obstacle.world_pose())
        self.generation = GENERATION.value


class CollisionScene:
    """The geometry pairs of ``pairs`` on ``robot`` (see the module docstring), in a Pinocchio
    geometry model built once; :meth:`query` at any q, from any thread.

    Attributes:
        pairs: The geometry pairs, (a, b) each.
        chains: (k, 2) the chain link of each side (0: the world).
    """

    def __init__(self, robot: SceneRobot, pairs: object, moving_only: bool = False) -> None:
        self.robot = robot
        self.pairs = expand_pairs(robot, pairs)
        if moving_only:  # a constraint's pairs: the base against an obstacle is the same at every q
            self.pairs = [(a, b) for a, b in self.pairs if a.chain or b.chain]
            if not self.pairs:
                raise InputError(
                    "every pair is fixed to the world (the base against an obstacle): nothing moves them",
                    field="pairs",
                )
        self.model = robot.pinocchio()
        names = list(self.model.names)[1:]
        if names != list(robot.joint_names):
            raise InputError(f"the Pinocchio model's joints {names} are not the chain's {robot.joint_names}")
        self.geometry_model = pin.GeometryModel()
        index: dict[int, int] = {}
        self.obstacles: list[tuple[int, Obstacle]] = []
        for pair in self.pairs:
            for g in pair:
                if id(g) not in index:
                    index[id(g)] = self._add(g)
        self.indices = [(index[id(a)], index[id(b)]) for a, b in self.pairs]
        """The geometry-model indices of each pair's two shapes."""
        for ia, ib in self.indices:
            self.geometry_model.addCollisionPair(pin.CollisionPair(ia, ib))
        self.chains = np.array([[a.chain, b.chain] for a, b in self.pairs], dtype=float).reshape(-1, 2)
        self.chain_rows = [[float(a.chain), float(b.chain), 1.0] for a, b in self.pairs]
        """Each pair's chain links and the used flag, the end of its per-step row (plain floats)."""
        self.names = tuple((a.name, b.name) for a, b in self.pairs)
        self._threads = PerThread(lambda: _ThreadState(self))

    def _add(self, g: Geometry) -> int:
        """Add one geometry to the model; its index."""
        if g.obstacle is not None:
            obj = pin.GeometryObject(g.name, 0, _se3(g.obstacle.world_pose()), g.obstacle.coal_geometry())
            i = self.geometry_model.addGeometryObject(obj)
            self.obstacles.append((i, g.obstacle))
            return i
        assert g.link is not None and g.shape is not None  # a robot's shape: on a link
        chain, placement = _link_placement(self.robot, g.link)
        obj = pin.GeometryObject(g.name, chain, _se3(placement @ g.shape.placement), coal_geometry(g.shape))
        return self.geometry_model.addGeometryObject(obj)

    def state(self) -> _ThreadState:
        """This thread's state, its obstacles moved if a parameter changed since."""
        s = self._threads.get()
        if s.generation != GENERATION.value:
            s.place_obstacles(self)
        return s

    def query(self, q: np.ndarray) -> list:
        """Every pair's distance at q (float64, the robot's dof): coal's results, in pair order
        (this thread's objects, overwritten by its next query)."""
        s = self.state()
        pin.computeDistances(self.model, s.data, s.geometry_model, s.geometry_data, q)
        return s.results

    def distances(self, q: ArrayLike) -> Distances:
        """:class:`Distances` of every pair at q (new arrays)."""
        results = self.query(np.array(q, dtype=float))
        k = len(results)
        out = Distances(
            self.names,
            np.array([r.min_distance for r in results]),
            np.array([r.getNearestPoint1() for r in results]).reshape(k, 3),
            np.array([r.getNearestPoint2() for r in results]).reshape(k, 3),
            np.array([r.normal for r in results]).reshape(k, 3),
        )
        return out

    def closest(self, q: ArrayLike) -> float:
        """The smallest distance of the pairs at q [m] (inf without pairs)."""
        results = self.query(np.array(q, dtype=float))
        return min((r.min_distance for r in results), default=math.inf)


def _key(item: object) -> object:
    """A hashable key of a pair list (obstacles by identity: a scene holds them)."""
    if isinstance(item, Obstacle):
        return ("obstacle", id(item))
    if isinstance(item, str):
        return item
    if isinstance(item, Sequence):
        return tuple(_key(x) for x in item)
    return ("other", repr(item))


def scene_for(robot: SceneRobot, pairs: object, moving_only: bool = False) -> CollisionScene:
    """The :class:`CollisionScene` of ``pairs`` on ``robot``, built once per robot and pair list
    and held in the process's bounded engine cache (new obstacle objects do not pile up);
    ``moving_only``: without the pairs no joint moves (a constraint's: see CollisionScene)."""
    key = ("collision_scene", robot.identity, _key(pairs), moving_only)
    return ENGINES.get(key, lambda: CollisionScene(robot, pairs, moving_only))
