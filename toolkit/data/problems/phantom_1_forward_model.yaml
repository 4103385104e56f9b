# Sheet, PHANTOM, question 1: "Give the forward geometric model of the PHANTOM, first by the
# vector loop (Chasles), then with the Denavit-Hartenberg parameters; the configuration of the
# figure is θ = (0, 0, π/2)."
title: PHANTOM Q1 — forward model at the figure's configuration θ = (0, 0, π/2)
source: sheet PHANTOM Q1 (1re méthode Chasles, 2e méthode DH)
question: >
  Give the forward geometric model of the PHANTOM by the vector loop and by the DH
  parameters, at the configuration of the figure θ = (0, 0, π/2).
robot: phantom
kind: forward_model
inputs: {q: [0, 0, pi/2]}
expect:
  - {quantity: position, value: [-L1, L2, L0 + L3], tol: 1e-12, note: "O3 = (−L1, L2, L0 + L3) on the figure"}
  - {quantity: vector_loop_position, value: [-L1, L2, L0 + L3], tol: 1e-12, note: "1re méthode (Chasles)"}
  - {quantity: closed_form_gap, op: "<=", value: 1e-12}
