# PHANTOM Omni (SensAble, now 3D Systems Touch), the real device: its arm from the base to the
# gimbal centre, read from omni.urdf (beside this file; reconstructed from the published URDF,
# see its header). Its q is the URDF's joint values (waist, shoulder, elbow), as the Omni's ROS
# driver publishes them, so a configuration from either applies as is; its tool point is the
# URDF's `tip` link, the gimbal centre.
#
# How it relates to the sheet's arm (robots/phantom.yaml): the tip is the sheet's tool point with
# L1 = 0 (the URDF's two 7.5 mm offsets along the shoulder axis cancel there) at
# theta1 = waist, theta2 = shoulder, theta3 = elbow - 1.5 rad (the URDF's elbow origin has
# rpy -1.5). The `omni` closed forms are the sheet's formulas under that change of variables.
#
# The elbow's range, and the parallelogram. The device measures the lower arm through a
# parallelogram: the elbow motor and its encoder sit on the turret, so OpenHaptics' joint 3 is
# the lower arm's angle to the turret, not to the upper arm, and a ROS driver of the Omni
# (the phantom_omni package, omni.cpp) publishes elbow = joint 3 - joint 2 of OpenHaptics.
# The range -0.81..1.25 rad the URDF puts on `elbow` is the range of the motor's own joint
# (its stops are on the turret's capstan): it bounds OpenHaptics' joint 3, that is
# shoulder + elbow, the `parallelogram` row below. The relative angle `elbow` has no published
# range of its own: its box is the one the row implies with the shoulder's range,
# -0.81 - 1.75 .. 1.25 - 0 rad. [Our reading of the sources quoted in SPEC section 8; the driver
# and the URDF were not re-read when this file was written: to be confirmed on the device.]
#
# Published figures (SI units):
# - Force: 3.3 N peak (CHAI3D, src/devices/CPhantomDevices.cpp, maximum force; SensAble's
#   datasheet), 0.88 N continuous (SensAble's datasheet). CHAI3D's other limits: stiffness
#   700 N/m, damping 5 N·s/m, workspace radius 0.10 m. Servo loop 1 kHz.
# - Encoders: 15,000 counts per revolution (about 0.42 mrad).
# - Effort limits: the joint torque clamps of OpenHaptics' examples, 200/350/200 mN·m.
# - Velocity limits: not published; 10 rad/s is our choice (the URDF's 100 is a placeholder).
# - Motors: not published for the Omni. Stand-in: the PHANToM Premium's Maxon RE25,
#   23.4 mN·m/A, capstan ratios 13.3/11.2/11.2 (mahilab/Phantom, cpp/src/PhantomModel.hpp);
#   current limits: the effort limit over (torque constant × gear ratio). Masses: stand-ins, in
#   omni.urdf. Damping 2 mN·m·s/rad: our estimate, as for robots/phantom.yaml.
name: omni
description: PHANTOM Omni haptic device, 3R, from its URDF (q = waist, shoulder, elbow; tool = gimbal centre)
urdf: omni.urdf
tool: tip
closed_form: omni
params:
  L0: 0.125            # [m] height of the shoulder axis (0.090 + 0.035)
  L2: 0.134            # [m] upper arm
  L3: 0.1325           # [m] lower arm to the gimbal centre (0.080 + 0.0525)
  elbow_offset: 1.5    # [rad] theta3 = elbow - elbow_offset (the URDF's elbow origin rpy)
  m2: 0.026220         # [kg] upper arm (stand-in, as in omni.urdf)
  m3: 0.026146         # [kg] lower arm (stand-in, as in omni.urdf)
  d2: 0.067            # [m] its centre of mass from the shoulder axis (mid-link)
  d3: 0.06625          # [m] its centre of mass from the elbow axis (mid-link)
  g: 9.81              # [m/s²]
  kt: 0.0234           # [N·m/A] torque constant (stand-in: Maxon RE25)
  peak_force: 3.3      # [N] (CHAI3D; datasheet)
  continuous_force: 0.88   # [N] (datasheet)
  max_stiffness: 700.0     # [N/m] (CHAI3D)
  max_damping: 5.0         # [N·s/m] (CHAI3D)
  workspace_radius: 0.10   # [m] (CHAI3D)
  encoder_counts: 15000    # per revolution
  servo_rate: 1000.0       # [Hz]
joints:
  waist:
    limits: {effort: 0.200, velocity: 10.0}
    actuator: {torque_constant: kt, gear_ratio: 13.3, current_limit: 0.200 / (kt * 13.3)}
    damping: 0.002
  shoulder:
    limits: {effort: 0.350, velocity: 10.0}
    actuator: {torque_constant: kt, gear_ratio: 11.2, current_limit: 0.350 / (kt * 11.2)}
    damping: 0.002
  elbow:
    limits: {lower: -0.81 - 1.75, upper: 1.25, effort: 0.200, velocity: 10.0}
    actuator: {torque_constant: kt, gear_ratio: 11.2, current_limit: 0.200 / (kt * 11.2)}
    damping: 0.002
joint_constraints:
  - name: parallelogram
    coefficients: {shoulder: 1, elbow: 1}
    lower: -0.81
    upper: 1.25
    source: >-
      the Omni URDF's elbow range (jhu-saw/sawSensablePhantom, models/urdf/omni.urdf) on OpenHaptics'
      joint 3 = shoulder + elbow (a ROS driver of the Omni publishes elbow = joint 3 - joint 2)
