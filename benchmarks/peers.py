"""The peers of the benchmarks, each set up on the same PHANTOM model as the toolkit.

- pink (pin-pink): position-only FrameTask on the toolkit's own Pinocchio model (same file),
  default configuration limit; the target rotation is set to the tool's current one, since
  pink's frame error is the log of the whole pose error.
- Robotics Toolbox: a DHRobot with the same standard-DH rows, base and limits; its C++
  ``ETS.ik_LM`` and Python ``ikine_LM``, position mask.
- IKPy: a chain read from the toolkit's exported URDF.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

import toolkit


def median_us(fn, calls: int = 3000, warmup: int = 50) -> float:
    """Median wall time of ``fn()`` [µs] over ``calls`` calls."""
    for _ in range(warmup):
        fn()
    times = np.empty(calls)
    for k in range(calls):
        t = time.perf_counter()
        fn()
        times[k] = time.perf_counter() - t
    return float(np.median(times) * 1e6)


class Pink:
    """pink's differential IK on the same Pinocchio model."""

    def __init__(self, robot: toolkit.Robot, solver: str = "proxqp") -> None:
        import pink
        from pink.tasks import FrameTask

        self.pink, self.solver = pink, solver
        self.model = robot.pinocchio()
        self.data = self.model.createData()
        self.task = FrameTask("tool", position_cost=1.0, orientation_cost=0.0)
        self.conf = pink.Configuration(self.model, self.data, np.zeros(robot.dof))

    def step(self, q: np.ndarray, target: np.ndarray, dt: float) -> np.ndarray:
        self.conf.update(q)
        T = self.conf.get_transform_frame_to_world("tool").copy()
        T.translation = target
        self.task.set_target(T)
        v = self.pink.solve_ik(self.conf, [self.task], dt, solver=self.solver, safety_break=False)
        return q + v * dt


def rtb_robot(robot: toolkit.Robot):
    import roboticstoolbox as rtb
    from spatialmath import SE3

    links = [
        rtb.RevoluteDH(d=j.d, a=j.a, alpha=j.alpha, offset=j.theta, qlim=[j.lower, j.upper])
        for j in robot.description.joints
    ]
    return rtb.DHRobot(links, base=SE3(robot.description.base, check=False), name=robot.name)


def ikpy_chain(robot: toolkit.Robot, folder: Path):
    from ikpy.chain import Chain

    path = folder / f"{robot.name}.urdf"
    path.write_text(robot.to_urdf())
    with warnings.catch_warnings():  # IKPy warns that its default mask holds fixed links
        warnings.simplefilter("ignore")
        chain = Chain.from_urdf_file(str(path), base_elements=["world"])
    mask = [link.joint_type != "fixed" for link in chain.links]
    return Chain.from_urdf_file(str(path), base_elements=["world"], active_links_mask=mask)
