# Sheet, RRPR, questions 9-10: "9) hG3 = L0 + L2 S1 − (d3 − λ3) C1 S2, hG2 = L0 + λ2 S1,
# hG1 = L0; 10) Ep = m1 g L0 + m2 g (L0 + λ2 S1) + m3 g (L0 + L2 S1 − (d3 − λ3) C1 S2);
# τ_gravité = ∂Ep/∂q = ((m2 λ2 + m3 L2) C1 + (d − λ3) S1 S2, −m3 g (d − λ3) C2, −m3 g C1 S2)."
# Corrected (SPEC §4): with L3 ≠ 0, hG3 has the term −L3 C1 C2 (the sheet's holds for L3 = 0);
# τ's first entry is g [(m2 λ2 + m3 L2) C1 + m3 S1 (L3 C2 + (d3 − λ3) S2)] (the sheet drops g and
# m3 from its second term), its second m3 g C1 (L3 S2 − (d3 − λ3) C2) (the sheet misses C1), its
# third −m3 g C1 S2; θ4 carries nothing. The sheet's three bodies: m4 = 0 (no wrist), said
# here so that the file does not depend on the robot file's default. A fourth height, of the
# wrist body at O4, is Pz (Q3). At the figure's configuration, at d3 = 0 and at two general
# configurations (every sine and cosine nonzero).
title: RRPR Q9–Q10 — heights of the centres of mass, potential energy, gravity torques
source: sheet RRPR Q9–Q10
question: Give the heights of the centres of mass, the potential energy and the gravity torques.
robot: rrpr
params: {m4: 0.0}
kind: gravity
configurations:
  - {q: [0, pi/2, 0.25, 0]}
  - {q: [0.3, 0.5, 0, -1.0]}
  - {q: [0.3, 0.5, 0.2, 0.1]}
  - {q: [-2.0, 2.6, 0.35, 2.2]}
expect:
  - {quantity: "com_heights[0]", value: L0, tol: 1e-15, note: "hG1"}
  - {quantity: "com_heights[1]", value: L0 + lambda2*sin(theta1), tol: 1e-15, note: "hG2"}
  - {quantity: "com_heights[2]", tol: 1e-15, note: "hG3, with −L3 C1 C2",
     value: "L0 + L2*sin(theta1) - L3*cos(theta1)*cos(theta2) - (d3 - lambda3)*cos(theta1)*sin(theta2)"}
  - {quantity: "com_heights[3]", tol: 1e-15, note: "the wrist's, at O4: Pz",
     value: "L0 + L2*sin(theta1) - L3*cos(theta1)*cos(theta2) - d3*cos(theta1)*sin(theta2)"}
  - quantity: potential
    tol: 1e-14
    value: >-
      m1*g*L0 + m2*g*(L0 + lambda2*sin(theta1))
      + m3*g*(L0 + L2*sin(theta1) - L3*cos(theta1)*cos(theta2) - (d3 - lambda3)*cos(theta1)*sin(theta2))
  - quantity: tau
    tol: 1e-14
    value:
      - "g*((m2*lambda2 + m3*L2)*cos(theta1) + m3*sin(theta1)*(L3*cos(theta2) + (d3 - lambda3)*sin(theta2)))"
      - "m3*g*cos(theta1)*(L3*sin(theta2) - (d3 - lambda3)*cos(theta2))"
      - "-m3*g*cos(theta1)*sin(theta2)"
      - 0
