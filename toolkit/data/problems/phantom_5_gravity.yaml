# Sheet, PHANTOM, question 5: "Si compensation de gravité seule, τ = ∂V/∂θ;
# V = m1 g z11 + m2 g d2 sin θ2 + m3 g (d3 sin(θ2 + θ3) + L2 sin θ2)", z11 the height of body 1's
# centre of mass. The sheet measures heights from the shoulder axis (our file from the base, so
# L0 is added to each: a constant, no torque) and its τ is garbled by the OCR; corrected
# (SPEC §3): g(θ) = (0, g (m2 d2 + m3 L2) C2 + m3 g d3 C23, m3 g d3 C23). Our file puts body 1's
# centre of mass 0.03 m below the shoulder: z11 = L0 − 0.03, constant (τ1 = 0).
# At θ = 0, at the figure's θ = (0, 0, π/2) and at two general configurations.
title: PHANTOM Q5 — gravity compensation torques, and the heights in V
source: sheet PHANTOM Q5
question: Give the torques that compensate gravity alone, τ = ∂V/∂θ.
robot: phantom
kind: gravity
configurations:
  - {q: [0, 0, 0]}
  - {q: [0, 0, pi/2]}
  - {q: [0.3, 0.5, 0.4]}
  - {q: [-0.7, 1.2, 2.5]}
expect:
  - quantity: tau
    value: [0, "g*(m2*d2 + m3*L2)*cos(theta2) + m3*g*d3*cos(theta2 + theta3)", "m3*g*d3*cos(theta2 + theta3)"]
    tol: 1e-15
  - quantity: com_heights
    value: [L0 - 0.03, "L0 + d2*sin(theta2)", "L0 + d3*sin(theta2 + theta3) + L2*sin(theta2)"]
    tol: 1e-15
    note: "z11, z2, z3 of V"
  - quantity: potential
    value: "m1*g*(L0 - 0.03) + m2*g*(L0 + d2*sin(theta2)) + m3*g*(L0 + d3*sin(theta2 + theta3) + L2*sin(theta2))"
    tol: 1e-15
