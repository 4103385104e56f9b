# Beyond the sheet: the real Omni's force capability from its effort limits (OpenHaptics' clamps
# 200/350/200 mN·m, robots/omni.yaml), against its published figures: 3.3 N peak (CHAI3D,
# CPhantomDevices.cpp; datasheet) and 0.88 N continuous (datasheet), params peak_force and
# continuous_force of the file. At the nominal pose q = (0, 0.6, 0.4) (the docs' example, near
# the middle of the workspace) the isotropic force, the force the device renders in every
# direction, is the continuous figure; its strongest directions reach past the peak figure.
title: Omni — force capability from the effort limits, against the published 3.3 N peak and 0.88 N continuous
source: beyond the sheet (CHAI3D, SensAble's datasheet)
question: Which of the Omni's published force figures do its effort limits correspond to?
robot: omni
kind: force_capability
inputs:
  q: [0, 0.6, 0.4]
  directions: [[0, 0, 1], [0, 0, -1], [0, 1, 0], [1, 0, 0]]
  slice: {offset: [0, 0, 0], axis_u: [0, 1, 0], axis_v: [0, 0, 1], extent: 0.06, resolution: 25}
expect:
  - {quantity: isotropic, value: continuous_force, tol: 0.01, note: "0.88 N in every direction: the continuous figure"}
  - {quantity: peak, op: ">=", value: peak_force, note: "the corners of the set reach past 3.3 N"}
  - {quantity: "max_force[0]", op: "<=", value: peak_force, note: "but upwards it cannot give 3.3 N"}
  - {quantity: bounded, op: is, value: true}
  - {quantity: map_isotropic_min, op: "<=", value: continuous_force, note: "nor everywhere on the slice"}
