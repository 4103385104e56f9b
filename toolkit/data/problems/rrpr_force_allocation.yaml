# Beyond the sheet: a force beyond the effort limits; the nearest achievable force (ProxSuite QP)
# within the limits.
title: RRPR — force allocation beyond the effort limits
source: beyond the sheet
question: Apply 2 kN at the tool; what can the motors do?
robot: rrpr
kind: statics
inputs: {q: [0.3, 0.5, 0.2, 0.1], F: [0, 0, -2000]}
expect:
  - {quantity: saturated, op: is, value: true}
  - {quantity: within_limits, op: is, value: true}
