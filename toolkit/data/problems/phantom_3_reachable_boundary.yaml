# Sheet, PHANTOM, question 3: "θ3 = 0 ou π: limite du domaine atteignable." The distance of O3
# from the shoulder O1 = (0, 0, L0), where the shoulder axis meets the waist axis, is
#   |O1O3|² = L1² + L2² + L3² + 2 L2 L3 cos θ3   (L1 along the shoulder axis; the rest, ρ² = L2² +
#   L3² + 2 L2 L3 cos θ3, is the squared distance from that axis),
# largest, √(L1² + (L2+L3)²), exactly when θ3 = 0, and smallest, √(L1² + (L2−L3)²), when θ3 = π.
# Checked: the stretched points (θ3 = 0, at three (θ1, θ2), every sine and cosine of θ1, θ2
# nonzero) are at that largest distance, no sampled point is farther, and 0.1 mm farther along
# the radius has no solution at all (joint limits not applied) while 0.1 mm nearer has: they
# are the outer boundary. The folded points (θ3 = π) are the inner one, the other way round.
title: PHANTOM Q3 — θ3 = 0 and θ3 = π are the boundaries of the reachable domain
source: sheet PHANTOM Q3
question: Show that the singular configurations θ3 = 0 and π bound the reachable domain.
robot: phantom
kind: workspace
inputs:
  centre: [0, 0, L0]
  samples: 20000
  boundary_q: [[0.3, 0.5, 0], [-0.7, 1.2, 0], [0.9, 0.2, 0], [0.3, 0.5, pi], [-0.7, 1.2, pi]]
  boundary_step: 1e-4
expect:
  - quantity: boundary_distance
    value: ["sqrt(L1**2 + (L2 + L3)**2)", "sqrt(L1**2 + (L2 + L3)**2)", "sqrt(L1**2 + (L2 + L3)**2)",
            "sqrt(L1**2 + (L2 - L3)**2)", "sqrt(L1**2 + (L2 - L3)**2)"]
    tol: 1e-15
    note: "|O1O3| at θ3 = 0 (three) and θ3 = π (two)"
  - {quantity: farther_reachable, op: is, value: [false, false, false, true, true],
     note: "nothing beyond the stretched points"}
  - {quantity: nearer_reachable, op: is, value: [true, true, true, false, false],
     note: "nothing nearer than the folded points"}
  - {quantity: reach_max, op: "<=", value: "sqrt(L1**2 + (L2 + L3)**2)", tol: 1e-15,
     note: "no sampled point beyond the stretched distance"}
  - {quantity: reach_min, op: ">=", value: "sqrt(L1**2 + (L2 - L3)**2)", tol: 1e-15}
