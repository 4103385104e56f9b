# Beyond the sheet: IK from the stretched arm θ = (0, 0.8, 0), to a target 3 cm nearer along
# the lost direction (towards the shoulder axis). Peers (pink, PlaCo, IKPy) bend the elbow the
# wrong way and stall 2.86 cm short; the toolkit steps along the null motion, on the side the
# joint limits leave room for, and reaches θ ≈ (0, 0.32, 0.96).
title: PHANTOM — IK from a singular start, along the lost direction
source: beyond the sheet
question: From the stretched PHANTOM, reach a point 3 cm nearer along the lost direction.
robot: phantom
kind: ik_qp
inputs:
  target: {q: [0, 0.8, 0], offset: 0.03, side: inward}
  q0: [0, 0.8, 0]
expect:
  - {quantity: status, op: is, value: converged}
  - {quantity: error, op: "<=", value: 1e-9}
  - {quantity: escaped, op: is, value: true}
  - {quantity: q, value: [0, 0.32, 0.96], tol: 0.01}
  - {quantity: within_limits, op: is, value: true}
