# Sheet, RRPR, question 6 in the general case L1, L3 ≠ 0 (not in the sheet): X = px + L1,
# Y = py, Z = pz − L0; d3 = √(X² + Y² + Z² − L2² − L3²); Y c1 + Z s1 = L2;
# [[d3, −L3], [L3, d3]] (c2, s2) = (X, Y s1 − Z c1).
title: RRPR Q6 — inverse model, general case L1, L3 ≠ 0
source: sheet RRPR Q6, generalised
question: Solve the inverse geometric model with L1 and L3 kept.
robot: rrpr
kind: ik_closed_form
configurations:
  - {q: [0.4, 0.6, 0.3, 0]}
  - {q: [-2.0, 2.6, 0.35, 0]}
  - {q: [1.1, -0.4, 0.1, 0]}
expect:
  - {quantity: solutions, op: contains, value: [theta1, theta2, d3, theta4], tol: 1e-9,
     note: "the configuration the target came from is among the solutions"}
  - {quantity: max_gap, op: "<=", value: 1e-12, tol: 0}
  - {quantity: "solutions[0][2]", value: "sqrt((px + L1)**2 + py**2 + (pz - L0)**2 - L2**2 - L3**2)", tol: 1e-15,
     note: "d3 = √(X² + Y² + Z² − L2² − L3²)"}
