# Beyond the sheet: from θ = 0 the point 3 cm nearer at the same height needs θ2 = −θ3/2 < 0 or
# θ3 < −0.81 rad (L2 ≈ L3): the joint limits exclude every solution. The IK says so and gives
# the nearest reachable point.
title: PHANTOM — IK from θ = 0 to a target the joint limits exclude
source: beyond the sheet
question: From θ = 0, reach a point 3 cm nearer along the lost direction.
robot: phantom
kind: ik_qp
inputs:
  target: {q: [0, 0, 0], offset: 0.03, side: inward}
  q0: [0, 0, 0]
expect:
  - {quantity: status, op: is, value: unreachable}
  - {quantity: active_limits, op: contains, value: theta3}
  - {quantity: error, op: ">=", value: 0.005}
