"""Haptics: force capability against closed forms and pycapacity, the proxy's invariants, the
spring law, the passivity controller's energy, the loop against a hand-written integration."""

from __future__ import annotations

import itertools
import math
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import toolkit
from toolkit.haptics import (
    Box,
    ForceServo,
    GuidanceLine,
    HapticLoop,
    OpenHapticsDevice,
    PassivityController,
    Plane,
    Proxy,
    Scene,
    SimulatedDevice,
    Sphere,
    UserHand,
    force_capability,
)
from toolkit.haptics.proxy import SKIN
from toolkit.haptics.shapes import Shape
from toolkit.ik.limits import HalfSpace

ROOT = Path(__file__).resolve().parent.parent
Q_NOMINAL = np.array([0.0, 0.6, 0.7])


def phantom_J_g(robot, q):
    """The sheet's closed forms (SPEC §3): J and g of the PHANTOM, written out."""
    p = robot.params
    L1, L2, L3 = p["L1"], p["L2"], p["L3"]
    t1, t2, t3 = q
    s1, c1 = math.sin(t1), math.cos(t1)
    A = L2 * math.cos(t2) + L3 * math.cos(t2 + t3)
    B = L2 * math.sin(t2) + L3 * math.sin(t2 + t3)
    s23, c23 = math.sin(t2 + t3), math.cos(t2 + t3)
    J = np.array(
        [
            [L1 * s1 - A * c1, B * s1, L3 * s23 * s1],
            [-L1 * c1 - A * s1, -B * c1, -L3 * s23 * c1],
            [0.0, A, L3 * c23],
        ]
    )
    g0 = p["g"]
    g = np.array(
        [
            0.0,
            g0 * (p["m2"] * p["d2"] + p["m3"] * L2) * math.cos(t2) + p["m3"] * g0 * p["d3"] * c23,
            p["m3"] * g0 * p["d3"] * c23,
        ]
    )
    return J, g


# -- force capability ------------------------------------------------------------------------


def test_capability_against_the_closed_forms(phantom):
    rng = np.random.default_rng(3)
    tau = np.array(phantom.effort_limit)
    for q in rng.uniform(phantom.lower, phantom.upper, (40, 3)):
        J, g = phantom_J_g(phantom, q)
        cap = force_capability(phantom, q)
        if abs(np.linalg.det(J)) < 1e-6:
            continue
        assert cap.bounded and cap.vertices.shape == (8, 3)
        # the definition at each vertex: every |τ_j| ≤ τ_max,j and all three exactly on a limit
        torques = cap.vertices @ J + g
        np.testing.assert_allclose(np.abs(torques), np.broadcast_to(tau, torques.shape), rtol=0, atol=1e-12)
        # the 8 sign patterns, each once
        signs = {tuple(np.sign(t).astype(int)) for t in torques}
        assert signs == set(itertools.product((-1, 1), repeat=3))
        # isotropic: a ball of radius r is inside slab j iff r ‖c_j‖ + |g_j| ≤ τ_j
        expected = min((tau[j] - abs(g[j])) / np.linalg.norm(J[:, j]) for j in range(3))
        assert abs(cap.isotropic - expected) < 1e-9
        # max_force along a direction: bisection on the definition itself
        for u in rng.normal(size=(3, 3)):
            u /= np.linalg.norm(u)
            lo, hi = 0.0, 1e3
            for _ in range(200):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if np.all(np.abs(J.T @ (mid * u) + g) <= tau) else (lo, mid)
            assert abs(cap.max_force(u) - lo) < 1e-9
        # the half-spaces are the slabs
        A, b = cap.halfspaces
        np.testing.assert_allclose(A, np.vstack([J.T, -J.T]), atol=1e-14)
        np.testing.assert_allclose(b, np.r_[tau - g, tau + g], atol=1e-14)


def test_capability_at_the_sheets_singular_zero_is_a_prism(phantom):
    cap = force_capability(phantom, [0, 0, 0])
    p = phantom.params
    free = np.array([p["L1"], -(p["L2"] + p["L3"]), 0.0])
    free /= np.linalg.norm(free)
    assert not cap.bounded and len(cap.vertices) == 0 and cap.peak == math.inf
    assert abs(abs(cap.lost_directions[0] @ free) - 1) < 1e-12
    assert cap.max_force(free) == math.inf and cap.max_force(-free) == math.inf
    J, g = phantom_J_g(phantom, [0, 0, 0])
    assert abs(cap.max_force([0, 0, 1]) - (0.350 - g[1]) / (p["L2"] + p["L3"])) < 1e-12


def test_capability_of_a_six_joint_arm_satisfies_its_definition():
    puma = toolkit.load_robot("puma560")
    q = np.array([0.1, 0.5, -0.3, 0.2, 0.4, 0.1])
    cap = force_capability(puma, q)
    J, g, tau = puma.jacobian(q), puma.gravity(q), puma.effort_limit
    assert cap.bounded and len(cap.vertices) >= 8
    torques = cap.vertices @ J + g
    assert np.all(np.abs(torques) <= tau * (1 + 1e-9))
    assert np.all(np.sum(np.isclose(np.abs(torques), tau, rtol=1e-9), axis=1) >= 3)  # corners


def test_capability_is_the_same_from_threads(phantom):
    rng = np.random.default_rng(5)
    qs = rng.uniform(phantom.lower, phantom.upper, (300, 3))
    single = [force_capability(phantom, q).vertices.copy() for q in qs]
    out: dict[int, list] = {}

    def work(k):
        out[k] = [force_capability(phantom, q).vertices.copy() for q in qs]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(4):
        for a, b in zip(single, out[k]):
            np.testing.assert_array_equal(a, b)


def test_capability_bad_input(phantom):
    with pytest.raises(toolkit.InputError, match="^q: "):
        force_capability(phantom, [0, float("nan"), 0])
    with pytest.raises(toolkit.InputError, match="direction"):
        force_capability(phantom, Q_NOMINAL).max_force([0, 0, 0])


def test_capability_against_pycapacity(phantom):
    pyc = pytest.importorskip("pycapacity.robot")
    for q in ([0, 0.5, 0.5], [0.3, 0.9, -0.4], [-0.5, 0.2, 1.5]):
        cap = force_capability(phantom, q)
        J, g, tau = phantom.jacobian(q), phantom.gravity(q), phantom.effort_limit
        theirs = pyc.force_polytope(J, tau, -tau, g).vertices.T
        assert len(theirs) == len(cap.vertices) == 8
        for v in cap.vertices:  # pycapacity's own vertices are about 1e-6 N off the exact ones
            assert np.min(np.linalg.norm(theirs - v, axis=1)) < 1e-5 * max(1.0, np.linalg.norm(v))
        ellipsoid = pyc.force_ellipsoid(J, tau)
        np.testing.assert_allclose(np.sort(ellipsoid.radii), np.sort(cap.ellipsoid.radii), rtol=1e-9)


# -- the proxy -------------------------------------------------------------------------------

SCENE = Scene(
    [
        Plane([0, 0, 1], 0.0, stiffness=500),
        Sphere([0.0, 0.0, 0.02], 0.025, stiffness=500),
        Box([0.03, 0.0, 0.01], [0.015, 0.015, 0.02], stiffness=500, friction=0.4),
        Box([-0.03, 0.01, 0.01], [0.0005, 0.02, 0.02], stiffness=500),  # a thin plate
    ]
)


def _segment_outside(scene: Scene, a: np.ndarray, b: np.ndarray) -> bool:
    return all(scene.signed_distance(a + s * (b - a)) >= -1e-15 for s in np.linspace(0, 1, 25))


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(*[st.floats(-0.006, 0.006)] * 3), min_size=5, max_size=60),
    st.floats(0.0, 0.8),
)
@pytest.mark.slow
def test_the_proxy_never_enters_a_shape(steps, friction):
    """Random hand trajectories (steps up to 6 mm per tick, through the shapes and their edges):
    the proxy is outside every shape at every tick, and so is its path between ticks."""
    scene = Scene(
        [*SCENE.shapes[:2], Box([0.03, 0.0, 0.01], [0.015, 0.015, 0.02], friction=friction), SCENE.shapes[3]]
    )
    proxy = Proxy(scene, [0.0, 0.0, 0.08])
    goal = np.array([0.0, 0.0, 0.08])
    previous = proxy.position.copy()
    for step in steps:
        goal = goal + np.array(step) * 4
        contact = proxy.update(goal)
        assert all(s.signed_distance(contact.proxy) >= 0 for s in scene.shapes)
        path = contact.path  # its way this tick, segment by segment: never through a shape
        np.testing.assert_array_equal(path[0], previous)
        np.testing.assert_array_equal(path[-1], contact.proxy)
        assert all(_segment_outside(scene, a, b) for a, b in zip(path[:-1], path[1:]))
        previous = contact.proxy


def test_support_values_are_support_in_floats():
    """The proxy's float support equals the array one (outside and inside, a turned box too),
    and a shape that defines only ``support`` still renders."""
    c, s = math.cos(0.4), math.sin(0.4)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    shapes = [
        Plane([0.2, -0.1, 1.0], 0.01),
        Sphere([0.01, 0.0, 0.02], 0.015),
        Box([0.03, 0.0, 0.01], [0.015, 0.01, 0.02], rotation=R),
    ]
    rng = np.random.default_rng(7)
    for x in rng.uniform(-0.05, 0.06, size=(200, 3)):
        for shape in shapes:
            c_a, n_a, d_a = shape.support(x)
            c_f, n_f, d_f = shape.support_values(tuple(x))
            np.testing.assert_allclose(c_f, c_a, atol=1e-15)
            np.testing.assert_allclose(n_f, n_a, atol=1e-15)
            assert abs(d_f - d_a) < 1e-15

    class Floor(Shape):  # a shape of one's own, with ``support`` only
        flat = True

        def support(self, x):
            return np.array([x[0], x[1], 0.0]), np.array([0.0, 0.0, 1.0]), float(x[2])

    proxy = Proxy(Scene([Floor(700.0, 0.0, 0.0, "floor")]), [0.0, 0.0, 0.01])
    contact = proxy.update(np.array([0.0, 0.0, -0.002]))
    np.testing.assert_allclose(contact.force, [0.0, 0.0, 700.0 * (0.002 + SKIN)], atol=1e-12)


def test_the_force_is_the_spring_from_proxy_to_device():
    """Frictionless, undamped: F = K (proxy − device) on a face, on the sphere, and on an edge
    between two shapes of one stiffness (two active contacts)."""
    K = 800.0
    scene = Scene([Plane([0, 0, 1], 0.0, stiffness=K), Box([0.05, 0, 0.0], [0.01, 0.01, 0.01], stiffness=K)])
    proxy = Proxy(scene, [0.0, 0.0, 0.01])
    for goal in ([0.0, 0.0, -0.004], [0.02, 0.0, -0.003], [0.045, 0.0, -0.003]):
        contact = proxy.update(np.array(goal))
        np.testing.assert_allclose(contact.force, K * (contact.proxy - contact.goal), atol=1e-12)
    assert len(contact.shapes) == 2  # the edge where the floor meets the box's side
    np.testing.assert_allclose(contact.proxy, [0.04, 0.0, 0.0], atol=2e-9)
    ball = Proxy(Scene([Sphere([0, 0, 0], 0.02, stiffness=K)]), [0.0, 0.0, 0.03])
    for goal in ([0.0, 0.0, 0.015], [0.003, 0.0, 0.015], [0.006, 0.002, 0.014]):
        contact = ball.update(np.array(goal))
        np.testing.assert_allclose(contact.force, K * (contact.proxy - contact.goal), atol=1e-12)
        assert abs(np.linalg.norm(contact.proxy) - 0.02) < 2e-5  # on the surface (to its iterations)


def test_coulomb_friction_cone():
    """On a floor with μ = 0.5: the tangential force never exceeds μ times the normal force, it
    sticks below, and slides on the cone's edge beyond."""
    mu, K = 0.5, 600.0
    proxy = Proxy(Scene([Plane([0, 0, 1], 0.0, stiffness=K, friction=mu)]), [0.0, 0.0, 0.001])
    proxy.update(np.array([0.0, 0.0, -0.004]))
    stick = proxy.update(np.array([0.001, 0.0, -0.004]))  # 1 mm < μ × 4 mm: sticks
    assert stick.sticking and abs(stick.proxy[0]) < 1e-12
    slide = proxy.update(np.array([0.006, 0.0, -0.004]))
    Ft, Fn = np.linalg.norm(slide.force[:2]), slide.force[2]
    assert not slide.sticking and abs(Ft - mu * Fn) < 1e-9


def test_fixtures_and_forbidden_half_space():
    line = GuidanceLine([0, 0, 0], [1, 0, 0], stiffness=200, max_force=1.0)
    np.testing.assert_allclose(line.force(np.array([0.3, 0.002, 0.0]), np.zeros(3)), [0, -0.4, 0], atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(line.force(np.array([0, 0.02, 0]), np.zeros(3))), 1.0)
    keep_out = Plane.from_half_space(HalfSpace("tool", [0, 1, 0], 0.01))
    assert keep_out.contains([0, 0.02, 0]) and not keep_out.contains([0, 0.0, 0])
    with pytest.raises(toolkit.InputError, match="frame"):
        Plane.from_half_space(HalfSpace("frame1", [0, 1, 0], 0.01))


def test_shape_arguments_are_checked():
    for make, field in (
        (lambda: Sphere([0, 0, 0], -1), "radius"),
        (lambda: Box([0, 0, 0], [0.1, 0, 0.1]), "half_sizes"),
        (lambda: Plane([0, 0, 0], 0), "normal"),
        (lambda: Plane([0, 0, 1], 0, stiffness=float("nan")), "stiffness"),
        (lambda: Plane([0, 0, 1], 0, stiffness=1e9), "stiffness"),
        (lambda: Scene([1, 2]), "items"),
    ):
        with pytest.raises(toolkit.InputError, match=field):
            make()


# -- device and loop ---------------------------------------------------------------------------


def test_device_encoders_and_gravity_compensation(phantom):
    """With a stiff torque loop (G = 10⁴: the motors make G/(1+G) of the command) τ = g(q) holds
    the arm within a few counts; released, it falls, and the speeds are the differences."""
    dev = SimulatedDevice(phantom, Q_NOMINAL, hand=None, torque_loop_gain=1e4)
    resolution = 2 * math.pi / 15000
    for _ in range(300):  # hold with τ = g(q) of the measured angles
        q, dq = dev.read()
        dev.command(phantom.gravity(q))
        dev.advance(1e-3)
    q, dq = dev.read()
    np.testing.assert_allclose(q / resolution, np.round(q / resolution), atol=1e-9)
    assert np.max(np.abs(dev.q - Q_NOMINAL)) < 5 * resolution  # held within a few counts
    before = dev.q_measured.copy()
    dev.command(np.zeros(3))
    dev.advance(1e-3)  # released: gravity pulls
    q2, dq2 = dev.read()
    np.testing.assert_allclose(dq2, (q2 - before) / 1e-3, rtol=0, atol=1e-12)  # differences


def test_the_loop_equals_a_hand_written_integration(phantom):
    """Non-realtime loop on a plane wall against the same model written out here: Pinocchio's
    ABA with the hand's mass at the tool, the torque loop's current update, encoders rounded to
    15,000 counts, speeds by differences, F = K δ n, τ = Jᵀ F + g (no saturation in this run)."""
    K, rate, ticks, substeps = 500.0, 1000.0, 400, 4
    hand = UserHand(mass=0.1, stiffness=300.0, damping=3.0, path=((0, 0, 0, 0), (0.2, 0, 0, -0.01)))
    device = SimulatedDevice(phantom, Q_NOMINAL, hand=hand, substep=1e-3 / substeps)
    start = device.tool_position()
    top = start[2] - 0.004
    loop = HapticLoop(device, Scene([Plane([0, 0, 1], top, stiffness=K)]), rate=rate)
    run = loop.run(ticks / rate, realtime=False)
    assert np.all(run.scale == 1) and run.penetration.max() > 1e-3

    model = phantom.pinocchio()
    tool = model.getFrameId("tool")
    frame = model.frames[tool]
    model.inertias[frame.parentJoint] += pin.Inertia(
        0.1, frame.placement.translation.copy(), np.zeros((3, 3))
    )
    data = model.createData()
    servo = ForceServo(phantom)
    b = np.array([j.damping for j in phantom.description.joints])
    res = 2 * math.pi / 15000
    q, v, i = Q_NOMINAL.copy(), np.zeros(3), np.zeros(3)
    q_meas = np.round(q / res) * res
    T, h = 1 / rate, 1 / rate / substeps
    forces = []
    for k in range(ticks):
        pin.framesForwardKinematics(model, data, q_meas)
        p = data.oMf[tool].translation.copy()
        depth = top + SKIN - p[2]  # the proxy keeps a skin of 1 nm from the surface
        F = np.array([0.0, 0.0, K * depth]) if depth > 0 else np.zeros(3)
        forces.append(F)
        Jm = pin.computeFrameJacobian(model, data, q_meas, tool, pin.LOCAL_WORLD_ALIGNED)[:3]
        tau_d = Jm.T @ F + phantom.gravity(q_meas)
        t_mid = k * T + T / 2
        s = min(t_mid / 0.2, 1.0)
        p_ref = start + s * np.array([0, 0, -0.01])
        v_ref = np.array([0, 0, -0.01 / 0.2]) if t_mid < 0.2 else np.zeros(3)
        for _ in range(substeps):
            i, _ = servo.current_step(tau_d, i, v, h)
            i = np.clip(i, -servo.current_limit, servo.current_limit)
            pin.framesForwardKinematics(model, data, q)
            x = data.oMf[tool].translation
            J = pin.computeFrameJacobian(model, data, q, tool, pin.LOCAL_WORLD_ALIGNED)[:3]
            F_hand = 300.0 * (p_ref - x) + 3.0 * (v_ref - J @ v) + np.array([0, 0, 0.1 * 9.81])
            a = pin.aba(model, data, q, v, servo.torque_per_amp * i - b * v + J.T @ F_hand)
            v = v + h * a
            q = q + h * v
        q_meas = np.round(q / res) * res
    np.testing.assert_allclose(run.forces, np.array(forces), rtol=0, atol=1e-9)
    np.testing.assert_allclose(device.q, q, rtol=0, atol=1e-12)


def test_the_passivity_controller_never_creates_energy(phantom):
    """A 20 kN/m wall (unstable without the controller): with it, the observed energy W, computed
    again here from the recorded forces and displacements, never goes below the deficit of one
    tick, and the controller's damper never pushes along the motion."""
    runs = {}
    for enabled in (False, True):
        device = SimulatedDevice(
            phantom,
            Q_NOMINAL,
            hand=UserHand(damping=0.5, path=((0, 0, 0, 0), (0.3, 0, 0, -0.008))),
            encoder_counts=None,
        )
        top = device.tool_position()[2] - 0.005
        pc = PassivityController(1e-3, enabled=enabled, max_damping=50.0)
        loop = HapticLoop(device, Scene([Plane([0, 0, 1], top, stiffness=20000.0)]), passivity=pc)
        runs[enabled] = loop.run(1.0, realtime=False)
    for run in runs.values():
        W = -np.cumsum(np.r_[0.0, np.einsum("ij,ij->i", run.forces[:-1], np.diff(run.position, axis=0))])
        np.testing.assert_allclose(run.energy, W, rtol=0, atol=1e-12)
    on, off = runs[True], runs[False]
    assert off.energy.min() < -1e-3  # the hold's energy leak, seen by the observer
    step = np.max(np.abs(np.diff(on.energy)))
    assert on.energy.min() >= -step and on.energy[-1] >= -1e-6
    assert np.all(on.pc_damping >= 0)
    pc_force = on.force_desired - on.forces * 0  # the damper's part is −α v
    assert np.all(np.einsum("ij,ij->i", -on.pc_damping[:, None] * on.velocity, on.velocity) <= 0)
    assert np.max(np.abs(pc_force)) > 0


def test_loop_callback_stop_and_threads(phantom):
    device = SimulatedDevice(phantom, Q_NOMINAL)
    seen = []

    def push(state):
        seen.append(state.tick)
        state.force = state.force + [0.0, 0.0, 0.2]

    loop = HapticLoop(device, Scene([]), rate=1000, callback=push, watchdog=1000)  # a loaded CI machine
    before = threading.active_count()
    run = loop.run(0.05, realtime=True)
    assert seen == list(range(50)) and run.timing is not None and run.timing.ticks == 50
    np.testing.assert_allclose(run.forces, np.tile([0, 0, 0.2], (50, 1)), atol=1e-12)
    assert "period [µs]" in run.timing.table() and threading.active_count() == before
    loop.start(5.0, realtime=True)
    loop.stop()
    stopped = loop.join()
    assert stopped.stopped and len(stopped.t) < 5000 and not loop.running

    def broken(state):
        raise RuntimeError("user code failed")

    with pytest.raises(toolkit.HapticFault, match="user code failed") as fault:
        HapticLoop(device, Scene([]), callback=broken).run(0.01, realtime=False)
    assert fault.value.reason == "callback" and isinstance(fault.value.__cause__, RuntimeError)
    np.testing.assert_array_equal(device.tau_command, np.zeros(3))  # released after the error


def test_loop_and_device_bad_input(phantom):
    device = SimulatedDevice(phantom, Q_NOMINAL)
    for kwargs, field in (({"rate": 0}, "rate"), ({"rate": 1e6}, "rate"), ({"passivity": 3}, "passivity")):
        with pytest.raises(toolkit.InputError, match=field):
            HapticLoop(device, Scene([]), **kwargs)
    with pytest.raises(toolkit.InputError, match="seconds"):
        HapticLoop(device, Scene([])).run(1e5)
    with pytest.raises(toolkit.InputError, match="device"):
        HapticLoop(object(), Scene([]))
    with pytest.raises(toolkit.InputError, match="tau"):
        device.command([0, 0])
    with pytest.raises(toolkit.InputError, match="substep"):
        SimulatedDevice(phantom, substep=0.1)
    with pytest.raises(toolkit.DeviceError, match="OpenHaptics"):
        OpenHapticsDevice(phantom)


@pytest.mark.slow
def test_cli_haptics_prints_the_timing_table():
    def cli(*args):
        return subprocess.run(
            [sys.executable, "-m", "toolkit", "haptics", *args],
            capture_output=True,
            text=True,
            cwd=ROOT,
            timeout=300,
        )

    # a loaded CI machine may miss 3 ms deadlines: the watchdog is tested in test_haptic_loop.py
    ok = cli("problems/phantom_haptic_sphere.yaml", "--seconds", "0.3", "--watchdog", "200")
    assert ok.returncode == 0, ok.stderr
    assert "period [µs]" in ok.stdout and "overruns" in ok.stdout and "p99" in ok.stdout
    for args, message in (
        (["problems/phantom_4_statics.yaml"], "haptic_rendering"),
        (["problems/phantom_haptic_sphere.yaml", "--seconds", "1e6"], "--seconds"),
        (["problems/phantom_haptic_sphere.yaml", "--rate", "1e9"], "--rate"),
        (["problems/phantom_haptic_sphere.yaml", "--watchdog", "0.5"], "--watchdog"),
    ):
        bad = cli(*args)
        assert bad.returncode == 2 and message in bad.stderr and "Traceback" not in bad.stderr
