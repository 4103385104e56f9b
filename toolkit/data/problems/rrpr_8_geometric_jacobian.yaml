# Sheet, RRPR, question 8: "J = [z0 × O0O4 | z1 × O1O4 | z2] dans R_b, with ᵇz0 = (1, 0, 0),
# ᵇz1 = ᵇR₀ ⁰R₁ (0, 0, 1) = (0, C1, S1), ᵇz2 = ᵇR₂ (0, 0, 1) = (C2, S1 S2, −C1 S2)."
# (the OCR's "G" is C1). The third column is ᵇz2 itself; the rule gives the differentiated J
# (Q7). At the figure's configuration, at d3 = 0 and at two general configurations.
title: RRPR Q8 — geometric Jacobian, equal to the differentiated one
source: sheet RRPR Q8
question: Compute the Jacobian from the joint axes, and compare.
robot: rrpr
kind: jacobian
configurations:
  - {q: [0, pi/2, 0.25, 0]}
  - {q: [0.3, 0.5, 0, -1.0]}
  - {q: [0.3, 0.5, 0.2, 0.1]}
  - {q: [-2.0, 2.6, 0.35, 2.2]}
expect:
  - {quantity: methods_gap, op: "<=", value: 1e-15, tol: 0}
  - {quantity: "J_geometric[0][2]", value: cos(theta2), tol: 1e-15, note: "ᵇz2 = (C2, S1 S2, −C1 S2)"}
  - {quantity: "J_geometric[1][2]", value: sin(theta1)*sin(theta2), tol: 1e-15}
  - {quantity: "J_geometric[2][2]", value: -cos(theta1)*sin(theta2), tol: 1e-15}
