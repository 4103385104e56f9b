# Beyond the sheet (issue "the open core"): a PHANTOM whose elbow is driven through a parallelogram,
# as the real Omni's is, has a range that couples the shoulder and the elbow: the lower arm's angle
# from the horizontal, θ2 + θ3 (the sheet's θ3 is relative to the upper arm), must stay below a
# bound. Here θ2 + θ3 ≤ 1.35 rad, a LinearJointLimit row. The 3 cm vertical circle asks for
# θ2 + θ3 between 0.93 and 1.40 rad once started (measured without the row), so the row is active on
# part of the circle: the step must never cross it (1e-10 rad) and track wherever it is free.
title: PHANTOM — tracking a 3 cm circle into a coupled (parallelogram) elbow limit θ2 + θ3 ≤ 1.35 rad
source: beyond the sheet (the Omni's parallelogram, SPEC §8)
question: >
  Track a vertical circle of radius 3 cm in 2 s with the differential IK while θ2 + θ3 ≤ 1.35 rad.
  Is the coupled limit ever crossed? Is it active? Does the tracking hold where it is not?
robot: phantom
kind: tracking
inputs:
  q0: [0.0, 0.6, 0.7]
  circle: {centre_q: [0.0, 0.6, 0.7], radius: 0.03, normal: [0, 1, 0], period: 2.0, offset: [-0.03, 0, 0]}
  duration: 2.0
  dt: 0.001
options:
  constraints:
    - {type: linear_joint_limit, coefficients: [0, 1, 1], upper: 1.35, name: parallelogram}
expect:
  - {quantity: "constraint_violation[0]", op: "<=", value: 1e-10, tol: 0, note: "never crossed"}
  - {quantity: "constraint_active_fraction[0]", op: ">=", value: 0.1, tol: 0, note: "and active on part of the circle"}
  - {quantity: within_limits, op: is, value: true}
  - {quantity: failed_steps, value: 0, tol: 0, note: "every QP solve passed its check"}
  - {quantity: finite, op: is, value: true}
