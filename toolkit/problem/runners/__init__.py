"""One runner per kind of problem: inputs in, named results (with units) out.

A runner gets a :class:`Context` (the robot, the validated inputs and options, and a
resolver that turns numbers and expressions into floats, naming the field on error)
and returns a :class:`Outcome`: ``results`` (what checks may name), ``units``,
``series`` (time series and samples for plots, not printed) and ``variables`` (names that
a check's expected value may use, and that checks may name too, not printed):

- kinds with a configuration ``q``: the joint names (``theta1``, ``d3``, ...) [rad, m];
- ``statics``: also ``Fx, Fy, Fz`` [N], the force of the file;
- ``ik_closed_form``: ``px, py, pz`` [m], the target point;
- ``force_servo``: the servo's own signals, one row per servo tick (see
  :func:`~toolkit.problem.runners.force_servo.run_force_servo`), and its constants.

A configuration outside the robot's joint limits is refused (``ProblemFileError`` naming the
field and the joint) unless the file sets ``options: {outside_limits: true}``.
"""

from __future__ import annotations

from collections.abc import Callable

from .context import Context, Outcome, effort_unit, joint_unit
from .force_servo import run_force_servo
from .haptic import MAX_HAPTIC_TICKS, build_haptic_loop, run_haptic_rendering
from .kinematics import run_forward_model, run_ik_closed_form, run_jacobian
from .motion import MAX_TRACKING_STEPS, run_ik_qp, run_tracking
from .singular import run_singular_set, run_singularity
from .statics import run_force_capability, run_gravity, run_statics
from .workspace import run_workspace

RUNNERS: dict[str, Callable[[Context], Outcome]] = {
    "forward_model": run_forward_model,
    "jacobian": run_jacobian,
    "singularity": run_singularity,
    "singular_set": run_singular_set,
    "ik_closed_form": run_ik_closed_form,
    "ik_qp": run_ik_qp,
    "tracking": run_tracking,
    "statics": run_statics,
    "gravity": run_gravity,
    "force_servo": run_force_servo,
    "workspace": run_workspace,
    "force_capability": run_force_capability,
    "haptic_rendering": run_haptic_rendering,
}

__all__ = [
    "MAX_HAPTIC_TICKS",
    "MAX_TRACKING_STEPS",
    "RUNNERS",
    "Context",
    "Outcome",
    "build_haptic_loop",
    "effort_unit",
    "joint_unit",
]
