# Sheet, RRPR, question 3: "Px = −L3 S2 + d3 C2 − L1, Py = L3 S1 C2 + d3 S1 S2 + L2 C1,
# Pz = −L3 C1 C2 − d3 C1 S2 + L2 S1 + L0."
title: RRPR Q3 — forward model
source: sheet RRPR Q3
question: Give the position of the tool point O4 in the base frame.
robot: rrpr
kind: forward_model
inputs: {q: [0.3, 0.5, 0.2, 0.1]}
expect:
  - quantity: position
    tol: 1e-12
    value:
      - -L3*sin(0.5) + 0.2*cos(0.5) - L1
      - L3*sin(0.3)*cos(0.5) + 0.2*sin(0.3)*sin(0.5) + L2*cos(0.3)
      - -L3*cos(0.3)*cos(0.5) - 0.2*cos(0.3)*sin(0.5) + L2*sin(0.3) + L0
  - {quantity: closed_form_gap, op: "<=", value: 1e-12}
