# Sheet, PHANTOM, question 4: "θ1 = θ2 = θ3 = 0, configuration singulière; τ = Jᵀ F:
# τ1 = −(L2+L3) Fx − L1 Fy, τ2 = (L2+L3) Fz, τ3 = L3 Fz; τ2 et τ3 ne peuvent être contrôlés
# séparément." At θ = 0 for three forces F (no gravity: this is τ = Jᵀ F alone).
title: PHANTOM Q4 — statics at θ = 0, τ = Jᵀ F
source: sheet PHANTOM Q4
question: With θ = (0, 0, 0), give the motor torques that produce a force F at the tool.
robot: phantom
kind: statics
inputs: {q: [0, 0, 0], F: [0.3, -0.2, 0.5]}
configurations:
  - {F: [0.3, -0.2, 0.5]}
  - {F: [-0.4, 0.1, -0.3]}
  - {F: [0.2, 0.5, 0.1]}
options: {gravity: false}
expect:
  - {quantity: tau, value: ["-(L2 + L3)*Fx - L1*Fy", "(L2 + L3)*Fz", "L3*Fz"], tol: 1e-15}
  - {quantity: saturated, op: is, value: false}
