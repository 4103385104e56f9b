# Sheet, RRPR, question 7: "Jacobian by differentiation; d3 = 0 gives det J = 0." Corrected
# (the sheet's first column misses −L2 s1 and +L2 c1), with w = L3 c2 + d3 s2:
# [[0, −L3 c2 − d3 s2, c2], [−L2 s1 + w c1, s1 (d3 c2 − L3 s2), s1 s2], [L2 c1 + w s1, −c1 (d3 c2 − L3 s2), −c1 s2]];
# the fourth column (θ4) is zero: O4 does not depend on θ4. det of the first three columns
# = −d3 (L3 c2 + d3 s2). At the figure's configuration, at d3 = 0 and at two general ones.
title: RRPR Q7 — Jacobian by differentiation, and det J = −d3 (L3 c2 + d3 s2)
source: sheet RRPR Q7
question: Compute the Jacobian of O4 by differentiating the forward model; when is it singular?
robot: rrpr
kind: jacobian
configurations:
  - {q: [0, pi/2, 0.25, 0]}
  - {q: [0.3, 0.5, 0, -1.0]}
  - {q: [0.3, 0.5, 0.2, 0.1]}
  - {q: [-2.0, 2.6, 0.35, 2.2]}
expect:
  - quantity: J
    tol: 1e-15
    value:
      - [0, -L3*cos(theta2) - d3*sin(theta2), cos(theta2), 0]
      - - -L2*sin(theta1) + (L3*cos(theta2) + d3*sin(theta2))*cos(theta1)
        - sin(theta1)*(d3*cos(theta2) - L3*sin(theta2))
        - sin(theta1)*sin(theta2)
        - 0
      - - L2*cos(theta1) + (L3*cos(theta2) + d3*sin(theta2))*sin(theta1)
        - -cos(theta1)*(d3*cos(theta2) - L3*sin(theta2))
        - -cos(theta1)*sin(theta2)
        - 0
  - {quantity: det, value: "-d3*(L3*cos(theta2) + d3*sin(theta2))", tol: 1e-15}
