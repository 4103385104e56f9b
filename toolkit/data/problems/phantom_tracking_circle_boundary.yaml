# Beyond the sheet: a circle that runs past the joint limits near the stretched arm: the IK
# stays within the limits (θ2 ≥ 0, θ3 ≥ −0.81), tracks what it can and never returns NaN.
title: PHANTOM — tracking a circle near the workspace boundary, joint limits active
source: beyond the sheet
question: Track a circle that leaves the reachable domain within the joint limits.
robot: phantom
kind: tracking
inputs:
  q0: [0.0, 0.05, 0.1]
  circle: {centre_q: [0.0, 0.05, 0.1], radius: 0.03, normal: [1, 0, 0], period: 2.0}
  duration: 2.0
  dt: 0.001
expect:
  - {quantity: within_limits, op: is, value: true}
  - {quantity: finite, op: is, value: true}
  - {quantity: limits_active_fraction, op: ">=", value: 0.05}
  - {quantity: max_error, op: "<=", value: 0.06}
