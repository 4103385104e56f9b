# Sheet, RRPR, questions 9-10: heights of the centres of mass hG1 = L0, hG2 = L0 + λ2 s1,
# hG3 = L0 + L2 s1 − L3 c1 c2 − (d3 − λ3) c1 s2; Ep = Σ m g h; τ_gravity = ∂Ep/∂q, corrected
# (the second entry has the factor c1). Our file adds the wrist's point mass m4 at O4.
title: RRPR Q9–Q10 — potential energy and gravity torques
source: sheet RRPR Q9–Q10
question: Give the potential energy and the gravity torques of the RRPR arm.
robot: rrpr
kind: gravity
inputs: {q: [0.3, 0.5, 0.2, 0.1]}
expect:
  - quantity: potential
    tol: 1e-12
    value: >-
      m1*g*L0 + m2*g*(L0 + lambda2*sin(0.3))
      + m3*g*(L0 + L2*sin(0.3) - L3*cos(0.3)*cos(0.5) - (0.2 - lambda3)*cos(0.3)*sin(0.5))
      + m4*g*(L0 + L2*sin(0.3) - L3*cos(0.3)*cos(0.5) - 0.2*cos(0.3)*sin(0.5))
  - quantity: tau
    tol: 1e-12
    value:
      - "g*((m2*lambda2 + m3*L2)*cos(0.3) + m3*sin(0.3)*(L3*cos(0.5) + (0.2 - lambda3)*sin(0.5))) + m4*g*(L2*cos(0.3) + sin(0.3)*(L3*cos(0.5) + 0.2*sin(0.5)))"
      - "m3*g*cos(0.3)*(L3*sin(0.5) - (0.2 - lambda3)*cos(0.5)) + m4*g*cos(0.3)*(L3*sin(0.5) - 0.2*cos(0.5))"
      - "-(m3 + m4)*g*cos(0.3)*sin(0.5)"
      - 0
