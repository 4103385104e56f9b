"""Independent checks of one robot: CasADi against Pinocchio against the closed forms."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .errors import InputError
from .robot import Robot
from .validation import as_count

TOLERANCE = 1e-10
"""The one tolerance every comparison must meet [m, m/rad, N·m]."""
MAX_SAMPLES = 100_000
"""Most configurations one check compares (about 20 s on the PHANTOM)."""


@dataclass
class ConsistencyReport:
    """Worst gap (max absolute entry difference) of each comparison, over ``samples`` configurations."""

    robot: str
    samples: int
    gaps: dict[str, float] = field(default_factory=dict)
    tolerance: float = TOLERANCE

    @property
    def ok(self) -> bool:
        return all(gap <= self.tolerance for gap in self.gaps.values())

    def __str__(self) -> str:
        width = max(len(k) for k in self.gaps)
        lines = [
            f"consistency of {self.robot!r} over {self.samples} random configurations "
            f"(tolerance {self.tolerance:.0e}):"
        ]
        for key, gap in self.gaps.items():
            lines.append(f"  {key:<{width}}  {gap:.2e}  {'ok' if gap <= self.tolerance else 'FAILED'}")
        return "\n".join(lines)


def random_configurations(robot: Robot, samples: int, seed: int = 0) -> np.ndarray:
    """``samples`` configurations drawn uniformly within the joint limits and the joint
    constraints (by rejection), (samples, dof).

    Raises:
        InputError: when hardly any configuration of the box meets the joint constraints.
    """
    rng = np.random.default_rng(seed)
    if not robot.joint_constraints:
        return rng.uniform(robot.lower, robot.upper, size=(samples, robot.dof))
    kept: list[np.ndarray] = []
    for _ in range(1000):
        batch = rng.uniform(robot.lower, robot.upper, size=(max(samples, 64), robot.dof))
        kept += [q for q in batch if robot.within_limits(q)]
        if len(kept) >= samples:
            return np.array(kept[:samples]).reshape(samples, robot.dof)
    raise InputError(
        f"fewer than {samples} of {1000 * max(samples, 64)} random configurations of {robot.name!r} meet its "
        "joint constraints",
        field="joint_constraints",
    )


def _pinocchio_values(model: pin.Model, data: pin.Data, q: np.ndarray):
    fid = model.getFrameId("tool")
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    T = data.oMf[fid].homogeneous
    J6 = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    J6 = J6.reshape(6, model.nv)  # a one-joint arm's comes back flat, (6,): it broadcast against (6, 1)
    g = pin.computeGeneralizedGravity(model, data, q)
    return T, J6[:3], g, J6


def _frame_ids(model: pin.Model, names: list[str]) -> dict[str, int]:
    """Pinocchio's frame of each named frame (a URDF link is a BODY frame; ours are OP_FRAMEs)."""
    ids = {}
    for name in names:
        for kind in (pin.FrameType.OP_FRAME, pin.FrameType.BODY):
            if model.existFrame(name, kind):
                ids[name] = model.getFrameId(name, kind)
                break
    return ids


def check_consistency(robot: Robot, samples: int = 300, seed: int = 0) -> ConsistencyReport:
    """Compare every model of ``robot`` at ``samples`` random configurations within its limits.

    Comparisons: CasADi tool transform, position and pose Jacobians, gravity and every named
    frame against Pinocchio's (built from the same file: from the chain for a DH file, by
    Pinocchio's own URDF parser for a URDF), and Pinocchio's against the exported URDF's;
    analytic against geometric Jacobian;
    against the arm family's closed forms (position, Jacobian, gravity, the PHANTOM's
    vector loop); closed-form IK round trips ``q ∈ ik(fk(q))``.

    Raises:
        InputError: for ``samples`` outside 1..MAX_SAMPLES or a negative ``seed``.
    """
    samples = as_count(samples, "samples", minimum=1, maximum=MAX_SAMPLES)
    seed = as_count(seed, "seed", maximum=2**63 - 1)
    model = robot.pinocchio()
    data = model.createData()
    urdf_model = pin.buildModelFromXML(robot.to_urdf())
    urdf_model.gravity.linear = model.gravity.linear
    urdf_data = urdf_model.createData()
    gaps: dict[str, float] = {}

    def record(key: str, a: ArrayLike, b: ArrayLike) -> None:
        a, b = np.asarray(a), np.asarray(b)
        gap = float(np.max(np.abs(a - b))) if a.shape == b.shape else np.inf  # never broadcast
        gaps[key] = max(gaps.get(key, 0.0), gap)

    cf: Any = robot.closed_form  # a family of the tool point, where it is used below
    P = robot.description.params
    frames = _frame_ids(model, robot.frame_names)
    for q in random_configurations(robot, samples, seed):
        T, J, g = robot.fk(q), robot.jacobian(q), robot.gravity(q)
        T_pin, J_pin, g_pin, J6_pin = _pinocchio_values(model, data, q)
        T_urdf, J_urdf, g_urdf, _ = _pinocchio_values(urdf_model, urdf_data, q)
        record("fk: casadi vs pinocchio", T, T_pin)
        record("jacobian: casadi vs pinocchio", J, J_pin)
        record("pose jacobian: casadi vs pinocchio", robot.jacobian_pose(q), J6_pin)
        record("gravity: casadi vs pinocchio", g, g_pin)
        for name, fid in frames.items():
            record("named frames: casadi vs pinocchio", robot.frame(name, q), data.oMf[fid].homogeneous)
        record("fk: pinocchio vs URDF", T_pin, T_urdf)
        record("jacobian: pinocchio vs URDF", J_pin, J_urdf)
        record("gravity: pinocchio vs URDF", g_pin, g_urdf)
        record("jacobian: analytic vs geometric", J, robot.jacobian(q, "geometric"))
        if robot.closed_form_target == "pose":  # a family found from the kinematics
            best = min((np.max(np.abs(s - q)) for s in robot.ik(T, q_hint=q)), default=np.inf)
            record("ik: q in ik(fk(q)) (pose)", best, 0.0)
        elif cf is not None:
            record("position: casadi vs closed form", T[:3, 3], cf.position(P, q))
            record("jacobian: casadi vs closed form", J, cf.jacobian(P, q))
            record("gravity: casadi vs closed form", g, cf.gravity(P, q))
            if hasattr(cf, "position_vector_loop"):
                record("position: DH vs vector loop", T[:3, 3], cf.position_vector_loop(P, q))
            solutions = robot.ik(T[:3, 3], q_hint=q)
            best = min((np.max(np.abs(s - q)) for s in solutions), default=np.inf)
            record("ik: q in ik(fk(q))", best, 0.0)
    return ConsistencyReport(robot=robot.name, samples=samples, gaps=gaps)
