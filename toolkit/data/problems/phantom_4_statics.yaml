# Sheet, PHANTOM, question 4: "τ = Jᵀ F: τ1 = −(L2+L3) Fx − L1 Fy, τ2 = (L2+L3) Fz, τ3 = L3 Fz;
# τ2 and τ3 cannot be controlled separately."
title: PHANTOM Q4 — statics at θ = 0, τ = Jᵀ F
source: sheet PHANTOM Q4
question: With θ = (0, 0, 0), give the motor torques that produce a force F at the tool.
robot: phantom
kind: statics
inputs: {q: [0, 0, 0], F: [0.3, -0.2, 0.5]}
options: {gravity: false}
expect:
  - {quantity: tau, value: ["-(L2 + L3)*0.3 - L1*(-0.2)", "(L2 + L3)*0.5", "L3*0.5"], tol: 1e-14}
  - {quantity: saturated, op: is, value: false}
