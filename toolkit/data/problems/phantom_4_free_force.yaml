# Sheet, PHANTOM, question 4 (what follows from it): at θ = 0 a force along (L1, −(L2+L3), 0)
# is carried by the structure with no motor torque, however large.
title: PHANTOM Q4 — a 10 N force along (L1, −(L2+L3), 0) costs no torque at θ = 0
source: sheet PHANTOM Q4
question: At θ = 0, what torques does a force along (L1, −(L2+L3), 0) need?
robot: phantom
kind: statics
inputs: {q: [0, 0, 0], F: ["10*L1/sqrt(L1**2 + (L2+L3)**2)", "-10*(L2+L3)/sqrt(L1**2 + (L2+L3)**2)", 0]}
options: {gravity: false}
expect:
  - {quantity: tau, value: [0, 0, 0], tol: 1e-14}
  - {quantity: free_force, value: ["10*L1/sqrt(L1**2 + (L2+L3)**2)", "-10*(L2+L3)/sqrt(L1**2 + (L2+L3)**2)", 0], tol: 1e-12}
  - {quantity: saturated, op: is, value: false}
