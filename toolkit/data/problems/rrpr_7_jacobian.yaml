# Sheet, RRPR, question 7: "Jacobian by differentiation; d3 = 0 gives det J = 0." Corrected
# (the sheet's first column misses −L2 s1 and +L2 c1), with w = L3 c2 + d3 s2:
# [[0, −L3 c2 − d3 s2, c2], [−L2 s1 + w c1, s1 (d3 c2 − L3 s2), s1 s2], [L2 c1 + w s1, −c1 (d3 c2 − L3 s2), −c1 s2]].
title: RRPR Q7 — Jacobian by differentiation, and det J = −d3 (L3 c2 + d3 s2)
source: sheet RRPR Q7
question: Compute the Jacobian of O4 by differentiating the forward model; when is it singular?
robot: rrpr
kind: jacobian
inputs: {q: [0.3, 0.5, 0.2, 0.1]}
expect:
  - quantity: J
    tol: 1e-12
    value:
      - [0, -L3*cos(0.5) - 0.2*sin(0.5), cos(0.5), 0]
      - [-L2*sin(0.3) + (L3*cos(0.5) + 0.2*sin(0.5))*cos(0.3), sin(0.3)*(0.2*cos(0.5) - L3*sin(0.5)), sin(0.3)*sin(0.5), 0]
      - [L2*cos(0.3) + (L3*cos(0.5) + 0.2*sin(0.5))*sin(0.3), -cos(0.3)*(0.2*cos(0.5) - L3*sin(0.5)), -cos(0.3)*sin(0.5), 0]
  - {quantity: det, value: "-0.2*(L3*cos(0.5) + 0.2*sin(0.5))", tol: 1e-14}
