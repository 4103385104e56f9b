# Beyond the sheet: the reachable domain of the PHANTOM within its joint limits, seen from the
# shoulder point (0, 0, L0): nothing beyond √(L1² + (L2+L3)²).
title: PHANTOM — reachable domain within the joint limits
source: "beyond the sheet (sheet Q3: the boundary of the reachable domain)"
question: Which points can the PHANTOM reach?
robot: phantom
kind: workspace
inputs:
  centre: [0, 0, L0]
  samples: 20000
  probes: [[0, 0.5, L0], [-L1, 0.18, L0 + 0.15]]
expect:
  - {quantity: reach_max, op: "<=", value: "sqrt(L1**2 + (L2 + L3)**2)", tol: 1e-12}
  - {quantity: probe_reachable, op: is, value: [false, true]}
