# Sheet, PHANTOM, question 3: the other elbow singularity, θ3 = π (folded), outside the
# device's joint range but a singularity of the model all the same.
title: PHANTOM Q3 — singular at θ3 = π (folded elbow)
source: sheet PHANTOM Q3
question: Find the singular configurations of the PHANTOM (the folded elbow).
robot: phantom
kind: singularity
inputs: {q: [0.2, 0.7, pi]}
expect:
  - {quantity: singular, op: is, value: true}
  - {quantity: null_motion, op: parallel, value: [0, L3, -(L3 - L2)], tol: 1e-9}
