# Sheet, RRPR, question 7: "d3 = 0: det J = 0, O4 on the axis of joint 2 (with L3 = 0), the
# robot loses one operational mobility." With d3 = 0, J's second column is −L3 z2 and its third
# z2: (θ̇2, ḋ3) ∝ (1, L3) moves nothing, whatever θ1, θ2. At three (θ1, θ2, θ4).
title: RRPR Q7 — singular at d3 = 0
source: sheet RRPR Q7
question: Show that d3 = 0 is singular and say what is lost.
robot: rrpr
kind: singularity
configurations:
  - {q: [0.3, 0.5, 0, 0]}
  - {q: [-2.0, 2.6, 0, 2.2]}
  - {q: [1.1, -0.4, 0, 0]}
expect:
  - {quantity: singular, op: is, value: true}
  - {quantity: null_motion, op: parallel, value: [0, 1, L3, 0], tol: 1e-12,
     note: "columns 2 and 3 colinear: J2 = −L3 z2, J3 = z2"}
