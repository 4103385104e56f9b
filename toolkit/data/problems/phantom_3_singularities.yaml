# Sheet, PHANTOM, question 3: "Since z1 = z2, columns 2 and 3 of J are colinear when O1O3 is
# colinear with O2O3, that is O1, O2, O3 aligned, θ3 = 0 or π: the boundary of the reachable
# domain."
title: PHANTOM Q3 — singular at θ3 = 0 (stretched elbow)
source: sheet PHANTOM Q3
question: Find the singular configurations of the PHANTOM.
robot: phantom
kind: singularity
inputs: {q: [0.2, 0.7, 0]}
expect:
  - {quantity: singular, op: is, value: true}
  - {quantity: sigma_min, op: "<=", value: 1e-12}
  - {quantity: null_motion, op: parallel, value: [0, L3, -(L2 + L3)], tol: 1e-12,
     note: "columns 2 and 3 colinear: θ2 and θ3 move against each other"}
