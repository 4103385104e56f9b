# Sheet, PHANTOM, question 4: "τ2 and τ3 depend on Fz alone: they cannot be controlled
# separately." The singularity report says it, and names the force the structure carries.
title: PHANTOM Q4 — τ2 and τ3 tied, and the force carried for free, at θ = 0
source: sheet PHANTOM Q4
question: At θ = 0, which torques cannot be set separately, and which force costs no torque?
robot: phantom
kind: singularity
inputs: {q: [0, 0, 0]}
expect:
  - {quantity: findings, op: contains, value: "τ[theta2] = 0.2665·F_z: it depends on F_z alone"}
  - {quantity: findings, op: contains, value: "τ[theta3] = 0.1325·F_z: it depends on F_z alone"}
  - {quantity: "free_forces[0]", op: parallel, value: [L1, -(L2 + L3), 0], tol: 1e-12,
     note: "its line meets all three joint axes"}
