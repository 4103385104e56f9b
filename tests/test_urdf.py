"""URDF in, URDF out: the chain from a URDF against Pinocchio's own reading and hand-written
forward models; errors naming the file and the element; to_urdf() round trips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import toolkit

from .conftest import random_q

# A tree: base -(fixed)- column -(revolute z)- arm -(fixed, turned)- elbow_mount -(prismatic,
# unaligned axis)- slider -(continuous about -y)- hand -(fixed)- tip, with a branch off the
# arm (a revolute "finger" off the chain, held at zero) and inertias on most links.
TREE = """<?xml version="1.0"?>
<robot name="tree">
  <link name="base"/>
  <joint name="mount" type="fixed"><parent link="base"/><child link="column"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0.3"/></joint>
  <link name="column"><inertial><origin xyz="0 0 0.1"/><mass value="2.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="turn" type="revolute"><parent link="column"/><child link="arm"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/><dynamics damping="0.1"/></joint>
  <link name="arm"><inertial><origin xyz="0.15 0 0" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
    <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="finger" type="revolute"><parent link="arm"/><child link="finger_link"/>
    <origin xyz="0.05 0.05 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="finger_link"><inertial><origin xyz="0 0.02 0"/><mass value="0.2"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="to_mount" type="fixed"><parent link="arm"/><child link="elbow_mount"/>
    <origin xyz="0.3 0 0" rpy="1.5707963267948966 0 0"/></joint>
  <link name="elbow_mount"/>
  <joint name="slide" type="prismatic"><parent link="elbow_mount"/><child link="slider"/>
    <origin xyz="0 0.02 0" rpy="0 0.4 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="0" upper="0.2" effort="50" velocity="0.5"/></joint>
  <link name="slider"><inertial><origin xyz="0 0 0.05"/><mass value="0.8"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="wrist" type="continuous"><parent link="slider"/><child link="hand"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 -1 0"/><limit effort="3" velocity="4"/></joint>
  <link name="hand"><inertial><origin xyz="0.03 0 0"/><mass value="0.3"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="to_tip" type="fixed"><parent link="hand"/><child link="tip"/>
    <origin xyz="0.08 0 0.01" rpy="0 0 0"/></joint>
  <link name="tip"/>
</robot>
"""

PLANAR = """<robot name="planar">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="5" velocity="1"/></joint>
  <link name="l1"/>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="5" velocity="1"/></joint>
  <link name="l2"/>
  <joint name="e" type="fixed"><parent link="l2"/><child link="end"/><origin xyz="0.3 0 0"/></joint>
  <link name="end"/>
</robot>
"""


@pytest.fixture()
def tree(tmp_path) -> Path:
    path = tmp_path / "tree.urdf"
    path.write_text(TREE)
    return path


def test_planar_urdf_against_its_forward_model(tmp_path):
    """p = (0.4 c1 + 0.3 c12, 0.4 s1 + 0.3 s12, 0), written by hand."""
    path = tmp_path / "planar.urdf"
    path.write_text(PLANAR)
    robot = toolkit.load_robot(path)  # the only leaf: end
    assert robot.joint_names == ["j1", "j2"] and robot.frame_names == ["base", "l1", "l2", "end", "tool"]
    for q in random_q(robot, 50):
        c1, s1, c12, s12 = np.cos(q[0]), np.sin(q[0]), np.cos(q.sum()), np.sin(q.sum())
        np.testing.assert_allclose(
            robot.position(q), [0.4 * c1 + 0.3 * c12, 0.4 * s1 + 0.3 * s12, 0], atol=1e-15
        )
        J = [[-0.4 * s1 - 0.3 * s12, -0.3 * s12], [0.4 * c1 + 0.3 * c12, 0.3 * c12], [0, 0]]
        np.testing.assert_allclose(robot.jacobian(q), J, atol=1e-15)


def test_tree_chain_against_pinocchio_reading_the_file(tree):
    robot = toolkit.load_robot(tree, tool="tip")
    assert robot.joint_names == ["turn", "slide", "wrist"]
    assert robot.joint_types == ["revolute", "prismatic", "revolute"]
    np.testing.assert_allclose(robot.lower, [-2, 0, -np.pi])
    np.testing.assert_allclose(robot.effort_limit, [10, 50, 3])
    assert robot.description.locked == ("finger",)
    assert {"base", "column", "arm", "finger_link", "elbow_mount", "slider", "hand", "tip", "tool"} == set(
        robot.frame_names
    )
    # Pinocchio's own parser, the branch locked at zero by hand, independent of ours
    full = pin.buildModelFromUrdf(str(tree))
    full.gravity.linear = np.array([0, 0, -9.81])
    data = full.createData()
    tip, finger = full.getFrameId("tip"), full.getJointId("finger")
    for q in random_q(robot, 200):
        q_full = pin.neutral(full)
        for name, value in zip(robot.joint_names, q):
            jid = full.getJointId(name)
            idx = full.joints[jid].idx_q
            if full.joints[jid].nq == 2:  # continuous: (cos, sin)
                q_full[idx : idx + 2] = [np.cos(value), np.sin(value)]
            else:
                q_full[idx] = value
        assert full.joints[finger].nq == 1 and q_full[full.joints[finger].idx_q] == 0
        pin.framesForwardKinematics(full, data, q_full)
        np.testing.assert_allclose(robot.fk(q), data.oMf[tip].homogeneous, atol=1e-12)
        for name in ("column", "arm", "finger_link", "slider", "hand"):
            fid = full.getFrameId(name, pin.FrameType.BODY)
            np.testing.assert_allclose(robot.frame(name, q), data.oMf[fid].homogeneous, atol=1e-12)
        # gravity of the chain's joints: the full model's, in its velocity coordinates
        g_full = pin.computeGeneralizedGravity(full, data, q_full)
        idx_v = [full.joints[full.getJointId(n)].idx_v for n in robot.joint_names]
        np.testing.assert_allclose(robot.gravity(q), g_full[idx_v], atol=1e-12)
    report = toolkit.check_consistency(robot, samples=100)
    assert report.ok, str(report)


def test_jacobian_of_a_urdf_chain_matches_finite_differences(tree):
    robot = toolkit.load_robot(tree, tool="tip")
    for q in random_q(robot, 30):
        h = 1e-6
        fd = np.array(
            [(robot.position(q + h * e) - robot.position(q - h * e)) / (2 * h) for e in np.eye(3)]
        ).T
        np.testing.assert_allclose(robot.jacobian(q), fd, atol=1e-8)
        np.testing.assert_allclose(robot.jacobian(q, "geometric"), robot.jacobian(q), atol=1e-14)


def _equal_robots(a: toolkit.Robot, b: toolkit.Robot, samples: int = 200) -> None:
    assert a.joint_names == b.joint_names and a.joint_types == b.joint_types
    for field in ("lower", "upper", "velocity_limit", "effort_limit"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    np.testing.assert_array_equal(
        [j.damping for j in a.description.joints], [j.damping for j in b.description.joints]
    )
    assert np.isclose(sum(x.mass for x in a.description.bodies), sum(x.mass for x in b.description.bodies))
    for q in random_q(a, samples):
        np.testing.assert_allclose(a.fk(q), b.fk(q), atol=1e-12)
        np.testing.assert_allclose(a.jacobian(q), b.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(a.gravity(q), b.gravity(q), atol=1e-12)
        for name in a.frame_names:
            np.testing.assert_allclose(a.frame(name, q), b.frame(name, q), atol=1e-12)


@pytest.mark.parametrize("name", toolkit.bundled_robots())
def test_to_urdf_loads_back_equal_to_the_bundled_robot(name, tmp_path):
    robot = toolkit.load_robot(name)
    path = tmp_path / f"{name}.urdf"
    path.write_text(robot.to_urdf())
    back = toolkit.load_robot(path, tool="tool")
    assert set(robot.frame_names) <= set(back.frame_names)
    _equal_robots(robot, back)


def test_to_urdf_of_a_urdf_robot_loads_back_equal(tree, tmp_path):
    robot = toolkit.load_robot(tree, tool="tip")
    path = tmp_path / "again.urdf"
    path.write_text(robot.to_urdf())
    _equal_robots(robot, toolkit.load_robot(path, tool="tool"))


def _broken(tmp_path: Path, old: str, new: str) -> Path:
    assert old in TREE, old
    path = tmp_path / "broken.urdf"
    path.write_text(TREE.replace(old, new, 1))
    return path


BROKEN = [
    ('rpy="0 0.4 0"', 'rpy="0 zero 0"', "joint[slide].origin.rpy", "expected 3 numbers"),
    ('xyz="0 0 0.3" rpy="0 0 0"', 'xyz="0 0 nan"', "joint[turn].origin.xyz", "finite"),
    (
        '<parent link="column"/><child link="arm"/>',
        '<parent link="colum"/><child link="arm"/>',
        "joint[turn].parent",
        "no link named 'colum'",
    ),
    ('type="prismatic"', 'type="floating"', "joint[slide].type", "cannot be on a serial chain"),
    ('type="prismatic"', 'type="sliding"', "joint[slide].type", "unknown joint type"),
    ('lower="0" upper="0.2"', 'lower="0.3" upper="0.2"', "joint[slide].limit.lower", "above the upper"),
    ('<axis xyz="0.6 0 0.8"/>', '<axis xyz="0 0 0"/>', "joint[slide].axis.xyz", "must not be zero"),
    ('<mass value="1.5"/>', '<mass value="-1.5"/>', "link[arm].inertial.mass.value", ">= 0"),
    ('<limit lower="-2" upper="2" effort="10" velocity="2"/>', "", "joint[turn].limit", "missing <limit>"),
    ('effort="50"', 'effort="0"', "joint[slide].limit.effort", "robot YAML"),
    ('<link name="hand">', '<link name="slider">', "link[slider]", "duplicate link"),
    ("</robot>", "", "line", "not valid XML"),
    # Python's float() reads these; Pinocchio's URDF parser refuses them (a traceback before)
    ('velocity="0.5"', 'velocity="\u0663"', "joint[slide].limit.velocity", "expected 1"),
    ('velocity="0.5"', 'velocity="1_0"', "joint[slide].limit.velocity", "expected 1"),
    (
        '<origin xyz="0.08 0 0.01" rpy="0 0 0"/></joint>',
        '<origin xyz="0.08 0 0.01" rpy="0 0 0"/><mimic joint="turn" multiplier="nan"/></joint>',
        "joint 'to_tip'.mimic.multiplier",
        "finite",
    ),
]


@pytest.mark.parametrize(("old", "new", "field", "words"), BROKEN, ids=[b[2] + ":" + b[3] for b in BROKEN])
def test_broken_urdf_names_file_and_element(tmp_path, old, new, field, words):
    path = _broken(tmp_path, old, new)
    with pytest.raises(toolkit.RobotFileError) as info:
        toolkit.load_robot(path, tool="tip")
    message = str(info.value)
    assert message.startswith(f"{path}: {field}"), message
    assert words in message and "\n" not in message


def test_tool_must_be_a_link(tree):
    with pytest.raises(toolkit.RobotFileError, match=r"tool: no link named 'hnd' \(links: base, column"):
        toolkit.load_robot(tree, tool="hnd")
    with pytest.raises(toolkit.RobotFileError, match="several leaf links"):
        toolkit.load_robot(tree)
    with pytest.raises(toolkit.RobotFileError, match="no movable joint"):
        toolkit.load_robot(tree, tool="column")


def test_a_yaml_pointing_at_a_urdf_adds_what_it_lacks(tree, tmp_path):
    yaml_path = tmp_path / "tree.yaml"
    yaml_path.write_text(
        f"""
name: tree_arm
urdf: {tree.name}
tool: hand
params: {{g: 9.8, kt: 0.05, reach: 0.4}}
joints:
  wrist: {{limits: {{lower: -1.0, upper: 1.5}}, damping: 0.02,
          actuator: {{torque_constant: kt, gear_ratio: 10, current_limit: 3 / (kt * 10)}}}}
  slide: {{limits: {{effort: 80}}}}
joint_constraints:
  - {{name: coupled, coefficients: {{turn: 1, wrist: -1}}, lower: -2.5, upper: .inf, source: ours}}
"""
    )
    robot = toolkit.load_robot(yaml_path)
    assert robot.name == "tree_arm" and robot.params["reach"] == 0.4
    assert robot.frame_names[-1] == "tool" and "tip" in robot.frame_names
    np.testing.assert_allclose(robot.lower, [-2, 0, -1.0])
    np.testing.assert_allclose(robot.effort_limit, [10, 80, 3])
    wrist = robot.description.joints[2]
    assert wrist.damping == 0.02 and np.isclose(wrist.current_limit, 6.0)
    (row,) = robot.joint_constraints
    assert isinstance(row, toolkit.LinearJointLimit) and row.name == "coupled" and row.source == "ours"
    np.testing.assert_array_equal(row.G, [[1, 0, -1]])
    assert robot.within_limits([0.0, 0.1, 1.0]) and not robot.within_limits([-2.0, 0.1, 1.0])
    report = toolkit.check_consistency(robot, samples=60)
    assert report.ok, str(report)
    model = robot.pinocchio()
    assert model.effortLimit[1] == 80.0 and model.gravity.linear[2] == -9.8


@pytest.mark.parametrize(
    ("text", "field", "words"),
    [
        ("joints: {elbow: {damping: 1}}", "joints.elbow", "no joint named 'elbow' on the chain"),
        ("joints: {wrist: {limits: {lower: 2, upper: 1}}}", "joints.wrist.limits.lower", "above the upper"),
        ("joints: {wrist: {colour: red}}", "joints.wrist.colour", "unknown key"),
        ("urdf: nowhere.urdf", "urdf", "no such URDF file"),
        (
            "closed_form: puma",
            "closed_form",
            "unknown closed-form family 'puma' (known: omni, phantom, rrpr)",
        ),
        (
            "joint_constraints: [{name: c, coefficients: [1, 0], lower: 0, upper: 1}]",
            "joint_constraints[0].coefficients",
            "expected 3 coefficients",
        ),
        (
            "joint_constraints: [{name: c, coefficients: {elbow: 1}, lower: 0, upper: 1}]",
            "joint_constraints[0].coefficients.elbow",
            "no joint named 'elbow'",
        ),
        (
            "joint_constraints: [{name: c, coefficients: [0, 0, 0], lower: 0, upper: 1}]",
            "joint_constraints[0].coefficients",
            "must not all be zero",
        ),
        (
            "joint_constraints: [{name: c, coefficients: [1, 0, 1], lower: 2, upper: 1}]",
            "joint_constraints[0].lower",
            "admit no joint values",
        ),
        (
            "joint_constraints: [{name: c, coefficients: [1, 0, .nan], lower: 0, upper: 1}]",
            "joint_constraints[0].coefficients[2]",
            "finite",
        ),
    ],
)
def test_broken_yaml_over_a_urdf(tree, tmp_path, text, field, words):
    path = tmp_path / "over.yaml"
    base = {"name": "x", "urdf": tree.name, "tool": "tip", "params": "{g: 9.81}"}
    key = text.split(":")[0]
    lines = [f"{k}: {v}" for k, v in base.items() if k != key] + [text]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(toolkit.RobotFileError) as info:
        toolkit.load_robot(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {field}: "), message
    assert words in message


def test_tool_argument_is_for_urdf_robots():
    with pytest.raises(toolkit.RobotFileError, match="tool= is for URDF robots"):
        toolkit.load_robot("phantom", tool="frame2")


def test_to_urdf_keeps_a_root_called_world(tmp_path):
    path = tmp_path / "world.urdf"
    path.write_text(TREE.replace('"base"', '"world"'))
    robot = toolkit.load_robot(path, tool="tip")
    assert robot.frame_names[0] == "world"
    again = tmp_path / "again.urdf"
    again.write_text(robot.to_urdf())
    back = toolkit.load_robot(again, tool="tool")
    assert set(robot.frame_names) <= set(back.frame_names)
    _equal_robots(robot, back, samples=50)
