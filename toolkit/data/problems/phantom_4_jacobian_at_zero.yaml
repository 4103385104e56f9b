# Sheet, PHANTOM, question 4: "θ1 = θ2 = θ3 = 0, a singular configuration:
# J = [[−L2−L3, 0, 0], [−L1, 0, 0], [0, L2+L3, L3]]."
title: PHANTOM Q4 — the Jacobian at θ = 0
source: sheet PHANTOM Q4
question: Give J at θ = (0, 0, 0).
robot: phantom
kind: jacobian
inputs: {q: [0, 0, 0]}
expect:
  - {quantity: J, value: [[-L2 - L3, 0, 0], [-L1, 0, 0], [0, L2 + L3, L3]], tol: 1e-15}
  - {quantity: det, value: 0, tol: 1e-15}
