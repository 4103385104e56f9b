# Sheet, RRPR, questions 7-8, in the sheet's own case L1 = L3 = 0 (the Q5 forward model):
# "J = [[0, −d3 S2, C2], [d3 C1 S2, d3 S1 C2, S1 S2], [d3 S1 S2, −d3 C1 C2, −C1 S2]]" and, by the
# joint axes, "z0 × O0O4 = (0, d3 C1 S2 − L2 S1, d3 S1 S2 + L2 C1)".
# Corrected: the first column of Q7 misses −L2 S1 and +L2 C1, which Q8's own z0 × O0O4 has:
# J = [[0, −d3 S2, C2], [−L2 S1 + d3 C1 S2, d3 S1 C2, S1 S2], [L2 C1 + d3 S1 S2, −d3 C1 C2, −C1 S2]];
# det J = −d3² S2. "d3 = 0: det J = 0, O4 sur l'axe de la liaison 2": column 2 vanishes there.
# At d3 = 0 and at three configurations with every sine and cosine nonzero.
title: RRPR Q7–Q8 — Jacobian with L1 = L3 = 0, both methods, and d3 = 0
source: sheet RRPR Q7–Q8 (L1 = L3 = 0)
question: With L1 = L3 = 0, compute J by differentiation and by the joint axes; when is it singular?
robot: rrpr
params: {L1: 0.0, L3: 0.0}
kind: jacobian
configurations:
  - {q: [0.3, 0.5, 0, 0]}
  - {q: [0.3, 0.5, 0.2, 0.1]}
  - {q: [-2.0, 2.6, 0.35, 2.2]}
  - {q: [1.1, -0.4, 0.1, 0]}
expect:
  - quantity: J
    tol: 1e-15
    value:
      - [0, -d3*sin(theta2), cos(theta2), 0]
      - [-L2*sin(theta1) + d3*cos(theta1)*sin(theta2), d3*sin(theta1)*cos(theta2), sin(theta1)*sin(theta2), 0]
      - [L2*cos(theta1) + d3*sin(theta1)*sin(theta2), -d3*cos(theta1)*cos(theta2), -cos(theta1)*sin(theta2), 0]
  - {quantity: methods_gap, op: "<=", value: 1e-15, tol: 0, note: "Q8's joint axes give the same J"}
  - {quantity: det, value: "-d3**2*sin(theta2)", tol: 1e-15}
