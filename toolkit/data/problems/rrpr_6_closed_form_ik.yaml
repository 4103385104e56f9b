# Sheet, RRPR, question 6 (L1 = L3 = 0): "d3 = √(px² + py² + (pz − L0)² − L2²) ≥ 0"
# (the sheet's θ2 = arctan(px/d3) and py c1 + pz s1 = L2 are wrong; the toolkit solves the
# general case, checked here against the sheet's d3).
title: RRPR Q6 — inverse model with L1 = L3 = 0
source: sheet RRPR Q6
question: With L1 = L3 = 0, solve the inverse geometric model.
robot: rrpr
params: {L1: 0.0, L3: 0.0}
kind: ik_closed_form
inputs: {p: [0.1, 0.25, 0.6]}
expect:
  - {quantity: "solutions[0][2]", value: "sqrt(0.1**2 + 0.25**2 + (0.6 - L0)**2 - L2**2)", tol: 1e-12}
  - {quantity: count, value: 2, note: "two θ1 for the one d3 ≥ 0 (θ4 free, kept at 0)"}
  - {quantity: max_gap, op: "<=", value: 1e-12}
