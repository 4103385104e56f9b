# Sheet, PHANTOM, question 6: "τᵈ = Jᵀ Fᵈ (Fᵈ désiré); tension de commande du moteur
# u = k (τᵈ − τ_courant), mesuré grâce au courant." With gravity compensated (SPEC §3):
# τᵈ = Jᵀ Fᵈ + g(θ); the torque is measured through the motor current, τ = N kt i.
# Simulated: the 1 kHz servo renders a virtual wall (K = 400 N/m, 1 cm below the stylus) while
# the user's hand (a 300 N/m, 3 N·s/m spring–damper) pushes its reference 15 mm down in 0.5 s.
#
# The law is checked tick by tick, on the servo's own records (1,500 ticks), to round-off:
#   u = k (τᵈ − τ_measured), with k = G R / (N kt) [V/(N·m)] (G the torque-loop gain, R the
#   winding resistance); τ_measured = N kt i; τᵈ = Jᵀ Fᵈ + g, with g the sheet's Q5 formula at
#   the measured angles; Fᵈ = K δ n while penetrating.
# The bounds come from the physics. At rest the loop makes G/(1+G) of τᵈ, so the wall pushes
# back with K' δ, K' = K G/(1+G), against the hand's K_h (5 mm − δ):
#   δ = K_h · 5 mm / (K_h + K') = 2.203 mm;
# while the hand's reference moves (v = 15 mm / 0.5 s) its damper adds B_h v = 0.09 N:
#   max δ = (K_h · 5 mm + B_h v) / (K_h + K') = 2.335 mm.
# Both are within 0.1 mm: the encoders (15,000 counts per revolution) move the measured tool
# point by one count of θ2 = 0.061 mm along z here (J's third row × 2π/15000), and the
# gravity the loop leaves uncompensated, J⁻ᵀ g/(1+G) = 0.020 N at the tool, moves the rest
# point by 0.03 mm. The same 0.020 N is why the produced force is G/(1+G) of the desired one
# less 2.3 %.
title: PHANTOM Q6 — force servo rendering a 400 N/m wall at 1 kHz
source: sheet PHANTOM Q6
question: Control the force of the haptic device, u = k (τᵈ − τ_measured), with τᵈ = Jᵀ Fᵈ.
robot: phantom
kind: force_servo
inputs:
  q0: [0, 0.6, 0.7]
  wall: {offset: [0, 0, -0.01], normal: [0, 0, 1], stiffness: 400, damping: 0}
  hand: {stiffness: 300, damping: 3, push: [0, 0, -0.015], push_time: 0.5}
  duration: 1.5
options: {torque_loop_gain: 20}
expect:
  # the law, at each of the 1,500 ticks
  - {quantity: voltage, value: "torque_loop_gain*resistance/(gear_ratio*torque_constant)*(tau_desired - tau_measured)",
     tol: 1e-12, note: "u = k (τᵈ − τ_measured), k = G R/(N kt)"}
  - {quantity: tau_measured, value: "gear_ratio*torque_constant*current", tol: 1e-15,
     note: "the torque measured through the current, τ = N kt i"}
  - {quantity: tau_desired, value: "matvec(transpose(J), F_desired) + gravity", tol: 1e-14, note: "τᵈ = Jᵀ Fᵈ + g"}
  - quantity: gravity
    value: [0, "g*(m2*d2 + m3*L2)*cos(theta2) + m3*g*d3*cos(theta2 + theta3)", "m3*g*d3*cos(theta2 + theta3)"]
    tol: 1e-14
    note: "g(θ) of Q5 at the measured angles"
  - {quantity: F_desired, value: [0, 0, "wall_stiffness*(penetration + abs(penetration))/2"], tol: 1e-12,
     note: "Fᵈ = K δ n while δ > 0, else 0"}
  - {quantity: voltage_saturated_periods, value: 0, note: "u never clipped to the supply: the law holds as written"}
  - {quantity: current_limited_periods, value: 0}
  - {quantity: force_saturated_periods, value: 0, note: "Fᵈ within the motors' torques: τᵈ = Jᵀ Fᵈ + g exactly"}
  # what the physics gives
  - {quantity: stable, op: is, value: true}
  - {quantity: final_penetration, tol: 1e-4,
     value: "hand_stiffness*(0.015 - 0.01)/(hand_stiffness + wall_stiffness*torque_loop_gain/(1 + torque_loop_gain))",
     note: "δ = K_h · 5 mm / (K_h + K G/(1+G))"}
  - {quantity: max_penetration, tol: 1e-4,
     value: "(hand_stiffness*(0.015 - 0.01) + hand_damping*0.015/0.5)/(hand_stiffness + wall_stiffness*torque_loop_gain/(1 + torque_loop_gain))",
     note: "the hand's damper adds B_h v while its reference moves"}
  - {quantity: "final_force/final_force_desired", value: "torque_loop_gain/(1 + torque_loop_gain)", tol: 0.03,
     note: "the loop makes G/(1+G) of τᵈ at rest, less the uncompensated gravity g/(1+G)"}
  - {quantity: force_error_rms, op: "<=", value: "wall_stiffness*max(penetration)/(1 + torque_loop_gain) + 0.020",
     tol: 0.005, note: "at most Fᵈ/(1+G) plus the 0.020 N of uncompensated gravity"}
