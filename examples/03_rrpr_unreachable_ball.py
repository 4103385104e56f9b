"""The RRPR of the sheet with L1 = L3 = 0 (Q5): px² + py² + (pz − L0)² = d3² + L2², so no point
inside the ball of radius L2 about (0, 0, L0) is reachable. Sampled, and by the closed form.
Run: python examples/03_rrpr_unreachable_ball.py
"""

import numpy as np
from _common import QUICK

import toolkit

robot = toolkit.load_robot("rrpr", params={"L1": 0.0, "L3": 0.0})
L0, L2 = robot.params["L0"], robot.params["L2"]
rng = np.random.default_rng(0)
qs = rng.uniform(robot.lower, robot.upper, size=(2000 if QUICK else 20000, robot.dof))
distance = np.array([np.linalg.norm(robot.position(q) - [0, 0, L0]) for q in qs])
print(
    f"{len(qs)} random configurations: nearest tool point {distance.min():.6f} m from (0, 0, L0); L2 = {L2} m"
)
for r in (0.5 * L2, 0.99 * L2, 1.01 * L2, 1.5 * L2):
    p = np.array([0.0, r / np.sqrt(2), L0 + r / np.sqrt(2)])
    solutions = robot.ik(p)
    print(
        f"  a point {r:.4f} m from the centre: {len(solutions)} closed-form solution(s)"
        + (f", e.g. q = {np.round(solutions[0], 4)}" if solutions else "")
    )
