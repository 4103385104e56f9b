"""Tasks and constraints as objects: a position task, a weak posture task, and a HalfSpace the
tool must not cross (a virtual fixture). The target lies beyond the plane: the tool stops on it.
Run: python examples/09_keep_out_plane.py
"""

import numpy as np

import toolkit
from toolkit.ik.limits import HalfSpace, default_constraints
from toolkit.ik.tasks import PositionTask, PostureTask

robot = toolkit.load_robot("phantom")
q = np.array([0.0, 0.7, 0.9])
p0 = robot.position(q)
floor = HalfSpace("tool", normal=[0, 0, -1], offset=-(p0[2] - 0.02), name="floor 2 cm below")  # z ≥ z0 − 2 cm
ik = toolkit.DifferentialIK(
    robot,
    tasks=[PositionTask("tool"), PostureTask(q_ref=q, weight=1e-3)],
    constraints=default_constraints(robot) + [floor],
)
target = p0 + [0.0, 0.0, -0.05]  # 5 cm down: 3 cm past the floor
for _ in range(3000):
    step = ik.step(q, [target, None], 1e-3)
    q = step.q
p = robot.position(q)
print(
    f"tool went from z = {p0[2]:.4f} m towards {target[2]:.4f} m and stopped at z = {p[2]:.6f} m "
    f"(the floor: {p0[2] - 0.02:.4f} m); floor value {floor.value(robot, q):+.2e} m (≤ 0 inside)"
)
print(ik.qp(q, [target, None], 1e-3).A.shape, "rows of the last QP's constraint matrix A (readable: ik.qp)")
