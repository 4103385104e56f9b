# Beyond the sheet: virtual fixtures on the simulated PHANTOM at 1 kHz. A guidance line (a spring
# of 200 N/m towards the line through the start point along y) pulls the stylus while the hand
# drifts 5 mm off it and 3 mm past the limit; a forbidden region, the open core's HalfSpace y ≤ y0 + 15 mm (its forbidden
# side rendered as a solid by the proxy), stops it. At rest the hand's spring (300 N/m) and the
# fixture's share the 5 mm: the device sits 5 mm × 300 / (300 + 200) = 3 mm off the line.
title: PHANTOM — a guidance line and a forbidden half-space (virtual fixtures)
source: beyond the sheet (Rosenberg 1993; Abbott, Marayong & Okamura 2007)
question: Does the guidance line pull the stylus back as the springs say, and does the forbidden half-space hold?
robot: phantom
kind: haptic_rendering
inputs:
  q0: [0, 0.6, 0.7]
  scene:
    - {type: guidance_line, name: guide, point: [0, 0, 0], direction: [0, 1, 0], stiffness: 200, max_force: 3}
    - {type: half_space, name: keep out, normal: [0, 1, 0], offset: [0, 0.015, 0], stiffness: 700}
  hand:
    path: [[0, 0, 0, 0], [0.4, 0.005, 0.018, 0]]
  duration: 1.5
expect:
  - {quantity: half_space_violation, op: "<=", value: 0, tol: 0, note: "the proxy never crosses into the forbidden side"}
  - {quantity: touched, op: contains, value: keep out}
  - quantity: fixture_distance
    value: "0.005*300/(300 + 200)"
    tol: 3e-4
    note: "the two springs in series; within an encoder count or two at the tool"
