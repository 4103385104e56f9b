# Beyond the sheet: the closed-form inverse model of the PHANTOM (two shoulder branches × two
# elbows); within the device's limits two of the four remain here.
title: PHANTOM — closed-form IK, every solution within the limits
source: beyond the sheet
question: Give every θ that puts the tool at the point reached by θ = (0.2, 0.6, 0.5).
robot: phantom
kind: ik_closed_form
inputs: {q: [0.2, 0.6, 0.5]}
expect:
  - {quantity: count, value: 2}
  - {quantity: solutions, op: contains, value: [0.2, 0.6, 0.5], tol: 1e-9}
  - {quantity: max_gap, op: "<=", value: 1e-12}
