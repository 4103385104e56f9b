# Beyond the sheet: IK from the singular d3 = 0 (the lower limit of the prismatic joint) to a
# target 3 cm along the lost direction.
title: RRPR — IK from the singular start d3 = 0
source: beyond the sheet
question: From d3 = 0, reach a point 3 cm along the lost direction.
robot: rrpr
kind: ik_qp
inputs:
  target: {q: [0.3, 0.5, 0, 0], offset: 0.03, side: reachable}
  q0: [0.3, 0.5, 0, 0]
expect:
  - {quantity: status, op: is, value: converged}
  - {quantity: error, op: "<=", value: 1e-9}
  - {quantity: "q[2]", op: ">=", value: 0.01, note: "d3 left its singular value"}
