# Sheet, PHANTOM, question 1: the forward model "restricted to the position", by both methods,
#   x03 = −L1 cos θ1 − L2 cos θ2 sin θ1 − L3 cos(θ2 + θ3) sin θ1
#   y03 = −L1 sin θ1 + L2 cos θ2 cos θ1 + L3 cos(θ2 + θ3) cos θ1
#   z03 = L0 + L2 sin θ2 + L3 sin(θ2 + θ3)
# the vector loop O'0O3 = L0 z0 − L1 z1 + L2 x2 + L3 x3 (1re méthode, Chasles) and ⁰'T₀ ⁰T₃
# (2e méthode, DH), at the figure's θ = (0, 0, π/2), at θ = 0 and at two general
# configurations (every sine and cosine nonzero).
title: PHANTOM Q1 — the sheet's position formulas, by the vector loop and by DH
source: sheet PHANTOM Q1 (Modèle Géométrique Direct restreint à la position)
question: Write the tool position O3 as a function of θ1, θ2, θ3.
robot: phantom
kind: forward_model
configurations:
  - {q: [0, 0, pi/2]}
  - {q: [0, 0, 0]}
  - {q: [0.3, 0.5, 0.4]}
  - {q: [-0.7, 1.2, 2.5]}
expect:
  - quantity: position
    value:
      - -L1*cos(theta1) - L2*cos(theta2)*sin(theta1) - L3*cos(theta2 + theta3)*sin(theta1)
      - -L1*sin(theta1) + L2*cos(theta2)*cos(theta1) + L3*cos(theta2 + theta3)*cos(theta1)
      - L0 + L2*sin(theta2) + L3*sin(theta2 + theta3)
    tol: 1e-15
    note: "2e méthode: ⁰'T₀ ⁰T₃"
  - quantity: vector_loop_position
    value:
      - -L1*cos(theta1) - L2*cos(theta2)*sin(theta1) - L3*cos(theta2 + theta3)*sin(theta1)
      - -L1*sin(theta1) + L2*cos(theta2)*cos(theta1) + L3*cos(theta2 + theta3)*cos(theta1)
      - L0 + L2*sin(theta2) + L3*sin(theta2 + theta3)
    tol: 1e-15
    note: "1re méthode (Chasles)"
  - {quantity: "rotation[2][2]", value: 0, tol: 1e-15, note: "z3 = z1 stays horizontal"}
