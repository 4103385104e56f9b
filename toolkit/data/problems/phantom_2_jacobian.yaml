# Sheet, PHANTOM, question 2: "Compute the Jacobian, 1st method by differentiating the forward
# model, 2nd method from the joint axes (z_{i-1} × O_{i-1}O_3), expressed in R'0."
title: PHANTOM Q2 — Jacobian by differentiation and by the geometric rule
source: sheet PHANTOM Q2
question: >
  Compute the Jacobian by differentiating the forward model, then by the geometric rule
  J = [z0 × O0O3 | z1 × O1O3 | z2 × O2O3] in R'0; both must agree.
robot: phantom
kind: jacobian
inputs: {q: [0.3, 0.5, 0.4]}
expect:
  - {quantity: methods_gap, op: "<=", value: 1e-12}
  - quantity: J
    note: "[[L1 s1 − A c1, B s1, L3 s23 s1], [−L1 c1 − A s1, −B c1, −L3 s23 c1], [0, A, L3 c23]]"
    tol: 1e-12
    value:
      - [L1*sin(0.3) - (L2*cos(0.5) + L3*cos(0.9))*cos(0.3), (L2*sin(0.5) + L3*sin(0.9))*sin(0.3), L3*sin(0.9)*sin(0.3)]
      - [-L1*cos(0.3) - (L2*cos(0.5) + L3*cos(0.9))*sin(0.3), -(L2*sin(0.5) + L3*sin(0.9))*cos(0.3), -L3*sin(0.9)*cos(0.3)]
      - [0, L2*cos(0.5) + L3*cos(0.9), L3*cos(0.9)]
  - {quantity: det, value: -L2*L3*sin(0.4)*(L2*cos(0.5) + L3*cos(0.9)), tol: 1e-14}
