# Sheet, RRPR, question 7, in the sheet's own case L1 = L3 = 0: "d3 = 0: det(J) = 0, point O4
# sur l'axe de la liaison (2), le robot perd une mobilité opérationnelle."
# O4 on the axis of joint 2 means joint 2 does not move it: the null motion is θ2 alone,
# (0, 1, 0, 0) (θ4 moves nothing anywhere and is left out). The direction lost is along that
# axis, z1 = (0, C1, S1) in R_b: J's other columns, L2 (0, −S1, C1) and z2 = (C2, S1 S2, −C1 S2),
# are both orthogonal to it. At three (θ1, θ2), every sine and cosine nonzero.
title: RRPR Q7 — with L1 = L3 = 0, d3 = 0 puts O4 on the axis of joint 2
source: sheet RRPR Q7 (L1 = L3 = 0)
question: With L1 = L3 = 0, show that d3 = 0 is singular and say what is lost.
robot: rrpr
params: {L1: 0.0, L3: 0.0}
kind: singularity
configurations:
  - {q: [0.3, 0.5, 0, 0]}
  - {q: [-2.0, 2.6, 0, 2.2]}
  - {q: [1.1, -0.4, 0, 0]}
expect:
  - {quantity: singular, op: is, value: true}
  - {quantity: null_motion, op: parallel, value: [0, 1, 0, 0], tol: 1e-12,
     note: "θ2 does not move O4: O4 is on the axis of joint 2"}
  - {quantity: lost_direction, op: parallel, value: [0, cos(theta1), sin(theta1)], tol: 1e-12,
     note: "the direction of that axis, z1, is lost"}
