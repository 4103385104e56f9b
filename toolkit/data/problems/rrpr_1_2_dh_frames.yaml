# Sheet, RRPR, questions 1-2: "1) ᵇT₀ = [[0, 0, 1, 0], [0, −1, 0, 0], [1, 0, 0, L0], [0, 0, 0, 1]];
# 2) ⁰T₁ = [[C1, 0, S1, 0], [S1, 0, −C1, 0], [0, 1, 0, −L1], [0, 0, 0, 1]],
#    ¹T₂ = [[C2, 0, −S2, 0], [S2, 0, C2, 0], [0, −1, 0, L2], [0, 0, 0, 1]],
#    ²T₃ = [[1, 0, 0, −L3], [0, 1, 0, 0], [0, 0, 1, d3], [0, 0, 0, 1]],
#    ³T₄ = [[C4, −S4, 0, 0], [S4, C4, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]."
# Corrected OCR: in ⁰T₁ "G" is C1, and the second row's first entry, read "G", is S1; ²T₃ is
# garbled in the OCR ("[[1 1 −L3 0], [0 1 0 d3], [0 0 0 0]]"): its DH row (θ = 0, d = d3,
# a = −L3, α = 0) gives the identity rotation and the offset (−L3, 0, d3).
# At the figure's configuration, at d3 = 0, and at two general configurations (every sine and
# cosine nonzero, θ4 ≠ 0).
title: RRPR Q1–Q2 — base transform and each DH transform
source: sheet RRPR Q1–Q2
question: Give the fixed transform of the base and the DH transforms of the RRPR arm.
robot: rrpr
kind: forward_model
configurations:
  - {q: [0, pi/2, 0.25, 0]}
  - {q: [0.3, 0.5, 0, -1.0]}
  - {q: [0.3, 0.5, 0.2, 0.1]}
  - {q: [-2.0, 2.6, 0.35, 2.2]}
expect:
  - {quantity: T_world_0, value: [[0, 0, 1, 0], [0, -1, 0, 0], [1, 0, 0, L0], [0, 0, 0, 1]], tol: 1e-15,
     note: "ᵇT₀"}
  - quantity: T_0_1
    note: "⁰T₁"
    tol: 1e-15
    value: [[cos(theta1), 0, sin(theta1), 0], [sin(theta1), 0, -cos(theta1), 0], [0, 1, 0, -L1], [0, 0, 0, 1]]
  - quantity: T_1_2
    note: "¹T₂"
    tol: 1e-15
    value: [[cos(theta2), 0, -sin(theta2), 0], [sin(theta2), 0, cos(theta2), 0], [0, -1, 0, L2], [0, 0, 0, 1]]
  - quantity: T_2_3
    note: "²T₃"
    tol: 1e-15
    value: [[1, 0, 0, -L3], [0, 1, 0, 0], [0, 0, 1, d3], [0, 0, 0, 1]]
  - quantity: T_3_4
    note: "³T₄"
    tol: 1e-15
    value: [[cos(theta4), -sin(theta4), 0, 0], [sin(theta4), cos(theta4), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
