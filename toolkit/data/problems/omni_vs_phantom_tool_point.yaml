# Beyond the sheet: the real PHANTOM Omni (robots/omni.yaml, read from its URDF) against the sheet's
# forward model (SPEC §3). The URDF's gimbal centre is the sheet's tool point with L1 = 0 (its two
# 7.5 mm offsets along the shoulder axis cancel there) and θ3 = elbow − 1.5 rad (its elbow origin
# is turned by rpy −1.5); θ1 = waist, θ2 = shoulder.
title: Omni vs the sheet's PHANTOM — the gimbal centre is the sheet's tool point at θ3 = elbow − 1.5 rad, L1 = 0
source: beyond the sheet (SPEC §8; the Omni URDF of jhu-saw/sawSensablePhantom)
question: >
  At the Omni's joint values (waist, shoulder, elbow) = (0.3, 0.6, 0.4) rad, where is the gimbal
  centre? Write it with the sheet's forward model.
robot: omni
kind: forward_model
inputs: {q: [0.3, 0.6, 0.4]}
expect:
  - quantity: position
    value:
      - "-(L2*cos(0.6) + L3*cos(0.6 + 0.4 - elbow_offset))*sin(0.3)"
      - "(L2*cos(0.6) + L3*cos(0.6 + 0.4 - elbow_offset))*cos(0.3)"
      - "L0 + L2*sin(0.6) + L3*sin(0.6 + 0.4 - elbow_offset)"
    tol: 1e-12
    note: "the sheet's x = −L1 c1 − A s1, y = −L1 s1 + A c1, z = L0 + B with L1 = 0, θ3 = elbow − 1.5"
  - {quantity: closed_form_gap, op: "<=", value: 1e-12, note: "the omni closed forms (the sheet's, mapped)"}
