"""A first robot file in one try: the commented templates ``toolkit new robot`` writes.

Each template is the same 3R arm (a waist about the vertical, then a shoulder and an elbow
about horizontal axes: links L1 and L2 in a vertical plane, the shoulder L0 above the floor),
in standard DH, modified DH (Craig) or URDF, so that a newcomer edits numbers in a file that
already loads and passes ``toolkit check``.
"""

from __future__ import annotations

import re
from pathlib import Path

from .errors import InputError, ToolkitError

CONVENTIONS = ("standard", "modified", "urdf")

_HEAD = """\
# {name}: a robot file for toolkit, written by `toolkit new robot {name} --dh {convention}`.
# A 3R arm: a waist about the vertical, then a shoulder and an elbow about horizontal axes (links
# L1 and L2 in a vertical plane, the shoulder L0 above the floor). Edit the numbers, add or remove
# joints, then check the file:  toolkit check {file}   and look at it:  toolkit view {file}
# Units are SI: m, rad, kg, N·m (a prismatic joint: m, N). Every number may be an expression
# over `params` (L1 / 2, pi/2, 2*L0 ...). Unknown keys are refused, every field below is needed
# except where it says "optional".
name: {name}
description: a 3R arm from the toolkit's template   # optional, one line
convention: {dh:<21}# dh: standard DH; mdh: modified DH (Craig)
params:                          # named numbers used below (g is required)
  L0: 0.20                       # [m] height of the shoulder above the floor
  L1: 0.30                       # [m] upper arm
  L2: 0.25                       # [m] forearm
  m1: 1.0                        # [kg] waist
  m2: 0.8                        # [kg] upper arm
  m3: 0.5                        # [kg] forearm
  g: 9.81                        # [m/s²] gravity, along −z of the world
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]   # world ← frame 0 (4 × 4), z up
"""

_STANDARD = """\
# One DH row per joint, T(i-1, i) = Rz(theta)·Tz(d)·Tx(a)·Rx(alpha); the joint value adds to
# theta (revolute) or to d (prismatic). The tool point is the origin of the last frame.
joints:
  - name: waist
    type: revolute               # or prismatic
    theta: 0
    d: L0
    a: 0
    alpha: pi/2
    limits: {lower: -pi, upper: pi, velocity: 2.0, effort: 10.0}   # [rad] [rad] [rad/s] [N·m]
    # optional: actuator: {torque_constant: 0.05, gear_ratio: 50, current_limit: 4.0}, damping: 0.1
  - name: shoulder
    type: revolute
    theta: 0
    d: 0
    a: L1
    alpha: 0
    limits: {lower: -pi/2, upper: pi/2, velocity: 2.0, effort: 10.0}
  - name: elbow
    type: revolute
    theta: 0
    d: 0
    a: L2
    alpha: 0
    limits: {lower: -2.5, upper: 2.5, velocity: 2.0, effort: 5.0}
bodies:                          # one per joint: mass [kg], centre of mass in that joint's DH frame [m]
  - {mass: m1, com: [0, -L0 / 2, 0]}     # the column, below the shoulder (y1 is up)
  - {mass: m2, com: [-L1 / 2, 0, 0]}     # halfway along the upper arm (it ends at frame 2)
  - {mass: m3, com: [-L2 / 2, 0, 0], inertia: [0.001, 0.002, 0.002]}   # optional inertia [kg·m²]
"""

_MODIFIED = """\
# One row per joint, Craig's T(i-1, i) = Rx(alpha)·Tx(a)·Rz(theta)·Tz(d): alpha and a place the
# joint from the previous one; the joint value adds to theta (revolute) or d (prismatic).
# `tool` (optional) places the tool point in the last frame: here at the end of the forearm.
tool: [[1, 0, 0, L2], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - name: waist
    type: revolute               # or prismatic
    theta: 0
    d: L0
    a: 0
    alpha: 0
    limits: {lower: -pi, upper: pi, velocity: 2.0, effort: 10.0}   # [rad] [rad] [rad/s] [N·m]
    # optional: actuator: {torque_constant: 0.05, gear_ratio: 50, current_limit: 4.0}, damping: 0.1
  - name: shoulder
    type: revolute
    theta: 0
    d: 0
    a: 0
    alpha: pi/2
    limits: {lower: -pi/2, upper: pi/2, velocity: 2.0, effort: 10.0}
  - name: elbow
    type: revolute
    theta: 0
    d: 0
    a: L1
    alpha: 0
    limits: {lower: -2.5, upper: 2.5, velocity: 2.0, effort: 5.0}
bodies:                          # one per joint: mass [kg], centre of mass in that joint's frame [m]
  - {mass: m1, com: [0, 0, -L0 / 2]}     # the column, below the shoulder
  - {mass: m2, com: [L1 / 2, 0, 0]}      # halfway along the upper arm (it starts at frame 2)
  - {mass: m3, com: [L2 / 2, 0, 0], inertia: [0.001, 0.002, 0.002]}   # optional inertia [kg·m²]
"""

_URDF = """\
<?xml version="1.0"?>
<!-- {name}: a URDF for toolkit, written by `toolkit new robot {name}` (the URDF template).
     A 3R arm: a waist about the vertical, then a shoulder and an elbow about horizontal axes
     (upper arm 0.30 m and forearm 0.25 m in a vertical plane, the shoulder 0.20 m above the
     floor). The chain runs from the root link to the only leaf link (`tip`, the tool point;
     another leaf: load_robot(file, tool="link")). Fixed joints are folded in. Every movable
     joint needs a <limit> with lower, upper, velocity and effort. Units: m, rad, kg, N·m.
     Check it:  toolkit check {file}   look at it:  toolkit view {file}
     Parameters, coupled limits or actuators: a robot YAML with `urdf: {file}` adds them. -->
<robot name="{name}">
  <link name="base"/>
  <joint name="waist" type="revolute">  <!-- or prismatic (m, N); origin: in the parent link -->
    <parent link="base"/><child link="column"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" velocity="2.0" effort="10.0"/>
  </joint>
  <link name="column">  <!-- inertial: centre of mass [m] in the link's frame, mass [kg], inertia [kg·m²] -->
    <inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">  <!-- about −y: a positive angle lifts the arm -->
    <parent link="column"/><child link="upper_arm"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.5708" upper="1.5708" velocity="2.0" effort="10.0"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0.15 0 0"/><mass value="0.8"/>
      <inertia ixx="0.0005" iyy="0.006" izz="0.006" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.30 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.5" upper="2.5" velocity="2.0" effort="5.0"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0.125 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="tool" type="fixed">  <!-- the tool point, at the end of the forearm -->
    <parent link="forearm"/><child link="tip"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""


def robot_template(name: str, convention: str = "standard", file: str | None = None) -> str:
    """The text of a commented robot file named ``name`` (``convention``: ``standard`` or
    ``modified`` DH, or ``urdf``); ``file`` is the path its comments tell to check.

    Raises:
        InputError: for a name that is not a word (letters, digits, ``_``, ``-``) or an
            unknown convention.
    """
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]*", name):
        raise InputError(f"a robot's name is a word (letters, digits, _ or -), got {name!r}", field="NAME")
    if convention not in CONVENTIONS:
        raise InputError(f"expected one of {', '.join(CONVENTIONS)}, got {convention!r}", field="--dh")
    file = file or default_file(name, convention)
    if convention == "urdf":
        return _URDF.format(name=name, file=file)
    dh = "dh" if convention == "standard" else "mdh"
    return _HEAD.format(name=name, convention=convention, file=file, dh=dh) + (
        _STANDARD if convention == "standard" else _MODIFIED
    )


def default_file(name: str, convention: str) -> str:
    """``NAME.yaml``, or ``NAME.urdf`` for a URDF."""
    return f"{name}.urdf" if convention == "urdf" else f"{name}.yaml"


def write_robot_template(name: str, convention: str = "standard", output: str | None = None) -> Path:
    """Write :func:`robot_template` to ``output`` (default :func:`default_file`); never over an
    existing file.

    Raises:
        InputError: see :func:`robot_template`.
        ToolkitError: when the file exists or cannot be written.
    """
    path = Path(output or default_file(name, convention))
    text = robot_template(name, convention, str(path))
    if path.exists():
        raise ToolkitError("already exists (give another -o FILE, or remove it)", file=str(path))
    try:
        path.write_text(text)
    except OSError as exc:
        raise ToolkitError(f"cannot write: {exc.strerror}", file=str(path)) from None
    return path
