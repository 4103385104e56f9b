# RRPR arm of the exercise sheet ("Ex2"): DH rows and base transform of questions 1-2
# (the OCR's G is cos θ1). The tool point O4 = O3 does not depend on θ4.
#
# The sheet gives no numbers. These are plausible values for a small laboratory arm,
# chosen by us (not a real device): half-metre column, 20 cm shoulder, 40 cm stroke.
# Joint 3's lower limit is d3 = 0, the sheet's singular configuration.
name: rrpr
description: RRPR arm (sheet "Ex2"), plausible dimensions chosen by us
closed_form: rrpr
params:
  L0: 0.50       # [m] height of the axis of joint 1 above the base
  L1: 0.10       # [m] offset along the axis of joint 1
  L2: 0.20       # [m] offset along the axis of joint 2
  L3: 0.05       # [m] offset of the prismatic axis from the axis of joint 2
  g: 9.81        # [m/s²]
  m1: 4.0        # [kg]
  m2: 2.0        # [kg]
  m3: 1.5        # [kg]
  m4: 0.0        # [kg] wrist and tool, centre of mass at O4: 0, the sheet's three bodies
                 # (Q9-Q11); a problem or load_robot(..., params={"m4": 0.3}) adds a wrist
  lambda2: 0.10  # [m] centre of mass of body 2, from O1 towards O2
  lambda3: 0.15  # [m] centre of mass of body 3, behind O4 along the prismatic axis
base: [[0, 0, 1, 0], [0, -1, 0, 0], [1, 0, 0, L0], [0, 0, 0, 1]]
joints:
  - name: theta1
    type: revolute
    theta: 0
    d: -L1
    a: 0
    alpha: pi/2
    limits: {lower: -pi, upper: pi, velocity: 2.0, effort: 40.0}
    actuator: {torque_constant: 0.0603, gear_ratio: 100, current_limit: 40.0 / (0.0603 * 100)}
    damping: 0.5
  - name: theta2
    type: revolute
    theta: 0
    d: L2
    a: 0
    alpha: -pi/2
    limits: {lower: -pi, upper: pi, velocity: 2.0, effort: 20.0}
    actuator: {torque_constant: 0.0603, gear_ratio: 100, current_limit: 20.0 / (0.0603 * 100)}
    damping: 0.5
  - name: d3
    type: prismatic
    theta: 0
    d: 0
    a: -L3
    alpha: 0
    limits: {lower: 0.0, upper: 0.40, velocity: 0.5, effort: 150.0}
    actuator: {torque_constant: 0.0302, gear_ratio: 2000, current_limit: 150.0 / (0.0302 * 2000)}
    damping: 20.0
  - name: theta4
    type: revolute
    theta: 0
    d: 0
    a: 0
    alpha: 0
    limits: {lower: -pi, upper: pi, velocity: 3.0, effort: 2.0}
    actuator: {torque_constant: 0.0302, gear_ratio: 50, current_limit: 2.0 / (0.0302 * 50)}
    damping: 0.05
bodies:
  - {mass: m1, com: [0, 0, 0], inertia: [0.02, 0.02, 0.01]}            # on the axis of joint 1
  - {mass: m2, com: [0, L2 - lambda2, 0], inertia: [0.008, 0.002, 0.008]}  # on O1O2 (y2 = -z1)
  - {mass: m3, com: [0, 0, -lambda3], inertia: [0.01, 0.01, 0.001]}    # on the prismatic axis
  - {mass: m4, com: [0, 0, 0], inertia: [0.0004, 0.0004, 0.0002]}  # wrist: m4 = 0 by default, inertia kept for θ4
