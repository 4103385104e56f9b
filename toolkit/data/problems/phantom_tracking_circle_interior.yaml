# Beyond the sheet: tracking a 2 cm circle inside the workspace with the QP differential IK at 1 kHz.
title: PHANTOM — tracking a 2 cm circle at 1 kHz
source: beyond the sheet
question: Track a circle of radius 2 cm in 2 s with the differential IK.
robot: phantom
kind: tracking
inputs:
  q0: [0.0, 0.7, 0.9]
  circle: {radius: 0.02, normal: [0, 0, 1], period: 2.0}   # no centre_q: it starts at the tool point of q0
  duration: 2.0
  dt: 0.001
expect:
  - {quantity: start_error, value: 0, tol: 1e-12, note: "the first target is the tool point of q0"}
  - {quantity: max_error, op: "<=", value: 2e-4, note: "a step behind a target moving 63 µm per step"}
  - {quantity: within_limits, op: is, value: true}
  - {quantity: finite, op: is, value: true}
