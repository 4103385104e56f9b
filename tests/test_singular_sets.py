"""The symbolic singular set of any arm: examples within the limits, tolerance scaled to the
factor, exact quarter turns, non-square Jacobians, the time budget."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

import toolkit
from toolkit.consistency import random_configurations

from .test_any_arm import UR5

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

ROBOTS = Path(__file__).parent / "robots"

ELBOW_3R = """
name: offset3r
params: {{a2: 0.3, a3: 0.25, g: 9.81}}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {{name: q1, type: revolute, theta: 0, d: 0.2, a: 0, alpha: {alpha},
     limits: {{lower: -3, upper: 3, velocity: 1, effort: 5}}}}
  - {{name: q2, type: revolute, theta: {theta2}, d: 0, a: a2, alpha: 0,
     limits: {{lower: -3, upper: 3, velocity: 1, effort: 5}}}}
  - {{name: q3, type: revolute, theta: 0.5, d: 0, a: a3, alpha: 0,
     limits: {{lower: {lower3}, upper: {upper3}, velocity: 1, effort: 5}}}}
bodies: [{{mass: 1, com: [0, 0, 0]}}, {{mass: 1, com: [0, 0, 0]}}, {{mass: 1, com: [0, 0, 0]}}]
"""


def _arm(tmp_path, name="offset3r", alpha="pi/2", theta2="0", lower3=-1.0, upper3=1.0) -> toolkit.Robot:
    path = tmp_path / f"{name}.yaml"
    path.write_text(ELBOW_3R.format(alpha=alpha, theta2=theta2, lower3=lower3, upper3=upper3))
    return toolkit.load_robot(path)


def _values(robot, factor):
    """The factor as a numpy function of q, from its printed expression (not from our search)."""
    subs = {sp.Symbol(k, real=True): v for k, v in robot.params.items()}
    symbols = [sp.Symbol(n, real=True) for n in robot.joint_names]
    return sp.lambdify(symbols, factor.expression.subs(subs), "numpy")


def _check_examples(robot, s, samples=3000):
    """Every example is within the limits, on its factor and singular; a factor that changes sign
    within the limits (so vanishes there: the feasible set is convex) has an example."""
    Q = random_configurations(robot, samples, seed=9)
    for f in s.factors:
        fun = _values(robot, f)
        values = np.broadcast_to(np.asarray(fun(*Q.T), float), (samples,))
        scale = np.abs(values).max()
        if values.min() < 0 < values.max():
            assert f.example is not None, (robot.name, f.equation)
        if f.example is not None:
            assert robot.within_limits(f.example), (robot.name, f.equation, f.example)
            assert abs(float(fun(*f.example))) <= 1e-9 * max(scale, 1e-300)
            report = toolkit.singularity(robot, f.example, task=s.task)
            assert report.rank < s.rank and report.singular
            assert "no configuration" not in f.meaning


@pytest.mark.parametrize("name", toolkit.bundled_robots())
def test_examples_of_every_bundled_arm(name):
    robot = toolkit.load_robot(name)
    s = toolkit.singular_set(robot)
    assert s.factors
    _check_examples(robot, s)
    assert all(f.example is not None for f in s.factors)  # each bundled arm reaches every factor


def test_offset_arm_examples_stay_within_the_limits(tmp_path):
    """The issue's offset 3R: sin(q3 + 0.5) = 0 is at q3 = −0.5 within [−1, 1], not at −16.1 rad."""
    robot = _arm(tmp_path)
    s = toolkit.singular_set(robot)
    (elbow,) = [f for f in s.factors if f.joints == ["q3"]]
    assert np.isclose(elbow.example[2], -0.5, atol=1e-12)
    _check_examples(robot, s)


def test_a_factor_out_of_reach_says_so(tmp_path):
    robot = _arm(tmp_path, lower3=0.1, upper3=2.0)  # q3 + 0.5 in [0.6, 2.5]: sin never 0
    s = toolkit.singular_set(robot)
    (elbow,) = [f for f in s.factors if f.joints == ["q3"]]
    assert elbow.example is None and "no configuration within the joint limits" in elbow.meaning
    q3 = np.linspace(0.1, 2.0, 2001)
    assert np.all(np.abs(np.sin(q3 + 0.5)) > 0.5)  # and indeed it is never 0 there
    _check_examples(robot, s)


def test_the_puma_elbow_is_found_at_any_scale():
    """Coefficients around 4,318 (the Puma in millimetres) do not hide the elbow singularity."""
    for scale in (1.0, 1000.0):
        params = {k: v * scale for k, v in toolkit.load_robot("puma560").params.items() if k[0] in "ad"}
        robot = toolkit.load_robot("puma560", params=params)
        s = toolkit.singular_set(robot)
        (elbow,) = [f for f in s.factors if f.joints == ["q3"]]
        q3 = np.arctan2(-robot.params["d4"], robot.params["a3"])  # d4 cos q3 + a3 sin q3 = 0
        assert np.isclose(elbow.example[2], q3, atol=1e-9)
        _check_examples(robot, s)


def test_quarter_turns_written_as_floats_print_as_pi_over_2(tmp_path):
    exact = toolkit.singular_set(_arm(tmp_path, "exact", alpha="pi/2", theta2="pi/2"))
    floats = toolkit.singular_set(_arm(tmp_path, "floats", alpha=repr(np.pi / 2), theta2=repr(np.pi / 2)))
    text = str(floats)
    assert "15707963267949" not in text and "1.5707963" not in text
    assert sp.simplify(exact.determinant - floats.determinant) == 0
    assert [f.equation for f in exact.factors] == [f.equation for f in floats.factors]


def test_non_square_jacobian_through_its_minors(tmp_path):
    """A 4R arm whose wrist moves the tool: J is 3 × 4, generically rank 3, singular where all
    four 3 × 3 minors vanish; a factor common to all of them is a hypersurface of the set."""
    text = """
name: redundant
params: {g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: 0.3, a: 0, alpha: pi/2,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q2, type: revolute, theta: 0, d: 0, a: 0.3, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q3, type: revolute, theta: 0, d: 0, a: 0.2, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q4, type: revolute, theta: 0, d: 0, a: 0.1, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
bodies:
  - {mass: 1, com: [0, 0, 0]}
  - {mass: 1, com: [0, 0, 0]}
  - {mass: 1, com: [0, 0, 0]}
  - {mass: 1, com: [0, 0, 0]}
"""
    path = tmp_path / "redundant.yaml"
    path.write_text(text)
    robot = toolkit.load_robot(path)
    s = toolkit.singular_set(robot)
    assert s.rank == 3 and s.of == "gcd of the 3 × 3 minors of J (3 × 4)"
    # planar 3R in a vertical plane turned by q1: rank drops when the tool is on the axis of q1
    # (the planar reach x = 0.3 c2 + 0.2 c23 + 0.1 c234 vanishes), for any q3, q4
    (reach,) = s.factors
    assert set(reach.joints) == {"q2", "q3", "q4"}
    _check_examples(robot, s)
    assert "minors divided by the gcd" in s.residual
    if s.residual_example is not None:
        assert robot.within_limits(s.residual_example)
        assert toolkit.singularity(robot, s.residual_example).rank < 3


def test_a_tiny_budget_refuses_in_one_line():
    robot = toolkit.load_robot("puma560")
    with pytest.raises(toolkit.SolverError) as info:
        toolkit.singular_set(robot, budget=1e-3)
    message = str(info.value)
    assert "passed its 0.001 s budget" in message and "\n" not in message
    assert message.startswith(str(robot.description.source))
    with pytest.raises(toolkit.InputError, match="budget"):
        toolkit.singular_set(robot, budget=-1)


def test_singular_set_of_a_prismatic_only_arm(tmp_path):
    """A Cartesian XY table: J is constant, rank 2 everywhere, no factor."""
    text = """
name: xy
params: {g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: x, type: prismatic, theta: 0, d: 0, a: 0, alpha: pi/2,
     limits: {lower: 0, upper: 1, velocity: 1, effort: 5}}
  - {name: y, type: prismatic, theta: pi/2, d: 0, a: 0, alpha: pi/2,
     limits: {lower: 0, upper: 1, velocity: 1, effort: 5}}
bodies: [{mass: 1, com: [0, 0, 0]}, {mass: 1, com: [0, 0, 0]}]
"""
    path = tmp_path / "xy.yaml"
    path.write_text(text)
    s = toolkit.singular_set(toolkit.load_robot(path))
    assert s.rank == 2 and not s.factors and "rank 2 at most" in s.everywhere


# -- the pose Jacobian ---------------------------------------------------------------------


def _pose_arm(name: str, tmp_path) -> toolkit.Robot:
    if name == "ur5_urdf":
        return toolkit.load_robot(ROBOTS / "ur5.urdf", tool="tool0")
    if name == "ur5_dh":
        path = tmp_path / "ur5.yaml"
        path.write_text(UR5)
        return toolkit.load_robot(path)
    return toolkit.load_robot(name)


def _known_factors(name: str, P: dict):
    """The known factors of det J of the pose Jacobian, (meaning, f(q)), written from the arms'
    tables: the Puma's (Corke's DH: the wrist sin q5, the elbow d4 cos q3 + a3 sin q3, the
    shoulder a2 cos q2 + a3 cos(q2 + q3) − d4 sin(q2 + q3): the wrist centre over axis 1); the
    UR5's (Hawkins: the wrist sin q5, the elbow sin q3, the shoulder a2 cos q2 + a3 cos(q2 + q3)
    + d5 sin(q2 + q3 + q4), the URDF's a2, a3 of the other sign)."""
    if name == "puma560":
        return [
            ("wrist", lambda q: np.sin(q[4])),
            ("elbow", lambda q: P["d4"] * np.cos(q[2]) + P["a3"] * np.sin(q[2])),
            (
                "shoulder",
                lambda q: (
                    P["a2"] * np.cos(q[1]) + P["a3"] * np.cos(q[1] + q[2]) - P["d4"] * np.sin(q[1] + q[2])
                ),
            ),
        ]
    a2, a3, d5 = (P["a2"], P["a3"], P["d5"]) if name == "ur5_dh" else (0.425, 0.39225, -0.09465)
    return [
        ("wrist", lambda q: np.sin(q[4])),
        ("elbow", lambda q: np.sin(q[2])),
        (
            "shoulder",
            lambda q: a2 * np.cos(q[1]) + a3 * np.cos(q[1] + q[2]) + d5 * np.sin(q[1] + q[2] + q[3]),
        ),
    ]


def _proportional(a: np.ndarray, b: np.ndarray) -> bool:
    scale = np.dot(a, b) / np.dot(b, b)
    return bool(np.allclose(a, scale * b, rtol=0, atol=1e-9 * np.abs(a).max()))


@pytest.mark.parametrize("name", ["puma560", "ur5_dh", "ur5_urdf"])
def test_pose_singular_sets_have_the_known_factors(name, tmp_path):
    """det J of the 6 × 6 pose Jacobian within the default budget: the wrist, elbow and shoulder
    factors, each equal to the known one up to a constant and named by the closed-form family;
    their product is det J of Pinocchio's frame Jacobian up to a constant; the determinant is
    det J of the CasADi pose Jacobian itself (det J does not depend on the frame or the point)."""
    robot = _pose_arm(name, tmp_path)
    s = toolkit.singular_set(robot, task="pose")
    assert s.task == "pose" and s.of == "det J" and s.rank == 6 and len(s.factors) == 3
    Q = random_configurations(robot, 60, seed=4)
    found = {f.equation: np.array([_values(robot, f)(*q) for q in Q], dtype=float) for f in s.factors}
    for meaning, known in _known_factors(name, robot.params):
        theirs = np.array([known(q) for q in Q])
        (match,) = [f for f in s.factors if _proportional(found[f.equation], theirs)]
        assert match.meaning.startswith(meaning + ":"), (match.equation, match.meaning)
    model = robot.pinocchio()
    data, frame = model.createData(), model.getFrameId("tool")
    ratios = []
    for k, q in enumerate(Q):
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        ratios.append(np.linalg.det(J) / np.prod([v[k] for v in found.values()]))
    assert np.ptp(ratios) <= 1e-9 * np.abs(ratios).max()
    subs = {sp.Symbol(k, real=True): v for k, v in robot.params.items()}
    det = sp.lambdify([sp.Symbol(n, real=True) for n in robot.joint_names], s.determinant.subs(subs), "numpy")
    for q in Q[:20]:
        assert np.isclose(float(det(*q)), np.linalg.det(robot.jacobian_pose(q)), rtol=1e-9, atol=1e-12)
    _check_examples(robot, s)


def test_pose_task_is_checked(tmp_path):
    with pytest.raises(toolkit.InputError, match="^task: unknown task 'twist'"):
        toolkit.singular_set(toolkit.load_robot("puma560"), task="twist")
