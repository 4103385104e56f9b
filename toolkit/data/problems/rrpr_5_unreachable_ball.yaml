# Sheet, RRPR, question 5: "L3 = 0, L1 = 0: px² + py² + (pz − L0)² = d3² + L2²: the domain
# inside the ball of radius L2 about (0, 0, L0) cannot be reached."
title: RRPR Q5 — with L1 = L3 = 0, the ball of radius L2 is not reachable
source: sheet RRPR Q5
question: With L1 = L3 = 0, which domain can the arm not reach?
robot: rrpr
params: {L1: 0.0, L3: 0.0}
kind: workspace
inputs:
  centre: [0, 0, L0]
  samples: 20000
  probes: [[0, 0, L0], [0.05, 0.1, L0 + 0.05], [0.2, 0.25, L0 + 0.1]]
expect:
  - {quantity: reach_min, op: ">=", value: L2, tol: 1e-12, note: "nothing inside the ball of radius L2"}
  - {quantity: reach_max, op: "<=", value: "sqrt(0.40**2 + L2**2)", tol: 1e-12, note: "d3 ≤ 0.40 m"}
  - {quantity: probe_reachable, op: is, value: [false, false, true]}
