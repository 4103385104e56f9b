"""A live 1 kHz differential-IK loop on the PHANTOM: track a 2 cm circle, plot the error.

The loop is what a servo thread would run: one compiled QP step per millisecond, within the
joint and velocity limits. Run: python examples/01_dik_circle.py
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from _common import QUICK, save  # noqa: E402

import toolkit  # noqa: E402

robot = toolkit.load_robot("phantom")
ik = toolkit.DifferentialIK(robot)  # built once: position task, joint and velocity limits
q = np.array([0.0, 0.7, 0.9])
start = robot.position(q)
radius, period, dt = 0.02, 2.0, 1e-3
centre = start - [0.0, radius, 0.0]  # the circle starts at the tool point
t = np.arange(0.0, 0.5 if QUICK else 2.0, dt)
errors = np.zeros(len(t))
for k, tk in enumerate(t):
    angle = 2 * np.pi * tk / period
    target = centre + radius * np.array([np.sin(angle), np.cos(angle), 0.0])
    step = ik.step(q, target, dt)
    q = step.q
    errors[k] = step.error_after  # ‖p* − p(q)‖ after the step
print(
    f"{len(t)} steps of {dt * 1e3:g} ms: largest error after a step {errors.max() * 1e6:.2f} µm, "
    f"last {errors[-1] * 1e6:.2f} µm; q = {np.round(q, 4)} within limits: {robot.within_limits(q)}"
)
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.semilogy(t, np.maximum(errors, 1e-12))
ax.set_xlabel("t [s]")
ax.set_ylabel("‖p(q) − p*‖ after each step [m]")
ax.set_title("PHANTOM: 1 kHz differential IK on a 2 cm circle")
save(fig, "01_dik_circle.png")
