# Sheet, PHANTOM, question 3: the other elbow singularity, θ3 = π (folded), outside the
# URDF's elbow range but inside the sheet's: the columns are (L2 − L3) z1 × x2 and −L3 z1 × x2,
# so (θ̇2, θ̇3) ∝ (L3, −(L3 − L2)) moves nothing. At three (θ1, θ2).
title: PHANTOM Q3 — singular at θ3 = π (folded elbow)
source: sheet PHANTOM Q3
question: Find the singular configurations of the PHANTOM (the folded elbow).
robot: phantom
kind: singularity
configurations:
  - {q: [0.2, 0.7, pi]}
  - {q: [-0.5, 1.3, pi]}
  - {q: [0.9, 0.1, pi]}
expect:
  - {quantity: singular, op: is, value: true}
  - {quantity: null_motion, op: parallel, value: [0, L3, -(L3 - L2)], tol: 1e-9}
