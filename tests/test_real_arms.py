"""The UR5 and the Panda from example-robot-data (kinematic copies in tests/robots/, their
meshes removed): loaded as a user loads them, against Pinocchio's own reading of each file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import toolkit

from .conftest import random_q

ROBOTS = Path(__file__).parent / "robots"
ARMS = {"ur5": "tool0", "panda": "panda_hand"}


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request) -> tuple[toolkit.Robot, Path, str]:
    path = ROBOTS / f"{request.param}.urdf"
    return toolkit.load_robot(path, tool=ARMS[request.param]), path, ARMS[request.param]


def _full_q(model: pin.Model, robot: toolkit.Robot, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of its whole model: the chain's joints at q, the rest (the
    Panda's fingers) at their neutral values."""
    full = pin.neutral(model)
    for name, value in zip(robot.joint_names, q):
        full[model.joints[model.getJointId(name)].idx_q] = value
    return full


def test_kinematics_and_gravity_match_pinocchio_reading_the_file(arm):
    robot, path, tool = arm
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.linear = np.array([0.0, 0.0, -robot.description.gravity])
    data = model.createData()
    fid = model.getFrameId(tool)
    columns = [model.joints[model.getJointId(n)].idx_v for n in robot.joint_names]
    for q in random_q(robot, 100):
        qf = _full_q(model, robot, q)
        pin.computeJointJacobians(model, data, qf)
        pin.framesForwardKinematics(model, data, qf)
        np.testing.assert_allclose(robot.fk(q), data.oMf[fid].homogeneous, atol=1e-12)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, columns]
        np.testing.assert_allclose(robot.jacobian(q), J[:3], atol=1e-12)
        g = pin.computeGeneralizedGravity(model, data, qf)[columns]
        np.testing.assert_allclose(robot.gravity(q), g, atol=1e-10)


def test_pose_ik_reaches_poses_of_random_configurations(arm):
    """solve_ik on 40 poses of random configurations: each answer within the limits, reaching
    the pose by Pinocchio's FK to 1e-6 m and 1e-5 rad."""
    robot, path, tool = arm
    model = pin.buildModelFromUrdf(str(path))
    data, fid = model.createData(), model.getFrameId(tool)
    misses = 0
    for q in random_q(robot, 40, seed=7):
        T = robot.fk(q)
        result = toolkit.solve_ik(robot, T)
        if not result.converged:
            misses += 1
            continue
        assert robot.within_limits(result.q, tol=1e-12)
        pin.framesForwardKinematics(model, data, _full_q(model, robot, result.q))
        reached = data.oMf[fid]
        assert np.linalg.norm(reached.translation - T[:3, 3]) <= 1e-6
        assert np.linalg.norm(pin.log3(reached.rotation.T @ T[:3, :3])) <= 1e-5
    assert misses <= 1
