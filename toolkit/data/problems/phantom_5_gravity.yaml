# Sheet, PHANTOM, question 5: "τ = Jᵀ F + ∂V/∂θ. Gravity compensation alone: τ = ∂V/∂θ",
# corrected: g(θ) = (0, g (m2 d2 + m3 L2) c2 + m3 g d3 c23, m3 g d3 c23).
title: PHANTOM Q5 — gravity compensation torques
source: sheet PHANTOM Q5
question: Give the torques that compensate gravity alone, τ = ∂V/∂θ.
robot: phantom
kind: gravity
inputs: {q: [0.3, 0.5, 0.4]}
expect:
  - {quantity: tau, value: [0, "g*(m2*d2 + m3*L2)*cos(0.5) + m3*g*d3*cos(0.9)", "m3*g*d3*cos(0.9)"], tol: 1e-14}
  - {quantity: potential, value: "m1*g*(L0 - 0.03) + m2*g*(L0 + d2*sin(0.5)) + m3*g*(L0 + L2*sin(0.5) + d3*sin(0.9))", tol: 1e-14}
