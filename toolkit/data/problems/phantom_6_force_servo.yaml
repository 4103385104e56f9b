# Sheet, PHANTOM, question 6: "τᵈ = Jᵀ Fᵈ (Fᵈ desired); motor voltage u = k (τᵈ − τ_current),
# the torque measured through the current." Simulated: the 1 kHz servo renders a virtual wall
# (K = 400 N/m, 1 cm below the stylus) while the user's hand pushes into it.
title: PHANTOM Q6 — force servo rendering a 400 N/m wall at 1 kHz
source: sheet PHANTOM Q6
question: Control the force of the haptic device, u = k (τᵈ − τ_measured), with τᵈ = Jᵀ Fᵈ.
robot: phantom
kind: force_servo
inputs:
  q0: [0, 0.6, 0.7]
  wall: {offset: [0, 0, -0.01], normal: [0, 0, 1], stiffness: 400, damping: 0}
  duration: 1.5
expect:
  - {quantity: stable, op: is, value: true}
  - {quantity: servo_rate, value: 1000, tol: 1e-9}
  - {quantity: max_penetration, op: "<=", value: 0.01}
  - {quantity: force_error_rms, op: "<=", value: 0.1, note: "desired force K δ against the force the motors make"}
  - {quantity: final_force_desired, op: ">=", value: 0.5}
