"""Tracking with a coupled limit: the real Omni's parallelogram bounds shoulder + elbow
(robot.joint_constraints, a LinearJointLimit every solver honours). A circle that asks for more
is tracked as far as the limit lets it, never past it. Run: python examples/08_coupled_limit_tracking.py
"""

import numpy as np
from _common import QUICK

import toolkit

omni = toolkit.load_robot("omni")
(parallelogram,) = omni.joint_constraints
print(parallelogram)
ik = toolkit.DifferentialIK(omni)  # default constraints: joint, velocity and the parallelogram
q = np.array([0.0, 0.6, 0.4])
centre, radius, dt = omni.position(q) + [0.0, 0.0, 0.04], 0.06, 1e-3
t = np.arange(0.0, 1.0 if QUICK else 2.0, dt)
G = np.asarray(parallelogram.G)[0]
worst, active, errors = -np.inf, 0, []
for tk in t:
    target = centre + radius * np.array([0.0, np.sin(np.pi * tk), -np.cos(np.pi * tk)])
    q = ik.step(q, target, dt).q
    value = G @ q
    worst = max(worst, value - parallelogram.upper[0], parallelogram.lower[0] - value)
    active += bool(min(abs(value - parallelogram.upper[0]), abs(value - parallelogram.lower[0])) < 1e-6)
    errors.append(np.linalg.norm(omni.position(q) - target))
print(
    f"{len(t)} steps: shoulder + elbow at its limit in {active} of them, never beyond it "
    f"(worst {worst:+.1e} rad); tracking error up to {max(errors) * 1e3:.1f} mm where the limit holds the arm"
)
