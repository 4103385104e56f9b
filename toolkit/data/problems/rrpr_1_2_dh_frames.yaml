# Sheet, RRPR, questions 1-2: "Give the fixed base transform bT0 and the DH transforms."
# bT0 = [[0,0,1,0],[0,−1,0,0],[1,0,0,L0],[0,0,0,1]]; the product up to frame 3 is the sheet's bT3.
title: RRPR Q1–Q2 — base transform and DH frames
source: sheet RRPR Q1–Q2
question: Give the fixed transform of the base and the DH transforms of the RRPR arm.
robot: rrpr
kind: forward_model
inputs: {q: [0.3, 0.5, 0.2, 0.1]}
expect:
  - {quantity: "frames[0]", value: [[0, 0, 1, 0], [0, -1, 0, 0], [1, 0, 0, L0], [0, 0, 0, 1]], tol: 1e-15,
     note: "bT0"}
  - quantity: "frames[3]"
    note: "bT3 of the sheet, Q3"
    tol: 1e-12
    value:
      - [sin(0.5), 0, cos(0.5), -L3*sin(0.5) + 0.2*cos(0.5) - L1]
      - [-sin(0.3)*cos(0.5), -cos(0.3), sin(0.3)*sin(0.5), L3*sin(0.3)*cos(0.5) + 0.2*sin(0.3)*sin(0.5) + L2*cos(0.3)]
      - [cos(0.3)*cos(0.5), -sin(0.3), -cos(0.3)*sin(0.5), -L3*cos(0.3)*cos(0.5) - 0.2*cos(0.3)*sin(0.5) + L2*sin(0.3) + L0]
      - [0, 0, 0, 1]
