# Beyond the sheet (issue "the open core"): saturating a force the motors cannot make. The
# nearest achievable force (the default) can turn away from the request: here its y component
# flips sign. A haptic device scales the request instead, α F with the largest α ∈ [0, 1] within
# the limits: the user feels the direction asked for. α is the smallest ratio, over the joints,
# of the torque left by gravity to the torque the request needs (a ratio per joint, exact).
title: PHANTOM — saturation that keeps the direction, α F with the largest α
source: beyond the sheet (force rendering of a haptic device)
question: >
  At θ = (0.1, 0.5, 0.3), the tool is asked for F = (3, 2, −5) N, beyond the motors. Which force,
  parallel to F, is the largest the motors can make?
robot: phantom
kind: statics
inputs: {q: [0.1, 0.5, 0.3], F: [3.0, 2.0, -5.0]}
options: {keep_direction: true}
expect:
  - {quantity: saturated, op: is, value: true}
  - {quantity: force_on_environment, op: parallel, value: [3.0, 2.0, -5.0], tol: 1e-12, note: "the request's direction"}
  - {quantity: "force_on_environment[1]", op: ">=", value: 0, tol: 0, note: "y keeps its sign (the nearest force flips it)"}
  - {quantity: scale, op: "<=", value: 1, tol: 0}
  - {quantity: within_limits, op: is, value: true}
