# Sheet, PHANTOM, question 1, "2e méthode paramètres DH": the transforms the sheet writes out,
#   ⁰'T₀ = [[0, −1, 0, 0], [1, 0, 0, 0], [0, 0, 1, L0], [0, 0, 0, 1]]   (fixed, on the base)
#   ⁰T₁ = [[C1, 0, S1, 0], [S1, 0, −C1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]
#   ¹T₂ = [[C2, −S2, 0, L2 C2], [S2, C2, 0, L2 S2], [0, 0, 1, −L1], [0, 0, 0, 1]]
#   ⁰T₂ = [[C1C2, −C1S2, S1, L2 C2C1 − L1 S1], [S1C2, −S1S2, −C1, L2 C2S1 + L1 C1],
#          [S2, C2, 0, L2 S2], [0, 0, 0, 1]]
#   ²T₃ = [[C3, −S3, 0, L3 C3], [S3, C3, 0, L3 S3], [0, 0, 1, 0], [0, 0, 0, 1]]
#   ⁰T₃ = [⁰R₃ | C1(L3 C2C3 − L3 S3S2) + L2 C2C1 − L1 S1; S1(L3 C2C3 − L3 S3S2) + L2 C2S1 + L1 C1;
#          L3 C3S2 + L3 S3C2 + L2 S2]
# Corrected: the table's D is 0 (as the sheet's own ⁰T₁ shows); in ⁰T₃ the OCR's "L2(C2C1 − L1 S1"
# misplaces a parenthesis (it is L2 C2C1 − L1 S1, as in ⁰T₂). The sheet does not write ⁰R₃ out:
# ⁰R₃ = ⁰R₂ ²R₃ = [[C1C23, −C1S23, S1], [S1C23, −S1S23, −C1], [S23, C23, 0]].
# At the figure's θ = (0, 0, π/2), at θ = 0, and at two general configurations (every sine and
# cosine nonzero).
title: PHANTOM Q1 — each DH transform, ⁰T₁, ¹T₂, ⁰T₂, ²T₃, ⁰T₃ and ⁰R₃
source: sheet PHANTOM Q1 (2e méthode DH)
question: Write the DH transforms of the PHANTOM, and their products ⁰T₂ and ⁰T₃.
robot: phantom
kind: forward_model
configurations:
  - {q: [0, 0, pi/2]}
  - {q: [0, 0, 0]}
  - {q: [0.3, 0.5, 0.4]}
  - {q: [-0.7, 1.2, 2.5]}
expect:
  - {quantity: T_world_0, value: [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, L0], [0, 0, 0, 1]], tol: 1e-15,
     note: "⁰'T₀, the fixed transform on the base"}
  - quantity: T_0_1
    note: "⁰T₁"
    tol: 1e-15
    value:
      - [cos(theta1), 0, sin(theta1), 0]
      - [sin(theta1), 0, -cos(theta1), 0]
      - [0, 1, 0, 0]
      - [0, 0, 0, 1]
  - quantity: T_1_2
    note: "¹T₂"
    tol: 1e-15
    value:
      - [cos(theta2), -sin(theta2), 0, L2*cos(theta2)]
      - [sin(theta2), cos(theta2), 0, L2*sin(theta2)]
      - [0, 0, 1, -L1]
      - [0, 0, 0, 1]
  - quantity: T_0_2
    note: "⁰T₂"
    tol: 1e-15
    value:
      - [cos(theta1)*cos(theta2), -cos(theta1)*sin(theta2), sin(theta1), L2*cos(theta2)*cos(theta1) - L1*sin(theta1)]
      - [sin(theta1)*cos(theta2), -sin(theta1)*sin(theta2), -cos(theta1), L2*cos(theta2)*sin(theta1) + L1*cos(theta1)]
      - [sin(theta2), cos(theta2), 0, L2*sin(theta2)]
      - [0, 0, 0, 1]
  - quantity: T_2_3
    note: "²T₃"
    tol: 1e-15
    value:
      - [cos(theta3), -sin(theta3), 0, L3*cos(theta3)]
      - [sin(theta3), cos(theta3), 0, L3*sin(theta3)]
      - [0, 0, 1, 0]
      - [0, 0, 0, 1]
  - quantity: R_0_3
    note: "⁰R₃ = ⁰R₂ ²R₃"
    tol: 1e-15
    value:
      - [cos(theta1)*cos(theta2 + theta3), -cos(theta1)*sin(theta2 + theta3), sin(theta1)]
      - [sin(theta1)*cos(theta2 + theta3), -sin(theta1)*sin(theta2 + theta3), -cos(theta1)]
      - [sin(theta2 + theta3), cos(theta2 + theta3), 0]
  - quantity: "T_0_3[0][3]"
    value: cos(theta1)*(L3*cos(theta2)*cos(theta3) - L3*sin(theta3)*sin(theta2)) + L2*cos(theta2)*cos(theta1) - L1*sin(theta1)
    tol: 1e-15
    note: "⁰T₃, position, first row"
  - quantity: "T_0_3[1][3]"
    value: sin(theta1)*(L3*cos(theta2)*cos(theta3) - L3*sin(theta3)*sin(theta2)) + L2*cos(theta2)*sin(theta1) + L1*cos(theta1)
    tol: 1e-15
  - quantity: "T_0_3[2][3]"
    value: L3*cos(theta3)*sin(theta2) + L3*sin(theta3)*cos(theta2) + L2*sin(theta2)
    tol: 1e-15
