"""Unit tests of :class:`toolkit.robot.Robot`'s methods on the bundled arms.

References, each independent of the CasADi model under test: Pinocchio's own model of the same
file (forward kinematics, frame Jacobians, generalized gravity, potential energy), numpy products
of the sheet's DH rows, central finite differences, and values worked by hand for the limits.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.errors import InputError

NAMES = ["phantom", "rrpr", "puma560", "omni"]
H = 1e-6  # finite-difference step [rad or m]


@pytest.fixture(scope="module", params=NAMES)
def arm(request) -> toolkit.Robot:
    return toolkit.load_robot(request.param)


@pytest.fixture(scope="module")
def puma() -> toolkit.Robot:
    return toolkit.load_robot("puma560")


@pytest.fixture(scope="module")
def omni() -> toolkit.Robot:
    return toolkit.load_robot("omni")


def samples(robot: toolkit.Robot, n: int = 4, seed: int = 3) -> np.ndarray:
    return np.random.default_rng(seed).uniform(robot.lower, robot.upper, (n, robot.dof))


def pin_fk(model: pin.Model, q: np.ndarray, frame: str = "tool") -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(frame)].homogeneous


def dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH: Rz(θ) Tz(d) Tx(a) Rx(α)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]
    )


def phantom_fk(q: np.ndarray) -> np.ndarray:
    """The sheet's PHANTOM: base transform and the three DH rows of robots/phantom.yaml."""
    L0, L1, L2, L3 = 0.125, 0.0075, 0.134, 0.1325
    base = np.array([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, L0], [0, 0, 0, 1]], dtype=float)
    return base @ dh(q[0], 0, 0, math.pi / 2) @ dh(q[1], -L1, L2, 0) @ dh(q[2], 0, L3, 0)


def rrpr_fk(q: np.ndarray) -> np.ndarray:
    """The sheet's RRPR: base transform and the four DH rows of robots/rrpr.yaml."""
    L0, L1, L2, L3 = 0.50, 0.10, 0.20, 0.05
    base = np.array([[0, 0, 1, 0], [0, -1, 0, 0], [1, 0, 0, L0], [0, 0, 0, 1]], dtype=float)
    rows = [dh(q[0], -L1, 0, math.pi / 2), dh(q[1], L2, 0, -math.pi / 2), dh(0, q[2], -L3, 0)]
    rows.append(dh(q[3], 0, 0, 0))
    return base @ rows[0] @ rows[1] @ rows[2] @ rows[3]


def fd_jacobian(f, q: np.ndarray) -> np.ndarray:
    cols = []
    for k in range(len(q)):
        e = np.zeros(len(q))
        e[k] = H
        cols.append((f(q + e) - f(q - e)) / (2 * H))
    return np.array(cols).T


# -- fk, position, frames ------------------------------------------------------------------
def test_fk_matches_pinocchio(arm):
    model = arm.pinocchio()
    for q in samples(arm):
        np.testing.assert_allclose(arm.fk(q), pin_fk(model, q), atol=1e-12)


@pytest.mark.parametrize("name, reference", [("phantom", phantom_fk), ("rrpr", rrpr_fk)])
def test_fk_matches_the_sheets_dh_product(name, reference):
    robot = toolkit.load_robot(name)
    for q in samples(robot):
        np.testing.assert_allclose(robot.fk(q), reference(q), atol=1e-12)


def test_phantom_position_at_zero_is_the_stretched_arm(phantom):
    # θ = 0: the base turns x0 to world y; the arm lies along world y at the shoulder height, and
    # d2 = -L1 along z1 = -y0 is +L1 along y0, that is world -x
    p = phantom.position([0.0, 0.0, 0.0])
    np.testing.assert_allclose(p, [-0.0075, 0.134 + 0.1325, 0.125], atol=1e-12)


def test_position_is_the_translation_of_fk(arm):
    for q in samples(arm):
        assert arm.position(q).shape == (3,)
        np.testing.assert_allclose(arm.position(q), arm.fk(q)[:3, 3], atol=1e-14)


def test_frames_end_with_the_tool_and_follow_the_joint_axes(arm):
    model = arm.pinocchio()
    data = model.createData()
    for q in samples(arm, 2):
        frames = arm.frames(q)
        assert len(frames) == arm.dof + 1
        np.testing.assert_allclose(frames[-1], arm.fk(q), atol=1e-12)
        pin.forwardKinematics(model, data, q)
        for k in range(arm.dof):
            joint = data.oMi[k + 1]
            motion = model.joints[k + 1].shortname()
            local_axis = {"X": 0, "Y": 1, "Z": 2}[motion[-1]] if motion[-1] in "XYZ" else None
            if local_axis is None:  # an unaligned axis: read it from the joint model
                local_axis_vec = np.asarray(model.joints[k + 1].extract().axis).reshape(3)
            else:
                local_axis_vec = np.eye(3)[local_axis]
            axis = joint.rotation @ local_axis_vec
            z = frames[k][:3, 2]
            assert abs(abs(z @ axis) - 1) < 1e-9, (arm.name, k)
            # the frame's origin lies on the joint's axis line
            offset = frames[k][:3, 3] - joint.translation
            assert np.linalg.norm(np.cross(offset, axis)) < 1e-9, (arm.name, k)


def test_named_frame_matches_pinocchio(arm):
    model = arm.pinocchio()
    q = samples(arm, 1)[0]
    for name in arm.frame_names:
        np.testing.assert_allclose(arm.frame(name, q), pin_fk(model, q, name), atol=1e-12, err_msg=name)


def test_unknown_frame_name_is_refused(phantom):
    with pytest.raises(InputError) as info:
        phantom.frame("elbow_nowhere", [0.0, 0.5, 0.5])
    assert "frame1" in str(info.value)


# -- Jacobians --------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["analytic", "geometric"])
def test_jacobian_matches_finite_differences(arm, method):
    for q in samples(arm, 3):
        J = arm.jacobian(q, method=method)
        assert J.shape == (3, arm.dof)
        np.testing.assert_allclose(J, fd_jacobian(arm.position, q), atol=1e-7)


def test_jacobian_unknown_method_is_refused(phantom):
    with pytest.raises(InputError) as info:
        phantom.jacobian([0.0, 0.5, 0.5], method="numeric")
    assert info.value.field == "method"


def test_jacobian_pose_matches_pinocchio_and_finite_differences(arm):
    model = arm.pinocchio()
    data = model.createData()
    fid = model.getFrameId("tool")
    for q in samples(arm, 3):
        J6 = arm.jacobian_pose(q)
        assert J6.shape == (6, arm.dof)
        expected = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J6, expected, atol=1e-12)
        # angular rows: ω from R(q + h e_k) R(q)ᵀ ≈ I + [ω h]×, central differences
        R = arm.fk(q)[:3, :3]
        for k in range(arm.dof):
            e = np.zeros(arm.dof)
            e[k] = H
            W = (arm.fk(q + e)[:3, :3] - arm.fk(q - e)[:3, :3]) @ R.T / (2 * H)
            omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
            np.testing.assert_allclose(J6[3:, k], omega, atol=1e-7)
        np.testing.assert_allclose(J6[:3], arm.jacobian(q), atol=1e-12)


def test_rrpr_theta4_does_not_move_the_tool_point(rrpr):
    for q in samples(rrpr):
        np.testing.assert_allclose(rrpr.jacobian(q)[:, 3], 0.0, atol=1e-15)
    assert rrpr.moving_joints == (0, 1, 2)


# -- gravity ------------------------------------------------------------------------------------
def test_gravity_matches_pinocchio_and_the_gradient_of_the_potential(arm):
    model = arm.pinocchio()
    data = model.createData()

    def potential(q: np.ndarray) -> float:
        return float(pin.computePotentialEnergy(model, data, q))

    for q in samples(arm, 3):
        g = arm.gravity(q)
        assert g.shape == (arm.dof,)
        np.testing.assert_allclose(g, pin.computeGeneralizedGravity(model, data, q), atol=1e-10)
        grad = [(potential(q + H * e) - potential(q - H * e)) / (2 * H) for e in np.eye(arm.dof)]
        np.testing.assert_allclose(g, grad, atol=1e-6)


def test_rrpr_prismatic_gravity_is_the_weight_along_the_stroke(rrpr):
    # Joint 3 slides along the world's vertical when the prismatic axis points up
    q = np.array([0.3, 0.0, 0.2, 0.0])
    axis = rrpr.jacobian(q)[:, 2]  # ∂p/∂d3: the unit prismatic axis in world
    assert abs(np.linalg.norm(axis) - 1) < 1e-12
    m3, m4, g = 1.5, 0.0, 9.81
    # only bodies 3 and 4 ride on the stroke: ∂V/∂d3 = (m3 + m4) g a_z
    assert rrpr.gravity(q)[2] == pytest.approx((m3 + m4) * g * axis[2], abs=1e-10)


# -- limits ---------------------------------------------------------------------------------------
def test_within_limits_at_and_beyond_the_box(phantom):
    assert phantom.within_limits(phantom.lower)
    assert phantom.within_limits(phantom.upper)
    q = np.array(phantom.upper)
    q[1] += 1e-6
    assert not phantom.within_limits(q)
    assert phantom.within_limits(q, tol=2e-6)
    q = np.array(phantom.lower)
    q[0] -= 1e-3
    assert not phantom.within_limits(q, tol=1e-4)


def test_within_limits_refuses_a_negative_tolerance(phantom):
    with pytest.raises(InputError) as info:
        phantom.within_limits([0.0, 0.5, 0.5], tol=-1.0)
    assert info.value.field == "tol"


def test_within_limits_checks_the_omni_parallelogram(omni):
    # shoulder + elbow within [-0.81, 1.25], every joint inside its own box
    assert omni.within_limits([0.0, 1.0, 0.2])  # sum 1.2
    assert not omni.within_limits([0.0, 1.0, 0.3])  # sum 1.3 > 1.25
    assert not omni.within_limits([0.0, 0.0, -0.9])  # sum -0.9 < -0.81
    assert omni.within_limits([0.0, 1.0, 0.3], tol=0.06)


@pytest.mark.parametrize(
    "q, field",
    [([0.0, 0.5], "q"), ([0.0, 0.5, float("nan")], "q"), ("abc", "q"), ([0.0, 0.5, None], "q")],
)
def test_checked_q_refuses_bad_vectors(phantom, q, field):
    with pytest.raises(InputError) as info:
        phantom.checked_q(q)
    assert info.value.field == field


def test_checked_q_names_the_argument_and_returns_floats(phantom):
    with pytest.raises(InputError) as info:
        phantom.checked_q([1, 2], name="q_hint")
    assert info.value.field == "q_hint"
    q = phantom.checked_q([0, 1, 2])
    assert q.dtype == np.float64 and q.tolist() == [0.0, 1.0, 2.0]


def test_bad_q_is_refused_by_every_evaluation(phantom):
    for method in (phantom.fk, phantom.position, phantom.jacobian, phantom.jacobian_pose, phantom.gravity):
        with pytest.raises(InputError):
            method([0.0, 0.0])


def test_wrap_into_limits_by_hand(rrpr, phantom):
    q = np.array([0.5 + 2 * math.pi, -0.5 - 4 * math.pi, 0.1, 3.0 - 2 * math.pi])
    np.testing.assert_allclose(rrpr.wrap_into_limits(q), [0.5, -0.5, 0.1, 3.0], atol=1e-12)
    # a prismatic joint is not wrapped: outside its stroke is None
    assert rrpr.wrap_into_limits(np.array([0.0, 0.0, 0.5, 0.0])) is None
    # round-off beyond a limit is snapped onto it, more is not a solution
    snapped = rrpr.wrap_into_limits(np.array([0.0, 0.0, -1e-12, 0.0]))
    assert snapped is not None and snapped[2] == 0.0
    assert rrpr.wrap_into_limits(np.array([0.0, 0.0, -1e-6, 0.0])) is None
    # the PHANTOM's shoulder 0..1.75: 2.0 is outside for every turn
    assert phantom.wrap_into_limits(np.array([0.0, 2.0, 0.0])) is None
    assert phantom.wrap_into_limits(np.array([0.0, 1.0, 0.5 + 2 * math.pi]))[2] == pytest.approx(0.5)
    assert phantom.wrap_into_limits(np.array([float("nan"), 1.0, 0.5])) is None


def test_wrap_into_limits_over_a_turn_picks_the_nearest_to_the_reference(puma):
    # the Puma's q6 spans ±4.64 rad (more than 2π): 3.0 and 3.0 − 2π ≈ −3.28 are both inside
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 3.0])
    assert puma.wrap_into_limits(q)[5] == pytest.approx(3.0 - 2 * math.pi)  # the lowest
    near_high = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 2.5])
    near_low = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -4.0])
    assert puma.wrap_into_limits(q, near_high)[5] == pytest.approx(3.0)
    assert puma.wrap_into_limits(q, near_low)[5] == pytest.approx(3.0 - 2 * math.pi)
    # 1.0 − 2π is below −4.64: 1.0 is the only angle, whatever the reference
    q[5] = 1.0
    assert puma.wrap_into_limits(q, near_low)[5] == pytest.approx(1.0)


def test_wrap_into_limits_rows_by_hand(rrpr):
    rows = np.array(
        [
            [0.5 + 2 * math.pi, -0.5 - 4 * math.pi, 0.1, 3.0 - 2 * math.pi],
            [0.0, 0.0, 0.5, 0.0],
            [0.0, 0.0, -1e-12, 0.0],
            [float("nan"), 0.0, 0.1, 0.0],
        ]
    )
    wrapped, inside = rrpr.wrap_into_limits_rows(rows)
    assert inside.tolist() == [True, False, True, False]
    np.testing.assert_allclose(wrapped[0], [0.5, -0.5, 0.1, 3.0], atol=1e-12)
    assert wrapped[2, 2] == 0.0
    np.testing.assert_array_equal(rows[1], [0.0, 0.0, 0.5, 0.0])  # the input is not written
    wrapped3, inside3 = rrpr.wrap_into_limits_rows(rows.reshape(2, 2, 4))
    assert inside3.shape == (2, 2) and inside3.ravel().tolist() == inside.tolist()


# -- closed-form IK -------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["phantom", "rrpr", "omni"])
def test_ik_of_a_point_finds_the_configuration_and_only_true_solutions(name):
    robot = toolkit.load_robot(name)
    model = robot.pinocchio()
    for q in samples(robot, 3, seed=5):
        if not robot.within_limits(q):
            continue
        p = pin_fk(model, q)[:3, 3]
        solutions = robot.ik(p, q_hint=q)
        assert solutions, (name, q)
        for s in solutions:
            assert robot.within_limits(s, tol=1e-9)
            np.testing.assert_allclose(pin_fk(model, s)[:3, 3], p, atol=1e-9)
        moving = list(robot.moving_joints)
        assert min(np.abs(s[moving] - q[moving]).max() for s in solutions) < 1e-7


def test_ik_of_an_unreachable_point_is_empty(phantom):
    assert phantom.ik([1.0, 1.0, 1.0]) == []


def test_ik_of_a_pose_finds_the_configuration(puma):
    model = puma.pinocchio()
    for q in samples(puma, 3, seed=7):
        T = pin_fk(model, q)
        solutions = puma.ik(T, q_hint=q)
        assert solutions
        for s in solutions:
            np.testing.assert_allclose(pin_fk(model, s), T, atol=1e-8)
            assert puma.within_limits(s, tol=1e-9)
        assert min(np.abs(s - q).max() for s in solutions) < 1e-6


def test_ik_refuses_a_target_of_the_other_kind(phantom, puma):
    with pytest.raises(InputError) as info:
        phantom.ik(np.eye(4))
    assert info.value.field == "p"
    with pytest.raises(InputError) as info:
        puma.ik([0.3, 0.1, 0.5])
    assert info.value.field == "T"
    with pytest.raises(InputError) as info:
        phantom.ik([0.1, 0.1, 0.1], q_hint=[0.0])
    assert info.value.field == "q_hint"


def test_pinocchio_is_a_new_model_of_the_same_arm(arm):
    a, b = arm.pinocchio(), arm.pinocchio()
    assert a is not b
    assert a.nq == arm.dof and a.nv == arm.dof
    names = {f.name for f in a.frames}
    assert set(arm.frame_names) <= names
    np.testing.assert_allclose(a.lowerPositionLimit, arm.lower)
    np.testing.assert_allclose(a.upperPositionLimit, arm.upper)
