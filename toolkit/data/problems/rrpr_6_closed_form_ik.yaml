# Sheet, RRPR, question 6 (L1 = L3 = 0): "d3 = √(px² + py² + (pz − L0)² − L2²) ≥ 0;
# θ2 = arctan(px/d3) si d3 ≠ 0; py C1 + pz S1 = L2 → θ1."
# Corrected (SPEC §4): θ2 = arctan(px/d3) and py C1 + pz S1 = L2 are wrong (px = d3 C2 gives
# C2 = px/d3, and S2 = (py S1 − (pz − L0) C1)/d3; the second misses L0: py C1 + (pz − L0) S1 =
# L2). The toolkit solves
# the general case; checked here against the sheet's d3 at three points, and every solution
# reaches its point. Two θ1 for the one d3 ≥ 0 (θ4 free, kept at 0).
title: RRPR Q6 — inverse model with L1 = L3 = 0
source: sheet RRPR Q6
question: With L1 = L3 = 0, solve the inverse geometric model.
robot: rrpr
params: {L1: 0.0, L3: 0.0}
kind: ik_closed_form
configurations:
  - {p: [0.1, 0.25, 0.6]}
  - {p: [-0.15, 0.05, 0.3]}
  - {p: [0.2, -0.1, 0.75]}
expect:
  - {quantity: "solutions[0][2]", value: "sqrt(px**2 + py**2 + (pz - L0)**2 - L2**2)", tol: 1e-15, note: "d3"}
  - {quantity: "solutions[1][2]", value: "sqrt(px**2 + py**2 + (pz - L0)**2 - L2**2)", tol: 1e-15}
  - {quantity: "py*cos(solutions[0][0]) + (pz - L0)*sin(solutions[0][0])", value: L2, tol: 1e-15,
     note: "py C1 + (pz − L0) S1 = L2, corrected (the sheet misses L0)"}
  - {quantity: "py*cos(solutions[1][0]) + (pz - L0)*sin(solutions[1][0])", value: L2, tol: 1e-15}
  - {quantity: count, value: 2}
  - {quantity: max_gap, op: "<=", value: 1e-15, tol: 0}
