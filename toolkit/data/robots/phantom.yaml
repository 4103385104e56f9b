# THE SHEET'S ARM, NOT THE REAL DEVICE. This file is the exercise sheet's PHANTOM model; the real
# PHANTOM Omni, read from its URDF, is robots/omni.yaml. How the two differ:
# - Joint values: here the sheet's theta1..3, theta3 relative to the upper arm with theta3 = 0
#   stretched; the Omni's q is its URDF's (waist, shoulder, elbow) with theta1 = waist,
#   theta2 = shoulder, theta3 = elbow - 1.5 rad (the URDF's elbow origin rpy -1.5).
# - Tool point: here L1 = 7.5 mm along the shoulder axis; the URDF has two 7.5 mm offsets that
#   cancel at its tip, so this file's tool point is 7.5 mm off the Omni's gimbal centre (they agree
#   with L1 = 0: problems/phantom_vs_omni_tool_point.yaml, problems/omni_vs_phantom_tool_point.yaml).
# - Elbow range: the Omni's -0.81..1.25 rad bounds shoulder + elbow (the parallelogram), a
#   joint_constraints row of robots/omni.yaml; this file's limits are boxes that hold the sheet's
#   configurations, not the device's range.
# - Inertias, motors, torque clamps: the same stand-ins and figures as robots/omni.yaml.
#
# PHANTOM haptic interface (3 revolute joints), exercise sheet "Interface haptique PHANTOM",
# "2e méthode" DH table (the table's D is 0, as the sheet's own 0T1 shows) and base transform.
#
# Sources of the numbers (SI units):
# - Geometry and joint ranges: PHANTOM Omni URDF of jhu-saw/sawSensablePhantom,
#   models/urdf/omni.urdf: base to waist axis 0.090 m and waist to shoulder 0.035 m up
#   (L0 = 0.125 m, the height of the shoulder axis), upper arm 0.134 m (L2), lower arm
#   0.080 + 0.0525 = 0.1325 m (L3). The URDF's shoulder joint sits 0.0075 m along its own
#   axis from the waist axis: that is the sheet's L1. (The URDF's upper arm brings the elbow
#   back by the same 0.0075 m, which a 3-row DH table cannot say; we keep the sheet's model.)
#   Ranges: waist ±0.98 rad, shoulder 0…1.75 rad, elbow −0.81…1.25 rad. The URDF's elbow
#   range is the parallelogram's angle; we apply it to the relative angle θ3 as a box limit.
#   The figure's configuration θ3 = π/2 is outside it (the sheet only asks its forward model);
#   θ = (0, 0, 0), the sheet's singular configuration, is inside (on the shoulder's limit).
# - Effort limits: the joint torque clamps of OpenHaptics' examples, 200/350/200 mN·m.
# - Velocity limits: not published; 10 rad/s is our choice (the URDF's 100 is a placeholder).
# - Masses, centres of mass, inertias and motors of the Omni are not published. Stand-in:
#   the identified PHANToM Premium 1.5 model of mahilab/Phantom (cpp/src/PhantomModel.hpp):
#   turret m_g = 0.36159 kg, links m_a = 0.026220 kg and m_c = 0.026146 kg and their
#   principal inertias; Maxon RE25 motors, 23.4 mN·m/A, capstan ratios 13.3/11.2/11.2.
#   Centres of mass at mid-link (d2 = L2/2, d3 = L3/2) are our assumption.
#   Current limits: the effort limit over (torque constant × gear ratio).
# - Joint damping b: not published; 2 mN·m·s/rad is our estimate of a capstan drive's
#   viscous friction (it sets the virtual-wall passivity bound K < 2b/T).
# - Collision capsules (`collision:`): OUR ESTIMATES, no collision model of the device is
#   published. The arm's segments run along the DH link lines (upper arm from the shoulder
#   axis to the elbow, L2; lower arm from the elbow to the gimbal centre, L3) with the radii of
#   the Omni's tubes as they look beside its 0.134 m upper arm (about 12 and 10 mm across,
#   radii 8 and 6 mm, rounded up); the turret a 30 mm ball about the shoulder axis; the base a
#   column under it (radius 40 mm, up to 20 mm below the turret).
name: phantom
description: PHANTOM Omni haptic interface, 3R (sheet "Interface haptique PHANTOM")
closed_form: phantom
params:
  L0: 0.125      # [m] height of the shoulder axis above the base
  L1: 0.0075     # [m] offset of the arm along the shoulder axis
  L2: 0.134      # [m] upper arm
  L3: 0.1325     # [m] lower arm (to the gimbal centre, the tool point)
  g: 9.81        # [m/s²]
  m1: 0.36159    # [kg] turret
  m2: 0.026220   # [kg] upper arm
  m3: 0.026146   # [kg] lower arm
  d2: 0.067      # [m] centre of mass of body 2 along x2 from the joint-2 axis
  d3: 0.06625    # [m] centre of mass of body 3 along x3 from the joint-3 axis
  kt: 0.0234     # [N·m/A] Maxon RE25 torque constant
base: [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, L0], [0, 0, 0, 1]]
joints:
  - name: theta1
    type: revolute
    theta: 0
    d: 0
    a: 0
    alpha: pi/2
    limits: {lower: -0.98, upper: 0.98, velocity: 10.0, effort: 0.200}
    actuator: {torque_constant: kt, gear_ratio: 13.3, current_limit: 0.200 / (kt * 13.3)}
    damping: 0.002
  - name: theta2
    type: revolute
    theta: 0
    d: -L1
    a: L2
    alpha: 0
    limits: {lower: 0.0, upper: 1.75, velocity: 10.0, effort: 0.350}
    actuator: {torque_constant: kt, gear_ratio: 11.2, current_limit: 0.350 / (kt * 11.2)}
    damping: 0.002
  - name: theta3
    type: revolute
    theta: 0
    d: 0
    a: L3
    alpha: 0
    # upper π, not the Omni's 1.25: the sheet's figure θ3 = π/2 (Q1) and its singular θ3 = 0
    # and π (Q3) must be inside; the sheet uses no θ3 < 0, so the lower limit stays the URDF's.
    # The real device's elbow range belongs to the `omni` robot.
    limits: {lower: -0.81, upper: pi, velocity: 10.0, effort: 0.200}
    actuator: {torque_constant: kt, gear_ratio: 11.2, current_limit: 0.200 / (kt * 11.2)}
    damping: 0.002
bodies:
  # centre of mass in the joint's own DH frame (frame i, origin on the next joint's axis)
  - {mass: m1, com: [0, -0.03, 0], inertia: [7.5505e-4, 1.5725e-3, 1.3427e-3]}
  - {mass: m2, com: [d2 - L2, 0, 0], inertia: [5.7e-7, 6.029e-5, 6.004e-5]}
  - {mass: m3, com: [d3 - L3, 0, 0], inertia: [8.9e-7, 1.3177e-4, 1.3138e-4]}
collision:
  source: our estimates (see the header); segments along the DH link lines
  shapes:
    - {link: frame0, capsule: {from: [0, 0, -L0], to: [0, 0, -0.05], radius: 0.04}}
    - {link: frame1, sphere: {centre: [0, 0, 0], radius: 0.03}}
    - {link: frame2, capsule: {from: [-L2, 0, 0], to: [0, 0, 0], radius: 0.008}}
    - {link: frame3, capsule: {from: [-L3, 0, 0], to: [0, 0, 0], radius: 0.006}}
