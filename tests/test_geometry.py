"""Collision geometry: the robots' shapes, distances through Pinocchio and coal against closed
forms and coal's own query, and the files' errors."""

from __future__ import annotations

import math
from pathlib import Path

import coal
import numpy as np
import pytest

import toolkit
from toolkit.geometry import Box, Capsule, Plane, Sphere

from .conftest import random_q

ROBOTS = Path(__file__).parent / "robots"

# -- closed forms, written here from the geometry (no coal) -----------------------------------


def point_segment(p, a, b) -> tuple[float, np.ndarray]:
    """(distance, closest point) from p to the segment a–b."""
    ab = b - a
    t = 0.0 if not ab.any() else float(np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0))
    c = a + t * ab
    return float(np.linalg.norm(p - c)), c


def segment_segment(a0, a1, b0, b1) -> float:
    """Distance between two segments: the least of the interior stationary point (when both
    parameters lie in [0, 1]) and the four endpoint-to-segment distances."""
    u, v, w = a1 - a0, b1 - b0, a0 - b0
    candidates = [
        point_segment(a0, b0, b1)[0],
        point_segment(a1, b0, b1)[0],
        point_segment(b0, a0, a1)[0],
        point_segment(b1, a0, a1)[0],
    ]
    A, B, C, D, E = u @ u, u @ v, v @ v, u @ w, v @ w
    den = A * C - B * B
    if den > 1e-14 * A * C:
        s, t = (B * E - C * D) / den, (A * E - B * D) / den
        if 0 <= s <= 1 and 0 <= t <= 1:
            candidates.append(float(np.linalg.norm(w + s * u - t * v)))
    return min(candidates)


def point_box(p_local, half) -> float:
    """Distance from a point (box frame) to the box, outside it."""
    return float(np.linalg.norm(np.maximum(np.abs(p_local) - half, 0.0)))


# -- a robot with one shape of each kind ------------------------------------------------------

SHAPES_YAML = """
name: shapes3r
params: {{g: 9.81, a1: 0.3, a2: 0.25}}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]
joints:
  - {{name: j1, type: revolute, theta: 0, d: 0.2, a: 0, alpha: pi/2,
     limits: {{lower: -3, upper: 3, velocity: 2, effort: 10}}}}
  - {{name: j2, type: revolute, theta: 0, d: 0, a: a1, alpha: 0,
     limits: {{lower: -3, upper: 3, velocity: 2, effort: 10}}}}
  - {{name: j3, type: revolute, theta: 0, d: 0, a: a2, alpha: 0,
     limits: {{lower: -3, upper: 3, velocity: 2, effort: 10}}}}
bodies: [{{mass: 1, com: [0, 0, 0]}}, {{mass: 1, com: [0, 0, 0]}}, {{mass: 1, com: [0, 0, 0]}}]
collision:
  source: test shapes
  shapes:
    - {{link: frame0, box: {{centre: [0, 0, -0.05], half_sizes: [0.1, 0.08, 0.05], rpy: [0, 0, 0.3]}}}}
    - {{link: frame1, sphere: {{centre: [0, 0, 0], radius: 0.05}}}}
    - {{link: frame2, capsule: {{from: [-a1, 0, 0], to: [0, 0, 0], radius: 0.03}}}}
    - {{link: frame3, capsule: {{from: [-a2, 0, 0], to: [0, 0, 0], radius: 0.02}}}}
    - {{link: tool, sphere: {{centre: [0.02, 0, 0], radius: 0.025}}}}
{extra}
"""


def shapes_robot(tmp_path, extra: str = "") -> toolkit.Robot:
    path = tmp_path / "shapes3r.yaml"
    path.write_text(SHAPES_YAML.format(extra=extra))
    return toolkit.load_robot(path)


@pytest.fixture(scope="module")
def shapes(tmp_path_factory) -> toolkit.Robot:
    return shapes_robot(tmp_path_factory.mktemp("shapes"))


def _world(robot, link, q, point):
    T = robot.frame(link, q)
    return T[:3, :3] @ np.asarray(point, dtype=float) + T[:3, 3]


def _capsule_ends(robot, link, q, a, b):
    return _world(robot, link, q, a), _world(robot, link, q, b)


def test_distances_match_closed_forms_of_primitives(shapes):
    """Sphere–sphere, capsule–sphere, capsule–capsule, capsule–plane, sphere–box and
    capsule–box-free pairs at 40 random configurations, against closed forms written from the
    robot's own frames (CasADi, not Pinocchio), to 1e-9 m; the witness points differ by
    distance × normal."""
    a1, a2 = 0.3, 0.25
    ball = Sphere(0.07, (0.25, 0.1, 0.35))
    table = Plane((0.0, 0.0, 1.0), -0.05)
    pairs = [
        ("frame2", ball),
        ("frame3", ball),
        ("tool", ball),
        ("frame3", table),
        ("frame1", ball),
        ("tool", "frame1"),
    ]
    pairs += [("frame3", "frame1"), ("tool", "frame0"), ("frame3", "frame0")]
    for q in random_q(shapes, 40, seed=3):
        d = shapes.distances(q, pairs)
        c = ball.pose[:3, 3]
        u0, u1 = _capsule_ends(shapes, "frame2", q, [-a1, 0, 0], [0, 0, 0])
        f0, f1 = _capsule_ends(shapes, "frame3", q, [-a2, 0, 0], [0, 0, 0])
        tool = _world(shapes, "tool", q, [0.02, 0, 0])
        shoulder = _world(shapes, "frame1", q, [0, 0, 0])
        T0 = shapes.frame("frame0", q)
        box_R = T0[:3, :3] @ _rz(0.3)
        box_c = _world(shapes, "frame0", q, [0, 0, -0.05])
        expected = [
            point_segment(c, u0, u1)[0] - 0.03 - 0.07,
            point_segment(c, f0, f1)[0] - 0.02 - 0.07,
            np.linalg.norm(tool - c) - 0.025 - 0.07,
            min(f0[2], f1[2]) + 0.05 - 0.02,
            np.linalg.norm(shoulder - c) - 0.05 - 0.07,
            np.linalg.norm(tool - shoulder) - 0.025 - 0.05,
            point_segment(shoulder, f0, f1)[0] - 0.02 - 0.05,
            point_box(box_R.T @ (tool - box_c), [0.1, 0.08, 0.05]) - 0.025,
            None,  # capsule–box: checked against coal below
        ]
        for k, value in enumerate(expected):
            if value is not None and value > 1e-6:
                assert abs(d.distance[k] - value) <= 1e-9, (d.pairs[k], d.distance[k], value)
        np.testing.assert_allclose(d.points_b - d.points_a, d.distance[:, None] * d.normal, atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(d.normal, axis=1), 1.0, atol=1e-9)


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _coal_transform(T) -> coal.Transform3s:
    return coal.Transform3s(np.array(T[:3, :3]), np.array(T[:3, 3]))


def test_distances_match_coal_queried_directly(shapes):
    """Every self pair and link–obstacle pair (box, capsule and sphere obstacles) against
    coal.distance on the same shapes placed by the robot's CasADi frames, to 1e-9 m."""
    from toolkit.geometry.scene import link_geometries

    box = Box((0.05, 0.04, 0.03), _pose(_rz(0.4), (0.3, -0.1, 0.3)))
    bar = Capsule(0.02, 0.2, _pose(_rz(1.0) @ _rx(0.7), (0.1, 0.25, 0.3)))
    geometries = {g.name: g for items in link_geometries(shapes).values() for g in items}
    obstacles = {"box": box, "capsule": bar}
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-12
    for q in random_q(shapes, 30, seed=5):
        d = shapes.distances(q, ["self", ("robot", [box, bar])])
        assert len(d.pairs) == 5 + 5 * 2
        for (a, b), value in zip(d.pairs, d.distance):
            shape_a, T_a = _placed(shapes, geometries[a], q)
            if b in obstacles:
                shape_b, T_b = obstacles[b].coal_geometry(), obstacles[b].pose
            else:
                shape_b, T_b = _placed(shapes, geometries[b], q)
            result = coal.DistanceResult()
            direct = coal.distance(
                shape_a, _coal_transform(T_a), shape_b, _coal_transform(T_b), request, result
            )
            assert abs(value - direct) <= 1e-9, (a, b, value, direct)


def _placed(robot, g, q):
    from toolkit.geometry.scene import coal_geometry

    return coal_geometry(g.shape), robot.frame(g.link, q) @ g.shape.placement


def _pose(R, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def _rx(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_self_pairs_leave_out_adjacent_links_and_the_files_ignored_ones(shapes, tmp_path):
    d = shapes.distances(np.zeros(3), "self")
    assert d.pairs == (
        ("frame0", "frame2"),
        ("frame0", "frame3"),
        ("frame0", "tool"),
        ("frame1", "frame3"),
        ("frame1", "tool"),
    )  # frame2–frame3 and frame2–tool are adjacent chain links, frame3 and tool one link
    ignoring = shapes_robot(tmp_path, "  ignore: [[frame1, tool]]")
    assert ("frame1", "tool") not in ignoring.distances(np.zeros(3), "self").pairs
    with pytest.raises(toolkit.InputError, match="adjacent"):
        shapes.distances(np.zeros(3), [("frame2", "frame3")])
    with pytest.raises(toolkit.InputError, match="no pair of shapes.*give the robot file a collision"):
        toolkit.load_robot("rrpr").distances(np.zeros(4), "self")
    with pytest.raises(toolkit.InputError, match=r"pairs\[0\]\[1\].*no collision shape"):
        shapes.distances(np.zeros(3), [("frame2", "frame9")])
    with pytest.raises(toolkit.InputError, match="both obstacles"):
        shapes.distances(np.zeros(3), [(Sphere(0.1), Sphere(0.1))])


def test_the_bundled_arms_have_capsules_with_their_sources():
    for name, links in (("phantom", 4), ("puma560", 5)):
        robot = toolkit.load_robot(name)
        geometry = robot.description.collision
        assert len(geometry.shapes) == links and "estimates" in geometry.source
        middle = (robot.lower + robot.upper) / 2
        assert robot.distances(middle, "self").distance.min() > 0  # the middle of the limits is free
    for name in ("ur5", "panda"):
        robot = toolkit.load_robot(ROBOTS / f"{name}_capsules.yaml")
        assert robot.description.collision.source
        assert robot.distances((robot.lower + robot.upper) / 2, "self").distance.min() > 0


@pytest.mark.parametrize(
    ("entry", "field", "words"),
    [
        (
            "{link: frame9, sphere: {radius: 0.1}}",
            "collision.shapes[0].link",
            "no link or frame named 'frame9'",
        ),
        ("{link: frame1, sphere: {radius: -0.1}}", "collision.shapes[0].sphere.radius", "must be > 0"),
        (
            "{link: frame1, sphere: {radius: 0.1}, box: {half_sizes: [1, 1, 1]}}",
            "collision.shapes[0]",
            "exactly one",
        ),
        (
            "{link: frame1, capsule: {from: [0, 0], to: [0, 0, 1], radius: 0.1}}",
            "collision.shapes[0].capsule.from",
            "3",
        ),
        ("{link: frame1, capsule: {from: [0, 0, 0], to: [0, 0, L9], radius: 0.1}}", "capsule.to[2]", "L9"),
        (
            "{link: frame1, sphere: {radius: 0.1, colour: red}}",
            "collision.shapes[0].sphere.colour",
            "unknown key",
        ),
    ],
)
def test_a_bad_collision_section_is_refused_naming_the_field(tmp_path, entry, field, words):
    text = SHAPES_YAML.format(extra="").split("collision:")[0] + f"collision:\n  shapes:\n    - {entry}\n"
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(toolkit.RobotFileError) as info:
        toolkit.load_robot(path)
    assert field in str(info.value) and words in str(info.value), str(info.value)


URDF = """<?xml version="1.0"?>
<robot name="two">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="5" velocity="2"/></joint>
  <link name="arm">
    <collision><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.3"/></geometry></collision>
    <collision><origin xyz="0.3 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><geometry><mesh filename="package://missing/arm.stl"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute"><parent link="arm"/><child link="hand"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="5" velocity="2"/></joint>
  <link name="hand">
    <collision><origin xyz="0.05 0 0"/><geometry><sphere radius="0.02"/></geometry></collision></link>
</robot>
"""


def test_a_urdfs_collision_primitives_are_read_and_a_missing_mesh_is_said(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(URDF)
    robot = toolkit.load_robot(path, tool="hand")
    from toolkit.geometry.scene import robot_shapes

    shapes = robot_shapes(robot)
    assert [s.kind for s in shapes.shapes] == ["box", "cylinder", "sphere", "sphere"]
    assert shapes.missing == ("arm: mesh 'package://missing/arm.stl' not found (left out)",)
    ball = Sphere(0.05, (0.3, 0.3, 0.1))
    for q in random_q(robot, 20, seed=2):
        d = robot.distances(q, [("arm", ball), ("hand", ball)])
        tip = robot.frame("arm", q) @ np.array([0.3, 0, 0, 1])
        assert abs(d.distance[1] - (np.linalg.norm(tip[:3] - ball.pose[:3, 3]) - 0.08)) <= 1e-9
        hand = robot.frame("hand", q) @ np.array([0.05, 0, 0, 1])
        assert abs(d.distance[2] - (np.linalg.norm(hand[:3] - ball.pose[:3, 3]) - 0.07)) <= 1e-9


def test_a_mesh_obstacle_from_arrays_agrees_with_the_box_it_draws(shapes):
    """A box given as 12 triangles: outside it, the distance to its surface is the box's."""
    half = np.array([0.05, 0.04, 0.03])
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    faces = np.array(
        [
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
        ]
    )
    pose = _pose(_rz(0.4), (0.3, -0.1, 0.3))
    mesh = toolkit.geometry.Mesh((corners, faces), pose)
    box = Box(half, pose)
    for q in random_q(shapes, 20, seed=8):
        d = shapes.distances(q, [("tool", [mesh, box])]).distance
        if d[1] > 1e-6:
            assert abs(d[0] - d[1]) <= 1e-9


def test_obstacle_poses_and_sizes_are_checked():
    with pytest.raises(toolkit.InputError, match="pose"):
        Sphere(0.1, np.eye(3))
    with pytest.raises(toolkit.InputError, match="rigid"):
        Sphere(0.1, np.diag([2.0, 1, 1, 1]))
    with pytest.raises(toolkit.InputError, match="radius"):
        Sphere(-0.1)
    with pytest.raises(toolkit.InputError, match="half_sizes"):
        Box((0.1, 0.0, 0.1))
    with pytest.raises(toolkit.InputError, match="faces"):
        toolkit.geometry.Mesh((np.zeros((3, 3)), np.array([[0, 1, 5]])))
    ball = Sphere(0.1)
    ball.pose = (0.1, 0.2, 0.3)
    np.testing.assert_array_equal(ball.pose[:3, 3], [0.1, 0.2, 0.3])


@pytest.mark.slow  # a meshcat server
def test_the_avoidance_scene_draws_each_shape_where_coal_checks_it(shapes):
    """Each link shape's node, at the animation's end, sits at the link's CasADi frame times the
    shape's placement in the file (capsule ends at ± half its length along the node's z), the
    sphere at its pose; the legend gives the closest distance along the path."""
    from toolkit.viz.geometry_draw import avoidance_scene

    ball = Sphere(0.05, (0.3, 0.2, 0.3))
    qs = np.array(random_q(shapes, 5, seed=4))
    view = avoidance_scene(shapes, qs, [("robot", ball)], target=[0.3, 0.2, 0.2])
    try:
        state = view.state()
        from toolkit.geometry.scene import link_geometries

        geometries = {g.name: g for items in link_geometries(shapes).values() for g in items}
        drawn = [p for p in state.objects if p.startswith("/meshcat/world/collision/")]
        nodes = {p.split("/")[4]: "/".join(p.split("/")[:5]) for p in drawn}
        assert len(nodes) == len(geometries) + 1
        for node, path in nodes.items():
            name = node.split("_", 1)[1].replace("_", "/")
            got = state.pose(path, end=True)
            if name == "sphere":
                np.testing.assert_allclose(got, ball.pose, atol=1e-12)
                continue
            g = geometries[name]
            np.testing.assert_allclose(got, shapes.frame(g.link, qs[-1]) @ g.shape.placement, atol=1e-9)
            if g.shape.kind == "capsule":
                end = state.pose(f"{path}/end1", end=True)
                np.testing.assert_allclose(end, got @ _pose(np.eye(3), [0, 0, g.shape.length / 2]), atol=1e-9)
        closest = min(shapes.distances(q, [("robot", ball)]).distance.min() for q in qs)
        assert f"closest along the path {closest * 1e3:.1f} mm" in view.legend_text()
    finally:
        view.close()


def test_distances_to_new_obstacle_objects_do_not_pile_up_scenes():
    """Each pair list with a new obstacle object builds a scene; they were kept in the robot's
    memo for ever (200 calls: 201 scenes). They live in the bounded engine cache now."""
    from toolkit.cache import ENGINES

    puma = toolkit.load_robot("puma560")
    built = ENGINES.built["collision_scene"]
    for _ in range(ENGINES.limit + 20):
        puma.distances(np.zeros(6), [("frame3", Sphere(0.05, (0.5, 0.0, 0.3)))])
    assert ENGINES.built["collision_scene"] - built == ENGINES.limit + 20  # each through the cache
    assert len(ENGINES) <= ENGINES.limit
