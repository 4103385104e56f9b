"""Against the Robotics Toolbox for Python's DH models (skipped when it is not installed):
forward model, Jacobian and gravity of the Puma 560 (our bundled file against the Toolbox's)
and of two more of its arms, written as robot files from the Toolbox's tables (the Stanford
arm, standard DH with a prismatic joint; the Panda, modified DH with a tool transform)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import toolkit
from toolkit.consistency import random_configurations

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

rtb = pytest.importorskip("roboticstoolbox", reason="roboticstoolbox-python not installed (the test extra)")

SAMPLES = 1000
TOL = 1e-12


def robot_file(arm) -> str:
    """A robot file (YAML) of a Toolbox DH arm, from its link table."""
    joints, bodies = [], []
    for k, link in enumerate(arm.links):
        prismatic = bool(link.isprismatic)
        lower, upper = (float(v) for v in link.qlim)
        joints.append(
            {
                "name": f"j{k + 1}",
                "type": "prismatic" if prismatic else "revolute",
                "theta": float(link.theta if prismatic else link.offset),
                "d": float(link.offset if prismatic else link.d),
                "a": float(link.a),
                "alpha": float(link.alpha),
                "limits": {"lower": lower, "upper": upper, "velocity": 1.0, "effort": 1e4},
            }
        )
        bodies.append({"mass": float(link.m), "com": [float(v) for v in link.r]})
    spec = {
        "name": arm.name.replace(" ", "_"),
        "convention": "mdh" if arm.mdh else "dh",
        "params": {"g": float(-arm.gravity[2])},
        "base": arm.base.A.tolist(),
        "joints": joints,
        "bodies": bodies,
    }
    if not np.allclose(arm.tool.A, np.eye(4)):
        spec["tool"] = arm.tool.A.tolist()
    return yaml.safe_dump(spec, sort_keys=False)


@pytest.fixture(scope="module", params=["Puma560", "Stanford", "Panda"])
def pair(request, tmp_path_factory):
    arm = getattr(rtb.models.DH, request.param)()
    if request.param == "Puma560":
        return arm, toolkit.load_robot("puma560")  # our bundled file, typed from the published table
    path = tmp_path_factory.mktemp("toolbox") / f"{request.param}.yaml"
    path.write_text(robot_file(arm))
    return arm, toolkit.load_robot(path)


def test_the_converted_arms_use_both_conventions(pair):
    arm, robot = pair
    assert robot.description.convention == ("mdh" if arm.mdh else "dh")
    assert robot.joint_types == ["prismatic" if link.isprismatic else "revolute" for link in arm.links]


def test_forward_model_jacobian_and_gravity_against_the_toolbox(pair):
    arm, robot = pair
    for q in random_configurations(robot, SAMPLES, seed=11):
        np.testing.assert_allclose(robot.fk(q), arm.fkine(q).A, atol=TOL, rtol=0)
        np.testing.assert_allclose(robot.jacobian(q), arm.jacob0(q)[:3], atol=TOL, rtol=0)
        np.testing.assert_allclose(robot.jacobian_pose(q), arm.jacob0(q), atol=TOL, rtol=0)
        np.testing.assert_allclose(robot.gravity(q), arm.gravload(q), atol=TOL, rtol=0)


def test_puma_file_has_the_toolbox_limits(pair):
    arm, robot = pair
    np.testing.assert_allclose(robot.lower, arm.qlim[0], atol=1e-15)
    np.testing.assert_allclose(robot.upper, arm.qlim[1], atol=1e-15)


def test_singular_set_examples_or_a_refusal_within_its_budget(pair):
    arm, robot = pair
    try:
        s = toolkit.singular_set(robot, budget=5.0)
    except toolkit.SolverError as exc:
        assert "budget" in str(exc) and "\n" not in str(exc)
        return
    assert s.factors or s.residual
    for f in s.factors:
        if f.example is not None:
            assert robot.within_limits(f.example)
            assert toolkit.singularity(robot, f.example).rank < s.rank
            # and the Toolbox's own Jacobian is singular there too
            sigma = np.linalg.svd(arm.jacob0(f.example)[:3], compute_uv=False)
            assert sigma[-1] < 1e-9 * sigma[0]
