# Sheet, RRPR, question 8: "J = [z0 × O0O4 | z1 × O1O4 | z2] in R_b, with bz0 = (1, 0, 0),
# bz1 = (0, c1, s1), bz2 = (c2, s1 s2, −c1 s2)."
title: RRPR Q8 — geometric Jacobian, equal to the differentiated one
source: sheet RRPR Q8
question: Compute the Jacobian from the joint axes, and compare.
robot: rrpr
kind: jacobian
inputs: {q: [0.3, 0.5, 0.2, 0.1]}
expect:
  - {quantity: methods_gap, op: "<=", value: 1e-12}
  - {quantity: "J_geometric[0][2]", value: cos(0.5), tol: 1e-15, note: "bz2 = (c2, s1 s2, −c1 s2)"}
  - {quantity: "J_geometric[1][2]", value: sin(0.3)*sin(0.5), tol: 1e-15}
  - {quantity: "J_geometric[2][2]", value: -cos(0.3)*sin(0.5), tol: 1e-15}
