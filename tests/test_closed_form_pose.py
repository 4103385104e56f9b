"""Closed forms of the tool pose found from the kinematics: the Puma 560 (a spherical wrist), the
UR5 as a DH file and as a URDF (three parallel axes); every candidate against the forward model,
every solution against a numerical IK, and what is not detected."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.batch import kinematics_batch
from toolkit.closed_form import detect, detectors, families
from toolkit.validation import RIGID_TOL, as_transform

from .test_any_arm import PLANAR_2R, UR5

ROBOTS = Path(__file__).parent / "robots"
POSES = 10_000


def _load(name: str, tmp_path_factory) -> toolkit.Robot:
    if name == "puma560":
        return toolkit.load_robot("puma560")
    if name == "ur5_urdf":
        return toolkit.load_robot(ROBOTS / "ur5.urdf", tool="tool0")
    path = tmp_path_factory.mktemp("arms") / "ur5.yaml"
    path.write_text(UR5)
    return toolkit.load_robot(path)


@pytest.fixture(scope="module", params=["puma560", "ur5_dh", "ur5_urdf"])
def arm(request, tmp_path_factory) -> toolkit.Robot:
    return _load(request.param, tmp_path_factory)


def _fk(robot: toolkit.Robot, Q: np.ndarray) -> np.ndarray:
    """The CasADi model's tool transforms (N, 4, 4) (checked against Pinocchio elsewhere)."""
    return kinematics_batch(robot, Q, "fk", compiled=False)["fk"]


def _angle_gap(Q: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Largest joint difference modulo 2π, over the last axis."""
    return np.abs((Q - q + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)


def test_the_families_are_found_from_the_geometry(arm):
    expected = "spherical_wrist" if arm.name == "puma560" else "parallel_axes"
    assert arm.closed_form.name == expected and arm.closed_form_target == "pose"
    assert set(detectors()) == {"spherical_wrist", "parallel_axes"}
    assert not set(detectors()) & set(families())  # not names a robot file gives


@pytest.mark.slow
def test_every_candidate_of_ten_thousand_poses_reaches_its_pose(arm):
    """10,000 poses of random configurations (limits not applied, as the family's): every
    candidate reaches its pose to 1e-12 by the forward model, the configuration the pose came from
    is among them, and a generic pose has 8 (the Puma everywhere; the UR5 where its planar arm
    reaches for every shoulder and wrist branch)."""
    rng = np.random.default_rng(22)
    Q0 = rng.uniform(-np.pi, np.pi, size=(POSES, 6))
    T = _fk(arm, Q0)
    Q, ok = arm.closed_form.solve_rows(arm.params, T)
    assert Q.shape == (POSES, 8, 6) and ok.shape == (POSES, 8)
    reached = _fk(arm, Q[ok])
    assert np.abs(reached - T[np.nonzero(ok)[0]]).max() <= 1e-12
    gaps = np.where(ok, _angle_gap(Q, Q0[:, None, :]), np.inf)
    assert np.all(gaps.min(axis=1) <= 1e-6)  # q0 found, every time (to 1e-6 near singular poses)
    assert np.mean(gaps.min(axis=1) <= 1e-12) > 0.99
    counts = ok.sum(axis=1)
    if arm.name == "puma560":
        assert np.all(counts == 8)
    else:
        assert np.all(counts % 2 == 0) and np.mean(counts == 8) > 0.7
    # generic poses: the candidates are distinct solutions
    for i in range(200):
        C = Q[i, ok[i]]
        pairwise = _angle_gap(C[:, None, :], C[None, :, :]) + np.eye(len(C))
        assert pairwise.min() > 1e-6


def _compiled_rows(arm: toolkit.Robot, T: np.ndarray, hints: np.ndarray, nearest: float):
    """The compiled pose IK's four outputs for many poses (its CasADi function, mapped)."""
    f = arm.pose_ik_function.function.map(len(T))
    out = f(np.concatenate(list(T), axis=1), hints.T, nearest)
    Q_raw, ok_raw, Q, ok = (np.array(x) for x in out)
    as_rows = lambda Q: Q.reshape(6, len(T), 8).transpose(1, 2, 0)  # noqa: E731
    return as_rows(Q_raw), ok_raw.T > 0, as_rows(Q), ok.T > 0


def test_the_compiled_closed_form_is_the_numpy_family(arm):
    """The compiled branches (straight-line SX) against the numpy family, the reference: the same
    candidates exist, each reaches its pose to 1e-12, and they are the same to 1e-12 where the
    pose is regular (near a singularity both are exact to round-off, their difference that
    round-off times the condition number)."""
    rng = np.random.default_rng(40)
    Q0 = rng.uniform(-np.pi, np.pi, size=(2000, 6))
    Q0[:100, 4] = 0.0  # the wrist singular (the UR5's sin θ5 = 0, the Puma's axes 4 and 6 aligned)
    T = _fk(arm, Q0)
    hints = rng.uniform(-1, 1, size=Q0.shape)
    expected, expected_ok = arm.closed_form.solve_rows(arm.params, T, hints)
    Q, ok, _, _ = _compiled_rows(arm, T, hints, 0.0)
    assert np.array_equal(ok, expected_ok)
    assert np.abs(_fk(arm, Q[ok]) - T[np.nonzero(ok)[0]]).max() <= 1e-12
    rows, cols = np.nonzero(ok)
    J = kinematics_batch(arm, expected[rows, cols], "jacobian_pose", compiled=False)["jacobian_pose"]
    sigma = np.linalg.svd(J, compute_uv=False)
    regular = sigma[:, -1] >= 1e-3 * sigma[:, 0]
    gaps = _angle_gap(Q[rows, cols], expected[rows, cols])
    assert regular.mean() > 0.9 and gaps[regular].max() <= 1e-12
    assert np.all(gaps <= 1e-9)


def test_robot_ik_is_the_numpy_family_with_its_checks(arm):
    """``robot.ik`` (compiled) against the numpy family's candidates through the same checks
    (wrapped into the limits near the hint, verified by the forward model, each once). The
    hint q itself, a solution, puts the flipped wrist's q6 exactly half a turn away: both
    take the same turn of it (they once rounded that tie differently)."""
    rng = np.random.default_rng(41)
    for q in rng.uniform(arm.lower, arm.upper, size=(150, 6)):
        T, hint = arm.fk(q), rng.uniform(arm.lower, arm.upper)
        for h in (hint, None, q):
            expected = arm._solutions(arm.closed_form.solve(arm.params, T, h), T, h)
            found = arm.ik(T, q_hint=h)
            assert len(found) == len(expected)
            for s in expected:  # the same solutions, each joint on the same turn
                assert min(np.abs(f - s).max() for f in found) <= 1e-9
    info = arm.pose_ik_function.source.info
    assert isinstance(arm.pose_ik_function.source, toolkit.cache.CompiledFunction), info


def test_candidates_against_pinocchio(arm):
    """A sample of candidates, reaching their poses by Pinocchio's forward model (Pinocchio's own
    reading of the file for the URDF arm)."""
    model = arm.pinocchio()
    data, frame = model.createData(), model.getFrameId("tool")
    rng = np.random.default_rng(5)
    for q0 in rng.uniform(-np.pi, np.pi, size=(25, 6)):
        T = arm.fk(q0)
        for q in arm.closed_form.solve(arm.params, T):
            pin.framesForwardKinematics(model, data, q)
            assert np.abs(data.oMf[frame].homogeneous - T).max() <= 1e-12


@pytest.mark.slow
def test_numerical_ik_finds_no_solution_the_closed_form_lacks(arm):
    """Pose IK without the closed form, from many starts: each answer is one of ``robot.ik``'s."""
    rng = np.random.default_rng(3)
    found = 0
    for q in rng.uniform(arm.lower, arm.upper, size=(6, 6)):
        T = arm.fk(q)
        solutions = arm.ik(T, q_hint=q)
        assert any(np.abs(s - q).max() <= 1e-9 for s in solutions) and len(solutions) <= 8
        for start in rng.uniform(arm.lower, arm.upper, size=(12, 6)):
            result = toolkit.solve_ik(arm, T, start, use_closed_form=False, restarts=0)
            if result.converged:
                found += 1
                assert min(_angle_gap(s, result.q) for s in solutions) <= 1e-5, result.q
    assert found > 20


def test_ik_answers_are_within_the_limits_and_reach_the_pose(arm):
    rng = np.random.default_rng(11)
    for q in rng.uniform(arm.lower, arm.upper, size=(100, 6)):
        T = arm.fk(q)
        solutions = arm.ik(T, q_hint=q)
        assert any(np.abs(s - q).max() <= 1e-9 for s in solutions)
        for s in solutions:
            assert arm.within_limits(s)
            assert np.abs(arm.fk(s) - T).max() <= 1e-9


def test_singular_poses_keep_the_hint(arm):
    """At a wrist singularity (and the UR5's stretched arm at q = 0) a joint is free: the
    solution through the hint's value is among the answers."""
    for q in (
        np.array([0.3, 0.4, -0.5, 0.2, 0.0, 0.1]),
        np.zeros(6),
        np.array([0.0, -1.0, 0.0, 0.7, 0.0, -0.4]),
    ):
        q = np.clip(q, arm.lower, arm.upper)
        solutions = arm.ik(arm.fk(q), q_hint=q)
        assert any(np.abs(s - q).max() <= 1e-9 for s in solutions), (arm.name, q)


def test_pose_targets_are_checked(arm, phantom):
    q = (arm.lower + arm.upper) / 2
    T = arm.fk(q)
    with pytest.raises(toolkit.InputError, match="^T: .*not a rotation"):
        arm.ik(T @ np.diag([1.0, 1.0, 1.001, 1.0]))
    with pytest.raises(toolkit.InputError, match="^T: .*last row"):
        arm.ik(np.vstack([T[:3], [0, 0, 1, 1]]))
    with pytest.raises(toolkit.InputError, match="^T: .*closed form of the tool pose"):
        arm.ik(T[:3, 3])
    with pytest.raises(toolkit.InputError, match="^p: .*closed form of the tool point"):
        phantom.ik(np.eye(4))
    far = T.copy()
    far[:3, 3] += 10.0
    assert arm.ik(far) == []


def test_arms_of_no_class_are_not_detected(tmp_path, phantom):
    panda = toolkit.load_robot(ROBOTS / "panda.urdf", tool="panda_hand")
    assert panda.closed_form is None and detect(panda.description) is None
    assert phantom.closed_form.name == "phantom" and detect(phantom.description) is None
    assert detect(toolkit.load_robot(ROBOTS / "puma3r.yaml").description) is None
    path = tmp_path / "planar.yaml"
    path.write_text(PLANAR_2R)
    assert detect(toolkit.load_robot(path).description) is None
    # a UR5 whose wrist offset breaks "axes 5 and 6 meet", a Puma whose wrist axes miss each other
    bent = tmp_path / "bent_ur5.yaml"
    bent.write_text(UR5.replace("d: d5, a: 0, alpha: -pi/2", "d: d5, a: 0.01, alpha: -pi/2"))
    assert toolkit.load_robot(bent).closed_form is None
    robot = toolkit.load_robot("puma560", params={"d4": 0.4318})
    assert robot.closed_form is not None  # parameters change the numbers, not the class
    with pytest.raises(toolkit.InputError, match="no closed-form IK"):
        toolkit.load_robot(bent).ik(np.eye(4))


def _tight_ur5(tmp_path) -> toolkit.Robot:
    text = UR5.replace("lower: -pi, upper: pi", "lower: -0.4, upper: 0.4")
    path = tmp_path / "tight_ur5.yaml"
    path.write_text(text)
    return toolkit.load_robot(path)


def test_solve_ik_restarts_from_the_pose_closed_form_and_proves_unreachable(tmp_path):
    """A pose the arm reaches, but only outside its (tight) limits: the closed form proves it
    unreachable within them; without it the search can only say ``not_found``."""
    robot = _tight_ur5(tmp_path)
    T = robot.fk(np.array([1.2, -1.0, 1.3, 0.9, 1.1, 0.8]))
    candidates = robot.closed_form.solve(robot.params, T)
    assert candidates and robot.ik(T) == []  # reachable, but not within the limits
    assert all(np.linalg.svd(robot.jacobian_pose(q), compute_uv=False)[-1] > 1e-3 for q in candidates)
    proved = toolkit.solve_ik(robot, T, restarts=2)
    assert proved.status == "unreachable" and not proved.converged
    assert any("closed form: no solution within the joint limits" in e for e in proved.escapes)
    searched = toolkit.solve_ik(robot, T, restarts=2, use_closed_form=False)
    assert searched.status == "not_found"


def test_solve_ik_reports_the_nearest_pose_solution(arm):
    rng = np.random.default_rng(8)
    for q in rng.uniform(arm.lower, arm.upper, size=(5, 6)):
        result = toolkit.solve_ik(arm, arm.fk(q), nearest_closed_form=True)
        if result.converged:
            np.testing.assert_allclose(result.closed_form, result.q, atol=1e-6)
            assert np.abs(arm.fk(result.closed_form) - arm.fk(q)).max() <= 1e-9


def test_solve_ik_answers_a_reachable_pose_by_the_closed_form_first(arm):
    """A pose of a random configuration from a random start: solve_ik answers with ``robot.ik``'s
    solution nearest the start, without an iteration; without the closed form it iterates."""
    rng = np.random.default_rng(21)
    for q, start in zip(
        rng.uniform(arm.lower, arm.upper, (20, 6)), rng.uniform(arm.lower, arm.upper, (20, 6))
    ):
        T = arm.fk(q)
        nearest = min(arm.ik(T, q_hint=start), key=lambda s: np.linalg.norm(s - start))
        result = toolkit.solve_ik(arm, T, start)
        assert result.converged and result.iterations == 0 and not result.escapes
        assert np.abs(result.q - nearest).max() <= 1e-12
    assert toolkit.solve_ik(arm, T, start, use_closed_form=False).iterations > 0


def _accepted(value) -> bool:
    try:
        as_transform(value, "T")
    except toolkit.InputError:
        return False
    return True


def test_transforms_as_float_arrays_and_as_lists_are_checked_alike():
    """as_transform's float-array path and its general path accept the same matrices: rotations
    (Pinocchio's exp3) off by half and by four RIGID_TOL, a reflection, bad last rows, NaN, inf."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = pin.exp3(rng.normal(size=3)), rng.normal(size=3)
        cases = {True: [T, T @ np.diag([1 + RIGID_TOL / 4, 1, 1, 1])], False: []}
        cases[False].append(T @ np.diag([1 + 2 * RIGID_TOL, 1, 1, 1]))
        cases[False].append(T @ np.diag([1, 1, -1, 1]))  # a reflection: det R = -1
        for k, value in ((15, 2.0), (0, np.nan), (7, np.inf), (12, 1e-3)):  # flat index
            bad = T.copy()
            bad.flat[k] = value
            cases[False].append(bad)
        for expected, matrices in cases.items():
            for M in matrices:
                assert _accepted(M) is _accepted(M.tolist()) is expected, M
                if expected:
                    assert np.array_equal(as_transform(M, "T"), M) and as_transform(M, "T") is not M
