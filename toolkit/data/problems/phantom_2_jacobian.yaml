# Sheet, PHANTOM, question 2: "1ère méthode: dérivation par rapport au temps du MGD; 2ème
# méthode: J = [z0 × O0O3 | z1 × O1O3 | z2 × O2O3], exprimés dans R'0 lié à la base."
# With A = L2 C2 + L3 C23 and B = L2 S2 + L3 S23 the sheet's columns read
#   [[L1 S1 − A C1, B S1, L3 S23 S1], [−L1 C1 − A S1, −B C1, −L3 S23 C1], [0, A, L3 C23]]
# (the OCR writes S(θ2 + θ3) as "S θ2 + θ3"). Both methods, at θ = 0, at the figure's
# θ = (0, 0, π/2) and at two general configurations (every sine and cosine nonzero).
title: PHANTOM Q2 — Jacobian by differentiation and by the geometric rule
source: sheet PHANTOM Q2
question: >
  Compute the Jacobian by differentiating the forward model, then by the geometric rule
  J = [z0 × O0O3 | z1 × O1O3 | z2 × O2O3] in R'0; both must agree.
robot: phantom
kind: jacobian
configurations:
  - {q: [0, 0, 0]}
  - {q: [0, 0, pi/2]}
  - {q: [0.3, 0.5, 0.4]}
  - {q: [-0.7, 1.2, 2.5]}
expect:
  - {quantity: methods_gap, op: "<=", value: 1e-15, tol: 0, note: "the geometric rule gives the same J"}
  - quantity: J
    note: "[[L1 s1 − A c1, B s1, L3 s23 s1], [−L1 c1 − A s1, −B c1, −L3 s23 c1], [0, A, L3 c23]]"
    tol: 1e-15
    value:
      - - L1*sin(theta1) - (L2*cos(theta2) + L3*cos(theta2 + theta3))*cos(theta1)
        - (L2*sin(theta2) + L3*sin(theta2 + theta3))*sin(theta1)
        - L3*sin(theta2 + theta3)*sin(theta1)
      - - -L1*cos(theta1) - (L2*cos(theta2) + L3*cos(theta2 + theta3))*sin(theta1)
        - -(L2*sin(theta2) + L3*sin(theta2 + theta3))*cos(theta1)
        - -L3*sin(theta2 + theta3)*cos(theta1)
      - [0, L2*cos(theta2) + L3*cos(theta2 + theta3), L3*cos(theta2 + theta3)]
  - {quantity: det, value: "-L2*L3*sin(theta3)*(L2*cos(theta2) + L3*cos(theta2 + theta3))", tol: 1e-15}
