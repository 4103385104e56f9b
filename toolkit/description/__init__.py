"""Robot description files: schema, validation and resolution to one general chain.

A robot is either

- a **DH file** (``robots/NAME.yaml``): named parameters, a fixed base transform, one DH row
  per joint (``convention: dh``, standard, the default; or ``mdh``, modified DH after Craig),
  one body per joint, an optional ``tool`` transform; every number may be an expression over
  the parameters (see :mod:`toolkit.expressions`);
- a **URDF** (``load_robot("arm.urdf", tool="link")``), read by :mod:`toolkit.urdf`;
- a **YAML that points at a URDF** (``urdf: arm.urdf``, ``tool: link``) and adds what a URDF
  lacks: named parameters, per-joint limits, actuators and damping, ``joint_constraints``,
  ``closed_form``.

Any of them may declare ``joint_constraints`` (rows ``{name, coefficients, lower, upper,
source}``: ``lower ≤ coefficients · q ≤ upper``). Loading validates the whole file and
resolves it to a :class:`RobotDescription`: the joints of the general chain of
:mod:`toolkit.chain` (placement before the joint, axis, type), the bodies and named frames on
its links. Any problem raises :class:`~toolkit.errors.RobotFileError` naming the file and
the field (or the URDF element).

Modules: :mod:`.schema` (the files' schema), :mod:`.model` (:class:`RobotDescription`),
:mod:`.resolve` (numbers, constraints), :mod:`.from_dh` and :mod:`.from_urdf` (the two
resolutions), :mod:`.loading` (:func:`load_description`).
"""

from .loading import URDF_SUFFIXES, YAML_SUFFIXES, find_robot_file, load_description
from .model import DEFAULT_GRAVITY, MAX_JOINTS, Body, ConstraintRow, Joint, NamedFrame, RobotDescription
from .schema import (
    ActuatorSpec,
    BodySpec,
    ConstraintSpec,
    JointSpec,
    LimitsOverride,
    LimitsSpec,
    RobotSpec,
    UrdfJointSpec,
    UrdfRobotSpec,
    every_error,
    first_error,
)

__all__ = [
    "ActuatorSpec",
    "BodySpec",
    "ConstraintSpec",
    "JointSpec",
    "LimitsOverride",
    "LimitsSpec",
    "UrdfJointSpec",
    "DEFAULT_GRAVITY",
    "MAX_JOINTS",
    "URDF_SUFFIXES",
    "YAML_SUFFIXES",
    "Body",
    "ConstraintRow",
    "Joint",
    "NamedFrame",
    "RobotDescription",
    "RobotSpec",
    "UrdfRobotSpec",
    "every_error",
    "find_robot_file",
    "first_error",
    "load_description",
]
