# Beyond the sheet: the largest wall stiffness the 1 kHz servo renders stably, against
# Colgate's passivity bound K < 2b/T (device damping only) and the Omni's nominal 700 N/m.
title: PHANTOM — wall stiffness sweep at 1 kHz, against the passivity bound
source: beyond the sheet
question: How stiff a virtual wall can the servo render at 1 kHz?
robot: phantom
kind: force_servo
inputs:
  q0: [0, 0.6, 0.7]
  wall: {offset: [0, 0, -0.01], normal: [0, 0, 1], stiffness: 700}
  duration: 1.0
options: {sweep: [200, 700, 1500, 3000, 6000, 12000, 25000]}
expect:
  - {quantity: largest_stable_stiffness, op: ">=", value: 700, note: "at least the device's nominal maximum"}
  - {quantity: "sweep_stable[6]", op: is, value: false, note: "25 kN/m is beyond what the loop renders"}
  - {quantity: passivity_bound, op: ">=", value: 0}
