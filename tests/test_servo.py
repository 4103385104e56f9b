"""Force servo and virtual wall: the motor loop, and a stable wall below the bound."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.haptics import ForceServo, Plane, ServoTrial, passivity_bound, simulate_wall, stiffness_sweep

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

Q0 = np.array([0.0, 0.6, 0.7])


def _wall_below(robot, stiffness: float = 400.0) -> Plane:
    """A horizontal wall 1 cm below the tool at Q0 (solid below, normal +z)."""
    return Plane([0.0, 0.0, 1.0], robot.position(Q0)[2] - 0.01, stiffness=stiffness)


def test_current_step_matches_fine_integration(phantom):
    """The exact current update against explicit Euler with tiny steps of the same circuit."""
    servo = ForceServo(phantom)
    m, kn = servo.motor, servo.torque_per_amp
    tau_d, speed, i0 = np.array([0.05, -0.1, 0.02]), np.array([0.3, -0.2, 0.1]), np.zeros(3)
    h = 1e-4
    exact, saturated = servo.current_step(tau_d, i0, speed, h)
    i = i0.copy()
    steps = 200_000
    for _ in range(steps):
        u = np.clip(servo.gain * (tau_d - kn * i), -m.supply_voltage, m.supply_voltage)
        i = i + (h / steps) * (u - m.resistance * i - kn * speed) / m.inductance
    assert not saturated
    np.testing.assert_allclose(exact, i, rtol=1e-4, atol=1e-9)
    # torque follows G/(1+G) of the request at steady state (no motion)
    steady, _ = servo.current_step(tau_d, i0, np.zeros(3), 1.0)
    np.testing.assert_allclose(kn * steady, tau_d * 20 / 21, rtol=1e-12)


def test_wall_is_stable_below_the_passivity_bound(phantom):
    wall = _wall_below(phantom)
    bound = passivity_bound(phantom, Q0, wall.normal, 1e-3, wall.damping)
    assert wall.stiffness < bound
    sim = simulate_wall(phantom, wall, Q0, duration=1.5)
    assert sim.stable and np.all(np.isfinite(sim.q))
    assert sim.summary["max_penetration"] > 0
    # at rest in the wall the produced force balances K δ within the torque loop's error
    final = sim.summary
    assert np.isclose(final["final_force_desired"], 400.0 * final["final_penetration"], rtol=1e-6, atol=1e-3)
    assert abs(final["final_force"] - final["final_force_desired"]) < 0.15 * final["final_force_desired"]
    assert np.all(sim.t[1:] - sim.t[:-1] > 0) and np.isclose(sim.t[1] - sim.t[0], 1e-3)


def test_stiffness_sweep_finds_an_instability_and_reports_the_bounds(phantom):
    sweep = stiffness_sweep(
        phantom, Q0, [30000, 300, 3000], ServoTrial(_wall_below(phantom), {"duration": 1.0})
    )
    np.testing.assert_array_equal(sweep.stiffness, [300, 3000, 30000])  # sorted
    assert sweep.stable[0] and not sweep.stable[-1]
    assert sweep.largest_stable in (300.0, 3000.0)
    assert sweep.stable_with_pc is None and sweep.largest_stable_with_pc is None  # no controller
    assert [list(run) for run in sweep.runs] == [["without_pc"]] * 3
    assert sweep.runs[-1]["without_pc"].wall.stiffness == 30000
    # Colgate's 2 b / T with b = nᵀ J⁻ᵀ diag(b_j) J⁻¹ n at Q0, from the robot file's joint damping
    J = phantom.jacobian(Q0)
    b = np.array([j.damping for j in phantom.description.joints])
    n = np.array([0.0, 0.0, 1.0])
    Jinv_n = np.linalg.solve(J, n)
    assert np.isclose(sweep.tool_damping, Jinv_n @ (b * Jinv_n), rtol=1e-9)
    assert np.isclose(sweep.passivity_bound, 2 * sweep.tool_damping / 1e-3, rtol=1e-12)
    assert "Colgate's bound" in str(sweep)


def test_recorded_signals_obey_the_sheets_law_tick_by_tick(phantom):
    """Sheet Q6 on the servo's own records: u = k (τᵈ − τ_measured) with k = G R/(N kt) from the
    robot file, τ_measured = N kt i, τᵈ = Jᵀ Fᵈ + g with J and g from the CasADi model at the
    measured angles (the servo uses Pinocchio's), q_measured on the encoder grid."""
    G = 20.0
    servo = ForceServo(phantom, torque_loop_gain=G)
    sim = simulate_wall(phantom, _wall_below(phantom), Q0, duration=0.8, servo=servo)
    s = sim.signals
    ticks = len(sim.t)
    assert ticks == 800 and all(len(v) == ticks for v in s.values())
    joints = phantom.description.joints
    N = np.array([j.gear_ratio for j in joints])
    kt = np.array([j.torque_constant for j in joints])
    np.testing.assert_array_equal(kt, phantom.params["kt"])
    k = G * servo.motor.resistance / (N * kt)
    np.testing.assert_allclose(s["tau_measured"], N * kt * s["current"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(s["voltage"], k * (s["tau_desired"] - s["tau_measured"]), rtol=0, atol=1e-12)
    assert np.max(np.abs(s["voltage"])) < servo.motor.supply_voltage  # the law unclipped
    assert np.max(np.abs(s["current"])) > 0  # the motors did work
    resolution = 2 * np.pi / 15000
    np.testing.assert_allclose(
        s["q_measured"] / resolution, np.round(s["q_measured"] / resolution), atol=1e-6
    )
    assert sim.force_saturated == 0
    for n in range(0, ticks, 37):
        q = s["q_measured"][n]
        J, g = phantom.jacobian(q), phantom.gravity(q)
        np.testing.assert_allclose(s["jacobian"][n], J, atol=1e-15)
        np.testing.assert_allclose(s["gravity"][n], g, atol=1e-15)
        np.testing.assert_allclose(s["tau_desired"][n], J.T @ sim.force_desired[n] + g, atol=1e-15)
    # the wall's Fᵈ = K δ n while δ > 0
    np.testing.assert_allclose(sim.force_desired[:, 2], 400.0 * np.maximum(sim.penetration, 0), atol=1e-12)
    assert np.any(sim.penetration > 0)


def test_the_current_follows_the_loop_between_ticks(phantom):
    """The amplifier's loop settles in L / (R (1 + G)) ≈ 6 µs, far within a period: the current
    recorded at tick n + 1 makes G/(1+G) of tick n's τᵈ, less the back-EMF's N kt q̇ / (R (1+G))
    per N kt, small at rest in the wall (the last 0.3 s)."""
    servo = ForceServo(phantom)
    m = servo.motor
    assert m.inductance / (m.resistance * 21) < 1e-5
    sim = simulate_wall(phantom, _wall_below(phantom), Q0, duration=1.5, servo=servo)
    s = sim.signals
    tail = slice(-300, None)
    later, now = s["tau_measured"][1:][tail], s["tau_desired"][:-1][tail]
    np.testing.assert_allclose(later, 20 / 21 * now, atol=1e-3 * np.max(np.abs(now)))
