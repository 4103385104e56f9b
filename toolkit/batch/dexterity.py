"""Dexterity over many configurations: singular values, σ_min, manipulability, conditioning.

Per configuration, from the position Jacobian J (3 × dof) of the compiled map, the singular
values by LAPACK's SVD (numpy's, batched: the numbers of :func:`toolkit.singularity`):
``sigma_min`` [m/rad], the manipulability ``√det(J Jᵀ)`` = the product of the singular values
[m³/rad³ for three joints], and the inverse condition number ``σ_min/σ_max`` (0 at a
singularity, 1 where J is isotropic).

The *global conditioning index* (Gosselin & Angeles, 1991) is the mean of ``σ_min/σ_max``
over the joint space: :func:`gci` estimates it from configurations drawn uniformly within the
joint limits (and the file's coupled limits), in chunks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..robot import Robot
from ..validation import as_count
from .chunks import MAX_ITEMS, as_budget, as_rows, chunk_counts
from .distribute import run_tasks
from .kinematics import evaluate_rows, row_map


def singular_values(J: np.ndarray) -> np.ndarray:
    """The m singular values of each (m × n) J of a stack (N, m, n), largest first, zeros
    beyond n (as :func:`toolkit.singularity` pads them)."""
    s = np.linalg.svd(J, compute_uv=False)
    m = J.shape[1]
    if s.shape[1] < m:
        s = np.concatenate([s, np.zeros((s.shape[0], m - s.shape[1]))], axis=1)
    return s


def dexterity_rows(J: np.ndarray) -> dict[str, np.ndarray]:
    """``sigma`` (N, m), ``sigma_min``, ``manipulability``, ``inverse_condition`` (N,) of a stack of J."""
    sigma = singular_values(J)
    smax = sigma[:, 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        inverse = np.where(smax > 0, sigma[:, -1] / np.where(smax > 0, smax, 1.0), 0.0)
    return {
        "sigma": sigma,
        "sigma_min": sigma[:, -1].copy(),
        "manipulability": np.prod(sigma, axis=1),
        "inverse_condition": inverse,
    }


def _dexterity_task(robot: Robot, q: np.ndarray, compiled: bool) -> dict:
    (J,) = evaluate_rows(robot, ("jacobian",), q, compiled)
    return dexterity_rows(J)


def dexterity_map(
    robot: Robot,
    q: ArrayLike,
    *,
    workers: int | None = None,
    client: object = None,
    memory_budget: int | None = None,
    compiled: bool = True,
) -> dict[str, np.ndarray]:
    """σ, σ_min [m/rad], manipulability and σ_min/σ_max at every row of ``q`` (N, dof).

    Options as :func:`toolkit.batch.kinematics_batch`. Row k equals
    ``toolkit.singularity(robot, q[k])``'s ``sigma``, ``sigma_min`` and ``manipulability``.
    """
    q = as_rows(q, robot.dof, "q", as_budget(memory_budget))
    return row_map(
        robot, _dexterity_task, [q], (compiled,), workers=workers, client=client, memory_budget=memory_budget
    )


def within_constraints(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Which rows of q satisfy the robot file's coupled limits (``joint_constraints``)."""
    ok = np.ones(q.shape[0], dtype=bool)
    for row in robot.description.joint_constraints:
        value = q @ np.asarray(row.coefficients, dtype=float)
        ok &= (value >= row.lower) & (value <= row.upper)
    return ok


def uniform_configurations(robot: Robot, count: int, seed: int, index: int) -> np.ndarray:
    """``count`` configurations uniform in the joint limits, chunk ``index`` of stream ``seed``
    (the same numbers wherever they are drawn), those outside the coupled limits dropped."""
    rng = np.random.default_rng([seed, index])
    q = rng.uniform(robot.lower, robot.upper, (count, robot.dof))
    return q[within_constraints(robot, q)]


def _gci_task(robot: Robot, count: int, seed: int, index: int, compiled: bool) -> tuple[float, int]:
    q = uniform_configurations(robot, count, seed, index)
    if not len(q):
        return 0.0, 0
    (J,) = evaluate_rows(robot, ("jacobian",), q, compiled)
    return float(dexterity_rows(J)["inverse_condition"].sum()), int(len(q))


def gci(
    robot: Robot,
    samples: int = 100_000,
    *,
    seed: int = 0,
    chunk: int = 16_384,
    workers: int | None = None,
    client: object = None,
    compiled: bool = True,
) -> float:
    """The global conditioning index: the mean of σ_min/σ_max over configurations uniform in the
    joint limits (those outside the coupled limits are not counted), in [0, 1].

    Args:
        robot: The arm.
        samples: Configurations drawn (before the coupled limits), at most 10⁹.
        seed: Seed of the draws (chunk k draws from ``default_rng([seed, k])``).
        chunk: Configurations per task.
        workers, client, compiled: as :func:`toolkit.batch.kinematics_batch`.
    """

    samples = as_count(samples, "samples", minimum=1, maximum=MAX_ITEMS)
    chunk = as_count(chunk, "chunk", minimum=1, maximum=10**7)
    seed = as_count(seed, "seed", maximum=2**63 - 1)
    counts = chunk_counts(samples, chunk)
    total, kept = 0.0, 0
    for s, n in run_tasks(
        robot,
        _gci_task,
        len(counts),
        lambda k: (counts[k], seed, k, compiled),
        client=client,
        workers=workers,
    ):
        total += s
        kept += n
    return total / kept if kept else 0.0
