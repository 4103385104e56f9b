"""Force servo and virtual wall: the motor loop, and a stable wall below the bound."""

from __future__ import annotations

import numpy as np

import toolkit
from toolkit.servo import passivity_bound

Q0 = np.array([0.0, 0.6, 0.7])


def test_current_step_matches_fine_integration(phantom):
    """The exact current update against explicit Euler with tiny steps of the same circuit."""
    servo = toolkit.ForceServo(phantom)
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
    p0 = phantom.position(Q0)
    wall = toolkit.VirtualWall(p0 - [0, 0, 0.01], np.array([0.0, 0.0, 1.0]), 400.0)
    bound = passivity_bound(phantom, Q0, wall)
    assert wall.stiffness < bound
    sim = toolkit.simulate_wall(phantom, wall, Q0, duration=1.5)
    assert sim.stable and np.all(np.isfinite(sim.q))
    assert sim.summary["max_penetration"] > 0
    # at rest in the wall the produced force balances K δ within the torque loop's error
    final = sim.summary
    assert np.isclose(final["final_force_desired"], 400.0 * final["final_penetration"], rtol=1e-6, atol=1e-3)
    assert abs(final["final_force"] - final["final_force_desired"]) < 0.15 * final["final_force_desired"]
    assert np.all(sim.t[1:] - sim.t[:-1] > 0) and np.isclose(sim.t[1] - sim.t[0], 1e-3)


def test_stiffness_sweep_finds_an_instability_and_reports_the_bounds(phantom):
    p0 = phantom.position(Q0)
    sweep = toolkit.sweep_wall_stiffness(
        phantom, Q0, [300, 3000, 30000], p0 - [0, 0, 0.01], [0, 0, 1], duration=1.0
    )
    assert sweep.stable[0] and not sweep.stable[-1]
    assert sweep.largest_stable in (300.0, 3000.0)
    assert sweep.passivity_bound > 0 and sweep.nominal_maximum == 700.0
    assert "passivity bound" in str(sweep)
