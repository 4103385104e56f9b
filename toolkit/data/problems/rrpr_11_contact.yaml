# Sheet, RRPR, question 11: "τ = τ_gravity − Jᵀ F(env → robot)". At θ1 = 0, θ2 = π/2,
# d3 = 0.2: J = [[0, −d3, 0, 0], [d3, 0, 0, 0], [L2, L3, −1, 0]].
title: RRPR Q11 — contact with the environment, τ = τ_gravity − Jᵀ F
source: sheet RRPR Q11
question: Give the joint efforts when the environment pushes on the tool with F.
robot: rrpr
kind: statics
inputs: {q: [0, pi/2, 0.2, 0], F: [1, -2, 3]}
options: {force_on: robot}
expect:
  - quantity: tau
    tol: 1e-12
    value:
      - "g*(m2*lambda2 + (m3 + m4)*L2) - (0.2*(-2) + L2*3)"
      - "(m3 + m4)*g*L3 - (-0.2*1 + L3*3)"
      - "-(m3 + m4)*g + 3"
      - 0
  - {quantity: saturated, op: is, value: false}
