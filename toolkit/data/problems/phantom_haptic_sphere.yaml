# Beyond the sheet: a sphere rendered by the proxy (god-object) on the simulated PHANTOM at 1 kHz
# (Pinocchio ABA, the sheet's torque loop, 15,000-count encoders, the user's hand as a
# mass-spring-damper). The hand presses down on the sphere, then slides over its side: the proxy
# stays on the surface (never inside), and the force is the spring K (proxy − device).
title: PHANTOM — a sphere rendered by the proxy at 1 kHz
source: beyond the sheet (Zilles & Salisbury 1995; Ruspini et al. 1997)
question: Does the proxy keep out of the sphere while the hand presses and slides on it, and is the force K (proxy − device)?
robot: phantom
kind: haptic_rendering
inputs:
  q0: [0, 0.6, 0.7]
  scene:
    - {type: sphere, name: sphere, centre: [0, 0, -0.025], radius: 0.02, stiffness: 700}
  hand:
    path: [[0, 0, 0, 0], [0.3, 0, 0, -0.011], [0.8, 0.012, 0, -0.011]]
  duration: 1.0
expect:
  - {quantity: proxy_min_distance, op: ">=", value: 0, tol: 0, note: "never inside the sphere"}
  - {quantity: touched, op: contains, value: sphere}
  - {quantity: max_penetration, op: ">=", value: 0.001}
  - {quantity: spring_law_error, value: 0, tol: 1e-9, note: "F = K (proxy − device) at every tick in contact"}
  - {quantity: spring_law_ticks, op: ">=", value: 300}
