# Beyond the sheet: the RRPR with a wrist and tool of mass m4 = 0.3 kg at O4 (the sheet has
# three bodies; robots/rrpr.yaml has m4 = 0 and this is how to add one). The wrist adds its
# height Pz (Q3) to the potential, m4 g Pz, and so ∂(m4 g Pz)/∂q to the sheet's τ_gravity:
#   m4 g (L2 C1 + S1 (L3 C2 + d3 S2), C1 (L3 S2 − d3 C2), −C1 S2, 0).
title: RRPR — gravity torques with a 0.3 kg wrist at O4
source: beyond the sheet (sheet RRPR Q10, with a fourth body)
question: Add a wrist of mass m4 at O4; what do the gravity torques become?
robot: rrpr
params: {m4: 0.3}
kind: gravity
configurations:
  - {q: [0, pi/2, 0.25, 0]}
  - {q: [0.3, 0.5, 0.2, 0.1]}
  - {q: [-2.0, 2.6, 0.35, 2.2]}
expect:
  - quantity: tau
    tol: 1e-14
    value:
      - "g*((m2*lambda2 + m3*L2)*cos(theta1) + m3*sin(theta1)*(L3*cos(theta2) + (d3 - lambda3)*sin(theta2)))
         + m4*g*(L2*cos(theta1) + sin(theta1)*(L3*cos(theta2) + d3*sin(theta2)))"
      - "m3*g*cos(theta1)*(L3*sin(theta2) - (d3 - lambda3)*cos(theta2))
         + m4*g*cos(theta1)*(L3*sin(theta2) - d3*cos(theta2))"
      - "-(m3 + m4)*g*cos(theta1)*sin(theta2)"
      - 0
  - quantity: potential
    tol: 1e-14
    value: >-
      m1*g*L0 + m2*g*(L0 + lambda2*sin(theta1))
      + m3*g*(L0 + L2*sin(theta1) - L3*cos(theta1)*cos(theta2) - (d3 - lambda3)*cos(theta1)*sin(theta2))
      + m4*g*(L0 + L2*sin(theta1) - L3*cos(theta1)*cos(theta2) - d3*cos(theta1)*sin(theta2))
