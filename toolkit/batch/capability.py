"""Force capability over many configurations: the isotropic force, the largest force along a direction.

At q the tool can apply the forces F with ``|Jᵀ F + g(q)| ≤ τ_max`` (each joint's effort
limit), the half-spaces ``±J_iᵀ F ≤ τ_max,i ∓ g_i`` (J_i the column of joint i). Then, in closed
form (this module's own computation, exact, vectorised over configurations):

- the **isotropic force**, the radius of the largest ball of forces about 0 inside the set:
  ``min_i (τ_max,i − |g_i|) / ‖J_i‖`` over the joints that move the tool point (0 when
  gravity alone needs more than some joint's limit, the set then not holding F = 0);
- the **largest force along a unit direction u**: the largest α ≥ 0 with
  ``|α J_iᵀ u + g_i| ≤ τ_max,i`` for all i (infinite along a direction the structure holds at no
  torque, as at a singularity).

These are the definitions of :func:`toolkit.force_capability`
(``.isotropic``, ``.max_force(u)``); until that function is merged, this module computes them
itself. ``capability_map(..., measure=fn)`` evaluates any per-configuration function
``fn(robot, q) → float`` in the same batch machinery instead (e.g.
``lambda robot, q: force_capability(robot, q).isotropic``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import InputError
from ..robot import Robot
from ..validation import as_number_array, as_vector, unit_vector
from .chunks import as_budget, as_rows
from .kinematics import evaluate_rows, row_map


def _stack(J, g, effort) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J (N, 3, n), g (N, n) and τ_max (n,) as float arrays of those shapes."""
    J = as_number_array(J, "J", "a stack of Jacobians (N, 3, n)")
    if J.ndim != 3 or J.shape[1] != 3:
        raise InputError(f"expected a stack of Jacobians (N, 3, n), got shape {J.shape}", field="J")
    n_rows, _, n = J.shape
    g = as_number_array(g, "g", f"gravity torques ({n_rows}, {n})")
    if g.shape != (n_rows, n):
        raise InputError(f"expected gravity torques ({n_rows}, {n}), got shape {g.shape}", field="g")
    effort = as_number_array(effort, "effort", f"{n} effort limits")
    if effort.shape != (n,):
        raise InputError(f"expected {n} effort limits, got shape {effort.shape}", field="effort")
    for name, array in (("J", J), ("g", g), ("effort", effort)):
        if not np.all(np.isfinite(array)):
            raise InputError("every entry must be finite", field=name)
    return J, g, effort


def isotropic_forces(J: np.ndarray, g: np.ndarray, effort: np.ndarray) -> np.ndarray:
    """The isotropic force [N] of each configuration of a stack: J (N, 3, n), g (N, n), τ_max (n,)."""
    J, g, effort = _stack(J, g, effort)
    norms = np.linalg.norm(J, axis=1)  # (N, n): ‖J_i‖
    room = effort - np.abs(g)  # (N, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(norms > 0, room / np.where(norms > 0, norms, 1.0), np.inf)
    radius = ratio.min(axis=1)
    return np.where(np.all(room >= 0, axis=1), radius, 0.0)


def max_forces(J: np.ndarray, g: np.ndarray, effort: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """The largest force [N] along the unit ``direction`` at each configuration of a stack."""
    J, g, effort = _stack(J, g, effort)
    direction = as_number_array(direction, "direction", "a unit 3-vector")
    if direction.shape != (3,) or not np.all(np.isfinite(direction)):
        raise InputError(f"expected a finite unit 3-vector, got {direction}", field="direction")
    c = np.einsum("kmi,m->ki", J, direction)  # J_iᵀ u, (N, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(c > 0, (effort - g) / np.where(c > 0, c, 1.0), np.inf)
        down = np.where(c < 0, (effort + g) / np.where(c < 0, -c, 1.0), np.inf)
    alpha = np.minimum(up, down).min(axis=1)
    feasible = np.all(np.abs(g) <= effort, axis=1)
    return np.where(feasible, alpha, 0.0)


def _capability_task(robot: Robot, q: np.ndarray, direction, measure, compiled: bool) -> dict:
    J, g = evaluate_rows(robot, ("jacobian", "gravity"), q, compiled)
    effort = np.asarray(robot.effort_limit)
    out = {
        "isotropic": isotropic_forces(J, g, effort),
        "feasible": np.all(np.abs(g) <= effort, axis=1),
    }
    if direction is not None:
        out["max_force"] = max_forces(J, g, effort, direction)
    if measure is not None:
        out["measure"] = np.array([float(measure(robot, row)) for row in q])
    return out


def capability_map(
    robot: Robot,
    q,
    direction=None,
    measure: Callable[[Robot, np.ndarray], float] | None = None,
    *,
    workers: int | None = None,
    client: object = None,
    memory_budget: int | None = None,
    compiled: bool = True,
) -> dict[str, np.ndarray]:
    """Force capability at every row of ``q`` (N, dof), gravity included.

    Args:
        robot: The arm (its effort limits bound the joint torques).
        q: Joint values, (N, dof).
        direction: A direction in world axes for ``max_force`` (normalised here), or None.
        measure: Any ``fn(robot, q) → float`` evaluated at each row too (``measure`` output).
        workers, client, memory_budget, compiled: as :func:`toolkit.batch.kinematics_batch`.

    Returns:
        ``isotropic`` (N,) [N], ``feasible`` (N,) (gravity within every effort limit), and
        ``max_force`` (N,) [N] with a direction, ``measure`` (N,) with a measure.

    Raises:
        InputError: for a bad q or direction.
    """
    q = as_rows(q, robot.dof, "q", as_budget(memory_budget))
    if direction is not None:
        direction = unit_vector(as_vector(direction, 3, "direction"))
        if direction is None:
            raise InputError("the direction must not be zero", field="direction")
    return row_map(
        robot,
        _capability_task,
        [q],
        (direction, measure, compiled),
        workers=workers,
        client=client,
        memory_budget=memory_budget,
    )
