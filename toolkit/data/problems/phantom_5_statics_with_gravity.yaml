# Sheet, PHANTOM, question 5: "τ = Jᵀ F + ∂V/∂θ, V l'énergie potentielle": the force at the
# tool and the arm held against gravity at once. With A = L2 C2 + L3 C23, B = L2 S2 + L3 S23
# (Q2's J) and Q5's g(θ), corrected (SPEC §3):
#   τ1 = (L1 S1 − A C1) Fx − (L1 C1 + A S1) Fy
#   τ2 = B S1 Fx − B C1 Fy + A Fz + g (m2 d2 + m3 L2) C2 + m3 g d3 C23
#   τ3 = L3 S23 S1 Fx − L3 S23 C1 Fy + L3 C23 Fz + m3 g d3 C23
# at four configurations (three with every sine and cosine nonzero) and four forces, all within
# the motors' torques.
title: PHANTOM Q5 — τ = Jᵀ F + ∂V/∂θ, force and gravity together
source: sheet PHANTOM Q5
question: Give the motor torques that make a force F at the tool while holding the arm up.
robot: phantom
kind: statics
configurations:
  - {q: [0, 0, pi/2], F: [0.3, -0.2, 0.4]}
  - {q: [0.3, 0.5, 0.4], F: [0.3, -0.2, 0.4]}
  - {q: [-0.7, 1.2, 2.5], F: [-0.4, 0.3, 0.2]}
  - {q: [0.8, 0.9, -0.6], F: [0.2, 0.4, -0.5]}
options: {gravity: true}
expect:
  - quantity: tau
    tol: 1e-15
    value:
      - "(L1*sin(theta1) - (L2*cos(theta2) + L3*cos(theta2 + theta3))*cos(theta1))*Fx
         - (L1*cos(theta1) + (L2*cos(theta2) + L3*cos(theta2 + theta3))*sin(theta1))*Fy"
      - "(L2*sin(theta2) + L3*sin(theta2 + theta3))*(sin(theta1)*Fx - cos(theta1)*Fy)
         + (L2*cos(theta2) + L3*cos(theta2 + theta3))*Fz
         + g*(m2*d2 + m3*L2)*cos(theta2) + m3*g*d3*cos(theta2 + theta3)"
      - "L3*sin(theta2 + theta3)*(sin(theta1)*Fx - cos(theta1)*Fy) + L3*cos(theta2 + theta3)*Fz
         + m3*g*d3*cos(theta2 + theta3)"
  - {quantity: saturated, op: is, value: false, note: "within 200/350/200 mN·m: τ is the law itself"}
