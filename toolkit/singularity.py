"""Singularities at one configuration: what the Jacobian says there.

At a configuration q, the task Jacobian J (m × n: the tool point's position Jacobian, 3 × n,
or with ``task="pose"`` the 6 × n Jacobian of the tool's linear and angular velocity, world
axes) has singular values σ1 ≥ … ≥ σm (zeros beyond n when n < m). Its *rank* is the
number of σ above ``tol`` · σ1 (``tol`` is relative, so it is free of units and of the arm's
size; default 1e-6); the arm is *singular* when the rank is below m. Then:

- the *lost directions* are the left singular vectors u with σ ≤ tol · σ1 (and those
  beyond n): the tool cannot move along them to first order;
- the *forces held for free* are the same vectors: Jᵀ u = 0, so a force along u
  costs no motor torque (τ = Jᵀ F), the structure carries it;
- the *null motions* are the right singular vectors beyond the rank (n > rank, e.g. the
  RRPR's θ4 or a 2R arm's nothing): joint motions that do not move the tool; each one, v,
  also says which torques cannot be made: vᵀ τ = 0 for every τ = Jᵀ F;
- the *factors* are the known factors of det J that vanish at q, with what they mean: those
  of the arm's closed-form family for its task (the sheet's families for the position, the
  6R families found from the kinematics for the pose: wrist, elbow, shoulder). A factor
  vanishes when |f(q)| ≤ ``tol`` × its largest value at 32 random configurations within the
  limits (its scale).

The symbolic singular set over the whole joint space is :mod:`toolkit.singular_sets`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .closed_form import target_of
from .errors import InputError
from .robot import Robot
from .validation import as_positive

DEFAULT_TOL = 1e-6
SCALE_SAMPLES = 32
"""Random configurations whose largest |f| is a factor's scale."""
TASKS = ("position", "pose")
_FORCE_NAMES = {"position": ("F_x", "F_y", "F_z"), "pose": ("F_x", "F_y", "F_z", "M_x", "M_y", "M_z")}


@dataclass
class SingularityReport:
    """What the task Jacobian says at one configuration (units of J: m/rad or m/m; rad/rad).

    Attributes:
        q: The configuration.
        singular: The rank is below the task's dimension m.
        sigma: The m singular values, largest first (zeros beyond n).
        sigma_min: The smallest of them, √ of the smallest eigenvalue of J Jᵀ.
        det: det J when J is square, else None.
        manipulability: √det(J Jᵀ), the product of the singular values.
        lost_directions: (m − rank, m) unit vectors, world axes.
        null_motions: (n − rank, n) unit joint motions.
        free_forces: The forces (wrenches) the structure holds at no torque: the lost directions.
        tol: The relative tolerance used.
        findings: Sentences a person reads.
        rank: The rank of J at ``tol``.
        task: ``"position"`` (m = 3) or ``"pose"`` (m = 6).
        factors: ``(equation, meaning)`` of each known factor of det J that vanishes at q (see
            the module docstring).
    """

    q: np.ndarray
    singular: bool
    sigma: np.ndarray
    sigma_min: float
    det: float | None
    manipulability: float
    lost_directions: np.ndarray
    null_motions: np.ndarray
    free_forces: np.ndarray
    tol: float
    findings: list[str] = field(default_factory=list)
    rank: int = 0
    task: str = "position"
    factors: list[tuple[str, str]] = field(default_factory=list)

    def __str__(self) -> str:
        ratio = self.sigma_min / self.sigma[0] if self.sigma[0] > 0 else 0.0
        lines = [
            f"q = {np.array2string(self.q, precision=4)}: "
            f"{'SINGULAR' if self.singular else 'regular'} (σ = {np.array2string(self.sigma, precision=3)}, "
            f"σ_min/σ_max = {ratio:.2e}, rank {self.rank} of {len(self.sigma)}, tol {self.tol:.0e})"
        ]
        if self.det is not None:
            lines.append(f"  det J = {self.det:.3e}")
        lines.append(f"  manipulability √det(J Jᵀ) = {self.manipulability:.3e}")
        lines += [f"  {f}" for f in self.findings]
        return "\n".join(lines)


def _canonical(v: np.ndarray) -> np.ndarray:
    """A unit vector with its largest entry positive and round-off zeros cleared."""
    v = np.where(np.abs(v) < 1e-12, 0.0, v)
    if not np.any(v):
        return v + 0.0
    return v * np.sign(v[np.argmax(np.abs(v))]) + 0.0


def fmt_vector(v: np.ndarray) -> str:
    """``(a, b, c)`` with 4 significant digits."""
    return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"


def task_jacobian(robot: Robot, q: np.ndarray, task: str = "position") -> np.ndarray:
    """The Jacobian of a task at q: ``position`` (3 × n) or ``pose`` (6 × n, world axes)."""
    if task == "position":
        return robot.jacobian(q)
    if task == "pose":
        return robot.jacobian_pose(q)
    raise InputError(f"unknown task {task!r} (use one of {', '.join(TASKS)})", field="task")


def analyse(J: np.ndarray, tol: float) -> tuple[np.ndarray, int, np.ndarray, np.ndarray]:
    """(σ padded to m, rank, lost directions (m − rank, m), null motions (n − rank, n)) of any m × n J."""
    m, n = J.shape
    U, s, Vt = np.linalg.svd(J, full_matrices=True)
    sigma = np.zeros(m)
    sigma[: len(s)] = s
    sigma_max = sigma[0] if sigma[0] > 0 else 1.0
    rank = int(np.sum(sigma > tol * sigma_max)) if sigma[0] > 0 else 0
    lost = np.array([_canonical(u) for u in U[:, rank:].T]).reshape(-1, m)
    null = np.array([_canonical(v) for v in Vt[rank:]]).reshape(-1, n)
    return sigma, rank, lost, null


def vanishing_factors(robot: Robot, q: np.ndarray, task: str, tol: float) -> list[tuple[str, str]]:
    """``(equation, meaning)`` of the closed-form family's factors of det J (for ``task``) that
    vanish at q: |f(q)| ≤ tol × the factor's scale (cached per robot)."""
    family = robot.closed_form
    if family is None or target_of(family) != task:
        return []
    params = robot.description.params

    def scales() -> tuple[float, ...]:
        rng = np.random.default_rng(0)
        samples = rng.uniform(robot.lower, robot.upper, size=(SCALE_SAMPLES, robot.dof))
        return tuple(max(abs(float(f(params, x))) for x in samples) for _, f, _ in family.singular_factors)

    sizes = robot.memo.get(("singular_factor_scales", task), scales)
    return [
        (equation, meaning)
        for (equation, f, meaning), size in zip(family.singular_factors, sizes)
        if abs(float(f(params, q))) <= tol * size
    ]


def singularity(
    robot: Robot, q: ArrayLike, tol: float = DEFAULT_TOL, task: str = "position"
) -> SingularityReport:
    """Singularity report of ``robot`` at ``q`` (see the module docstring for ``tol``).

    Args:
        robot: Any arm, any number of joints.
        q: Joint values.
        tol: Relative tolerance on σ/σ_max.
        task: ``"position"`` (the tool point, 3 × n) or ``"pose"`` (6 × n).

    Raises:
        InputError: for a bad q, tol or task.
    """
    q = robot.checked_q(q)
    tol = as_positive(tol, "tol")
    J = task_jacobian(robot, q, task)
    m, n = J.shape
    sigma, rank, lost, null = analyse(J, tol)
    det = float(np.linalg.det(J)) if m == n else None
    findings = []
    factors = vanishing_factors(robot, q, task, tol)
    for equation, meaning in factors:
        findings.append(f"on the singular set {equation}: {meaning}")
    names = robot.joint_names
    forces = _FORCE_NAMES[task]
    scale = np.abs(J).max() if J.size else 0.0
    for i, column in enumerate(J.T):
        big = np.abs(column) > 1e-12 * scale
        if scale > 0 and big.sum() == 1:
            k = int(np.flatnonzero(big)[0])
            findings.append(f"τ[{names[i]}] = {column[k]:.4g}·{forces[k]}: it depends on {forces[k]} alone")
    if rank < m and n < m and rank == n:
        findings.append(f"{n} joint{'s' if n > 1 else ''} cannot span the {m} task directions anywhere")
    for u in lost:
        findings.append(f"lost direction (world): {fmt_vector(u)}; a force along it costs no torque")
    for v in null:
        moving = [names[i] for i in np.flatnonzero(np.abs(v) > 1e-9)]
        coupled = " + ".join(f"{c:.4g}·τ[{names[i]}]" for i, c in enumerate(v) if abs(c) > 1e-9)
        findings.append(
            f"null motion {fmt_vector(v)} ({', '.join(moving)}): torques are tied, "
            f"{coupled} = 0 for every τ = Jᵀ F"
        )
    return SingularityReport(
        q=q,
        singular=rank < m,
        sigma=sigma,
        sigma_min=float(sigma[-1]),
        det=det,
        manipulability=float(np.prod(sigma)),
        lost_directions=lost,
        null_motions=null,
        free_forces=lost.copy(),
        tol=tol,
        findings=findings,
        rank=rank,
        task=task,
        factors=factors,
    )


__all__ = ["SingularityReport", "singularity"]
