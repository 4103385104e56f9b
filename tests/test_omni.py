"""The real PHANTOM Omni: against its URDF through Pinocchio, against the sheet's model, its
parallelogram row and its published figures."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.bundled import robots_dir
from toolkit.consistency import random_configurations


@pytest.fixture(scope="module")
def omni() -> toolkit.Robot:
    return toolkit.load_robot("omni")


def test_omni_is_its_urdf_joint_values_and_tip(omni):
    assert omni.joint_names == ["waist", "shoulder", "elbow"] and omni.dof == 3
    assert omni.description.tool_link == "tip" and omni.description.urdf_file.endswith("omni.urdf")
    assert {"base", "torso", "upper_arm", "lower_arm", "tip", "tool"} <= set(omni.frame_names)


@pytest.mark.slow
def test_omni_against_its_urdf_through_pinocchio(omni):
    """Pinocchio reads omni.urdf itself; its `tip` frame is the Omni's tool, to 1e-12."""
    model = pin.buildModelFromUrdf(str(robots_dir() / "omni.urdf"))
    model.gravity.linear = np.array([0.0, 0.0, -omni.params["g"]])
    data = model.createData()
    tip = model.getFrameId("tip")
    assert list(model.names)[1:] == omni.joint_names
    for q in random_configurations(omni, 1000, seed=3):
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(omni.fk(q), data.oMf[tip].homogeneous, atol=1e-12)
        J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)[:3]
        np.testing.assert_allclose(omni.jacobian(q), J, atol=1e-12)
        np.testing.assert_allclose(omni.gravity(q), pin.computeGeneralizedGravity(model, data, q), atol=1e-12)


def test_tip_at_zero_from_the_urdf_figures(omni):
    """q = 0: the upper arm along +y, the lower arm turned by −1.5 rad; the 7.5 mm offsets cancel."""
    expected = [
        -0.0075 + 0.0075,
        0.134 + (0.080 + 0.0525) * np.cos(-1.5),
        0.090 + 0.035 + 0.1325 * np.sin(-1.5),
    ]
    np.testing.assert_allclose(omni.position([0, 0, 0]), expected, atol=1e-15)


def test_omni_is_the_sheets_phantom_with_l1_zero_and_theta3_elbow_minus_1_5(omni):
    sheet = toolkit.load_robot("phantom", params={"L1": 0.0})
    phantom = toolkit.load_robot("phantom")
    L1 = phantom.params["L1"]
    for q in random_configurations(omni, 300, seed=4):
        theta = q - [0.0, 0.0, 1.5]
        np.testing.assert_allclose(omni.position(q), sheet.position(theta), atol=1e-12)
        # the sheet's own arm is L1 = 7.5 mm off, along the shoulder axis (c1, s1, 0)
        shift = phantom.position(theta) - omni.position(q)
        np.testing.assert_allclose(shift, -L1 * np.array([np.cos(q[0]), np.sin(q[0]), 0.0]), atol=1e-12)
    assert L1 == 0.0075


def test_parallelogram_row_couples_shoulder_and_elbow(omni):
    (row,) = omni.joint_constraints
    assert isinstance(row, toolkit.LinearJointLimit) and row.name == "parallelogram"
    np.testing.assert_array_equal(row.G, [[0.0, 1.0, 1.0]])
    assert (row.lower[0], row.upper[0]) == (-0.81, 1.25)
    assert "joint 3 - joint 2" in row.source and "omni.urdf" in row.source
    # the box alone would admit these; the parallelogram does not
    assert omni.within_limits([0.0, 1.7, 1.0]) is False  # shoulder + elbow = 2.7 > 1.25
    assert omni.within_limits([0.0, 0.2, -1.2]) is False  # −1.0 < −0.81
    assert omni.within_limits([0.0, 1.5, -2.0])  # −0.5: inside, though elbow is below the URDF's −0.81
    assert omni.within_limits([0.0, 0.0, 1.25]) and not omni.within_limits([0.0, 0.0, 1.25 + 1e-9])
    assert omni.within_limits([0.0, 0.0, 1.25 + 1e-9], tol=1e-8)


def test_closed_form_ik_respects_the_parallelogram(omni):
    for q in random_configurations(omni, 200, seed=5):
        solutions = omni.ik(omni.position(q), q_hint=q)
        assert min(np.max(np.abs(s - q)) for s in solutions) < 1e-9
        assert all(omni.within_limits(s, 1e-10) for s in solutions)


def test_published_figures_are_in_the_file(omni):
    P = omni.params
    assert (P["peak_force"], P["continuous_force"], P["encoder_counts"]) == (3.3, 0.88, 15000)
    assert (P["max_stiffness"], P["max_damping"], P["workspace_radius"]) == (700.0, 5.0, 0.10)
    np.testing.assert_allclose(omni.effort_limit, [0.200, 0.350, 0.200])
    text = (robots_dir() / "omni.yaml").read_text()
    for words in ("CHAI3D", "OpenHaptics", "15,000 counts", "jhu-saw/sawSensablePhantom", "stand-in"):
        assert words in text, words


def test_phantom_says_how_it_differs_from_the_omni():
    head = (robots_dir() / "phantom.yaml").read_text().split("\nname:")[0]
    for words in ("robots/omni.yaml", "7.5 mm off", "elbow - 1.5", "parallelogram"):
        assert words in head, words


@pytest.mark.slow
def test_omni_singular_set_examples(omni):
    s = toolkit.singular_set(omni)
    equations = [f.equation for f in s.factors]
    assert equations == [
        "sin(elbow - 3/2) = 0",
        "268*cos(shoulder) + 265*cos(elbow + shoulder - 3/2) = 0",
    ]
    folded = s.factors[0].example
    assert np.isclose(folded[2], 1.5 - np.pi) and omni.within_limits(folded)
    for f in s.factors:
        assert omni.within_limits(f.example) and toolkit.singularity(omni, f.example).singular
