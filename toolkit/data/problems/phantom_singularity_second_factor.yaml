# Beyond the sheet: the singularity the sheet misses, A = L2 c2 + L3 c23 = 0: the tool above the
# foot of the shoulder axis. Here θ2 = 1.2, θ3 = acos(−L2 cos 1.2 / L3) − 1.2.
title: PHANTOM — singular where L2 cos θ2 + L3 cos(θ2 + θ3) = 0
source: beyond the sheet
question: Check the second factor of det J at a configuration on it.
robot: phantom
kind: singularity
inputs: {q: [0.3, 1.2, "acos(-L2*cos(1.2)/L3) - 1.2"]}
expect:
  - {quantity: singular, op: is, value: true}
  - {quantity: lost_direction, op: parallel, value: ["cos(0.3)", "sin(0.3)", 0], tol: 1e-9,
     note: "the direction along the shoulder axis is lost"}
