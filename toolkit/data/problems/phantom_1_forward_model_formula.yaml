# Sheet, PHANTOM, question 1: the forward model "restricted to the position", written out
# x = −L1 c1 − (L2 c2 + L3 c23) s1, y = −L1 s1 + (L2 c2 + L3 c23) c1, z = L0 + L2 s2 + L3 s23,
# checked at a general configuration against the DH product.
title: PHANTOM Q1 — the sheet's position formulas at θ = (0.3, 0.5, 0.4)
source: sheet PHANTOM Q1 (Modèle Géométrique Direct restreint à la position)
question: Write the tool position O3 as a function of θ1, θ2, θ3.
robot: phantom
kind: forward_model
inputs: {q: [0.3, 0.5, 0.4]}
expect:
  - quantity: position
    value:
      - -L1*cos(0.3) - (L2*cos(0.5) + L3*cos(0.9))*sin(0.3)
      - -L1*sin(0.3) + (L2*cos(0.5) + L3*cos(0.9))*cos(0.3)
      - L0 + L2*sin(0.5) + L3*sin(0.9)
    tol: 1e-12
  - {quantity: vector_loop_position, value: [-L1*cos(0.3) - (L2*cos(0.5) + L3*cos(0.9))*sin(0.3), -L1*sin(0.3) + (L2*cos(0.5) + L3*cos(0.9))*cos(0.3), L0 + L2*sin(0.5) + L3*sin(0.9)], tol: 1e-12}
