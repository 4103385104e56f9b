# Sheet, RRPR, question 3: "⁰T₂ = [[C1C2, −S1, −C1S2, L2 S1], [S1C2, C1, −S1S2, −L2 C1],
# [S2, 0, C2, −L1], [0, 0, 0, 1]]; ⁰T₃ = [⁰R₂ | −L3 C1C2 − d3 C1S2 + L2 S1;
# −L3 S1C2 − d3 S1S2 − L2 C1; −L3 S2 + d3 C2 − L1]; ᵇT₃ = [[S2, 0, C2, Px], [−S1C2, −C1, S1S2, Py],
# [C1C2, −S1, −C1S2, Pz], [0, 0, 0, 1]] with Px = −L3 S2 + d3 C2 − L1,
# Py = L3 S1C2 + d3 S1S2 + L2 C1, Pz = −L3 C1C2 − d3 C1S2 + L2 S1 + L0."
# Corrected OCR: "G" is C1 and "h2" is L2. ⁰R₃ = ⁰R₂ (²T₃ does not rotate); O4 = O3 (³T₄ does
# not move the origin). At the figure's configuration, at d3 = 0 and at two general ones.
title: RRPR Q3 — ⁰T₂, ⁰T₃, ᵇT₃ and the forward model
source: sheet RRPR Q3
question: Give ⁰T₂, ⁰T₃, ᵇT₃ and the position of the tool point O4 in the base frame.
robot: rrpr
kind: forward_model
configurations:
  - {q: [0, pi/2, 0.25, 0]}
  - {q: [0.3, 0.5, 0, -1.0]}
  - {q: [0.3, 0.5, 0.2, 0.1]}
  - {q: [-2.0, 2.6, 0.35, 2.2]}
expect:
  - quantity: T_0_2
    note: "⁰T₂"
    tol: 1e-15
    value:
      - [cos(theta1)*cos(theta2), -sin(theta1), -cos(theta1)*sin(theta2), L2*sin(theta1)]
      - [sin(theta1)*cos(theta2), cos(theta1), -sin(theta1)*sin(theta2), -L2*cos(theta1)]
      - [sin(theta2), 0, cos(theta2), -L1]
      - [0, 0, 0, 1]
  - quantity: T_0_3
    note: "⁰T₃ = [⁰R₂ | ⁰O₃]"
    tol: 1e-15
    value:
      - [cos(theta1)*cos(theta2), -sin(theta1), -cos(theta1)*sin(theta2), -L3*cos(theta1)*cos(theta2) - d3*cos(theta1)*sin(theta2) + L2*sin(theta1)]
      - [sin(theta1)*cos(theta2), cos(theta1), -sin(theta1)*sin(theta2), -L3*sin(theta1)*cos(theta2) - d3*sin(theta1)*sin(theta2) - L2*cos(theta1)]
      - [sin(theta2), 0, cos(theta2), -L3*sin(theta2) + d3*cos(theta2) - L1]
      - [0, 0, 0, 1]
  - quantity: "frames[3]"
    note: "ᵇT₃"
    tol: 1e-15
    value:
      - [sin(theta2), 0, cos(theta2), -L3*sin(theta2) + d3*cos(theta2) - L1]
      - [-sin(theta1)*cos(theta2), -cos(theta1), sin(theta1)*sin(theta2), L3*sin(theta1)*cos(theta2) + d3*sin(theta1)*sin(theta2) + L2*cos(theta1)]
      - [cos(theta1)*cos(theta2), -sin(theta1), -cos(theta1)*sin(theta2), -L3*cos(theta1)*cos(theta2) - d3*cos(theta1)*sin(theta2) + L2*sin(theta1) + L0]
      - [0, 0, 0, 1]
  - quantity: position
    note: "Px, Py, Pz: O4 = O3"
    tol: 1e-15
    value:
      - -L3*sin(theta2) + d3*cos(theta2) - L1
      - L3*sin(theta1)*cos(theta2) + d3*sin(theta1)*sin(theta2) + L2*cos(theta1)
      - -L3*cos(theta1)*cos(theta2) - d3*cos(theta1)*sin(theta2) + L2*sin(theta1) + L0
  - {quantity: closed_form_gap, op: "<=", value: 1e-15, tol: 0}
