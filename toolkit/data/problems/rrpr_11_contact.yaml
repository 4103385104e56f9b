# Sheet, RRPR, question 11: "τ = τ_gravité − Jᵀ F(env → Robot)": the environment pushes on the
# tool with F, the motors hold the arm and resist. With Q10's τ_gravity and Q7's J (both
# corrected, SPEC §4), w = L3 C2 + d3 S2 and u = d3 C2 − L3 S2:
#   τ1 = g [(m2 λ2 + m3 L2) C1 + m3 S1 w'] − [(−L2 S1 + w C1) Fy + (L2 C1 + w S1) Fz],
#        w' = L3 C2 + (d3 − λ3) S2
#   τ2 = m3 g C1 (L3 S2 − (d3 − λ3) C2) − [−w Fx + S1 u Fy − C1 u Fz]
#   f3 = −m3 g C1 S2 − [C2 Fx + S1 S2 Fy − C1 S2 Fz]
#   τ4 = 0
# The sheet's three bodies (m4 = 0). At the figure's configuration, at d3 = 0 and at two
# general configurations (every sine and cosine nonzero), with four forces.
title: RRPR Q11 — contact with the environment, τ = τ_gravity − Jᵀ F
source: sheet RRPR Q11
question: Give the joint efforts when the environment pushes on the tool with F.
robot: rrpr
params: {m4: 0.0}
kind: statics
configurations:
  - {q: [0, pi/2, 0.2, 0], F: [1, -2, 3]}
  - {q: [0.3, 0.5, 0, -1.0], F: [-3, 1, 2]}
  - {q: [0.3, 0.5, 0.2, 0.1], F: [1, -2, 3]}
  - {q: [-2.0, 2.6, 0.35, 2.2], F: [2, 4, -1]}
options: {force_on: robot}
expect:
  - quantity: tau
    tol: 1e-13
    value:
      - "g*((m2*lambda2 + m3*L2)*cos(theta1) + m3*sin(theta1)*(L3*cos(theta2) + (d3 - lambda3)*sin(theta2)))
         - ((-L2*sin(theta1) + (L3*cos(theta2) + d3*sin(theta2))*cos(theta1))*Fy
            + (L2*cos(theta1) + (L3*cos(theta2) + d3*sin(theta2))*sin(theta1))*Fz)"
      - "m3*g*cos(theta1)*(L3*sin(theta2) - (d3 - lambda3)*cos(theta2))
         - (-(L3*cos(theta2) + d3*sin(theta2))*Fx + sin(theta1)*(d3*cos(theta2) - L3*sin(theta2))*Fy
            - cos(theta1)*(d3*cos(theta2) - L3*sin(theta2))*Fz)"
      - "-m3*g*cos(theta1)*sin(theta2) - (cos(theta2)*Fx + sin(theta1)*sin(theta2)*Fy - cos(theta1)*sin(theta2)*Fz)"
      - 0
  - {quantity: saturated, op: is, value: false}
