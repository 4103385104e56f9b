"""The singular escape: from the stretched PHANTOM (θ3 = 0), reach a point 3 cm nearer along
the direction the Jacobian has lost. A Newton step cannot move that way; the solver steps
along the null motion and bends the elbow. Run: python examples/02_singular_escape.py
"""

import numpy as np

import toolkit

robot = toolkit.load_robot("phantom")
q0 = np.array([0.0, 0.8, 0.0])
report = toolkit.singularity(robot, q0)
print(
    f"at q0 = {q0}: singular {report.singular}, σ_min {report.sigma_min:.2e}, "
    f"lost direction {np.round(report.lost_directions[0], 4)}"
)
target = robot.position(q0) - 0.03 * report.lost_directions[0]
result = toolkit.solve_ik(robot, target, q0)
print(result)
print("the solver's iterates (IKResult.path, what `toolkit view` animates):")
for k, q in enumerate(result.path):
    gap = np.linalg.norm(robot.position(q) - target)
    print(f"  {k}: q = {np.array2string(q, precision=4)}  {gap * 1e3:8.4f} mm from the target")
