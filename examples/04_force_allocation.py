"""Force allocation against the motors: τ = Jᵀ F + g(q) within the PHANTOM's torque limits.
A request beyond them gets the nearest achievable force, or (keep_direction=True, as a haptic
device saturates) the request scaled down. Run: python examples/04_force_allocation.py
"""

import numpy as np

import toolkit

robot = toolkit.load_robot("phantom")
q = np.array([0.1, 0.5, 0.3])
print(f"torque limits {robot.effort_limit} N·m; g(q) = {np.round(robot.gravity(q), 5)} N·m")
for F in ([0.5, 0.2, -0.5], [3.0, 2.0, -5.0]):
    nearest = toolkit.allocate_force(robot, q, F)
    scaled = toolkit.allocate_force(robot, q, F, keep_direction=True)
    print(f"F = {F} N:")
    print(
        f"  nearest:        τ = {np.round(nearest.tau, 5)}, force {np.round(nearest.force, 4)} N, "
        f"saturated {nearest.saturated}"
    )
    print(
        f"  keep direction: τ = {np.round(scaled.tau, 5)}, force {np.round(scaled.force, 4)} N "
        f"(α = {scaled.scale:.4f})"
    )
free = toolkit.singularity(robot, [0.0, 0.0, 0.0]).free_forces[0]
held = toolkit.allocate_force(robot, [0, 0, 0], 2 * free)
print(
    f"at θ = 0 the structure holds 2 N along {np.round(free, 4)} at no motor torque beyond gravity: "
    f"τ − g = {np.round(held.tau - held.gravity, 12) + 0.0} N·m"
)
