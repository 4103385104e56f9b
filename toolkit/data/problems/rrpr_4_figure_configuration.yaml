# Sheet, RRPR, question 4: "Configuration of the figure θ1 = 0, θ2 = π/2, θ4 = 0:
# bT4 = [[1, 0, 0, −L3 − L1], [0, −1, 0, L2], [0, 0, −1, L0 − d3], [0, 0, 0, 1]]."
title: RRPR Q4 — the figure's configuration θ1 = 0, θ2 = π/2, d3 = 0.25 m, θ4 = 0
source: sheet RRPR Q4
question: Give bT4 at the configuration of the figure.
robot: rrpr
kind: forward_model
inputs: {q: [0, pi/2, 0.25, 0]}
expect:
  - {quantity: T, value: [[1, 0, 0, -L3 - L1], [0, -1, 0, L2], [0, 0, -1, L0 - 0.25], [0, 0, 0, 1]], tol: 1e-12}
