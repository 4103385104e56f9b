# Beyond the sheet (issue "the open core"): full IK under a coupled joint limit and a keep-out
# plane. The start breaks the coupled limit (θ2 + θ3 = 1.6 rad > 1.2): the iterations must come
# back inside it and stay under z = 0.36 m, and the answer satisfy both (to 1e-10 rad and 1e-9 m).
title: PHANTOM — full IK inside θ2 + θ3 ≤ 1.2 rad and under z ≤ 0.36 m
source: beyond the sheet
question: Find joint values that reach the target with θ2 + θ3 ≤ 1.2 rad and the tool below z = 0.36 m.
robot: phantom
kind: ik_qp
inputs: {p: [-0.0075, 0.2, 0.3], q0: [0.0, 1.0, 0.6]}
options:
  constraints:
    - {type: linear_joint_limit, coefficients: [0, 1, 1], upper: 1.2, name: parallelogram}
    - {type: half_space, normal: [0, 0, 1], offset: 0.36, name: ceiling}
expect:
  - {quantity: status, op: is, value: converged}
  - {quantity: error, op: "<=", value: 1e-9, tol: 0}
  - {quantity: "constraint_violation[0]", op: "<=", value: 1e-10, tol: 0}
  - {quantity: "constraint_violation[1]", op: "<=", value: 1e-9, tol: 0}
  - {quantity: within_limits, op: is, value: true}
