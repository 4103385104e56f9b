# Beyond the sheet (issue "the open core"): a keep-out plane, a HalfSpace constraint
# normal · p ≤ offset on the tool point, linearised per step with a margin for its curvature.
# The vertical circle (radius 3 cm) rises 8.4 mm above z = 0.34 m; the tool must slide along the plane
# there (never more than 1e-6 m above it at 1 kHz) and follow the circle below it.
title: PHANTOM — tracking a circle under a keep-out plane z ≤ 0.34 m
source: beyond the sheet (virtual fixtures)
question: Track a vertical circle that crosses the plane z = 0.34 m while keeping the tool below it.
robot: phantom
kind: tracking
inputs:
  q0: [0.0, 0.6, 0.7]
  circle: {centre_q: [0.0, 0.6, 0.7], radius: 0.03, normal: [0, 1, 0], period: 2.0, offset: [0, 0, -0.01]}
  duration: 2.0
  dt: 0.001
options:
  constraints:
    - {type: half_space, frame: tool, normal: [0, 0, 1], offset: 0.34, name: ceiling}
expect:
  - {quantity: "constraint_violation[0]", op: "<=", value: 1e-6, tol: 0, note: "at most 1 µm above the plane"}
  - {quantity: "constraint_active_fraction[0]", op: ">=", value: 0.1, tol: 0, note: "the tool slides on it"}
  - {quantity: failed_steps, value: 0, tol: 0}
  - {quantity: within_limits, op: is, value: true}
