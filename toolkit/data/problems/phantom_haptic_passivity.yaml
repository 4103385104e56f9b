# Beyond the sheet: how stiff a wall renders stably on the simulated PHANTOM at 1 kHz, without and
# with the time-domain passivity observer and controller (Hannaford & Ryu 2002), against
# Colgate's bound K < 2b/T for the device alone (Colgate & Schenkel 1997). A light grip (hand
# damping 0.5 N·s/m), 15,000-count encoders, speeds by differences low-passed at 50 Hz, the
# controller's damper capped at the Omni's 5 N·s/m (CHAI3D). Each swept run: the hand pushes 3 mm
# past a horizontal wall 5 mm below the start and holds; stable when, over the last 0.3 s, the
# contact held, nothing saturated and the force's swing stayed below its mean.
title: PHANTOM — the largest stable wall stiffness, without and with the passivity controller
source: beyond the sheet (Hannaford & Ryu 2002; Colgate & Schenkel 1997)
question: How stiff a wall can the 1 kHz loop render stably, and what does the passivity controller add?
robot: phantom
kind: haptic_rendering
inputs:
  q0: [0, 0.6, 0.7]
  scene:
    - {type: plane, name: wall, normal: [0, 0, 1], offset: [0, 0, -0.005], stiffness: 6000}
  hand:
    damping: 0.5
    path: [[0, 0, 0, 0], [0.3, 0, 0, -0.008]]
  duration: 1.5
options:
  passivity: true
  velocity_cutoff: 50
  max_damping: 5
  sweep: [1500, 3000, 6000, 12000]
expect:
  - {quantity: proxy_min_distance, op: ">=", value: 0, tol: 0}
  - {quantity: "largest_stable_stiffness - passivity_bound", op: ">=", value: 0, note: "above the device-only bound: the hand damps too"}
  - {quantity: "largest_stable_stiffness_with_pc - largest_stable_stiffness", op: ">=", value: 1, note: "the controller renders a stiffer wall stably"}
  - {quantity: "sweep_stable_with_pc[2]", op: is, value: true, note: "6 kN/m with the controller"}
  - {quantity: "sweep_stable[2]", op: is, value: false, note: "6 kN/m bounces off without it"}
  - {quantity: pc_max_damping, op: "<=", value: 5, note: "the damper stays within its cap"}
