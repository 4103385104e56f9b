"""CollisionAvoidance: the velocity-damper rows against coal's distances, tracking runs that never
end a step too close, moving obstacles without building, and the full IK's answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import toolkit
from toolkit import cache
from toolkit.geometry import Capsule, Sphere
from toolkit.ik.avoidance import CollisionAvoidance
from toolkit.ik.limits import default_constraints

from .conftest import in_threads

ROBOTS = Path(__file__).parent / "robots"
D_MIN = 0.01


def built() -> tuple[int, int]:
    """(engines built, compiled-function handles made) so far in this process."""
    return cache.ENGINES.misses, len(cache._HANDLES)


@pytest.fixture(scope="module")
def ur5() -> toolkit.Robot:
    return toolkit.load_robot(ROBOTS / "ur5_capsules.yaml")


@pytest.fixture(scope="module")
def panda() -> toolkit.Robot:
    return toolkit.load_robot(ROBOTS / "panda_capsules.yaml")


def _collision_free(robot, scene, rng, margin: float) -> np.ndarray:
    while True:
        q = rng.uniform(robot.lower, robot.upper) * 0.9
        if scene.closest(q) > margin:
            return q


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_the_rows_are_the_rate_of_coals_distances(name, request):
    """Each row's A v equals d/dt of coal's distance of its pair along v, by central differences
    of coal itself (h = 1e-6), for every shape of the arm that a joint moves, against a sphere."""
    robot = request.getfixturevalue(name)
    rng = np.random.default_rng(1)
    ball = Sphere(0.05, (0.4, 0.1, 0.4))
    shapes = 8 if name == "ur5" else 12
    avoid = CollisionAvoidance([("robot", ball)], D_MIN, detection_distance=10.0, max_pairs=shapes)
    ik = toolkit.DifferentialIK(robot, constraints=[avoid], compiled=False)
    scene, checked = avoid.scene(robot), 0
    for q in rng.uniform(robot.lower, robot.upper, (10, robot.dof)) * 0.8:
        qp = ik.qp(q, robot.position(q), 1e-3)
        h, v = 1e-6, rng.normal(size=robot.dof)
        rates = (scene.distances(q + h * v).distance - scene.distances(q - h * v).distance) / (2 * h)
        for k, (row, rate) in enumerate(zip(qp.A, rates)):
            assert abs(row @ v - rate) <= 1e-6 * (1 + abs(rate)), (scene.names[k], row @ v, rate)
            checked += 1
    moved = shapes - (name == "panda")  # the Panda's base capsule: no joint moves it, no row
    assert len(scene.pairs) == moved and checked == 10 * moved


def _rigid_frame(robot, chain: int, q) -> np.ndarray:
    """A frame rigid on chain link ``chain`` (the next joint's frame, or the tool's)."""
    frames = robot.frames(q)
    return frames[chain] if chain < robot.dof else frames[-1]


def test_the_rows_of_self_pairs_are_the_rate_of_their_witness_points(panda):
    """For self pairs (both sides moving) and the rows of capsule ends: A v equals, by central
    differences, the rate of n · (p_b − p_a) with p_a, p_b carried rigidly by their links (the
    links' frames from the CasADi model)."""
    rng = np.random.default_rng(2)
    avoid = CollisionAvoidance("self", D_MIN, detection_distance=10.0, max_pairs=8)
    ik = toolkit.DifferentialIK(panda, constraints=[avoid], compiled=False)
    checked = 0
    for q in rng.uniform(panda.lower, panda.upper, (10, panda.dof)) * 0.8:
        qp = ik.qp(q, panda.position(q), 1e-3)
        rows = ik._workspaces.get().live[0][1]
        h, v = 1e-6, rng.normal(size=panda.dof)
        for A_row, live in zip(qp.A, rows):
            p_a, p_b, n, ca_, cb_ = live[0:3], live[3:6], live[6:9], int(live[10]), int(live[11])
            local_a = np.linalg.solve(_rigid_frame(panda, ca_, q), np.r_[p_a, 1.0])
            local_b = np.linalg.solve(_rigid_frame(panda, cb_, q), np.r_[p_b, 1.0])

            def gap(x, la=local_a, lb=local_b, a=ca_, b=cb_, n=n):
                return n @ ((_rigid_frame(panda, b, x) @ lb)[:3] - (_rigid_frame(panda, a, x) @ la)[:3])

            rate = (gap(q + h * v) - gap(q - h * v)) / (2 * h)
            assert abs(A_row @ v - rate) <= 1e-6 * (1 + abs(rate))
            checked += 1
    assert checked == 80


def _tracking_runs(robot, runs: int, steps: int, seed: int) -> tuple[float, dict]:
    """Runs toward targets behind an obstacle (a sphere or a capsule just ahead of the tool, the
    target beyond it), each from a collision-free start: the smallest distance any step ended
    at, and the steps' statuses."""
    rng = np.random.default_rng(seed)
    ball, bar = Sphere(0.05, (1.0, 1.0, 1.0)), Capsule(0.03, 0.15, (1.0, -1.0, 1.0))
    avoid = CollisionAvoidance([("robot", [ball, bar])], D_MIN, detection_distance=0.05)
    ik = toolkit.DifferentialIK(robot, constraints=[*default_constraints(robot), avoid])
    if ik.engine.step is not None:
        ik.engine.step.wait()  # compiled (built once, then from the disk cache)
    scene, worst, statuses = avoid.scene(robot), np.inf, {}
    for run in range(runs):
        while True:
            q = rng.uniform(robot.lower, robot.upper) * 0.9
            p, u = robot.position(q), rng.normal(size=3)
            u /= np.linalg.norm(u)
            radius, gap = rng.uniform(0.03, 0.08), rng.uniform(0.012, 0.03)
            near, far = (ball, bar) if run % 2 == 0 else (bar, ball)
            if near is ball:
                ball.radius = radius
            near.pose = p + u * (0.05 + radius + gap)
            far.pose = p - u * 2.0
            if scene.closest(q) > 0.012:
                break
        target = p + u * (0.1 + 2 * radius + gap)
        for _ in range(steps):
            step = ik.step(q, target, 2e-3)
            statuses[step.status] = statuses.get(step.status, 0) + 1
            q = step.q
            worst = min(worst, scene.closest(q))
    return worst, statuses


@pytest.mark.slow  # long simulations
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_no_tracking_step_ends_closer_than_the_minimum_distance(name, request):
    """500 runs of 40 steps (dt = 2 ms) on each arm toward targets behind a sphere or a capsule
    placed 1–3 cm beyond the tool's shapes: no step ends with a pair closer than
    min_distance − 1e-6 m (1,000 runs over both arms)."""
    robot = request.getfixturevalue(name)
    worst, statuses = _tracking_runs(robot, 500, 40, seed=11 if name == "ur5" else 12)
    assert worst >= D_MIN - 1e-6, worst
    assert worst < D_MIN + 0.005  # the obstacles were reached, not missed
    assert statuses.get("failed", 0) == 0, statuses


@pytest.mark.slow  # long simulations
def test_the_pandas_self_collision_is_held(panda):
    """120 runs of 100 steps pulling the hand into the arm's own shoulder and base (targets about
    (0, 0, 0.25)): no pair of non-adjacent links ever ends closer than min_distance − 1e-6 m."""
    rng = np.random.default_rng(7)
    avoid = CollisionAvoidance("self", 0.005, detection_distance=0.04)
    ik = toolkit.DifferentialIK(panda, constraints=[*default_constraints(panda), avoid])
    ik.engine.step.wait()
    scene, worst = avoid.scene(panda), np.inf
    closest_reached = 1.0
    for _ in range(120):
        q = _collision_free(panda, scene, rng, 0.01)
        target = np.array([0.0, 0.0, 0.25]) + rng.normal(0, 0.1, 3)
        for _ in range(100):
            q = ik.step(q, target, 2e-3).q
            d = scene.closest(q)
            worst = min(worst, d)
        closest_reached = min(closest_reached, d)
    assert worst >= 0.005 - 1e-6, worst
    assert closest_reached < 0.01  # the arm was brought against itself


def test_moving_an_obstacle_between_steps_builds_nothing_and_steps_as_a_fresh_engine(ur5):
    """The sphere moved (and min_distance, gain and detection_distance changed) between two steps:
    no engine or compiled handle is made, and the step equals, to 1e-12, that of a
    DifferentialIK built afresh (engine cache emptied) with the sphere already there."""
    q = np.array([0.1, -1.2, 1.5, -0.8, 1.4, 0.3])
    p = ur5.position(q)
    ball = Sphere(0.05, p + [0.0, 0.0, -0.2])
    avoid = CollisionAvoidance([("robot", ball)], D_MIN, detection_distance=0.05)
    ik = toolkit.DifferentialIK(ur5, constraints=[*default_constraints(ur5), avoid], compiled=False)
    target = p + [0.0, 0.0, -0.3]
    ik.step(q, target, 2e-3)
    before = built()
    ball.pose = p + [0.0, 0.0, -0.1]
    avoid.min_distance, avoid.gain, avoid.detection_distance = 0.02, 0.5, 0.1
    moved = ik.step(q, target, 2e-3)
    assert built() == before
    cache.ENGINES.clear()
    fresh_ball = Sphere(0.05, p + [0.0, 0.0, -0.1])
    fresh = CollisionAvoidance([("robot", fresh_ball)], 0.02, detection_distance=0.1, gain=0.5)
    expected = toolkit.DifferentialIK(ur5, constraints=[*default_constraints(ur5), fresh], compiled=False)
    np.testing.assert_allclose(moved.q, expected.step(q, target, 2e-3).q, rtol=0, atol=1e-12)
    assert np.abs(moved.q - ik.step(q, target, 2e-3).q).max() == 0  # and it is deterministic


def test_threads_sharing_one_solver_step_as_one_thread_does(ur5):
    ball = Sphere(0.05, (0.3, 0.2, 0.3))
    avoid = CollisionAvoidance([("robot", ball)], D_MIN, detection_distance=0.1)
    ik = toolkit.DifferentialIK(ur5, constraints=[*default_constraints(ur5), avoid], compiled=False)
    rng = np.random.default_rng(3)
    starts = rng.uniform(ur5.lower, ur5.upper, (4, 6)) * 0.5
    target = np.array([0.3, 0.2, 0.2])

    def track(q):
        out = []
        for _ in range(30):
            q = ik.step(q, target, 2e-3).q
            out.append(q)
        return np.array(out)

    alone = [track(q) for q in starts]
    together = in_threads(track, starts)
    for a, b in zip(alone, together):
        np.testing.assert_array_equal(a, b)


def test_full_ik_answers_hold_every_pair(ur5):
    """solve_ik with a sphere between the start's tool and targets (some behind it, some on it):
    every answer holds every pair ≥ min_distance − 1e-6 m by coal; those that converge reach the
    target to the tolerance with every pair held to 1e-10 m."""
    rng = np.random.default_rng(21)
    ball = Sphere(0.06, (1.0, 1.0, 1.0))
    avoid = CollisionAvoidance([("robot", ball)], D_MIN, detection_distance=0.05)
    constraints = [*default_constraints(ur5), avoid]
    scene = avoid.scene(ur5)
    converged = 0
    for k in range(24):
        while True:
            q0 = rng.uniform(ur5.lower, ur5.upper) * 0.8
            p = ur5.position(q0)
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            ball.pose = p + u * 0.15
            if scene.closest(q0) > D_MIN:
                break
        target = p + u * (0.15 if k % 3 == 0 else 0.3)  # on the ball (never reached), or behind it
        result = toolkit.solve_ik(ur5, target, q0, constraints=constraints, max_iterations=400, restarts=3)
        closest = scene.closest(result.q)
        assert closest >= D_MIN - 1e-6, (k, closest, result.status)
        if result.converged:
            converged += 1
            assert result.error <= 1e-9 and closest >= D_MIN - 1e-10
            assert np.linalg.norm(ur5.position(result.q) - target) <= 1e-9
        elif k % 3 == 0:
            assert result.status == "not_found"
    assert converged >= 8


def test_a_solver_without_collision_constraints_steps_as_before(ur5):
    ik = toolkit.DifferentialIK(ur5, compiled=False)
    assert ik.step.__func__ is toolkit.DifferentialIK.step  # no per-step geometry on the plain path
    assert ik.step_fast.__func__ is toolkit.DifferentialIK.step_fast


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"gain": 0.0}, "gain"),
        ({"gain": 1.5}, "gain"),
        ({"min_distance": -0.01}, "min_distance"),
        ({"min_distance": 0.1, "detection_distance": 0.05}, "min_distance"),
        ({"max_pairs": 0}, "max_pairs"),
        ({"pairs": [("wrist_9_link", Sphere(0.1))]}, r"pairs\[0\]\[0\]"),
        ({"pairs": [("upper_arm_link", "forearm_link")]}, r"pairs\[0\]"),
    ],
)
def test_bad_arguments_are_refused_naming_them(ur5, kwargs, field):
    arguments = {"pairs": [("robot", Sphere(0.1))], **kwargs}
    with pytest.raises(toolkit.InputError, match=field):
        avoid = CollisionAvoidance(**arguments)
        toolkit.DifferentialIK(ur5, constraints=[avoid], compiled=False)


def test_the_constraint_is_a_public_name():
    assert toolkit.CollisionAvoidance is CollisionAvoidance and "CollisionAvoidance" in toolkit.__all__


def test_a_bad_start_is_refused_naming_q0():
    """solve_ik with pairs ran its geometric search on an unchecked q0 (a numpy traceback for
    5 values or a string)."""
    puma = toolkit.load_robot("puma560")
    p = puma.position(np.full(6, 0.2))
    for q0, words in (([0.0] * 5, "expected 6 values"), ("abc", "expected a vector")):
        with pytest.raises(toolkit.InputError, match=words) as info:
            toolkit.solve_ik(puma, p, q0, constraints=[CollisionAvoidance("self")], compiled=False)
        assert info.value.field == "q0"


def test_pairs_that_no_joint_moves_are_left_out_of_the_constraint():
    """The base against an obstacle that overlaps it: no step can change that distance, so the
    pair is no row and no violation (before: not_found after the whole budget, never saying
    why); a constraint of such pairs only is refused."""
    puma = toolkit.load_robot("puma560")
    on_the_pedestal = Sphere(0.05, (0.13, 0.0, 0.2))
    assert puma.distances(np.zeros(6), [("frame0", on_the_pedestal)]).distance[0] < 0  # it overlaps
    q = np.array([1.5, 0.5, -0.5, 0.3, 0.4, 0.2])
    result = toolkit.solve_ik(
        puma,
        puma.position(q),
        q,
        constraints=[CollisionAvoidance([("robot", on_the_pedestal)])],
        compiled=False,
    )
    assert result.converged and result.violation == 0.0
    with pytest.raises(toolkit.InputError, match="nothing moves them"):
        toolkit.solve_ik(
            puma, puma.position(q), q, constraints=[CollisionAvoidance([("frame0", on_the_pedestal)])]
        )
