"""The PHANTOM's reachable domain within its joint limits: a vertical slice through the axis of
joint 1 (x = 0), each grid point tested by the closed-form IK. Run: python examples/06_workspace.py
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from _common import QUICK, save  # noqa: E402

import toolkit  # noqa: E402

robot = toolkit.load_robot("phantom")
L0 = robot.params["L0"]
n = 40 if QUICK else 120
y = np.linspace(-0.3, 0.3, n)
z = np.linspace(L0 - 0.3, L0 + 0.3, n)
reachable = np.array([[bool(robot.ik([0.0, yy, zz])) for yy in y] for zz in z])
reach = max(
    np.linalg.norm(robot.position(q) - [0, 0, L0])
    for q in np.random.default_rng(0).uniform(robot.lower, robot.upper, (2000, 3))
)
bound = np.hypot(robot.params["L1"], robot.params["L2"] + robot.params["L3"])
print(
    f"{reachable.mean() * 100:.1f} % of the slice is reachable; farthest sampled point {reach:.4f} m "
    f"from the shoulder (√(L1² + (L2 + L3)²) = {bound:.4f} m)"
)
fig, ax = plt.subplots(figsize=(5.5, 5))
ax.contourf(y, z, reachable.astype(float), levels=[0.5, 1.5], colors=["#9ecae1"])
ax.plot(0, L0, "k+", ms=10)
ax.set_aspect("equal")
ax.set_xlabel("y [m]")
ax.set_ylabel("z [m]")
ax.set_title("PHANTOM: reachable within the limits (slice x = 0)")
save(fig, "06_workspace.png")
