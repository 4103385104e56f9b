# Sheet, RRPR, question 4: "Configuration de la figure θ1 = 0, θ2 = π/2, θ4 = 0:
# ᵇT₄ = [[1, 0, 0, −L3 − L1], [0, −1, 0, L2], [0, 0, −1, L0 − d3], [0, 0, 0, 1]]."
# (the OCR writes θ3 = 0 for θ4 = 0: joint 3 is the prismatic d3, left free by the sheet).
# At the figure's angles for three strokes d3, the formula being over d3.
title: RRPR Q4 — the figure's configuration θ1 = 0, θ2 = π/2, θ4 = 0
source: sheet RRPR Q4
question: Give ᵇT₄ at the configuration of the figure.
robot: rrpr
kind: forward_model
configurations:
  - {q: [0, pi/2, 0, 0]}
  - {q: [0, pi/2, 0.25, 0]}
  - {q: [0, pi/2, 0.4, 0]}
expect:
  - {quantity: T, value: [[1, 0, 0, -L3 - L1], [0, -1, 0, L2], [0, 0, -1, L0 - d3], [0, 0, 0, 1]], tol: 1e-15}
