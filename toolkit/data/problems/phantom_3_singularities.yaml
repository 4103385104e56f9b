# Sheet, PHANTOM, question 3: "Since z1 = z2, columns 2 and 3 of J are colinear when O1O3 is
# colinear with O2O3, that is O1, O2, O3 aligned, θ3 = 0 or π: the boundary of the reachable
# domain." At three (θ1, θ2), every sine and cosine of them nonzero: at θ3 = 0 the columns are
# (L2+L3) z1 × x2 and L3 z1 × x2, so (θ̇2, θ̇3) ∝ (L3, −(L2+L3)) moves nothing, whatever θ1, θ2.
title: PHANTOM Q3 — singular at θ3 = 0 (stretched elbow)
source: sheet PHANTOM Q3
question: Find the singular configurations of the PHANTOM.
robot: phantom
kind: singularity
configurations:
  - {q: [0.2, 0.7, 0]}
  - {q: [-0.5, 1.3, 0]}
  - {q: [0.9, 0.1, 0]}
expect:
  - {quantity: singular, op: is, value: true}
  - {quantity: sigma_min, op: "<=", value: 1e-12, tol: 0}
  - {quantity: null_motion, op: parallel, value: [0, L3, -(L2 + L3)], tol: 1e-12,
     note: "columns 2 and 3 colinear: θ2 and θ3 move against each other"}
