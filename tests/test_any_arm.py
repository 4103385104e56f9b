"""A 2-joint and a 6-joint arm through every public function and command of the robot models,
the singularity analysis and their problem kinds: each answers, or refuses in one line (a
ToolkitError; exit code 2)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import toolkit

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

PLANAR_2R = """
name: planar2r
params: {l1: 0.3, l2: 0.2, g: 9.81}
base: [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0.1], [0, 0, 0, 1]]
joints:
  - {name: j1, type: revolute, theta: 0.1, d: 0, a: l1, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: j2, type: revolute, theta: 0, d: 0.05, a: l2, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
bodies:
  - {mass: 1.0, com: [-0.15, 0, 0]}
  - {mass: 0.5, com: [-0.1, 0.01, 0]}
"""

# Universal Robots UR5, standard DH as Universal Robots publishes it; the tool point (flange
# centre) moves with the wrist, so J is 3 × 6 (five columns move it).
UR5 = """
name: ur5
params: {d1: 0.089159, a2: -0.425, a3: -0.39225, d4: 0.10915, d5: 0.09465, d6: 0.0823, g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: d1, a: 0, alpha: pi/2,
     limits: {lower: -pi, upper: pi, velocity: 3, effort: 150}}
  - {name: q2, type: revolute, theta: 0, d: 0, a: a2, alpha: 0,
     limits: {lower: -pi, upper: pi, velocity: 3, effort: 150}}
  - {name: q3, type: revolute, theta: 0, d: 0, a: a3, alpha: 0,
     limits: {lower: -pi, upper: pi, velocity: 3, effort: 150}}
  - {name: q4, type: revolute, theta: 0, d: d4, a: 0, alpha: pi/2,
     limits: {lower: -pi, upper: pi, velocity: 3, effort: 28}}
  - {name: q5, type: revolute, theta: 0, d: d5, a: 0, alpha: -pi/2,
     limits: {lower: -pi, upper: pi, velocity: 3, effort: 28}}
  - {name: q6, type: revolute, theta: 0, d: d6, a: 0, alpha: 0,
     limits: {lower: -pi, upper: pi, velocity: 3, effort: 28}}
bodies:
  - {mass: 3.7, com: [0, -0.02561, 0.00193]}
  - {mass: 8.393, com: [0.2125, 0, 0.11336]}
  - {mass: 2.275, com: [0.15, 0, 0.0265]}
  - {mass: 1.219, com: [0, -0.0018, 0.01634]}
  - {mass: 1.219, com: [0, 0.0018, 0.01634]}
  - {mass: 0.1879, com: [0, 0, -0.001159]}
"""

ARMS = {"planar2r": PLANAR_2R, "ur5": UR5}


@pytest.fixture(scope="module", params=["planar2r", "ur5", "puma560"])
def arm(request, tmp_path_factory) -> tuple[Path | str, toolkit.Robot]:
    if request.param == "puma560":
        return "puma560", toolkit.load_robot("puma560")
    path = tmp_path_factory.mktemp("arms") / f"{request.param}.yaml"
    path.write_text(ARMS[request.param])
    return path, toolkit.load_robot(path)


def answers_or_refuses(call):
    """The call's result, or None when it refused with a one-line ToolkitError."""
    try:
        return call()
    except toolkit.ToolkitError as exc:
        assert "\n" not in str(exc), str(exc)
        return None


def test_models_answer(arm):
    _, robot = arm
    q = (robot.lower + robot.upper) / 2 + 0.1
    n = robot.dof
    assert robot.fk(q).shape == (4, 4) and robot.position(q).shape == (3,)
    assert robot.jacobian(q).shape == (3, n) and robot.jacobian(q, "geometric").shape == (3, n)
    assert robot.jacobian_pose(q).shape == (6, n) and robot.gravity(q).shape == (n,)
    assert len(robot.frames(q)) == n + 1
    for name in robot.frame_names:
        assert robot.frame(name, q).shape == (4, 4)
    with pytest.raises(toolkit.InputError, match="unknown frame 'nope' \\(frames: frame0, frame1"):
        robot.frame("nope", q)
    assert robot.within_limits(q) and robot.joint_constraints == []
    if robot.dof == 6:  # a 6R arm's closed form is found from its kinematics: of the tool pose
        assert robot.closed_form_target == "pose"
        with pytest.raises(toolkit.InputError, match="closed form of the tool pose"):
            robot.ik(robot.position(q))
        assert any(np.abs(s - q).max() < 1e-9 for s in robot.ik(robot.fk(q), q_hint=q))
    else:
        with pytest.raises(toolkit.InputError, match="no closed-form IK"):
            robot.ik(robot.position(q))
    assert robot.pinocchio().nq == n
    report = toolkit.check_consistency(robot, samples=30)
    assert report.ok, str(report)


@pytest.mark.parametrize("task", ["position", "pose"])
def test_singularity_of_any_jacobian(arm, task):
    _, robot = arm
    m = 3 if task == "position" else 6
    rng = np.random.default_rng(0)
    for q in rng.uniform(robot.lower, robot.upper, size=(20, robot.dof)):
        r = toolkit.singularity(robot, q, task=task)
        J = robot.jacobian(q) if task == "position" else robot.jacobian_pose(q)
        assert r.sigma.shape == (m,) and r.rank == np.linalg.matrix_rank(J, tol=1e-6 * r.sigma[0])
        assert r.lost_directions.shape == (m - r.rank, m) and r.null_motions.shape == (
            robot.dof - r.rank,
            robot.dof,
        )
        np.testing.assert_allclose(r.lost_directions @ J, 0, atol=1e-9)  # Jᵀ u = 0: held for free
        np.testing.assert_allclose(J @ r.null_motions.T, 0, atol=1e-9)
        assert r.singular == (r.rank < m) and (r.det is None) == (m != robot.dof)
        assert str(r)


def test_singular_set_answers_or_refuses_within_its_budget(arm):
    _, robot = arm
    s = answers_or_refuses(lambda: toolkit.singular_set(robot, budget=8.0))
    if s is not None:
        assert str(s)
        for f in s.factors:
            if f.example is not None:
                assert robot.within_limits(f.example)
                assert toolkit.singularity(robot, f.example).rank < s.rank
        if s.residual_example is not None:
            assert toolkit.singularity(robot, s.residual_example).rank < s.rank


def test_planar_2r_singular_set_is_the_elbow(tmp_path):
    path = tmp_path / "planar2r.yaml"
    path.write_text(PLANAR_2R)
    robot = toolkit.load_robot(path)
    s = toolkit.singular_set(robot)
    assert s.rank == 2 and "rank 2 at most" in s.everywhere
    assert [f.equation for f in s.factors] == ["sin(j2) = 0"]
    assert s.factors[0].example is not None and np.isclose(np.sin(s.factors[0].example[1]), 0, atol=1e-12)
    r = toolkit.singularity(robot, [0.3, 0.4])
    assert r.singular and r.rank == 2 and r.lost_directions.shape == (1, 3)  # the plane's normal
    np.testing.assert_allclose(np.abs(r.lost_directions[0]), [0, 1, 0], atol=1e-12)


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "toolkit", *args], capture_output=True, text=True, timeout=300
    )


def _one_line_or_ok(result: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in result.stderr, result.stderr
    if result.returncode == 2:
        assert result.stderr.startswith("toolkit: error: ") and result.stderr.count("\n") == 1, result.stderr
    else:
        assert result.returncode == 0, result.stdout + result.stderr


def test_commands_answer_or_refuse_in_one_line(arm, tmp_path):
    where, robot = arm
    q = [str(v) for v in (robot.lower + robot.upper) / 2]
    for args in (
        ("check", str(where), "--samples", "20"),
        ("singularities", str(where), "--at", *q, "--budget", "8"),
        ("singularities", str(where), "--at", *q, "--task", "pose", "--budget", "8"),
        ("export-urdf", str(where), "-o", str(tmp_path / "out.urdf")),
    ):
        _one_line_or_ok(run(*args))  # (a hang ends at run's 300 s timeout, a failure)
    bad = run("singularities", str(where), "--at", "0")
    assert bad.returncode == 2 and f"--at: expected {robot.dof} values, got 1" in bad.stderr


def test_problem_kinds_answer_or_refuse_in_one_line(arm, tmp_path):
    where, robot = arm
    robot_ref = where if isinstance(where, str) else str(where)
    q = ", ".join(f"{v:.3f}" for v in (robot.lower + robot.upper) / 2 + 0.1)
    for kind, extra in (
        ("jacobian", f"inputs: {{q: [{q}]}}"),
        ("singularity", f"inputs: {{q: [{q}]}}"),
        ("singular_set", ""),
    ):
        path = tmp_path / f"{kind}.yaml"
        path.write_text(
            f"# {kind} of {robot.name}\ntitle: {kind}\nquestion: what does it say\n"
            f"robot: {robot_ref}\nkind: {kind}\n{extra}\n"
            "expect:\n  - {quantity: "
            + ("rank" if kind != "singular_set" else "of")
            + ", op: is, value: x}\n"
        )
        result = run("run", str(path))
        assert "Traceback" not in result.stderr, result.stderr
        # the check is meant to fail (exit 1): what matters is that the kind ran
        assert result.returncode in (1, 2), result.stdout + result.stderr
        if result.returncode == 2:
            assert result.stderr.count("\n") == 1 and "budget" in result.stderr
