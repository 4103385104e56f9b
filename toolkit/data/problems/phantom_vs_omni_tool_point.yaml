# Beyond the sheet: the sheet's PHANTOM (robots/phantom.yaml) with L1 = 0, at θ3 = elbow − 1.5 rad,
# lands on the real Omni's gimbal centre, written from the Omni URDF's figures (shoulder height
# 0.090 + 0.035 m, upper arm 0.134 m, lower arm 0.080 + 0.0525 m). With the file's own
# L1 = 7.5 mm it is 7.5 mm off along the shoulder axis: the URDF's two offsets cancel, the sheet's
# one does not.
title: PHANTOM with L1 = 0 at θ3 = elbow − 1.5 rad — the Omni URDF's gimbal centre
source: beyond the sheet (SPEC §8; the Omni URDF of jhu-saw/sawSensablePhantom)
question: >
  With L1 = 0, at θ = (0.3, 0.5, 0.7 − 1.5), where is the sheet's tool point? Compare with the
  Omni's gimbal centre at (waist, shoulder, elbow) = (0.3, 0.5, 0.7), from the URDF's figures.
robot: phantom
params: {L1: 0.0}
kind: forward_model
inputs: {q: [0.3, 0.5, 0.7 - 1.5]}
expect:
  - quantity: position
    value:
      - "-(0.134*cos(0.5) + (0.080 + 0.0525)*cos(0.5 + 0.7 - 1.5))*sin(0.3)"
      - "(0.134*cos(0.5) + (0.080 + 0.0525)*cos(0.5 + 0.7 - 1.5))*cos(0.3)"
      - "0.090 + 0.035 + 0.134*sin(0.5) + (0.080 + 0.0525)*sin(0.5 + 0.7 - 1.5)"
    tol: 1e-12
    note: "the Omni URDF's tip, from its origins"
