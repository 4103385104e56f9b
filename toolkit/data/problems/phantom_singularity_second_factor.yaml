# Beyond the sheet: the singularity the sheet misses, A = L2 c2 + L3 c23 = 0: the tool above the
# foot of the shoulder axis. At three (θ1, θ2), θ3 = acos(−L2 cos θ2 / L3) − θ2; the direction
# lost is that of the shoulder axis, z1 = (C1, S1, 0) in R'0.
title: PHANTOM — singular where L2 cos θ2 + L3 cos(θ2 + θ3) = 0
source: beyond the sheet
question: Check the second factor of det J at configurations on it.
robot: phantom
kind: singularity
configurations:
  - {q: [0.3, 1.2, "acos(-L2*cos(1.2)/L3) - 1.2"]}
  - {q: [-0.6, 0.9, "acos(-L2*cos(0.9)/L3) - 0.9"]}
  - {q: [0.9, 1.5, "acos(-L2*cos(1.5)/L3) - 1.5"]}
expect:
  - {quantity: singular, op: is, value: true}
  - {quantity: lost_direction, op: parallel, value: ["cos(theta1)", "sin(theta1)", 0], tol: 1e-9,
     note: "the direction along the shoulder axis is lost"}
