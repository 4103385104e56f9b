# Beyond the sheet: the PHANTOM's motors (200/350/200 mN·m) cannot make 6 N; the nearest
# achievable force, weighted least squares, within the limits.
title: PHANTOM — force allocation under the torque limits
source: beyond the sheet
question: Ask the PHANTOM for (3, 2, −5) N; what does it apply?
robot: phantom
kind: statics
inputs: {q: [0.1, 0.5, 0.3], F: [3, 2, -5]}
expect:
  - {quantity: saturated, op: is, value: true}
  - {quantity: within_limits, op: is, value: true}
  - {quantity: tau, op: "<=", value: [0.200, 0.350, 0.200], tol: 1e-12}
  - {quantity: tau, op: ">=", value: [-0.200, -0.350, -0.200], tol: 1e-12}
