"""The general chain: modified DH against standard DH, the tool transform, named frames, joint
constraints in robot files, the closed-form registry."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import toolkit
from toolkit.closed_form import ClosedForm, families, registry

from .conftest import random_q

# The same planar-then-spatial 3R arm in both conventions. Standard DH rows (θ, d, a, α):
# (q1, 0.2, 0, π/2), (q2, 0, 0.3, 0), (q3, 0, 0.25, 0). Modified DH (Craig) shifts a and α one
# row down: (α0, a0, θ1, d1) = (0, 0, q1, 0.2), (π/2, 0, q2, 0), (0, 0.3, q3, 0), and the last
# a = 0.25 becomes the tool transform Tx(0.25).
SDH = """
name: sdh3r
params: {g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: 0.2, a: 0, alpha: pi/2,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q2, type: revolute, theta: 0, d: 0, a: 0.3, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q3, type: revolute, theta: 0, d: 0, a: 0.25, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
bodies: [{mass: 1, com: [-0.1, 0, 0]}, {mass: 2, com: [-0.15, 0, 0]}, {mass: 1.5, com: [-0.1, 0.01, 0]}]
joint_constraints:
  - {name: elbow_up, coefficients: [0, 1, 1], lower: -1.0, upper: .inf, source: "ours, for the test"}
"""

MDH = """
name: mdh3r
convention: mdh
params: {g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
tool: [[1, 0, 0, 0.25], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: 0.2, a: 0, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q2, type: revolute, theta: 0, d: 0, a: 0, alpha: pi/2,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q3, type: revolute, theta: 0, d: 0, a: 0.3, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
bodies: [{mass: 1, com: [0, 0, 0]}, {mass: 2, com: [0.15, 0, 0]}, {mass: 1.5, com: [0.15, 0.01, 0]}]
"""


@pytest.fixture()
def arms(tmp_path):
    out = []
    for name, text in (("sdh", SDH), ("mdh", MDH)):
        path = tmp_path / f"{name}.yaml"
        path.write_text(text)
        out.append(toolkit.load_robot(path))
    return out


def _forward(q):
    """The arm written from its figure: shoulder 0.2 up, links 0.3 and 0.25 in the vertical plane
    turned by q1."""
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    r = 0.3 * np.cos(q[1]) + 0.25 * np.cos(q[1] + q[2])
    z = 0.2 + 0.3 * np.sin(q[1]) + 0.25 * np.sin(q[1] + q[2])
    return np.array([r * c1, r * s1, z])


def test_modified_and_standard_dh_give_the_arm_of_the_figure(arms):
    sdh, mdh = arms
    assert (sdh.description.convention, mdh.description.convention) == ("dh", "mdh")
    for q in random_q(sdh, 100):
        np.testing.assert_allclose(sdh.position(q), _forward(q), atol=1e-15)
        np.testing.assert_allclose(mdh.position(q), _forward(q), atol=1e-15)
        np.testing.assert_allclose(mdh.fk(q), sdh.fk(q), atol=1e-15)
        np.testing.assert_allclose(mdh.jacobian(q), sdh.jacobian(q), atol=1e-15)
        # the same bodies (centres of mass written in each convention's frames): same gravity
        np.testing.assert_allclose(mdh.gravity(q), sdh.gravity(q), atol=1e-13)
    for robot in arms:
        report = toolkit.check_consistency(robot, samples=50)
        assert report.ok, str(report)


def test_modified_dh_frames_are_the_joint_frames(arms):
    """Craig's frame i sits on joint i's axis: the drawing frames are frames 1..n, then the tool."""
    _, mdh = arms
    q = np.array([0.3, -0.4, 0.9])
    frames = mdh.frames(q)
    assert len(frames) == 4
    for i in (1, 2, 3):
        np.testing.assert_allclose(frames[i - 1][:3, 2], mdh.frame(f"frame{i}", q)[:3, 2], atol=1e-15)
        np.testing.assert_allclose(frames[i - 1][:3, 3], mdh.frame(f"frame{i}", q)[:3, 3], atol=1e-15)
    np.testing.assert_allclose(mdh.frame("frame0", q), np.eye(4))
    np.testing.assert_allclose(frames[-1], mdh.fk(q))


def test_named_frames_of_a_dh_file(phantom):
    assert phantom.frame_names == ["frame0", "frame1", "frame2", "frame3", "tool"]
    for q in random_q(phantom, 10):
        frames = phantom.frames(q)
        for i in range(4):
            np.testing.assert_allclose(phantom.frame(f"frame{i}", q), frames[i], atol=1e-15)
        np.testing.assert_allclose(phantom.frame("tool", q), phantom.fk(q), atol=0)
    f = phantom.casadi.frame("frame2")
    assert isinstance(f, ca.Function) and f.name_in() == ["q"] and f.size_out(0) == (4, 4)
    with pytest.raises(
        toolkit.InputError, match=r"^frame: unknown frame 'frame9' \(frames: frame0, .*, tool\)"
    ):
        phantom.casadi.frame("frame9")
    with pytest.raises(toolkit.InputError, match="^q: "):
        phantom.frame("tool", [0, 0])


def test_joint_constraints_of_a_dh_file(arms):
    sdh, _ = arms
    (row,) = sdh.joint_constraints
    assert isinstance(row, toolkit.LinearJointLimit)
    assert (row.name, row.source, row.upper[0]) == ("elbow_up", "ours, for the test", np.inf)
    assert sdh.within_limits([0, 0.5, -1.0]) and not sdh.within_limits([0, 0.5, -1.6])
    assert sdh.within_limits([0, 0.5, -1.6], tol=0.11)


def test_the_tool_transform_is_validated(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(MDH.replace("[[1, 0, 0, 0.25]", "[[2, 0, 0, 0.25]"))
    with pytest.raises(
        toolkit.RobotFileError, match=r"bad.yaml: tool: the rotation part must be orthonormal"
    ):
        toolkit.load_robot(path)
    path.write_text(MDH.replace("convention: mdh", "convention: craig"))
    with pytest.raises(toolkit.RobotFileError, match="bad.yaml: convention: "):
        toolkit.load_robot(path)


def test_closed_forms_come_from_a_registry():
    found = families()
    assert {"phantom", "rrpr", "omni"} <= set(found)
    for name, family in found.items():
        assert isinstance(family, ClosedForm) and family.name == name
    # a family is one module: the registry names none, the robot files' schema lists none
    source = inspect.getsource(registry)
    assert '"phantom"' not in source and '"rrpr"' not in source and '"omni"' not in source
    schema = "".join(p.read_text() for p in Path(toolkit.description.__file__).parent.glob("*.py"))
    assert re.search(r"Literal\[[^\]]*(phantom|rrpr)", schema) is None
    assert toolkit.load_robot("omni").closed_form is found["omni"]


def test_a_closed_form_family_needs_its_parameters(tmp_path):
    path = tmp_path / "no_l1.yaml"
    text = (toolkit.bundled.robots_dir() / "phantom.yaml").read_text()
    path.write_text(text.replace("closed_form: phantom", "closed_form: rrpr"))
    with pytest.raises(
        toolkit.RobotFileError, match="no_l1.yaml: params: the 'rrpr' closed forms need the parameters"
    ):
        toolkit.load_robot(path)


def test_a_robot_shared_by_threads_gives_the_single_threaded_results():
    from concurrent.futures import ThreadPoolExecutor

    robot = toolkit.load_robot("omni")
    Q = random_q(robot, 400, seed=3)

    def work(rows):
        return [
            (
                robot.position(q),
                robot.jacobian(q),
                robot.gravity(q),
                robot.frame("upper_arm", q),
                robot.within_limits(q),
            )
            for q in rows
        ]

    alone = work(Q)
    with ThreadPoolExecutor(4) as pool:
        shared = [r for part in pool.map(work, np.array_split(Q, 8)) for r in part]
    for a, b in zip(alone, shared):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
